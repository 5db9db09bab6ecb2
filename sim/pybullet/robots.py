"""Differential-drive robots in pybullet: a URDF from the robot's parameters, wheel motors with a
torque-speed limit, terrain resistance, and a pure-pursuit tracker along a planned polyline.

The paper's Jetbots are "constructed from physically accurate articulated joints. The robot's speed
was first converted into individual wheel speeds, which were then sent as commands to the joint
drivers": :func:`wheel_speeds` is that conversion, ``(v -/+ w b / 2) / r`` for the left/right wheel,
and :meth:`DiffDriveRobot.drive` sends it to the two wheel joints' velocity motors.

Drive model (why the terrain matters): each wheel motor is a DC motor with a linear torque-speed
line, ``F(v) = F_stall (1 - |v| / v_free)`` at the wheel's rim, so a resisting force slows the robot
to where the line meets it instead of stopping it dead or being ignored. The ground resists with
``C_rr * N`` (rolling resistance coefficient of the cell's terrain times the measured wheel-ground
normal force, load included) against the direction of travel, and grips with the terrain's lateral
friction coefficient on the wheels. With a little wheel slip on top, mud (C_rr 0.32) slows an
empty robot from 1.0 m/s to about 0.35-0.45 m/s, gravel (0.14) to about 0.78 m/s.
"""

from __future__ import annotations

__all__ = [
    "DiffDriveRobot",
    "DriveParams",
    "PurePursuit",
    "TrackerParams",
    "robot_urdf",
    "wheel_speeds",
]

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pybullet as p

from sim.errors import SimulationError

FloatArray = npt.NDArray[np.float64]

GRAVITY = 9.81


def wheel_speeds(
    v: float, w: float, *, wheel_base: float, wheel_radius: float
) -> tuple[float, float]:
    """Left and right wheel angular speeds (rad/s) for body speed ``v`` (m/s) and yaw rate ``w``.

    The left wheel is on the robot's +y side (REP-103 body frame), so a positive (counter-clockwise)
    yaw rate turns it slower: ``left = (v - w b / 2) / r``, ``right = (v + w b / 2) / r``.

    Examples
    --------
    >>> wheel_speeds(1.0, 2.0, wheel_base=0.5, wheel_radius=0.1)
    (5.0, 15.0)
    """
    half = 0.5 * w * wheel_base
    return ((v - half) / wheel_radius, (v + half) / wheel_radius)


@dataclass(frozen=True, slots=True)
class DriveParams:
    """The twin's body and drive of one differential-drive robot (SI units).

    ``mass_kg`` is the robot's own mass (the store gives none: the default ties it to the rated
    payload, as for AMRs whose own mass is of the order of their payload); ``free_speed_factor``
    times the robot's top speed is the motors' no-load speed; ``stall_pull_g`` is the total wheel
    pull at stall in units of the robot's own weight.
    """

    mass_kg: float = 100.0
    free_speed_factor: float = 1.2
    stall_pull_g: float = 0.6
    wheel_width: float = 0.08
    deck_height: float = 0.12  # body box height above the axle's bottom clearance
    caster_radius: float = 0.05
    rim_height: float = 0.04  # the deck is a tray: a low rim round its edge keeps loads on
    rim_thickness: float = 0.02
    # implicit (smooth) wheel cylinders; the hand-over twin keeps the tessellated ones its
    # terrain and tracking tests were calibrated with
    smooth_wheels: bool = False

    def __post_init__(self) -> None:
        for name in ("mass_kg", "free_speed_factor", "stall_pull_g", "wheel_width"):
            if not getattr(self, name) > 0:
                raise SimulationError(f"drive parameter {name} must be positive")
        if self.free_speed_factor <= 1.0:
            raise SimulationError("free_speed_factor must exceed 1: the robot must reach its speed")


def _box_inertia(m: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    return (m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12)


class _Layout(NamedTuple):
    length: float
    width: float
    body_bottom: float  # body box bottom, relative to the axle (negative: below)
    deck_top: float  # top of the body box relative to the axle
    caster_x: float


def _layout(
    footprint_radius: float, wheel_base: float, wheel_radius: float, d: DriveParams
) -> _Layout:
    width = max(wheel_base - d.wheel_width - 0.02, 0.1)
    # the body's corners stay inside the footprint circle
    length = max(2.0 * math.sqrt(max(footprint_radius**2 - (width / 2) ** 2, 0.01)), 0.2)
    length = min(length, 2.0 * footprint_radius)
    body_bottom = -0.5 * wheel_radius
    deck_top = body_bottom + d.deck_height + 0.5 * wheel_radius
    caster_x = 0.5 * length - d.caster_radius
    return _Layout(length, width, body_bottom, deck_top, caster_x)


def robot_urdf(
    name: str,
    *,
    footprint_radius: float,
    wheel_base: float,
    wheel_radius: float,
    drive: DriveParams,
) -> str:
    """A URDF of a two-wheeled robot with two passive casters; the base frame sits on the axle.

    The wheels are at ``y = +/- wheel_base / 2`` (left is +y) with radius ``wheel_radius``; the box
    body fits the footprint circle; the casters (frictionless spheres, fixed) keep it level.
    """
    lay = _layout(footprint_radius, wheel_base, wheel_radius, drive)
    wheel_mass = max(0.04 * drive.mass_kg, 0.5)
    caster_mass = max(0.01 * drive.mass_kg, 0.2)
    body_mass = drive.mass_kg - 2 * wheel_mass - 2 * caster_mass
    body_h = lay.deck_top - lay.body_bottom
    bz = 0.5 * (lay.deck_top + lay.body_bottom)
    ixx, iyy, izz = _box_inertia(body_mass, lay.length, lay.width, body_h)
    r, wl = wheel_radius, drive.wheel_width
    w_ixx = wheel_mass * (3 * r * r + wl * wl) / 12
    w_iyy = wheel_mass * r * r / 2
    rc = drive.caster_radius
    c_i = 0.4 * caster_mass * rc * rc
    cz = -(wheel_radius - rc)

    def wheel(side: str, y: float) -> str:
        return f"""
  <link name="{side}_wheel">
    <inertial><mass value="{wheel_mass:.6g}"/>
      <inertia ixx="{w_ixx:.6g}" iyy="{w_iyy:.6g}" izz="{w_ixx:.6g}" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="{r}" length="{wl}"/></geometry>
      <material name="tyre"><color rgba="0.1 0.1 0.1 1"/></material></visual>
    <collision><origin rpy="1.5708 0 0"/>
      <geometry><cylinder radius="{r}" length="{wl}"/></geometry></collision>
  </link>
  <joint name="{side}_wheel_joint" type="continuous">
    <parent link="base"/><child link="{side}_wheel"/>
    <origin xyz="0 {y:.6g} 0"/><axis xyz="0 1 0"/>
  </joint>"""

    def caster(which: str, x: float) -> str:
        return f"""
  <link name="{which}_caster">
    <inertial><mass value="{caster_mass:.6g}"/>
      <inertia ixx="{c_i:.6g}" iyy="{c_i:.6g}" izz="{c_i:.6g}" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><sphere radius="{rc}"/></geometry></visual>
    <collision><geometry><sphere radius="{rc}"/></geometry></collision>
  </link>
  <joint name="{which}_caster_joint" type="fixed">
    <parent link="base"/><child link="{which}_caster"/><origin xyz="{x:.6g} 0 {cz:.6g}"/>
  </joint>"""

    rim = ""
    if drive.rim_height > 0:
        t, rh = drive.rim_thickness, drive.rim_height
        rz = lay.deck_top + rh / 2
        for x, y, sx, sy in (
            ((lay.length - t) / 2, 0.0, t, lay.width),
            (-(lay.length - t) / 2, 0.0, t, lay.width),
            (0.0, (lay.width - t) / 2, lay.length, t),
            (0.0, -(lay.width - t) / 2, lay.length, t),
        ):
            geom = (
                f'<origin xyz="{x:.6g} {y:.6g} {rz:.6g}"/>'
                f'<geometry><box size="{sx:.6g} {sy:.6g} {rh:.6g}"/></geometry>'
            )
            rim += f"""
    <visual>{geom}<material name="rim"><color rgba="0.3 0.3 0.3 1"/></material></visual>
    <collision>{geom}</collision>"""

    return f"""<?xml version="1.0"?>
<robot name="{name}">
  <link name="base">
    <inertial><origin xyz="0 0 {bz:.6g}"/><mass value="{body_mass:.6g}"/>
      <inertia ixx="{ixx:.6g}" iyy="{iyy:.6g}" izz="{izz:.6g}" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin xyz="0 0 {bz:.6g}"/>
      <geometry><box size="{lay.length:.6g} {lay.width:.6g} {body_h:.6g}"/></geometry>
      <material name="deck"><color rgba="0.95 0.75 0.1 1"/></material></visual>
    <collision><origin xyz="0 0 {bz:.6g}"/>
      <geometry><box size="{lay.length:.6g} {lay.width:.6g} {body_h:.6g}"/></geometry></collision>{
        rim
    }
  </link>{wheel("left", wheel_base / 2)}{wheel("right", -wheel_base / 2)}{
        caster("front", lay.caster_x)
    }{caster("rear", -lay.caster_x)}
</robot>
"""


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class BodyState(NamedTuple):
    """A robot body's measured planar state (map frame)."""

    x: float
    y: float
    yaw: float
    v: float  # speed along the body's heading (signed)
    w: float  # yaw rate
    tilt: float  # angle between the body's up axis and the world's (rad)


class DiffDriveRobot:
    """One differential-drive robot in a pybullet world (client id explicit throughout).

    Parameters
    ----------
    client
        The physics client id.
    name, footprint_radius, wheel_base, wheel_radius, max_speed
        From the robot's parameters (the store).
    x, y, yaw
        The start pose in the map frame.
    urdf_dir
        Where the generated URDF is written.
    """

    def __init__(
        self,
        client: int,
        *,
        name: str,
        footprint_radius: float,
        wheel_base: float,
        wheel_radius: float,
        max_speed: float,
        x: float,
        y: float,
        yaw: float,
        urdf_dir: Path,
        drive: DriveParams | None = None,
    ) -> None:
        self.client = client
        self.name = name
        self.drive_params = drive or DriveParams()
        self.wheel_base = wheel_base
        self.wheel_radius = wheel_radius
        self.max_speed = max_speed
        self.layout = _layout(footprint_radius, wheel_base, wheel_radius, self.drive_params)
        path = urdf_dir / f"{name}.urdf"
        path.write_text(
            robot_urdf(
                name,
                footprint_radius=footprint_radius,
                wheel_base=wheel_base,
                wheel_radius=wheel_radius,
                drive=self.drive_params,
            ),
            encoding="utf-8",
        )
        orn = p.getQuaternionFromEuler((0.0, 0.0, yaw), physicsClientId=client)
        try:
            # by default pybullet tessellates a URDF cylinder into a convex hull, and a polygonal
            # wheel rolls in bumps (vertical jolts of several g at 1 m/s): smooth_wheels asks for
            # the implicit cylinder
            flags = p.URDF_USE_IMPLICIT_CYLINDER if self.drive_params.smooth_wheels else 0
            self.body = p.loadURDF(
                str(path),
                (x, y, wheel_radius + 0.002),
                orn,
                flags=flags,
                physicsClientId=client,
            )
        except p.error as exc:
            raise SimulationError(f"cannot load the robot URDF {path}: {exc}") from exc
        joints = {
            p.getJointInfo(self.body, j, physicsClientId=client)[1].decode(): j
            for j in range(p.getNumJoints(self.body, physicsClientId=client))
        }
        self.left, self.right = joints["left_wheel_joint"], joints["right_wheel_joint"]
        self.casters = (joints["front_caster_joint"], joints["rear_caster_joint"])
        self.links = tuple(joints.values())
        for c in self.casters:
            p.changeDynamics(
                self.body,
                c,
                lateralFriction=0.0,
                rollingFriction=0.0,
                spinningFriction=0.0,
                physicsClientId=client,
            )
        self.mass = self.drive_params.mass_kg
        self.v_free = self.drive_params.free_speed_factor * max_speed
        self.f_stall = self.drive_params.stall_pull_g * self.mass * GRAVITY
        self.friction = math.nan
        self.rolling_resistance = 0.0
        self.set_surface(0.9, 0.015)
        self._wheel_cmd = (0.0, 0.0)

    @property
    def deck_size(self) -> tuple[float, float]:
        """Inner length and width of the deck (inside the rim)."""
        t = 2 * self.drive_params.rim_thickness if self.drive_params.rim_height > 0 else 0.0
        return (self.layout.length - t, self.layout.width - t)

    @property
    def deck_height(self) -> float:
        """World height of the top of the body (where a load sits) when standing level."""
        return self.wheel_radius + self.layout.deck_top

    def set_surface(self, lateral_friction: float, rolling_resistance: float) -> None:
        """The ground under the robot: wheel grip and rolling resistance coefficient."""
        self.rolling_resistance = rolling_resistance
        if lateral_friction != self.friction:
            self.friction = lateral_friction
            for j in (self.left, self.right):
                p.changeDynamics(
                    self.body, j, lateralFriction=lateral_friction, physicsClientId=self.client
                )

    def command(self, v: float, w: float) -> None:
        """Set the body speed and yaw rate the wheel motors will drive at (held until changed)."""
        self._wheel_cmd = wheel_speeds(
            v, w, wheel_base=self.wheel_base, wheel_radius=self.wheel_radius
        )

    def apply_drive(self, floor: int) -> None:
        """One physics substep's motor limits and ground resistance (call before each step).

        The available torque follows the torque-speed line at each wheel's current speed; the
        rolling resistance is ``C_rr`` times the wheels' and casters' normal force on ``floor``.
        """
        c = self.client
        (_, wl, _, _), (_, wr, _, _) = p.getJointStates(
            self.body, (self.left, self.right), physicsClientId=c
        )
        r = self.wheel_radius
        half_stall = 0.5 * self.f_stall * r
        forces = [
            self._torque(w, target, half_stall)
            for w, target in zip((wl, wr), self._wheel_cmd, strict=True)
        ]
        p.setJointMotorControlArray(
            self.body,
            (self.left, self.right),
            p.VELOCITY_CONTROL,
            targetVelocities=self._wheel_cmd,
            forces=forces,
            physicsClientId=c,
        )
        if self.rolling_resistance <= 0:
            return
        lin, _ = p.getBaseVelocity(self.body, physicsClientId=c)
        speed = math.hypot(lin[0], lin[1])
        if speed < 1e-4:
            return
        normal = sum(
            pt[9] for pt in p.getContactPoints(bodyA=self.body, bodyB=floor, physicsClientId=c)
        )
        # tanh: a smooth Coulomb force, so a standing robot is not pushed back and forth
        mag = self.rolling_resistance * normal * math.tanh(speed / 0.05)
        pos, _ = p.getBasePositionAndOrientation(self.body, physicsClientId=c)
        p.applyExternalForce(
            self.body,
            -1,
            (-mag * lin[0] / speed, -mag * lin[1] / speed, 0.0),
            pos,
            p.WORLD_FRAME,
            physicsClientId=c,
        )

    def _torque(self, omega: float, target: float, stall: float) -> float:
        """The wheel motor's torque limit: the torque-speed line while it drives the wheel
        faster, the full (stall) torque while it brakes."""
        if omega * target < 0 or abs(target) < abs(omega):
            return stall
        return max(stall * (1.0 - abs(omega) * self.wheel_radius / self.v_free), 0.02 * stall)

    def state(self) -> BodyState:
        """Measured planar pose, signed speed along the heading, yaw rate and tilt."""
        c = self.client
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=c)
        lin, ang = p.getBaseVelocity(self.body, physicsClientId=c)
        m = p.getMatrixFromQuaternion(orn, physicsClientId=c)
        yaw = math.atan2(m[3], m[0])
        v = lin[0] * math.cos(yaw) + lin[1] * math.sin(yaw)
        tilt = math.acos(max(-1.0, min(1.0, m[8])))
        return BodyState(pos[0], pos[1], yaw, v, ang[2], tilt)

    def wheel_positions(self) -> tuple[float, float]:
        """The two wheel joint angles (rad), for the logs."""
        (ql, _, _, _), (qr, _, _, _) = p.getJointStates(
            self.body, (self.left, self.right), physicsClientId=self.client
        )
        return (ql, qr)


@dataclass(frozen=True, slots=True)
class TrackerParams:
    """Pure pursuit: look-ahead ``max(min_lookahead, lookahead_time * |v|)`` metres along the path;
    heading gain for turning on the spot where the path turns sharply; yaw-rate limit (rad/s)."""

    min_lookahead: float = 0.3
    lookahead_time: float = 0.4
    max_yaw_rate: float = 2.0
    turn_in_place_deg: float = 50.0
    snap_distance: float = 0.04
    window: float = 0.6  # m of path ahead of the last progress that the projection searches


class PurePursuit:
    """Follows a polyline (vertices ``xy``, arc lengths ``s``, driving direction per edge).

    The path is cut into *stretches* at its reversals; within a stretch the robot's progress ``s``
    is the arc length of its projection on the polyline, never decreasing, and the look-ahead point
    never passes the stretch's end (where the velocity profile stops the robot anyway). When ``s``
    reaches a stretch's end the tracker moves on to the next one and the robot drives on in the
    other direction.
    """

    def __init__(
        self,
        xy: FloatArray,
        s: FloatArray,
        direction: FloatArray,
        *,
        params: TrackerParams | None = None,
        rests: Sequence[float] = (),
    ) -> None:
        self.xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        # arc lengths where the robot stops mid-stretch (waits): the look-ahead stops there too
        self.rests = sorted(float(r) for r in rests)
        self.s_vertex = np.asarray(s, dtype=np.float64)
        self.edge_dir = np.asarray(direction, dtype=np.float64)
        self.params = params or TrackerParams()
        n_edges = len(self.xy) - 1
        cuts = [0] + [i for i in range(1, n_edges) if self.edge_dir[i] != self.edge_dir[i - 1]]
        cuts.append(max(n_edges, 0))
        self.stretches = [(cuts[k], cuts[k + 1]) for k in range(len(cuts) - 1)] or [(0, 0)]
        self.stretch = 0
        self.s = 0.0

    @property
    def length(self) -> float:
        return float(self.s_vertex[-1])

    def _point(self, s: float) -> tuple[float, float]:
        return (
            float(np.interp(s, self.s_vertex, self.xy[:, 0])),
            float(np.interp(s, self.s_vertex, self.xy[:, 1])),
        )

    def _project(self, x: float, y: float, e0: int, e1: int, s_min: float) -> float:
        """Arc length of the closest point to (x, y) on edges e0..e1-1 within ``window`` metres
        ahead of ``s_min`` (a path that comes back past the same place is not confused)."""
        window = self.params.window
        lo = int(np.searchsorted(self.s_vertex, s_min, side="right")) - 1
        hi = int(np.searchsorted(self.s_vertex, s_min + window, side="left"))
        e0, e1 = max(e0, lo), min(e1, max(hi, lo + 1))
        if e1 <= e0:
            return s_min
        a = self.xy[e0:e1]
        b = self.xy[e0 + 1 : e1 + 1]
        d = b - a
        ll = np.einsum("ij,ij->i", d, d)
        t = np.clip(
            np.einsum("ij,ij->i", np.array([x, y]) - a, d) / np.where(ll > 0, ll, 1.0), 0.0, 1.0
        )
        q = a + d * t[:, None]
        dist = np.hypot(q[:, 0] - x, q[:, 1] - y)
        s_here = self.s_vertex[e0:e1] + t * np.sqrt(ll)
        # only points ahead of the last progress count; the nearest of them wins
        dist = np.where((s_here + 1e-9 >= s_min) & (s_here <= s_min + window), dist, np.inf)
        # nearest, with a slight preference for the least advance: where the path folds back
        # past itself, the robot is on the leg it reached first
        k = int(np.argmin(dist + 0.25 * (s_here - s_min)))
        return max(float(s_here[k]), s_min) if math.isfinite(dist[k]) else s_min

    def update(self, x: float, y: float) -> float:
        """Progress (m) along the whole path for the robot at (x, y); moves to the next stretch."""
        while True:
            e0, e1 = self.stretches[self.stretch]
            end = float(self.s_vertex[e1])
            self.s = self._project(x, y, e0, e1, self.s)
            if self.s >= end - self.params.snap_distance and self.stretch + 1 < len(self.stretches):
                self.s = end
                self.stretch += 1
                continue
            return self.s

    def direction(self) -> float:
        """+1 while the current stretch is driven forwards, -1 backwards."""
        e0, _ = self.stretches[self.stretch]
        return float(self.edge_dir[e0]) if len(self.edge_dir) else 1.0

    def control(self, x: float, y: float, yaw: float, speed: float) -> tuple[float, float]:
        """Body speed (signed) and yaw rate that follow the path at ``speed`` >= 0 m/s."""
        self.update(x, y)
        prm = self.params
        _, e1 = self.stretches[self.stretch]
        end = float(self.s_vertex[e1])
        end = min([end, *(r for r in self.rests if r > self.s + prm.snap_distance)])
        look = max(prm.min_lookahead, prm.lookahead_time * abs(speed))
        tx, ty = self._point(min(self.s + look, end))
        d = self.direction()
        heading = yaw if d > 0 else _wrap(yaw + math.pi)
        dx, dy = tx - x, ty - y
        dist = math.hypot(dx, dy)
        if dist < 1e-6:
            return (0.0, 0.0)
        alpha = _wrap(math.atan2(dy, dx) - heading)
        if abs(alpha) > math.radians(prm.turn_in_place_deg) and dist > 0.5 * prm.snap_distance:
            # far off the path's direction (a sharp corner): turn on the spot first
            w = math.copysign(prm.max_yaw_rate * min(1.0, abs(alpha)), alpha)
            return (0.0, w) if speed > 0 else (0.0, 0.0)
        # pure pursuit: curvature 2 sin(alpha) / L of the arc through the look-ahead point
        kappa = 2.0 * math.sin(alpha) / max(dist, 1e-3)
        w = max(-prm.max_yaw_rate, min(prm.max_yaw_rate, kappa * speed))
        v = speed
        if abs(kappa * speed) > prm.max_yaw_rate:
            v = prm.max_yaw_rate / abs(kappa)  # keep the arc when the yaw rate saturates
        return (d * v, w)
