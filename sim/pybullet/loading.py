"""The twin's loading scenario: a robot carrying a planned load through a turning manoeuvre.

The items of a :class:`sim.loading.LoadPlan` are boxes of their mass and size on the robot's deck
(a tray with a low rim). The robot accelerates straight, turns at a fixed yaw rate and brakes
(:class:`Manoeuvre`); :func:`run_load` measures, at every physics step, the robot's tilt (angle of
its up axis from the vertical), how far each item has moved on the deck (in the robot's frame),
and how far each item has tilted, and reports whether the robot tipped (its tilt exceeded
``tip_angle_rad``), how long a wheel or caster was off the ground, and whether the load slid (an
item moved more than ``slide_m``).
"""

from __future__ import annotations

__all__ = ["LoadRun", "Manoeuvre", "run_load"]

import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p

from sim.errors import SimulationError
from sim.loading import LoadPlan
from sim.pybullet.robots import DiffDriveRobot, DriveParams
from sim.pybullet.world import build_world
from sim.site import TwinSite


@dataclass(frozen=True, slots=True)
class Manoeuvre:
    """Straight at ``speed`` for ``straight_s``, a turn at ``yaw_rate`` for ``turn_s``, then a stop.

    The defaults are a brisk turn of about 0.45 m radius: 1.8 m/s^2 lateral acceleration.
    """

    speed: float = 0.9
    yaw_rate: float = 2.0
    straight_s: float = 2.5
    turn_s: float = 2.5
    stop_s: float = 2.0


@dataclass(frozen=True, slots=True)
class LoadRun:
    """What the manoeuvre did to the robot and its load."""

    com_offset_m: float
    max_tilt_rad: float
    max_shift_m: float  # largest displacement of an item on the deck
    max_item_tilt_rad: float
    lifted_s: float  # longest time a wheel or caster was off the ground
    tipped: bool
    slid: bool
    sim_s: float
    wall_s: float
    shifts: dict[str, float]

    def to_dict(self) -> dict[str, object]:
        return {
            "com_offset_m": round(self.com_offset_m, 4),
            "max_tilt_deg": round(math.degrees(self.max_tilt_rad), 2),
            "max_shift_m": round(self.max_shift_m, 4),
            "max_item_tilt_deg": round(math.degrees(self.max_item_tilt_rad), 2),
            "lifted_s": round(self.lifted_s, 3),
            "tipped": self.tipped,
            "slid": self.slid,
            "shifts_m": {k: round(v, 4) for k, v in self.shifts.items()},
            "sim_seconds": round(self.sim_s, 3),
            "wall_seconds": round(self.wall_s, 3),
        }


def _local(
    client: int, base: tuple[float, ...], orn: tuple[float, ...], pos: tuple[float, ...]
) -> tuple[float, float, float]:
    inv_p, inv_o = p.invertTransform(base, orn, physicsClientId=client)
    q, _ = p.multiplyTransforms(inv_p, inv_o, pos, (0, 0, 0, 1), physicsClientId=client)
    return (float(q[0]), float(q[1]), float(q[2]))


def run_load(
    plan: LoadPlan,
    *,
    manoeuvre: Manoeuvre | None = None,
    wheel_base: float = 0.55,
    wheel_radius: float = 0.165,
    footprint_radius: float = 0.35,
    robot_mass: float = 60.0,
    item_friction: float = 0.5,
    physics_hz: float = 240.0,
    tip_angle_rad: float = 0.15,
    slide_m: float = 0.02,
    gui: bool = False,
) -> LoadRun:
    """Drive ``plan``'s load on a robot through the manoeuvre and measure it (own pybullet client).

    Raises
    ------
    SimulationError
        When the load plan's tray is larger than the robot's deck, or pybullet fails.
    """
    m = manoeuvre or Manoeuvre()
    try:
        client = p.connect(p.GUI if gui else p.DIRECT)
    except p.error as exc:
        raise SimulationError(f"cannot start pybullet: {exc}") from exc
    wall0 = time.perf_counter()
    try:
        c = client
        p.setTimeStep(1.0 / physics_hz, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=30, physicsClientId=c)
        flat = TwinSite(
            map_iri="",
            shape=(1, 1),
            resolution=40.0,
            origin=(-20.0, -20.0),
            obstacles=np.zeros((1, 1), dtype=np.bool_),
            terrain=np.full((1, 1), -1, dtype=np.int64),
            surfaces=(),
        )
        world = build_world(c, flat)
        with tempfile.TemporaryDirectory(prefix="intero-load-") as tmp:
            robot = DiffDriveRobot(
                c,
                name="carrier",
                footprint_radius=footprint_radius,
                wheel_base=wheel_base,
                wheel_radius=wheel_radius,
                max_speed=max(m.speed + m.yaw_rate * wheel_base / 2, 0.1),
                x=0.0,
                y=0.0,
                yaw=0.0,
                urdf_dir=Path(tmp),
                drive=DriveParams(mass_kg=robot_mass, stall_pull_g=2.0),
            )
        deck_l, deck_w = robot.deck_size
        if plan.tray.length > deck_l + 1e-6 or plan.tray.width > deck_w + 1e-6:
            raise SimulationError(
                f"the {plan.tray.length} x {plan.tray.width} m tray does not fit the robot's "
                f"{deck_l:.3f} x {deck_w:.3f} m deck"
            )
        z0 = robot.deck_height
        items: dict[str, int] = {}
        for pl in plan.placements:
            half = [s / 2 for s in pl.size]
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            vis = p.createVisualShape(
                p.GEOM_BOX, halfExtents=half, rgbaColor=(0.7, 0.4, 0.2, 1), physicsClientId=c
            )
            body = p.createMultiBody(
                pl.item.mass, col, vis, (pl.x, pl.y, z0 + half[2] + 0.001), physicsClientId=c
            )
            p.changeDynamics(body, -1, lateralFriction=item_friction, physicsClientId=c)
            items[pl.item.name] = body
        for _ in range(int(0.5 * physics_hz)):  # settle
            robot.apply_drive(world.floor)
            p.stepSimulation(physicsClientId=c)
        bpos, born = p.getBasePositionAndOrientation(robot.body, physicsClientId=c)
        start = {
            n: _local(c, bpos, born, p.getBasePositionAndOrientation(b, physicsClientId=c)[0])
            for n, b in items.items()
        }
        shifts = dict.fromkeys(items, 0.0)
        max_tilt = max_item_tilt = 0.0
        lifted = longest = 0.0
        h = 1.0 / physics_hz
        total = m.straight_s + m.turn_s + m.stop_s
        steps = int(total * physics_hz)
        for k in range(steps):
            t = k * h
            if t < m.straight_s:
                v = min(m.speed, m.speed * t / 1.0)  # 1 s ramp
                robot.command(v, 0.0)
            elif t < m.straight_s + m.turn_s:
                robot.command(m.speed, m.yaw_rate)
            else:
                robot.command(0.0, 0.0)
            robot.apply_drive(world.floor)
            p.stepSimulation(physicsClientId=c)
            if k % 4:
                continue
            st = robot.state()
            max_tilt = max(max_tilt, st.tilt)
            touching = {
                pt[3]
                for pt in p.getContactPoints(bodyA=robot.body, bodyB=world.floor, physicsClientId=c)
            }
            wheels = {robot.left, robot.right, *robot.casters}
            if not wheels <= touching:
                lifted += 4 * h
                longest = max(longest, lifted)
            else:
                lifted = 0.0
            bpos, born = p.getBasePositionAndOrientation(robot.body, physicsClientId=c)
            for n, b in items.items():
                pos, orn = p.getBasePositionAndOrientation(b, physicsClientId=c)
                q = _local(c, bpos, born, pos)
                shifts[n] = max(shifts[n], math.hypot(q[0] - start[n][0], q[1] - start[n][1]))
                mat = p.getMatrixFromQuaternion(orn, physicsClientId=c)
                max_item_tilt = max(max_item_tilt, math.acos(max(-1.0, min(1.0, mat[8]))))
        max_shift = max(shifts.values(), default=0.0)
        tipped = max_tilt > tip_angle_rad
        return LoadRun(
            com_offset_m=plan.offset,
            max_tilt_rad=max_tilt,
            max_shift_m=max_shift,
            max_item_tilt_rad=max_item_tilt,
            lifted_s=longest,
            tipped=tipped,
            slid=max_shift > slide_m,
            sim_s=steps * h,
            wall_s=time.perf_counter() - wall0,
            shifts=shifts,
        )
    finally:
        p.disconnect(physicsClientId=client)
