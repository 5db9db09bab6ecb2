"""The twin's loading scenario: a robot carrying a planned load through a turning manoeuvre.

The items of a :class:`sim.loading.LoadPlan` are boxes of their mass, size and surface friction on
the robot's deck (a tray of the plan's friction with a low rim), stacked where the plan stacks
them. The robot drives the :class:`Manoeuvre`: it accelerates straight to ``speed``, enters a
turn of ``radius`` (lateral acceleration ``speed**2 / radius``), holds it through ``turn_deg``,
leaves it and brakes -- every wheel's acceleration within ``max_acceleration`` (the robot's
stored limit), so the load feels the turn and not a jolt. :func:`run_load` measures, every fourth
physics step, how far each item has moved on the deck (in the robot's frame: *load
displacement*), how far each item has tilted against the deck (*load tilt*) and the robot's own
tilt, and reports whether the load slid (an item moved more than ``slide_m``) or tipped (an item
tilted more than ``tip_deg``, or the robot more than ``robot_tip_deg``: a wheel lifted).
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
    """Accelerate straight to ``speed`` (m/s), hold it ``straight_s``, turn (``left`` or right) on
    ``radius`` (m) through ``turn_deg``, straighten, brake to a stop and stand ``settle_s``; every
    ramp at the wheels' ``max_acceleration`` (m/s^2).

    The defaults: amr2's stored limits (1.0 m/s, 1.0 m/s^2) in a 0.4 m turn (2.5 rad/s), 2.5 m/s^2
    (0.25 g) lateral acceleration at the robot's centre -- an item on the outer side of the deck
    feels more, ``yaw_rate**2`` times its distance from the turn's centre.
    """

    speed: float = 1.0
    radius: float = 0.4
    max_acceleration: float = 1.0
    left: bool = True
    straight_s: float = 0.5
    turn_deg: float = 180.0
    settle_s: float = 1.0

    def __post_init__(self) -> None:
        if not (self.speed >= 0 and self.radius > 0 and self.max_acceleration > 0):
            raise SimulationError("a manoeuvre needs speed >= 0, radius > 0, max_acceleration > 0")

    @property
    def yaw_rate(self) -> float:
        return self.speed / self.radius

    @property
    def lateral_acceleration(self) -> float:
        return self.speed**2 / self.radius

    def schedule(self, wheel_base: float) -> list[tuple[float, float, float]]:
        """``(duration_s, v_end, w_end)`` segments, ramped linearly from the previous end."""
        a = self.max_acceleration
        v, w = self.speed, self.yaw_rate
        ramp_v = v / a
        # the outer wheel's extra speed w b / 2 is ramped at the same wheel acceleration
        ramp_w = (w * wheel_base / 2) / a
        turn_s = math.radians(self.turn_deg) / w if w > 0 else 0.0
        hold = max(turn_s - ramp_w, 0.0)
        return [
            (ramp_v, v, 0.0),
            (self.straight_s, v, 0.0),
            (ramp_w, v, w if self.left else -w),
            (hold, v, w if self.left else -w),
            (ramp_w, v, 0.0),
            (self.straight_s, v, 0.0),
            (ramp_v, 0.0, 0.0),
            (self.settle_s, 0.0, 0.0),
        ]

    def to_dict(self) -> dict[str, float | str]:
        return {
            "speed_m_s": self.speed,
            "radius_m": self.radius,
            "yaw_rate_rad_s": round(self.yaw_rate, 4),
            "lateral_acceleration_m_s2": round(self.lateral_acceleration, 4),
            "lateral_acceleration_g": round(self.lateral_acceleration / 9.81, 4),
            "max_acceleration_m_s2": self.max_acceleration,
            "turn_deg": self.turn_deg,
            "turn": "left" if self.left else "right",
        }


@dataclass(frozen=True, slots=True)
class LoadRun:
    """What the manoeuvre did to the robot and its load."""

    com_offset_m: float
    com_height_m: float
    max_tilt_rad: float  # the robot's
    max_shift_m: float  # largest displacement of an item on the deck
    final_shift_m: float  # largest displacement left at the end
    max_item_tilt_rad: float  # largest tilt of an item against the deck
    lifted_s: float  # longest time a wheel or caster was off the ground
    tipped: bool
    slid: bool
    sim_s: float
    wall_s: float
    shifts: dict[str, float]
    item_tilts: dict[str, float]

    def to_dict(self) -> dict[str, object]:
        return {
            "com_offset_m": round(self.com_offset_m, 4),
            "com_height_m": round(self.com_height_m, 4),
            "max_robot_tilt_deg": round(math.degrees(self.max_tilt_rad), 2),
            "max_displacement_m": round(self.max_shift_m, 4),
            "final_displacement_m": round(self.final_shift_m, 4),
            "max_load_tilt_deg": round(math.degrees(self.max_item_tilt_rad), 2),
            "lifted_s": round(self.lifted_s, 3),
            "tipped": self.tipped,
            "slid": self.slid,
            "displacement_m": {k: round(v, 4) for k, v in self.shifts.items()},
            "tilt_deg": {k: round(math.degrees(v), 2) for k, v in self.item_tilts.items()},
            "sim_seconds": round(self.sim_s, 3),
            "wall_seconds": round(self.wall_s, 3),
        }


def _relative(
    client: int,
    base: tuple[float, ...],
    orn: tuple[float, ...],
    pos: tuple[float, ...],
    item_orn: tuple[float, ...],
) -> tuple[tuple[float, float, float], float]:
    """An item's position in the robot's frame and its tilt against the deck (rad)."""
    inv_p, inv_o = p.invertTransform(base, orn, physicsClientId=client)
    q, o = p.multiplyTransforms(inv_p, inv_o, pos, item_orn, physicsClientId=client)
    m = p.getMatrixFromQuaternion(o, physicsClientId=client)
    return (float(q[0]), float(q[1]), float(q[2])), math.acos(max(-1.0, min(1.0, m[8])))


def run_load(
    plan: LoadPlan,
    *,
    manoeuvre: Manoeuvre | None = None,
    wheel_base: float = 0.55,
    wheel_radius: float = 0.165,
    footprint_radius: float = 0.35,
    robot_mass: float = 100.0,
    physics_hz: float = 240.0,
    tip_deg: float = 10.0,
    robot_tip_deg: float = 3.0,
    slide_m: float = 0.02,
    gui: bool = False,
) -> LoadRun:
    """Drive ``plan``'s load on a robot through the manoeuvre and measure it (own pybullet client).

    The robot's geometry defaults to amr2's stored one (wheel base 0.55 m, wheel radius 0.165 m,
    footprint radius 0.35 m); its own mass to 100 kg (the store gives none; a 200 kg payload
    AMR weighs of the order of 100 kg).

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
        p.setPhysicsEngineParameter(numSolverIterations=50, physicsClientId=c)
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
        outer = m.speed + m.yaw_rate * wheel_base / 2
        with tempfile.TemporaryDirectory(prefix="intero-load-") as tmp:
            robot = DiffDriveRobot(
                c,
                name="carrier",
                footprint_radius=footprint_radius,
                wheel_base=wheel_base,
                wheel_radius=wheel_radius,
                max_speed=max(outer, 0.1),
                x=0.0,
                y=0.0,
                yaw=0.0,
                urdf_dir=Path(tmp),
                drive=DriveParams(mass_kg=robot_mass, stall_pull_g=1.0, smooth_wheels=True),
            )
        deck_l, deck_w = robot.deck_size
        if plan.tray.length > deck_l + 1e-6 or plan.tray.width > deck_w + 1e-6:
            raise SimulationError(
                f"the {plan.tray.length} x {plan.tray.width} m tray does not fit the robot's "
                f"{deck_l:.3f} x {deck_w:.3f} m deck"
            )
        # the deck (and its rim) is the tray's surface
        p.changeDynamics(robot.body, -1, lateralFriction=plan.tray.friction, physicsClientId=c)
        z0 = robot.deck_height
        items: dict[str, int] = {}
        for pl in plan.placements:
            half = [s / 2 for s in pl.size]
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            vis = p.createVisualShape(
                p.GEOM_BOX, halfExtents=half, rgbaColor=(0.7, 0.4, 0.2, 1), physicsClientId=c
            )
            body = p.createMultiBody(
                pl.item.mass,
                col,
                vis,
                (pl.x, pl.y, z0 + pl.base + half[2] + 0.001),
                physicsClientId=c,
            )
            p.changeDynamics(
                body, -1, lateralFriction=pl.item.friction, restitution=0.0, physicsClientId=c
            )
            items[pl.item.name] = body
        for _ in range(int(0.5 * physics_hz)):  # settle
            robot.apply_drive(world.floor)
            p.stepSimulation(physicsClientId=c)
        bpos, born = p.getBasePositionAndOrientation(robot.body, physicsClientId=c)
        start = {}
        for n, b in items.items():
            pos, orn = p.getBasePositionAndOrientation(b, physicsClientId=c)
            start[n] = _relative(c, bpos, born, pos, orn)[0]
        shifts = dict.fromkeys(items, 0.0)
        tilts = dict.fromkeys(items, 0.0)
        final = dict.fromkeys(items, 0.0)
        max_tilt = 0.0
        lifted = longest = 0.0
        h = 1.0 / physics_hz
        wheels = {robot.left, robot.right, *robot.casters}
        v0 = w0 = 0.0
        k = 0
        for duration, v1, w1 in m.schedule(wheel_base):
            n_steps = round(duration * physics_hz)
            for i in range(n_steps):
                f = (i + 1) / n_steps
                robot.command(v0 + (v1 - v0) * f, w0 + (w1 - w0) * f)
                robot.apply_drive(world.floor)
                p.stepSimulation(physicsClientId=c)
                k += 1
                if k % 4:
                    continue
                st = robot.state()
                max_tilt = max(max_tilt, st.tilt)
                touching = {
                    pt[3]
                    for pt in p.getContactPoints(
                        bodyA=robot.body, bodyB=world.floor, physicsClientId=c
                    )
                }
                if not wheels <= touching:
                    lifted += 4 * h
                    longest = max(longest, lifted)
                else:
                    lifted = 0.0
                bpos, born = p.getBasePositionAndOrientation(robot.body, physicsClientId=c)
                for n, b in items.items():
                    pos, orn = p.getBasePositionAndOrientation(b, physicsClientId=c)
                    q, tilt = _relative(c, bpos, born, pos, orn)
                    final[n] = math.hypot(q[0] - start[n][0], q[1] - start[n][1])
                    shifts[n] = max(shifts[n], final[n])
                    tilts[n] = max(tilts[n], tilt)
            v0, w0 = v1, w1
        max_shift = max(shifts.values(), default=0.0)
        max_item_tilt = max(tilts.values(), default=0.0)
        tipped = max_item_tilt > math.radians(tip_deg) or max_tilt > math.radians(robot_tip_deg)
        return LoadRun(
            com_offset_m=plan.offset,
            com_height_m=plan.com[2],
            max_tilt_rad=max_tilt,
            max_shift_m=max_shift,
            final_shift_m=max(final.values(), default=0.0),
            max_item_tilt_rad=max_item_tilt,
            lifted_s=longest,
            tipped=tipped,
            slid=max_shift > slide_m,
            sim_s=k * h,
            wall_s=time.perf_counter() - wall0,
            shifts=shifts,
            item_tilts=tilts,
        )
    finally:
        p.disconnect(physicsClientId=client)
