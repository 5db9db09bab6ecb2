"""An independent check of multi-robot plans, written without the planner's code.

A plan is one position per tick per robot (``paths[i][t]``; a robot stays at its last cell after
its path ends). :func:`plan_conflicts` lists every way the plan is wrong:

- ``blocked``: a robot on a blocked cell or off the map;
- ``jump``: two consecutive positions that are not the same cell or 8- (4-) neighbours;
- ``corner``: a diagonal move past a blocked orthogonal neighbour;
- ``vertex``: two robots in one cell at one tick;
- ``swap``: two robots exchanging cells between two ticks;
- ``crossing``: two diagonal moves across the same 2x2 block in the same tick;
- ``radius``: two robots whose centres come closer than the sum of their radii (cells) at a
  tick or half tick (the midpoints of their moves).

A plan *document* (:class:`planner.plan.Plan`, continuous time) is checked by
:func:`separation_conflicts`: every robot's centre moves in a straight line at constant speed
from one timed waypoint to the next (standing at a cell through the waits listed there), and for
every pair of robots, at every instant, the centres must be at least the sum of their footprint
radii (plus a margin) apart, up to 1e-6 cells. The distance is minimised exactly on each piece
where both move linearly, so a crossing between two waypoints is caught.
"""

from __future__ import annotations

__all__ = [
    "Conflict",
    "StaticBody",
    "document_conflicts",
    "plan_conflicts",
    "robot_waypoints",
    "separation_conflicts",
    "timed_to_ticks",
]

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from planner.plan import Plan, TimedPath

Cell = tuple[int, int]
FloatArray = npt.NDArray[np.float64]
# cells: the separation check forgives this much (the document's times are rounded to 1e-9 s, and
# a planner may let two robots pass exactly at their separation)
_SEP_TOLERANCE = 1e-6


class Conflict(NamedTuple):
    kind: str
    robots: tuple[int, ...]
    tick: float
    cells: tuple[Cell, ...]


def timed_to_ticks(cells: Sequence[Cell], ticks: Sequence[int]) -> list[Cell]:
    """Per-tick positions of a path given as cells reached at (integer) ticks, from tick 0.

    Before its first tick a robot is at its first cell; during a move it is at the source cell
    until the tick it arrives.
    """
    out: list[Cell] = []
    for i, cell in enumerate(cells):
        end = ticks[i + 1] if i + 1 < len(cells) else ticks[i] + 1
        begin = 0 if i == 0 else ticks[i]
        out.extend([tuple(cell)] * max(0, end - begin))  # type: ignore[list-item]
    return out


def plan_conflicts(
    passable: npt.NDArray[np.bool_],
    paths: Sequence[Sequence[Cell]],
    *,
    radii: Sequence[float] | None = None,
    connectivity: int = 8,
    corner_cutting: bool = False,
) -> list[Conflict]:
    """Every conflict in ``paths`` (empty for a valid plan); ``radii`` in cells (default 0)."""
    rows, cols = passable.shape
    out: list[Conflict] = []
    n = len(paths)
    rad = list(radii) if radii is not None else [0.0] * n
    length = max((len(p) for p in paths), default=0)

    def at(i: int, t: int) -> Cell:
        p = paths[i]
        c = p[t] if t < len(p) else p[-1]
        return (int(c[0]), int(c[1]))

    def free(c: Cell) -> bool:
        return 0 <= c[0] < rows and 0 <= c[1] < cols and bool(passable[c[0], c[1]])

    for i, p in enumerate(paths):
        for t, c in enumerate(p):
            cell = (int(c[0]), int(c[1]))
            if not free(cell):
                out.append(Conflict("blocked", (i,), t, (cell,)))
            if t == 0:
                continue
            prev = (int(p[t - 1][0]), int(p[t - 1][1]))
            dr, dc = cell[0] - prev[0], cell[1] - prev[1]
            step = abs(dr) + abs(dc) if connectivity == 4 else max(abs(dr), abs(dc))
            if step > 1:
                out.append(Conflict("jump", (i,), t, (prev, cell)))
            elif (
                dr
                and dc
                and not corner_cutting
                and not (free((prev[0] + dr, prev[1])) and free((prev[0], prev[1] + dc)))
            ):
                out.append(Conflict("corner", (i,), t, (prev, cell)))
    for i in range(n):
        for j in range(i + 1, n):
            sep = rad[i] + rad[j]
            for t in range(length):
                a, b = at(i, t), at(j, t)
                if a == b:
                    out.append(Conflict("vertex", (i, j), t, (a,)))
                elif sep > 0 and math.dist(a, b) < sep - 1e-9:
                    out.append(Conflict("radius", (i, j), t, (a, b)))
                if t == 0:
                    continue
                a0, b0 = at(i, t - 1), at(j, t - 1)
                if a0 == b and b0 == a and a != b:
                    out.append(Conflict("swap", (i, j), t - 0.5, (a0, a)))
                elif (
                    a0 != a
                    and b0 != b
                    and a0[0] != a[0]
                    and a0[1] != a[1]
                    and {a0, a} != {b0, b}
                    and {a0[0], a[0]} == {b0[0], b[0]}
                    and {a0[1], a[1]} == {b0[1], b[1]}
                    and (a0[0] - a[0]) * (a0[1] - a[1]) == -(b0[0] - b[0]) * (b0[1] - b[1])
                ):
                    out.append(Conflict("crossing", (i, j), t - 0.5, (a0, a, b0, b)))
                if sep > 0:
                    ma = ((a0[0] + a[0]) / 2, (a0[1] + a[1]) / 2)
                    mb = ((b0[0] + b[0]) / 2, (b0[1] + b[1]) / 2)
                    if math.dist(ma, mb) < sep - 1e-9 and not (a0 == a and b0 == b):
                        out.append(Conflict("radius", (i, j), t - 0.5, (a0, a, b0, b)))
    return out


class StaticBody(NamedTuple):
    """Something that stands still for the whole plan (an arm's base): its id, cell, radius (m)."""

    id: str
    cell: Cell
    radius_m: float


def robot_waypoints(path: TimedPath) -> tuple[FloatArray, FloatArray]:
    """``(times, positions)`` of a robot's centre (s; ``(k, 2)`` cells as ``(row, col)``): the
    plan's cells at their times, with a stop at a cell through every wait listed there before
    the robot leaves it (a wait may also be written as the cell repeated)."""
    times: list[float] = []
    points: list[tuple[float, float]] = []
    cells, stamps = path.cells, path.times
    for i, (cell, t) in enumerate(zip(cells, stamps, strict=True)):
        nxt = stamps[i + 1] if i + 1 < len(cells) else math.inf
        times.append(t)
        points.append((cell.row, cell.col))
        leave = max(
            (min(w.end, nxt) for w in path.waits if w.cell == cell and w.end > t and w.start < nxt),
            default=t,
        )
        if leave > t and math.isfinite(leave):
            times.append(leave)
            points.append((cell.row, cell.col))
    return np.asarray(times, dtype=np.float64), np.asarray(points, dtype=np.float64)


def _positions(times: FloatArray, points: FloatArray, at: FloatArray) -> FloatArray:
    # np.interp holds the ends: before its first time a robot is at its first cell, after its
    # last at its last; equal times (a jump) take the later point
    return np.stack(
        [np.interp(at, times, points[:, 0]), np.interp(at, times, points[:, 1])], axis=1
    )


def separation_conflicts(
    plan: Plan, *, margin_m: float = 0.0, static: Sequence[StaticBody] = ()
) -> list[Conflict]:
    """Every pair of bodies (robots of ``plan``, then ``static``) whose centres come closer than
    the sum of their footprint radii plus ``margin_m``, at any instant; one :class:`Conflict`
    (kind ``separation``) per time span of closeness, at the time of the closest approach.

    ``robots`` of a conflict are indices into ``plan.robots`` followed by ``static``; its
    ``cells`` are the two (rounded) cells at that time.
    """
    res = plan.frame.resolution
    tracks: list[tuple[FloatArray, FloatArray, float]] = []
    for r in plan.robots:
        t, p = robot_waypoints(r)
        tracks.append((t, p, r.params.footprint_radius))
    for body in static:
        point = np.array([[float(body.cell[0]), float(body.cell[1])]])
        tracks.append((np.zeros(1), point, body.radius_m))
    out: list[Conflict] = []
    for i in range(len(tracks)):
        for j in range(i + 1, len(tracks)):
            if i >= len(plan.robots):
                break  # two static bodies: not the plan's concern
            ti, pi, ri = tracks[i]
            tj, pj, rj = tracks[j]
            sep = (ri + rj + margin_m) / res  # cells
            if sep <= 0:
                continue
            out.extend(_pair_conflicts(i, j, ti, pi, tj, pj, sep))
    return out


def _pair_conflicts(
    i: int, j: int, ti: FloatArray, pi: FloatArray, tj: FloatArray, pj: FloatArray, sep: float
) -> list[Conflict]:
    stamps = np.unique(np.concatenate([ti, tj]))
    # one piece more past the last waypoint: both stand still there for good
    stamps = np.append(stamps, stamps[-1] + 1.0)
    a = _positions(ti, pi, stamps) - _positions(tj, pj, stamps)  # relative position
    # a waypoint pair at one time (a jump) is a piece of its own, ending at the later point
    r0, r1 = a[:-1], a[1:]
    d = r1 - r0
    dd = np.einsum("ij,ij->i", d, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(dd > 0, -np.einsum("ij,ij->i", r0, d) / dd, 0.0)
    s = np.clip(s, 0.0, 1.0)
    closest = r0 + s[:, None] * d
    dist = np.hypot(closest[:, 0], closest[:, 1])
    bad = dist < sep - _SEP_TOLERANCE
    out: list[Conflict] = []
    k = 0
    n = len(bad)
    while k < n:
        if not bad[k]:
            k += 1
            continue
        m = k
        while m + 1 < n and bad[m + 1]:
            m += 1
        w = k + int(np.argmin(dist[k : m + 1]))
        t = float(stamps[w] + s[w] * (stamps[w + 1] - stamps[w]))
        at = np.array([t])
        ci = _positions(ti, pi, at)[0]
        cj = _positions(tj, pj, at)[0]
        out.append(
            Conflict(
                "separation",
                (i, j),
                t,
                ((round(ci[0]), round(ci[1])), (round(cj[0]), round(cj[1]))),
            )
        )
        k = m + 1
    return out


def document_conflicts(
    plan: Plan,
    passable: npt.NDArray[np.bool_] | None = None,
    *,
    static: Sequence[StaticBody] = (),
    margin_m: float = 0.0,
    connectivity: int = 8,
) -> list[Conflict]:
    """Everything wrong with a plan document: each robot's path on ``passable`` (``blocked``,
    ``jump``, ``corner``, as :func:`plan_conflicts`; robot indices as in ``plan.robots``) and the
    continuous-time separation of every pair (:func:`separation_conflicts`)."""
    out: list[Conflict] = []
    if passable is not None:
        for i, r in enumerate(plan.robots):
            cells = [(c.row, c.col) for c in r.cells]
            for k in plan_conflicts(passable, [cells], connectivity=connectivity):
                out.append(k._replace(robots=(i,)))
    return out + separation_conflicts(plan, margin_m=margin_m, static=static)
