"""The twin's differential-drive robots: wheel speeds, the drive over terrain, path tracking."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from kg.geometry import PathGeometry
from kg.grid import Cell, GridFrame
from sim.pybullet.robots import DiffDriveRobot, DriveParams, PurePursuit, robot_urdf, wheel_speeds
from sim.pybullet.world import build_world
from sim.site import TwinSite

pytestmark = pytest.mark.sim

HZ = 240.0


@pytest.fixture
def client() -> Iterator[int]:
    cid = p.connect(p.DIRECT)
    p.setTimeStep(1.0 / HZ, physicsClientId=cid)
    p.setPhysicsEngineParameter(numSolverIterations=15, physicsClientId=cid)
    yield cid
    p.disconnect(physicsClientId=cid)


def _flat(client: int, size: int = 60) -> int:
    site = TwinSite(
        map_iri="",
        shape=(size, size),
        resolution=0.5,
        origin=(0.0, 0.0),
        obstacles=np.zeros((size, size), dtype=np.bool_),
        terrain=np.full((size, size), -1, dtype=np.int64),
        surfaces=(),
    )
    return build_world(client, site).floor


def _robot(client: int, tmp: Path, **kw: float) -> DiffDriveRobot:
    args = {"x": 2.0, "y": 2.0, "yaw": 0.0} | kw
    return DiffDriveRobot(
        client,
        name=f"r{len(list(tmp.iterdir()))}",
        footprint_radius=0.35,
        wheel_base=0.55,
        wheel_radius=0.165,
        max_speed=1.0,
        urdf_dir=tmp,
        drive=DriveParams(mass_kg=100.0),
        **args,
    )


def test_wheel_speeds_by_hand() -> None:
    # (v -/+ w b/2) / r with b = 0.5, r = 0.1
    assert wheel_speeds(1.0, 0.0, wheel_base=0.5, wheel_radius=0.1) == (10.0, 10.0)
    assert wheel_speeds(1.0, 2.0, wheel_base=0.5, wheel_radius=0.1) == (5.0, 15.0)
    assert wheel_speeds(0.0, 1.0, wheel_base=0.5, wheel_radius=0.1) == (-2.5, 2.5)
    assert wheel_speeds(-0.5, 0.0, wheel_base=0.5, wheel_radius=0.1) == (-5.0, -5.0)
    left, right = wheel_speeds(0.8, -0.4, wheel_base=0.55, wheel_radius=0.165)
    assert left == pytest.approx((0.8 + 0.4 * 0.275) / 0.165)
    assert right == pytest.approx((0.8 - 0.4 * 0.275) / 0.165)


def test_urdf_has_the_store_geometry() -> None:
    text = robot_urdf(
        "x", footprint_radius=0.3, wheel_base=0.42, wheel_radius=0.1, drive=DriveParams()
    )
    assert 'xyz="0 0.21 0"' in text and 'xyz="0 -0.21 0"' in text
    assert text.count('radius="0.1"') == 4  # two wheels, visual and collision


def _drive(client: int, floor: int, robots: list[DiffDriveRobot], seconds: float) -> None:
    for _ in range(int(seconds * HZ)):
        for r in robots:
            r.apply_drive(floor)
        p.stepSimulation(physicsClientId=client)


def test_commanded_speed_and_yaw_rate_are_executed(client: int, tmp_path: Path) -> None:
    floor = _flat(client)
    r = _robot(client, tmp_path)
    r.command(0.8, 0.0)
    _drive(client, floor, [r], 4.0)
    st = r.state()
    assert st.v == pytest.approx(0.8, rel=0.05)  # a few per cent of wheel slip
    assert abs(st.y - 2.0) < 0.05  # straight
    r.command(0.5, 0.5)
    _drive(client, floor, [r], 3.0)
    st = r.state()
    assert st.w == pytest.approx(0.5, rel=0.1)
    assert st.v == pytest.approx(0.5, rel=0.1)


def test_terrain_slows_a_robot(client: int, tmp_path: Path) -> None:
    """Rolling resistance C_rr against the motors' torque-speed line: the robot settles where
    they meet, below the ideal v_free (1 - C_rr m g / F_s) = 1.2 (1 - C_rr / 0.6) m/s because the
    wheels also slip a little. Paved ground keeps the commanded speed; gravel and mud do not."""
    floor = _flat(client)
    coefficients = {"paved": 0.015, "gravel": 0.14, "loose gravel": 0.22, "mud": 0.32}
    robots = {}
    for k, (name, c_rr) in enumerate(coefficients.items()):
        r = _robot(client, tmp_path, y=2.0 + 3.0 * k)
        r.set_surface(0.9, c_rr)
        r.command(1.0, 0.0)
        robots[name] = r
    _drive(client, floor, list(robots.values()), 8.0)
    speeds = {name: r.state().v for name, r in robots.items()}
    assert speeds["paved"] > 0.93
    assert speeds["paved"] > speeds["gravel"] > speeds["mud"]
    assert speeds["loose gravel"] > speeds["mud"]
    assert speeds["gravel"] < 0.9 * speeds["paved"]
    assert speeds["mud"] < 0.6 * speeds["paved"]
    for name, c_rr in coefficients.items():
        assert speeds[name] < 1.2 * (1.0 - c_rr / 0.6) + 0.01, name  # the model bounds it


def _follow(
    client: int, tmp: Path, cells: list[Cell], speed: float, seconds: float
) -> tuple[PathGeometry, PurePursuit, list[float], DiffDriveRobot]:
    frame = GridFrame(rows=60, cols=60, resolution=0.5)
    floor = _flat(client)
    g = PathGeometry.from_cells(cells, frame)
    tracker = PurePursuit(g.xy, g.s, g.edge_direction)
    yaw0 = float(g.heading(np.zeros(1))[0])
    r = _robot(client, tmp, x=float(g.xy[0, 0]), y=float(g.xy[0, 1]), yaw=yaw0)
    errors = []
    for k in range(int(seconds * HZ)):
        if k % 6 == 0:
            st = r.state()
            remaining = g.length - tracker.s
            # slow down to stop at the end, as the executive's profile does
            v = min(speed, math.sqrt(max(2 * 0.5 * max(remaining - 0.02, 0.0), 0.0)) + 0.02)
            r.command(*tracker.control(st.x, st.y, st.yaw, v if remaining > 0.03 else 0.0))
            pts = g.position(np.linspace(0, g.length, 400))
            errors.append(float(np.min(np.hypot(pts[:, 0] - st.x, pts[:, 1] - st.y))))
        r.apply_drive(floor)
        p.stepSimulation(physicsClientId=client)
    return g, tracker, errors, r


def test_straight_path_within_3_cm(client: int, tmp_path: Path) -> None:
    cells = [Cell(30, c) for c in range(5, 25)]
    g, tracker, errors, r = _follow(client, tmp_path, cells, 0.8, 16.0)
    assert max(errors) < 0.03
    st = r.state()
    end = g.xy[-1]
    assert math.hypot(st.x - end[0], st.y - end[1]) < 0.1
    assert tracker.s == pytest.approx(g.length, abs=0.1)


def test_curved_path_within_12_cm(client: int, tmp_path: Path) -> None:
    # east, a diagonal, north: two 45-degree corners
    cells = [Cell(40, c) for c in range(5, 15)]
    cells += [Cell(40 - k, 14 + k) for k in range(1, 6)]
    cells += [Cell(35 - k, 19) for k in range(1, 10)]
    g, tracker, errors, _r = _follow(client, tmp_path, cells, 0.6, 25.0)
    assert max(errors) < 0.12
    assert tracker.s == pytest.approx(g.length, abs=0.1)


def test_reversal_drives_back_and_progress_never_decreases(client: int, tmp_path: Path) -> None:
    out = [Cell(30, c) for c in range(5, 15)]
    cells = out + out[-2::-1]  # forwards, then reverse out the same way
    frame = GridFrame(rows=60, cols=60, resolution=0.5)
    floor = _flat(client)
    g = PathGeometry.from_cells(cells, frame)
    assert g.reversals
    tracker = PurePursuit(g.xy, g.s, g.edge_direction)
    r = _robot(client, tmp_path, x=float(g.xy[0, 0]), y=float(g.xy[0, 1]))
    seen, backwards = [], []
    for k in range(int(30 * HZ)):
        if k % 6 == 0:
            st = r.state()
            ahead = [g.s[i] for i in sorted(g.reversals) if g.s[i] > tracker.s + 0.02]
            stop = ahead[0] if ahead else g.length
            remaining = stop - tracker.s
            v = min(0.6, math.sqrt(max(remaining - 0.02, 0.0)) + 0.02)
            r.command(*tracker.control(st.x, st.y, st.yaw, v if remaining > 0.03 else 0.0))
            seen.append(tracker.s)
            backwards.append(st.v < -0.1)
        r.apply_drive(floor)
        p.stepSimulation(physicsClientId=client)
    assert all(b >= a for a, b in itertools.pairwise(seen))
    assert any(backwards)
    st = r.state()
    assert math.hypot(st.x - g.xy[0, 0], st.y - g.xy[0, 1]) < 0.12
    assert abs(math.cos(st.yaw) - 1.0) < 0.05  # it reversed: still facing east
