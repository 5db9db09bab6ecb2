"""Velocity profiles along a timed path, and their time parametrisation at a sampling rate.

The paper tracks robots "using the integral of velocity curves [...] at a pre-defined sampling
rate along the designated path". Here the velocity curve of a robot is built from three limits,

    speed = min(robot limit, per-cell speed limit, replayed profile where one exists),

with trapezoidal acceleration and deceleration (``|dv/dt| <= a_max``), a stop at every wait
cell, and the position is the integral of that velocity along the path (rectangle rule on the
sampling grid: the speed ``v[k]`` is held over ``[t[k], t[k] + dt)``, so
``s[k + 1] = s[k] + v[k] * dt`` exactly).

The robot drives through the centres of the path's cells (a polyline); its heading turns linearly
over the half-cells around a vertex. A turn sharper than ``reversal_angle_deg`` is a reversal (the
paper's first Jetbot "must reverse to clear the pathway"): the robot stops there and drives on
backwards. Differential-drive commands follow from the heading: ``omega = d(theta)/dt`` and the
wheel speeds ``(v -/+ omega * b / 2) / r`` for wheel base ``b`` and wheel radius ``r``.

Replay plugs in through :class:`SpeedSource`: any callable ``(robot, cell, s_m) -> m/s | None``.
"""

from __future__ import annotations

__all__ = [
    "Command",
    "CommandHook",
    "Motion",
    "MotionSampler",
    "ProfileParams",
    "ReleaseHook",
    "SpeedSource",
    "planned_release",
    "stop_speed",
    "time_parametrise",
]

import itertools
import logging
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np

from kg.arrays import FloatArray
from kg.geometry import PathGeometry, wrap_angle
from kg.grid import Cell, GridFrame
from kg.trajectory import RobotParams, Trajectory
from ontology.errors import InputError
from planner.errors import PlanningError
from planner.plan import TimedPath, Wait

logger = logging.getLogger(__name__)

_EPS = 1e-9


@dataclass(frozen=True, slots=True)
class ProfileParams:
    """How profiles are sampled.

    Parameters
    ----------
    rate_hz
        Sampling rate (the paper's "pre-defined sampling rate"); default 10 Hz.
    reversal_angle_deg
        A heading change larger than this at a vertex makes the robot stop and drive on backwards.
    brake_margin_steps
        Braking for a lower speed limit ahead starts this many sampling steps (at the current speed
        limit) early, so the sampled robot is at the lower limit when it enters the slower cell.
    max_duration_s
        A robot still driving after this long is reported as a planning error (a safeguard
        against a human input that holds the robot forever).
    """

    rate_hz: float = 10.0
    reversal_angle_deg: float = 135.0
    brake_margin_steps: float = 2.0
    max_duration_s: float = 24 * 3600.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise InputError(f"rate must be positive, got {self.rate_hz!r}", source="rate_hz")

    @property
    def dt(self) -> float:
        return 1.0 / self.rate_hz


class SpeedSource(Protocol):
    """A speed the robot should drive at a place, e.g. a replayed human-refined profile.

    Called once per path vertex with the robot id, the cell and the arc length (m) of the cell's
    centre along the path; returns a speed in m/s or ``None`` where it has nothing to say.
    """

    def __call__(self, robot: str, cell: Cell, s_m: float) -> float | None: ...


class Command(NamedTuple):
    """What a shared controller makes of the robot's own velocity at one step."""

    velocity: float  # m/s, before the acceleration clip
    increment: float  # the human's increment in m/s (after the input gain), 0 without input
    intensity: float  # the human input's intensity in [0, 1]


class CommandHook(Protocol):
    """``(t, v_robot) -> Command``: blends a robot's autonomous velocity with other inputs."""

    def __call__(self, t: float, v_robot: float) -> Command: ...


def stop_speed(distance: float, accel: float, dt: float) -> float:
    """The highest speed from which a sampled robot can stop within ``distance``.

    The robot holds each speed for one step and slows by at most ``accel * dt`` per step, so from
    ``v`` it covers ``D(v) = dt * sum_j max(v - j * accel * dt, 0)`` before standing still. This is
    the inverse of ``D``: with ``n`` the largest integer such that ``accel dt^2 n (n+1) / 2 <= d``,

        ``v = (d / dt + accel * dt * n * (n + 1) / 2) / (n + 1)``.

    Following it step by step slows by exactly ``accel * dt`` and ends exactly at the stop.
    """
    if distance <= 0:
        return 0.0
    unit = accel * dt * dt
    n = math.floor((math.sqrt(1.0 + 8.0 * distance / unit) - 1.0) / 2.0)
    while n > 0 and unit * n * (n + 1) / 2 > distance:  # guard float rounding
        n -= 1
    while unit * (n + 1) * (n + 2) / 2 <= distance:
        n += 1
    return (distance / dt + accel * dt * n * (n + 1) / 2) / (n + 1)


@dataclass(frozen=True)
class _Stretch:
    """A part of the path driven without stopping, from vertex ``first`` to vertex ``last``."""

    first: int
    last: int
    s0: float
    length: float
    grid: FloatArray  # local arc length
    hard: FloatArray  # limit envelope (robot + cell limits, braking for lower limits ahead)
    target: FloatArray  # the same with the replayed speed included


def _envelope(
    grid: FloatArray, bounds: FloatArray, caps: FloatArray, accel: float, margin: float
) -> FloatArray:
    """Speed envelope on ``grid`` for piecewise-constant ``caps`` (cap ``i`` up to ``bounds[i]``).

    ``v(s)^2 = min over s' >= s of cap(s' - margin)^2 + 2 a (s' - s)``: braking for every lower cap
    ahead, starting ``margin`` metres early.
    """
    idx = np.minimum(np.searchsorted(bounds, grid, side="right"), len(caps) - 1)
    cap = caps[idx]
    if margin > 0 and len(grid) > 1:
        ds = grid[1] - grid[0]
        shifts = math.ceil(margin / ds)
        ahead = cap.copy()
        for j in range(1, min(shifts, len(grid) - 1) + 1):
            ahead[:-j] = np.minimum(ahead[:-j], cap[j:])
        cap = ahead
    c = cap * cap + 2.0 * accel * grid
    best = np.minimum.accumulate(c[::-1])[::-1]
    return np.sqrt(np.maximum(best - 2.0 * accel * grid, 0.0))


@dataclass(frozen=True)
class Motion:
    """One robot's sampled motion along its path (planned, or as executed by a backend).

    Every array has one entry per sample ``t[k] = k * dt``; ``v[k]`` (speed along the path, m/s) is
    held over ``[t[k], t[k] + dt)`` and ``s[k]`` is the arc length reached at ``t[k]``.
    ``v_planned`` is the robot's own (autonomous) speed at its position, ``increment`` the human's
    increment in m/s and ``intensity`` its normalised intensity in ``[0, 1]``.
    ``measured`` holds the poses ``(x, y, yaw)`` a physics backend measured, one row per sample;
    without it the pose is the path's at ``s`` (ideal tracking).
    ``v_body`` is signed (negative when reversing); ``omega`` in rad/s; wheel speeds in rad/s.
    """

    robot: RobotParams
    geometry: PathGeometry
    dt: float
    start_time: float
    arrival_time: float
    t: FloatArray
    s: FloatArray
    v: FloatArray
    v_planned: FloatArray
    increment: FloatArray
    intensity: FloatArray
    measured: FloatArray | None = None
    x: FloatArray = field(init=False)
    y: FloatArray = field(init=False)
    heading: FloatArray = field(init=False)
    v_body: FloatArray = field(init=False)
    omega: FloatArray = field(init=False)
    wheel_left: FloatArray = field(init=False)
    wheel_right: FloatArray = field(init=False)

    def __post_init__(self) -> None:
        g = self.geometry
        if self.measured is not None:
            xy = self.measured[:, :2]
            theta = self.measured[:, 2]
        else:
            xy = g.position(self.s)
            theta = g.heading(self.s)
        # The direction of the stretch being driven: look just ahead of the sample's position.
        direction = g.direction(np.minimum(self.s + _EPS, g.length))
        v_body = direction * self.v
        omega = np.zeros(len(theta))
        if len(theta) > 1:
            omega[:-1] = wrap_angle(np.diff(theta)) / self.dt
        half_base = 0.5 * self.robot.wheel_base
        set_ = object.__setattr__
        set_(self, "x", np.asarray(xy[:, 0], dtype=np.float64))
        set_(self, "y", np.asarray(xy[:, 1], dtype=np.float64))
        set_(self, "heading", np.asarray(theta, dtype=np.float64))
        set_(self, "v_body", v_body)
        set_(self, "omega", omega)
        set_(self, "wheel_left", (v_body - omega * half_base) / self.robot.wheel_radius)
        set_(self, "wheel_right", (v_body + omega * half_base) / self.robot.wheel_radius)

    @property
    def length(self) -> float:
        return self.geometry.length

    @property
    def duration(self) -> float:
        return self.arrival_time - self.start_time

    def at_times(self, t: FloatArray) -> FloatArray:
        """``(n, 2)`` positions at times ``t``: the start before the start, the goal after arrival.

        Between samples the position is interpolated linearly (exact for the held speeds).
        """
        if self.measured is not None:
            return np.stack([np.interp(t, self.t, self.x), np.interp(t, self.t, self.y)], axis=1)
        s = np.interp(t, self.t, self.s)
        return self.geometry.position(s)

    def trajectory(self) -> Trajectory:
        """The samples as the shared :class:`kg.trajectory.Trajectory` (poses, v, omega)."""
        return Trajectory(
            robot=self.robot.id,
            t=self.t,
            x=self.x,
            y=self.y,
            yaw=self.heading,
            v=self.v_body,
            w=self.omega,
        )


def _waits_by_vertex(path: TimedPath, geometry: PathGeometry) -> dict[int, list[Wait]]:
    waits: dict[int, list[Wait]] = {}
    for w in path.waits:
        candidates = [j for j, c in enumerate(path.cells) if c == w.at]
        j = min(candidates, key=lambda k: abs(path.times[k] - w.start))
        waits.setdefault(geometry.entry_vertex[j], []).append(w)
    # A wait written only as a repeated cell: the robot is planned to stand from its first to its
    # last entry. Where the plan lists the wait too, the listed one (with its cause) rules.
    listed = set(waits)
    first: dict[int, int] = {}
    for j, vtx in enumerate(geometry.entry_vertex):
        first.setdefault(vtx, j)
        if j > first[vtx] and vtx not in listed:
            j0 = first[vtx]
            span = Wait(
                at=path.cells[j],
                start=path.times[j0],
                end=path.times[j],
                reason="repeated cell in the path",
            )
            waits[vtx] = [span]
    return waits


def planned_release(waits: Sequence[Wait], arrival: float) -> float:
    """When a robot that stood still at ``arrival`` leaves its waits, by the plan's times alone.

    ``max(to, arrival + (to - from))`` over the waits: never before the planned release and never
    after a shorter wait than planned (when it arrives late).
    """
    release = arrival
    for w in waits:
        release = max(release, w.end, arrival + w.duration)
    return release


class ReleaseHook(Protocol):
    """``(waits, arrival, t) -> bool``: may a robot standing at ``waits`` since ``arrival`` leave at
    ``t``? Asked at every sampling step while it stands (see :class:`MotionSampler`)."""

    def __call__(self, waits: Sequence[Wait], arrival: float, t: float) -> bool: ...


def _by_plan(waits: Sequence[Wait], arrival: float, t: float) -> bool:
    return t >= planned_release(waits, arrival) - _EPS


class MotionSampler:
    """One robot's sampled motion along its path, one sample per :meth:`step`.

    :func:`time_parametrise` runs it to the end; a multi-robot simulation steps several samplers
    in lockstep (sample ``k`` of every robot is at ``t = k * dt``) so that a robot's ``release``
    hook can look at where the others are (:mod:`sim.executive`). Arguments as
    :func:`time_parametrise`.

    Raises
    ------
    PlanningError, InputError
        As :func:`time_parametrise` (the planning errors from :meth:`step`).
    """

    def __init__(
        self,
        path: TimedPath,
        robot: RobotParams,
        frame: GridFrame,
        *,
        params: ProfileParams | None = None,
        speed_limits: FloatArray | None = None,
        speed_source: SpeedSource | None = None,
        command: CommandHook | None = None,
        speed_scale: float = 1.0,
        release: ReleaseHook | None = None,
    ) -> None:
        p = params or ProfileParams()
        self.path = path
        self.robot = robot
        self.params = p
        self.dt = p.dt
        self.geometry = geometry = PathGeometry.from_cells(
            path.cells, frame, reversal_angle_deg=p.reversal_angle_deg
        )
        for cell in geometry.vertices:
            if not (cell.row < frame.rows and cell.col < frame.cols):
                raise InputError(
                    f"cell {list(cell)} of robot {path.robot!r} is outside the {frame.rows}x"
                    f"{frame.cols} grid",
                    source="path",
                )
        if speed_limits is not None and speed_limits.shape != frame.shape:
            raise InputError(
                f"speed limits have shape {speed_limits.shape}, the grid {frame.shape}",
                source="speed_limits",
            )
        n = len(geometry.vertices)
        hard_caps = np.full(n, robot.max_speed, dtype=np.float64)
        target_caps = hard_caps.copy()
        for i, cell in enumerate(geometry.vertices):
            if speed_limits is not None:
                lim = float(speed_limits[cell.row, cell.col])
                if math.isfinite(lim):
                    if lim <= 0:
                        raise PlanningError(
                            f"robot {path.robot!r}: cell {list(cell)} on its path has speed limit "
                            f"{lim} m/s"
                        )
                    hard_caps[i] = min(hard_caps[i], lim)
            target_caps[i] = hard_caps[i]
            if speed_source is not None:
                replay = speed_source(path.robot, cell, float(geometry.s[i]))
                if replay is not None and math.isfinite(replay) and replay > 0:
                    target_caps[i] = min(target_caps[i], float(replay))
        hard_caps *= speed_scale
        target_caps *= speed_scale
        self.waits = _waits_by_vertex(path, geometry)
        rests = sorted({0, n - 1} | set(self.waits) | set(geometry.reversals))
        self._stretches = _stretches(
            geometry, rests, hard_caps, target_caps, robot.max_acceleration, p, robot, speed_scale
        )
        self._command = command
        self._release = release or _by_plan
        self.t: list[float] = []
        self.s: list[float] = []
        self._v: list[float] = []
        self._vp: list[float] = []
        self._inc: list[float] = []
        self._int: list[float] = []
        self.start_time = 0.0
        self.arrival_time = 0.0
        self.done = False
        self.waiting = False  # standing at a wait the release hook holds it at
        self.tolerance_m = 0.0  # how close to a stop counts as there (a physics backend's)
        self._observed: float | None = None
        self._steps = self._run()

    @property
    def command(self) -> float:
        """The speed (m/s, along the path) of the latest sample: what the robot drives next."""
        return self._v[-1] if self._v and not self.done else 0.0

    def observe(self, s: float) -> None:
        """Where an executing backend measured the robot after the latest step (arc length along
        the path, m). Without observations the sampler integrates its own speeds (ideal
        tracking: ``s[k + 1] = s[k] + v[k] * dt``)."""
        self._observed = s

    def step(self) -> bool:
        """Take the next sample; ``False`` once the robot has arrived (nothing was sampled).

        Raises
        ------
        PlanningError
            When the robot has not arrived after ``params.max_duration_s``.
        """
        if self.done:
            return False
        try:
            next(self._steps)
        except StopIteration:
            self.done = True
            self.waiting = False
            return False
        return True

    def s_at(self, k: int) -> float:
        """Arc length (m) at sample ``k`` (the last one once ``k`` is past the arrival)."""
        if not self.s:
            return 0.0
        return self.s[min(k, len(self.s) - 1)]

    def motion(self, measured: FloatArray | None = None) -> Motion:
        """The samples so far as a :class:`Motion` (run :meth:`step` to the end first), with the
        poses a backend measured (one row ``(x, y, yaw)`` per sample) where it did."""
        return Motion(
            robot=self.robot,
            geometry=self.geometry,
            dt=self.dt,
            start_time=self.start_time,
            arrival_time=self.arrival_time,
            t=np.asarray(self.t, dtype=np.float64),
            s=np.asarray(self.s, dtype=np.float64),
            v=np.asarray(self._v, dtype=np.float64),
            v_planned=np.asarray(self._vp, dtype=np.float64),
            increment=np.asarray(self._inc, dtype=np.float64),
            intensity=np.asarray(self._int, dtype=np.float64),
            measured=None if measured is None else measured[: len(self.t)],
        )

    def _sample(self, t: float, s: float, v: float, vp: float, c: Command) -> None:
        self.t.append(t)
        self.s.append(s)
        self._v.append(v)
        self._vp.append(vp)
        self._inc.append(c.increment)
        self._int.append(c.intensity)

    def _stand(self, t: float, s: float) -> None:
        command = self._command
        c = command(t, 0.0) if command is not None else Command(0.0, 0.0, 0.0)
        self._sample(t, s, 0.0, 0.0, c)

    def _run(self) -> Iterator[None]:
        p, dt = self.params, self.dt
        accel = self.robot.max_acceleration
        command = self._command
        max_steps = math.ceil(p.max_duration_s / dt)
        path = self.path

        def overdue() -> PlanningError:
            return PlanningError(
                f"robot {path.robot!r} has not arrived after {p.max_duration_s:.0f} s"
            )

        k = 0
        while k * dt < path.start_time - _EPS:
            self._stand(k * dt, 0.0)
            k += 1
            yield
        self.start_time = k * dt
        for st in self._stretches:
            # The rest before this stretch: a wait (if any) at its first vertex; a robot that
            # stopped on its way stands for at least one sample.
            if st.first != 0 or st.first in self.waits:
                arrival = k * dt
                waits = self.waits.get(st.first, [])
                must_stand = st.first != 0
                while must_stand or not self._release(waits, arrival, k * dt):
                    if k > max_steps:
                        raise overdue()
                    self.waiting = not must_stand
                    must_stand = False
                    self._stand(k * dt, st.s0)
                    k += 1
                    yield
                self.waiting = False
            s = 0.0
            v_prev = 0.0
            while True:
                if k > max_steps:
                    raise overdue()
                t = k * dt
                d = st.length - s
                v_stop = stop_speed(d, accel, dt)
                hard = float(np.interp(s, st.grid, st.hard))
                own = min(
                    float(np.interp(s, st.grid, st.target)),
                    stop_speed(s, accel, dt) + accel * dt,
                    v_stop,
                )
                c = command(t, own) if command is not None else Command(own, 0.0, 0.0)
                # The acceleration limit wins over the (continuous) braking curve for a lower
                # speed limit ahead, which the brake margin absorbs; the stop itself is never
                # overrun.
                lo = max(0.0, v_prev - accel * dt)
                hi = min(hard, v_prev + accel * dt)
                v = min(max(min(c.velocity, hi), lo), v_stop)
                self._sample(t, st.s0 + s, v, own, c)
                k += 1
                yield
                v_prev = v
                if self._observed is not None:
                    s_next = self._observed - st.s0
                    self._observed = None
                else:
                    s_next = s + v * dt
                if s_next >= st.length - _EPS - self.tolerance_m:
                    break
                s = s_next
        self.arrival_time = k * dt if self._stretches else self.start_time
        # A last sample at the goal, standing.
        self._stand(k * dt, self.geometry.length)
        yield


def time_parametrise(
    path: TimedPath,
    robot: RobotParams,
    frame: GridFrame,
    *,
    params: ProfileParams | None = None,
    speed_limits: FloatArray | None = None,
    speed_source: SpeedSource | None = None,
    command: CommandHook | None = None,
    speed_scale: float = 1.0,
    release: ReleaseHook | None = None,
) -> Motion:
    """Sample a robot's motion along ``path``: speeds, arc lengths, poses and wheel speeds.

    Parameters
    ----------
    path
        The timed path; the robot leaves at ``path.start_time``.
    robot
        Speed and acceleration limits, wheel base and radius.
    frame
        The grid's metric frame (cell centres in metres).
    params
        Sampling rate and reversal/braking settings.
    speed_limits
        Optional ``frame.shape`` array of per-cell speed limits in m/s (NaN or inf: none).
    speed_source
        Optional replayed speed per cell (see :class:`SpeedSource`); it lowers the robot's own
        target speed but not the hard limits a shared command is clipped to.
    command
        Optional shared-control hook applied to the autonomous speed at every driving step.
    speed_scale
        Multiplies every speed limit: a Monte Carlo draw of the robot's speed uncertainty.
    release
        When the robot may leave a wait (default: :func:`planned_release`, the plan's times).

    Waits: at a wait cell the robot stops and, by default, leaves at ``max(to, arrival + (to -
    from))`` -- never before the planned release and never after a shorter wait than planned (if
    it arrives late). A wait listed in the plan replaces the same wait written as a repeated cell.

    Raises
    ------
    PlanningError
        When a cell on the path has a speed limit <= 0 or the robot does not arrive within
        ``params.max_duration_s``.
    InputError
        When ``speed_limits`` does not have the frame's shape or a path cell is outside it.
    """
    sampler = MotionSampler(
        path,
        robot,
        frame,
        params=params,
        speed_limits=speed_limits,
        speed_source=speed_source,
        command=command,
        speed_scale=speed_scale,
        release=release,
    )
    while sampler.step():
        pass
    return sampler.motion()


def _stretches(
    geometry: PathGeometry,
    rests: list[int],
    hard_caps: FloatArray,
    target_caps: FloatArray,
    accel: float,
    p: ProfileParams,
    robot: RobotParams,
    speed_scale: float,
) -> list[_Stretch]:
    out: list[_Stretch] = []
    s_v = geometry.s
    margin = p.brake_margin_steps * robot.max_speed * speed_scale * p.dt
    for a, b in itertools.pairwise(rests):
        s0, s1 = float(s_v[a]), float(s_v[b])
        length = s1 - s0
        if length <= 0:
            continue
        edge_min = float(np.min(np.diff(s_v[a : b + 1])))
        ds = max(min(edge_min / 10.0, 0.02), length / 20000.0)
        grid = np.linspace(0.0, length, max(math.ceil(length / ds) + 1, 2))
        # Vertex i's cap holds up to the midpoint of its next edge.
        bounds = 0.5 * (s_v[a : b + 1][:-1] + s_v[a : b + 1][1:]) - s0
        hard = _envelope(grid, bounds, hard_caps[a : b + 1], accel, margin)
        target = np.minimum(_envelope(grid, bounds, target_caps[a : b + 1], accel, margin), hard)
        out.append(_Stretch(a, b, s0, length, grid, hard, target))
    return out
