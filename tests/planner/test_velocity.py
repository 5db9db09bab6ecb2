"""Velocity profiles: integral = path length, acceleration and speed limits, waits, kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from kg.grid import Cell, GridFrame
from kg.trajectory import RobotParams
from ontology.errors import InputError
from planner.errors import PlanningError
from planner.plan import TimedPath, Wait
from planner.velocity import ProfileParams, stop_speed, time_parametrise

RES = 0.5


def timed(cells: list[Cell] | tuple[Cell, ...], waits: tuple[Wait, ...] = ()) -> TimedPath:
    """``cells`` one second apart, robot ``r`` with default limits."""
    return TimedPath(
        robot="r",
        params=RobotParams("r"),
        cells=tuple(cells),
        times=tuple(float(i) for i in range(len(cells))),
        waits=waits,
    )


def straight(n: int, *, row: int = 0) -> TimedPath:
    return timed([Cell(row, c) for c in range(n)])


def frame_for(path: TimedPath) -> GridFrame:
    """The smallest frame holding the path's cells (RES cells)."""
    rows = max(c.row for c in path.cells) + 1
    cols = max(c.col for c in path.cells) + 1
    return GridFrame(rows=rows, cols=cols, resolution=RES)


def test_straight_trapezoid_matches_hand_computed_duration() -> None:
    # 10 cells = 9 edges of 0.5 m = 4.5 m; v_max 1, a 0.5, dt 0.1. Continuous time: 2 s up, 2.5 s
    # cruise, 2 s down = 6.5 s. Sampled (speed held over each step): up through 0.05, 0.10, ...,
    # 1.00 in 20 steps (0.005 * 210 = 1.05 m, 2.0 s), down through 0.95, ..., 0.05 in 19 steps
    # (0.95 m, 1.9 s), cruise 4.5 - 2.0 = 2.5 m (2.5 s): 6.4 s.
    robot = RobotParams("r", max_speed=1.0, max_acceleration=0.5)
    path = straight(10)
    tr = time_parametrise(path, robot, frame_for(path))
    assert tr.length == pytest.approx(4.5)
    assert tr.arrival_time == pytest.approx(6.4)
    assert abs(tr.arrival_time - 6.5) <= tr.dt + 1e-9
    assert tr.v.max() == pytest.approx(1.0)
    assert tr.s[-1] == pytest.approx(4.5)
    assert tr.v[-1] == 0.0


def test_integral_of_velocity_is_the_path_length() -> None:
    robot = RobotParams("r", max_speed=0.8, max_acceleration=0.6)
    cells = [Cell(0, c) for c in range(6)] + [Cell(r, 5) for r in range(1, 6)]
    cells += [Cell(5 + i, 5 + i) for i in range(1, 4)]
    path = timed(cells)
    tr = time_parametrise(path, robot, frame_for(path))
    expected = 10 * RES + 3 * RES * math.sqrt(2)
    # The rectangle rule the sampler integrates with is exact ...
    assert np.sum(tr.v * tr.dt) == pytest.approx(expected, abs=1e-9)
    # ... and the trapezoid integral of the sampled curve is within one step's travel.
    assert abs(np.trapezoid(tr.v, tr.t) - expected) <= robot.max_speed * tr.dt
    # positions are that integral along the path
    np.testing.assert_allclose(np.cumsum(tr.v * tr.dt)[:-1], tr.s[1:], atol=1e-9)


def test_stop_speed_is_the_exact_discrete_braking_curve() -> None:
    a, dt = 0.5, 0.1
    d = 1.234
    v = stop_speed(d, a, dt)
    travelled = 0.0
    steps = 0
    while v > 1e-12:
        travelled += v * dt
        nxt = stop_speed(d - travelled, a, dt)
        assert v - nxt == pytest.approx(a * dt, abs=1e-9) or nxt == pytest.approx(0.0)
        v = nxt
        steps += 1
    assert travelled == pytest.approx(d, abs=1e-9)
    assert steps < 100
    assert stop_speed(0.0, a, dt) == 0.0
    assert stop_speed(a * dt * dt, a, dt) == pytest.approx(a * dt)


def test_per_cell_speed_limit_is_respected() -> None:
    robot = RobotParams("r", max_speed=1.0, max_acceleration=0.5)
    path = straight(20)
    fr = frame_for(path)
    limits = np.full(fr.shape, np.inf)
    limits[0, 8:12] = 0.3
    tr = time_parametrise(path, robot, fr, speed_limits=limits)
    cells = fr.cells_of(np.stack([tr.x, tr.y], 1))
    # samples that start inside a limited cell and stay in it for the step
    inside = (cells[:, 1] >= 8) & (cells[:, 1] <= 11)
    assert inside.any()
    assert tr.v[inside].max() <= 0.3 + 1e-9
    assert tr.v.max() == pytest.approx(1.0)
    # a zero limit on the path cannot be driven
    limits[0, 5] = 0.0
    with pytest.raises(PlanningError, match="speed limit"):
        time_parametrise(path, robot, fr, speed_limits=limits)


def test_replayed_speed_lowers_the_target() -> None:
    robot = RobotParams("r")
    path = straight(20)
    fr = frame_for(path)
    seen: list[tuple[str, Cell, float]] = []

    def replay(robot_id: str, cell: Cell, s_m: float) -> float | None:
        seen.append((robot_id, cell, s_m))
        return 0.25 if 5 <= cell.col <= 14 else None

    tr = time_parametrise(path, robot, fr, speed_source=replay)
    assert len(seen) == 20 and seen[3] == ("r", Cell(0, 3), pytest.approx(1.5))
    cells = fr.cells_of(np.stack([tr.x, tr.y], 1))
    mid = (cells[:, 1] >= 7) & (cells[:, 1] <= 12)
    assert tr.v[mid].max() <= 0.25 + 1e-9
    assert tr.v_planned[mid].max() <= 0.25 + 1e-9


def test_robot_stops_at_wait_cells_and_leaves_at_the_planned_release() -> None:
    doc = {
        "id": "r",
        "params": {"id": "r"},
        "path": [[0, c] for c in range(8)],
        "times": [float(c) for c in range(8)],
        "waits": [{"at": [0, 4], "from": 4.0, "to": 9.0, "reason": "gate"}],
    }
    path = TimedPath.model_validate(doc)
    tr = time_parametrise(path, RobotParams("r"), frame_for(path))
    s_wait = 4 * RES
    at_wait = np.isclose(tr.s, s_wait)
    # standing from arrival until the step on which it drives off
    assert np.all(tr.v[at_wait][:-1] == 0.0) and at_wait.sum() > 10
    leave = tr.t[at_wait].max()
    assert leave >= 9.0 - 1e-9
    assert leave < 9.0 + tr.dt + 1e-9
    # a late robot waits the planned duration after its arrival
    slow = RobotParams("r", max_speed=0.2)
    tr2 = time_parametrise(path, slow, frame_for(path))
    at2 = np.isclose(tr2.s, s_wait)
    arrive, leave2 = tr2.t[at2].min(), tr2.t[at2].max()
    assert arrive > 9.0
    assert leave2 - arrive == pytest.approx(5.0, abs=tr.dt + 1e-9)


def test_repeated_cell_is_a_wait() -> None:
    doc = {
        "id": "r",
        "params": {"id": "r"},
        "path": [[0, 0], [0, 1], [0, 1], [0, 1], [0, 2]],
        "times": [0, 1, 3, 6, 7],
    }
    path = TimedPath.model_validate(doc)
    tr = time_parametrise(path, RobotParams("r"), frame_for(path))
    at = np.isclose(tr.s, RES)
    assert tr.t[at].max() >= 6.0 - 1e-9
    assert np.all(tr.v[at][:-1] == 0.0)


def test_reversal_drives_backwards() -> None:
    cells = [Cell(0, c) for c in range(5)] + [Cell(0, c) for c in range(3, -1, -1)]
    path = timed(cells)
    tr = time_parametrise(path, RobotParams("r"), frame_for(path))
    back = tr.s > 4 * RES + 1e-6
    assert back.any()
    moving_back = back & (tr.v > 0)
    assert np.all(tr.v_body[moving_back] < 0)
    # heading stays east (0 rad) while reversing: no spin
    assert np.allclose(tr.heading[moving_back], 0.0, atol=1e-9)
    assert np.abs(tr.omega).max() == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.abs(np.diff(tr.v_body)) <= tr.robot.max_acceleration * tr.dt + 1e-9)


def test_differential_drive_wheel_speeds() -> None:
    robot = RobotParams("r", wheel_base=0.5, wheel_radius=0.1)
    cells = [Cell(5, c) for c in range(6)] + [Cell(r, 5) for r in range(4, -1, -1)]
    path = timed(cells)
    tr = time_parametrise(path, robot, frame_for(path))
    # forward: v = r (wl + wr) / 2, omega = r (wr - wl) / b
    np.testing.assert_allclose(0.1 * (tr.wheel_left + tr.wheel_right) / 2, tr.v_body, atol=1e-9)
    np.testing.assert_allclose(0.1 * (tr.wheel_right - tr.wheel_left) / 0.5, tr.omega, atol=1e-9)
    # a left turn (east -> north): positive omega, heading ends at +90 degrees
    assert tr.omega.max() > 0 and tr.omega.min() >= -1e-9
    assert tr.heading[-1] == pytest.approx(math.pi / 2)
    # the turn is spread over the half-cells around the corner: rotation = integral of omega
    assert np.sum(tr.omega * tr.dt) == pytest.approx(math.pi / 2, abs=1e-6)
    straight_part = tr.s < 2.0
    assert np.allclose(tr.omega[straight_part], 0.0)


def test_bad_inputs_are_reported() -> None:
    path = straight(5)
    with pytest.raises(InputError, match="outside"):
        time_parametrise(path, RobotParams("r"), GridFrame(rows=1, cols=3, resolution=RES))
    with pytest.raises(InputError, match="shape"):
        time_parametrise(
            path, RobotParams("r"), frame_for(path), speed_limits=np.ones((2, 2), dtype=float)
        )
    with pytest.raises(ValidationError, match="max_speed"):
        RobotParams("r", max_speed=0.0)
    with pytest.raises(InputError):
        ProfileParams(rate_hz=0)


_MOVES = [(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1), (0, 0)]


@st.composite
def random_paths(draw: st.DrawFn) -> tuple[TimedPath, np.ndarray, RobotParams, float]:
    n = draw(st.integers(2, 25))
    cells = [Cell(10, 10)]
    for _ in range(n):
        dr, dc = draw(st.sampled_from(_MOVES))
        r, c = cells[-1]
        cells.append(Cell(min(max(r + dr, 0), 19), min(max(c + dc, 0), 19)))
    times = tuple(float(i) for i in range(len(cells)))
    waits: tuple[Wait, ...] = ()
    if draw(st.booleans()):
        j = draw(st.integers(0, len(cells) - 1))
        end = times[j] + draw(st.floats(0.0, 5.0))
        waits = (Wait(at=cells[j], start=times[j], end=end, reason="w"),)
    limits = np.full((20, 20), np.inf)
    for _ in range(draw(st.integers(0, 6))):
        r, c = draw(st.integers(0, 19)), draw(st.integers(0, 19))
        limits[r, c] = draw(st.floats(0.05, 1.5))
    robot = RobotParams(
        "r",
        max_speed=draw(st.floats(0.2, 2.0)),
        max_acceleration=draw(st.floats(0.2, 3.0)),
    )
    rate = draw(st.sampled_from([5.0, 10.0, 20.0]))
    path = TimedPath(robot="r", params=robot, cells=tuple(cells), times=times, waits=waits)
    return path, limits, robot, rate


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_paths())
def test_profile_invariants(case: tuple[TimedPath, np.ndarray, RobotParams, float]) -> None:
    path, limits, robot, rate = case
    tr = time_parametrise(
        path,
        robot,
        GridFrame(rows=20, cols=20, resolution=RES),
        speed_limits=limits,
        params=ProfileParams(rate),
    )
    dt = tr.dt
    # the position is the integral of the velocity, ending at the path length
    assert tr.s[-1] == pytest.approx(tr.length, abs=1e-9)
    assert np.sum(tr.v * dt) == pytest.approx(tr.length, abs=1e-8)
    # speeds within [0, v_max], acceleration within the limit (body frame, reversals included)
    assert tr.v.min() >= 0.0
    assert tr.v.max() <= robot.max_speed + 1e-9
    assert np.all(np.abs(np.diff(tr.v_body)) <= robot.max_acceleration * dt + 1e-9)
    # time only moves forwards on the sampling grid
    np.testing.assert_allclose(np.diff(tr.t), dt)
    assert np.all(np.diff(tr.s) >= -1e-12)
    # every wait is honoured: the robot is not past its wait vertex before the release
    for w in path.waits:
        candidates = [k for k, c in enumerate(path.cells) if c == w.at]
        j = min(candidates, key=lambda k: abs(path.times[k] - w.start))
        s_wait = tr.geometry.s[tr.geometry.entry_vertex[j]]
        early = tr.t < w.end - 1e-9
        assert np.all(tr.s[early] <= s_wait + 1e-9)
