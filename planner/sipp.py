"""Safe-interval path planning (SIPP; Phillips & Likhachev 2011) in continuous time, for the site
planner's robots with footprints, speed limits, acceleration and gates.

A robot's plan is a list of timed waypoints: it stands at a cell centre, then drives in a straight
line at constant speed to a neighbour's centre, arriving at a time in seconds. The robots planned
before it (and static bodies such as an arm's pedestal) are :class:`Reservations`: piecewise
linear motions in continuous time, each with a footprint radius; after its last waypoint a robot
stays where it is for good.

- A cell's *safe intervals* are the maximal time intervals during which a robot standing on it
  keeps the separation (the sum of the two footprint radii, in cells) from every reserved motion,
  and the cell's gate (a precondition over its zone, :mod:`planner.gates`) is open. They are
  computed exactly (a quadratic per reserved segment) and lazily, per cell.
- A move ``u -> v`` departing at ``tau`` is safe when, during the whole move, the moving centre
  keeps the separation from every reserved segment. The departure times at which a segment is
  too close form one interval (the projection of a convex set), computed exactly. Both run in
  numba (:mod:`planner._sipp_kernels`) over the segments a per-cell index keeps near the cell;
  every cell's safe intervals are computed at once, when a search first needs them.
- A search state is ``(cell, safe interval, at rest or moving)``; waits are intervals (the robot
  leaves a cell at the earliest safe departure, not at the next tick), and only a robot at rest
  may wait.

Move durations: ``step x resolution x (1/v_u + 1/v_v) / 2`` at cruise (the time objective's
per-cell times; ``v`` is the robot's speed capped by the store's limits). With an acceleration
``a``, the trapezoidal profile of :func:`planner.knowledge.traversal_times` instead: a move at the
speed of its slower cell, plus ``v / 2a`` for starting from rest and as much for stopping, and
``(v - w)^2 / (a v)`` for a turn through which the robot slows to ``w = v cos(turn)`` (turns of 90
degrees or more stop it). The planned times are then what an executor following the profile
needs, up to the profile's smoothing over one cell (on the hand-over, the kinematic twin arrives
0.4 s and 0.7 s before the planned times, where it arrives 4.2 s and 2.6 s before the tick
model's).

The search loop runs in numba too (:func:`planner._sipp_kernels.search`, the same operations as
the Python loop it replaced, so the same plans). The search is SIPP's: the first arrival in a
state's interval dominates later ones (the heading of a moving state is not part of it, so with
acceleration the result is near-optimal rather than optimal in arrival time). The heuristic is
the cruise time to the goal plus the least start and stop costs still to come (admissible).
"""

from __future__ import annotations

__all__ = [
    "REST",
    "MotionModel",
    "Reservations",
    "SafeInterval",
    "SippPath",
    "SippSearch",
    "motion_model",
    "warm_up",
]

import bisect
import logging
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from planner import _sipp_kernels as kern
from planner.spacetime import DIRECTIONS

logger = logging.getLogger(__name__)

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]
INF = math.inf
_EPS = 1e-7  # seconds: a departure just after a conflict interval
_SEP_MARGIN = 0.0  # cells: exact (robots may start exactly at their separation)
REST = -1  # heading of a robot at rest

_DR = np.array([d[0] for d in DIRECTIONS], dtype=np.int64)
_DC = np.array([d[1] for d in DIRECTIONS], dtype=np.int64)
_UNIT = np.array([[d[0], d[1]] for d in DIRECTIONS], dtype=np.float64)
_UNIT /= np.hypot(_UNIT[:, 0], _UNIT[:, 1])[:, None]
# cosines of the turns between headings, as MotionModel.turn_extra computes them
_COS = np.array([[float(_UNIT[h] @ _UNIT[k]) for k in range(8)] for h in range(8)])


class _Tables(NamedTuple):
    """A search's compiled reservations: the per-cell candidate segments (CSR), every cell's
    safe intervals (CSR rows ``start, end, gate_start, gate_end``) and the segment arrays."""

    cand_ptr: npt.NDArray[np.int64]
    cand_idx: IntArray
    iv_ptr: npt.NDArray[np.int64]
    ivs: FloatArray
    segments: tuple[FloatArray, ...]


@dataclass(frozen=True)
class MotionModel:
    """How one robot moves on the grid: per move its cruise duration (s; 0 where not allowed) and
    speed (m/s), and its acceleration (m/s^2; ``None`` for instant speed changes)."""

    free: npt.NDArray[np.bool_]
    durations: FloatArray  # (cells, 8)
    speeds: FloatArray  # (cells, 8) average speed over the move
    acceleration: float | None

    @property
    def shape(self) -> tuple[int, int]:
        r, c = self.free.shape
        return int(r), int(c)

    def cell(self, rc: tuple[int, int]) -> int:
        return int(rc[0]) * self.shape[1] + int(rc[1])

    def rc(self, cell: int) -> tuple[int, int]:
        r, c = divmod(int(cell), self.shape[1])
        return r, c

    def seconds_to(self, goal: tuple[int, int]) -> FloatArray:
        """Cruise seconds from every cell to ``goal`` ignoring other robots (the heuristic)."""
        rows, cols = self.shape
        return kern.seconds_to(self.durations, _DR, _DC, rows, cols, self.cell(goal))

    @cached_property
    def start_from_rest(self) -> FloatArray:
        """Per cell, the least seconds a start from rest there adds (through its slowest move
        out; 0 without an acceleration or a move): part of the search's heuristic."""
        if self.acceleration is None:
            return np.zeros(self.free.size)
        speeds = np.where(self.durations > 0, self.speeds, np.inf)
        out: FloatArray = speeds.min(axis=1) / (2.0 * self.acceleration)
        out[~np.isfinite(out)] = 0.0
        return out

    def start_extra(self, speed: float) -> float:
        return 0.0 if self.acceleration is None else speed / (2.0 * self.acceleration)

    def turn_extra(self, h: int, k: int, v_in: float, v_out: float) -> float:
        """Seconds a turn from heading ``h`` to ``k`` costs; ``inf`` when it needs a stop."""
        if h == k or self.acceleration is None:
            return 0.0
        cos = float(_UNIT[h] @ _UNIT[k])
        if cos < 1e-9:
            return INF
        v = min(v_in, v_out)
        w = v * cos
        return (v - w) ** 2 / (self.acceleration * v)


def motion_model(
    free: npt.NDArray[np.bool_],
    *,
    connectivity: int = 8,
    speed: float = 1.0,
    resolution: float = 1.0,
    speed_limit: FloatArray | None = None,
    acceleration: float | None = None,
) -> MotionModel:
    """The moves of a robot of top speed ``speed`` on ``free`` cells under ``speed_limit``.

    Diagonal moves may not cut a blocked corner. A cell whose limit is 0 cannot be entered.

    Raises
    ------
    ValueError
        For a connectivity other than 4 or 8, or a non-positive speed, resolution or
        acceleration.
    """
    if connectivity not in (4, 8):
        raise ValueError(f"connectivity must be 4 or 8, not {connectivity}")
    if not (speed > 0 and resolution > 0) or (acceleration is not None and acceleration <= 0):
        raise ValueError("speed, resolution and acceleration must be positive")
    rows, cols = free.shape
    ok_cells = np.asarray(free, dtype=bool)
    limit = np.full((rows, cols), INF) if speed_limit is None else np.asarray(speed_limit, float)
    vel = np.minimum(speed, limit)
    ok_cells = ok_cells & (vel > 0)
    vel = np.where(vel > 0, vel, 1.0)
    padded = np.zeros((rows + 2, cols + 2), dtype=bool)
    padded[1:-1, 1:-1] = ok_cells
    vpad = np.ones((rows + 2, cols + 2))
    vpad[1:-1, 1:-1] = vel
    durations = np.zeros((rows * cols, 8))
    speeds = np.zeros((rows * cols, 8))
    for d in range(4 if connectivity == 4 else 8):
        dr, dc = DIRECTIONS[d]
        ok = ok_cells & padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
        if dr and dc:
            ok &= padded[1 + dr : 1 + dr + rows, 1 : 1 + cols]
            ok &= padded[1 : 1 + rows, 1 + dc : 1 + dc + cols]
        step = math.hypot(dr, dc) * resolution
        v_to = vpad[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
        if acceleration is None:
            dur = step * (1.0 / vel + 1.0 / v_to) / 2.0  # half of the move in each cell
        else:
            dur = step / np.minimum(vel, v_to)  # the profile's convention: the slower cell's speed
        durations[:, d] = np.where(ok, dur, 0.0).ravel()
        speeds[:, d] = np.where(ok, step / dur, 0.0).ravel()
    return MotionModel(ok_cells, durations, speeds, acceleration)


@dataclass(frozen=True)
class SafeInterval:
    """``[start, end)`` during which a robot may stand on a cell; ``gate_start``/``gate_end``
    bound the open period of the cell's gate that contains it (a robot entering the cell must
    not start the move before ``gate_start``; one leaving it must be out by ``gate_end``)."""

    start: float
    end: float
    gate_start: float = 0.0
    gate_end: float = INF


@dataclass
class Reservations:
    """The motions of the robots planned so far (cells as ``(row, col)`` floats, radii in cells),
    as segments ``q(t) = p0 + w (t - t0)`` for ``t0 <= t <= t1``."""

    t0: list[float] = field(default_factory=list)
    t1: list[float] = field(default_factory=list)
    p0: list[tuple[float, float]] = field(default_factory=list)
    w: list[tuple[float, float]] = field(default_factory=list)
    radius: list[float] = field(default_factory=list)
    owner: list[str] = field(default_factory=list)
    _arrays: tuple[FloatArray, ...] | None = None

    def add(
        self,
        owner: str,
        times: FloatArray,
        points: FloatArray,
        radius: float,
        *,
        margin: float = 0.0,
    ) -> None:
        """A robot at ``points[i]`` at ``times[i]``, linear between, parked after the last.

        ``margin`` (cells) widens the robot on its way, not where it starts and ends: starts
        and goals are the request's, checked against the footprints alone."""
        last = len(times) - 2
        for i in range(len(times) - 1):
            dt = float(times[i + 1] - times[i])
            if dt <= 0:
                continue
            p, q = points[i], points[i + 1]
            at_rest_end = (i == 0 or i == last) and bool(np.all(p == q))
            rad = radius if at_rest_end else radius + margin
            self._segment(owner, float(times[i]), float(times[i + 1]), p, (q - p) / dt, rad)
        self._segment(owner, float(times[-1]), INF, points[-1], np.zeros(2), radius)
        if times[0] > 0:
            self._segment(owner, 0.0, float(times[0]), points[0], np.zeros(2), radius)

    def add_static(self, owner: str, cell: tuple[int, int], radius: float) -> None:
        self._segment(owner, 0.0, INF, np.asarray(cell, float), np.zeros(2), radius)

    def _segment(
        self,
        owner: str,
        t0: float,
        t1: float,
        p0: FloatArray,
        w: FloatArray,
        radius: float,
    ) -> None:
        self.t0.append(t0)
        self.t1.append(t1)
        self.p0.append((float(p0[0]), float(p0[1])))
        self.w.append((float(w[0]), float(w[1])))
        self.radius.append(radius)
        self.owner.append(owner)
        self._arrays = None

    def arrays(self) -> tuple[FloatArray, ...]:
        """``(t0, t1, p0, w, radius, box_lo, box_hi)`` of all segments."""
        if self._arrays is None:
            t0 = np.array(self.t0, dtype=np.float64)
            t1 = np.array(self.t1, dtype=np.float64)
            p0 = np.array(self.p0, dtype=np.float64).reshape(-1, 2)
            w = np.array(self.w, dtype=np.float64).reshape(-1, 2)
            rad = np.array(self.radius, dtype=np.float64)
            span = np.where(np.isfinite(t1), t1 - t0, 0.0)
            p1 = p0 + w * span[:, None]
            self._arrays = (t0, t1, p0, w, rad, np.minimum(p0, p1), np.maximum(p0, p1))
        return self._arrays

    def near(self, cells: list[tuple[int, int]], radius: float) -> set[str]:
        """Owners of segments that come within the separation of any of ``cells``."""
        if not self.t0:
            return set()
        _t0, _t1, _p0, _w, rad, lo, hi = self.arrays()
        out: set[str] = set()
        for r, c in cells:
            gap = np.hypot(
                np.maximum(0, np.maximum(lo[:, 0] - r, r - hi[:, 0])),
                np.maximum(0, np.maximum(lo[:, 1] - c, c - hi[:, 1])),
            )
            out |= {self.owner[i] for i in np.flatnonzero(gap < rad + radius)}
        return out


def _edge_conflict(
    u: FloatArray,
    a: FloatArray,
    d: float,
    s0: float,
    s1: float,
    q0: FloatArray,
    w: FloatArray,
    r2: float,
) -> tuple[float, float] | None:
    """Departure times ``tau`` at which a move ``p(t) = u + a (t - tau)``, ``tau <= t <= tau + d``,
    comes closer than ``sqrt(r2)`` to the segment ``q(t) = q0 + w (t - s0)``, ``s0 <= t <= s1``:
    one interval (the projection of a convex set), or ``None``."""
    lo, hi, ok = kern.edge_conflict(
        float(u[0]), float(u[1]), float(a[0]), float(a[1]), d, s0, s1,
        float(q0[0]), float(q0[1]), float(w[0]), float(w[1]), r2,
    )  # fmt: skip
    return (float(lo), float(hi)) if ok else None


@dataclass
class SippPath:
    """A searched segment: per waypoint the cell, the arrival time and the departure time (the
    robot stands at the cell in between; the last one's departure is when it is done there)."""

    cells: list[int]
    arrive: list[float]
    depart: list[float]
    moving_at_end: bool = False
    heading: int = REST
    expansions: int = 0


class SippSearch:
    """Safe-interval search for one robot against fixed reservations and gates.

    ``gate_group[cell]`` is the gate group of a cell (-1: none) and ``gate_open[g]`` the sorted
    open intervals (s) of group ``g``.
    """

    def __init__(
        self,
        model: MotionModel,
        reservations: Reservations,
        radius: float,
        *,
        gate_group: IntArray | None = None,
        gate_open: list[list[tuple[float, float]]] | None = None,
        horizon_s: float = INF,
    ) -> None:
        self.model = model
        self.res = reservations
        self.radius = radius
        n = model.free.size
        self.gate_group = gate_group if gate_group is not None else np.full(n, -1, np.int32)
        self.gate_open = gate_open or []
        self.horizon_s = horizon_s
        self._intervals: dict[int, list[SafeInterval]] = {}
        self._starts: dict[int, list[float]] = {}
        self._tables: _Tables | None = None

    def _compiled(self) -> _Tables:
        """The reservations' per-cell index and every cell's safe intervals (numba, once)."""
        if self._tables is None:
            rows, cols = self.model.shape
            if self.res.t0:
                t0, t1, p0, w, rad, lo, hi = self.res.arrays()
            else:
                t0 = t1 = rad = np.zeros(0)
                p0 = w = lo = hi = np.zeros((0, 2))
            cand_ptr, cand_idx = kern.cell_index(rows, cols, lo, hi, rad, float(self.radius))
            group = np.ascontiguousarray(self.gate_group, dtype=np.int32).ravel()
            if group.size != rows * cols or int(group.max(initial=-1)) >= len(self.gate_open):
                raise ValueError("gate_group must give every cell a group of gate_open (or -1)")
            sizes = [len(g) for g in self.gate_open]
            gate_ptr = np.zeros(len(sizes) + 1, dtype=np.int64)
            gate_ptr[1:] = np.cumsum(sizes)
            spans = [iv for g in self.gate_open for iv in g]
            gate = np.array(spans, dtype=np.float64).reshape(-1, 2)
            iv_ptr, ivs = kern.safe_intervals(
                cols,
                cand_ptr,
                cand_idx,
                t0,
                t1,
                p0,
                w,
                rad,
                float(self.radius + _SEP_MARGIN),
                group,
                gate_ptr,
                np.ascontiguousarray(gate[:, 0]),
                np.ascontiguousarray(gate[:, 1]),
            )
            self._tables = _Tables(cand_ptr, cand_idx, iv_ptr, ivs, (t0, t1, p0, w, rad, lo, hi))
        return self._tables

    # -- safe intervals --------------------------------------------------------------------------

    def intervals(self, cell: int) -> list[SafeInterval]:
        """The safe intervals of ``cell``, in time order."""
        got = self._intervals.get(cell)
        if got is not None:
            return got
        tab = self._compiled()
        rows = tab.ivs[tab.iv_ptr[cell] : tab.iv_ptr[cell + 1]].tolist()
        out = [SafeInterval(a, b, ga, gb) for a, b, ga, gb in rows]
        self._intervals[cell] = out
        self._starts[cell] = [s.start for s in out]
        return out

    def interval_at(self, cell: int, t: float) -> int:
        """The index of the safe interval of ``cell`` that contains ``t``, or -1."""
        ivs = self.intervals(cell)
        k = bisect.bisect_right(self._starts[cell], t + 1e-9) - 1
        if k >= 0 and ivs[k].start - 1e-9 <= t < ivs[k].end:
            return k
        return -1

    # -- the search -----------------------------------------------------------------------------

    def search(
        self,
        start: tuple[int, int],
        goal: tuple[int, int],
        *,
        t_start: float,
        heading: int = REST,
        min_arrival: float = 0.0,
        dwell: float = 0.0,
        stop: bool = True,
        max_expansions: int = 500_000,
    ) -> SippPath | None:
        """The earliest safe way from ``start`` (at ``t_start``, at rest or moving along
        ``heading``) to ``goal``: at rest there from ``max(arrival, min_arrival)`` for ``dwell``
        seconds (``inf``: for good) when ``stop``, else passed through (a via point)."""
        m = self.model
        s = m.cell(start)
        g = m.cell(goal)
        h = m.seconds_to(goal)
        # what acceleration adds at the least: the stop at the goal (through the slowest move
        # into it), and for a robot at rest the start (through its cell's slowest move out)
        h_rest = h
        if m.acceleration is not None:
            h_rest = m.start_from_rest.copy()
            if stop:
                rows_, cols_ = m.shape
                gr, gc = divmod(g, cols_)
                into = [
                    float(m.speeds[(gr - int(_DR[q])) * cols_ + gc - int(_DC[q]), q])
                    for q in range(8)
                    if 0 <= gr - int(_DR[q]) < rows_
                    and 0 <= gc - int(_DC[q]) < cols_
                    and m.durations[(gr - int(_DR[q])) * cols_ + gc - int(_DC[q]), q] > 0
                ]
                h = h + (min(into, default=0.0) / (2.0 * m.acceleration))
            h[g] = 0.0
            h_rest = h + h_rest
            h_rest[g] = 0.0
        if not math.isfinite(h[s]):
            return None
        # a robot on a cell whose gate has just closed (the gates are sampled) may still leave
        # at once: interval -1 stands for that instant
        i0 = self.interval_at(s, t_start)
        tab = self._compiled()
        t0, t1, p0, w, rad, lo, hi = tab.segments
        status, expansions, head, cells, arrive, depart = kern.search(
            m.durations,
            m.speeds,
            np.ascontiguousarray(h, dtype=np.float64),
            np.ascontiguousarray(h_rest, dtype=np.float64),
            _COS,
            _DR,
            _DC,
            m.shape[1],
            0.0 if m.acceleration is None else float(m.acceleration),
            tab.iv_ptr,
            tab.ivs,
            tab.cand_ptr,
            tab.cand_idx,
            t0,
            t1,
            p0,
            w,
            rad,
            lo,
            hi,
            float(self.radius + _SEP_MARGIN),
            s,
            g,
            i0,
            float(t_start),
            int(heading),
            float(min_arrival),
            float(dwell),
            bool(stop),
            float(self.horizon_s),
            int(max_expansions),
            _EPS,
        )
        if status < 0:
            logger.debug("SIPP: %d expansions, giving up", expansions)
        if status <= 0:
            return None
        return SippPath(
            cells.tolist(),
            arrive.tolist(),
            depart.tolist(),
            moving_at_end=int(head) != REST,
            heading=int(head),
            expansions=int(expansions),
        )


_warm = False


def warm_up() -> None:
    """Compile the numba kernels (cached on disk) on a tiny problem."""
    global _warm
    if _warm:
        return
    res = Reservations()
    res.add("a", np.array([0.0, 2.0]), np.array([[0.0, 0.0], [0.0, 2.0]]), 0.4)
    search = SippSearch(motion_model(np.ones((3, 3), dtype=bool)), res, 0.4)
    search.search((2, 0), (0, 2), t_start=0.0)
    _warm = True
