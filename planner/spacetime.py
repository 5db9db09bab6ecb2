"""Space-time A* on a grid with a reservation table, footprint radii and time-gated regions.

The search sees only numpy arrays and ints (compiled with numba). Time is discrete: one *tick* is
the unit; a move takes ``ticks[cell, direction]`` ticks (1 for classic MAPF, more for slow robots or
speed-limited cells). During a move of ``k`` ticks the robot is at its source cell for ``k - 1``
ticks and at its target from the ``k``-th tick on, so a plan is a position per tick.

Conflicts with the robots already planned (held in a :class:`ReservationTable`):

- *vertex*: two robots in one cell at one tick;
- *swap*: two robots exchanging cells between two ticks;
- *diagonal crossing*: two diagonal moves across the same 2x2 block in the same tick;
- *radius*: robots with a footprint whose centres come closer than the sum of their radii (in
  cells), checked at every tick and at every half tick (the midpoints of the moves).

A cell may belong to a *gate group*: the robot may occupy it at tick ``t`` only when
``gate_open[group, t]`` is set (the precondition of the group holds at ``t``; the last column
holds for every later tick).
"""

from __future__ import annotations

__all__ = [
    "DIRECTIONS",
    "FOREVER",
    "UNREACHABLE",
    "ReservationTable",
    "SpaceTimeGrid",
    "TickPath",
    "move_ticks",
    "search_leg",
    "warm_up",
]

import heapq
import logging
import math
from dataclasses import dataclass, field

import numba as nb
import numpy as np
import numpy.typing as npt

logger = logging.getLogger(__name__)

# (d_row, d_col): the four orthogonal moves, then the four diagonal ones.
DIRECTIONS: tuple[tuple[int, int], ...] = (
    (-1, 0),
    (1, 0),
    (0, -1),
    (0, 1),
    (-1, -1),
    (-1, 1),
    (1, -1),
    (1, 1),
)
_DR = np.array([d[0] for d in DIRECTIONS], dtype=np.int64)
_DC = np.array([d[1] for d in DIRECTIONS], dtype=np.int64)
UNREACHABLE = np.iinfo(np.int32).max // 4
FOREVER = -1  # dwell value: stay at the goal for good (the robot's last leg)

IntArray = npt.NDArray[np.int32]


def move_ticks(
    passable: npt.NDArray[np.bool_],
    *,
    connectivity: int = 8,
    corner_cutting: bool = False,
    speed: float = 1.0,
    resolution: float = 1.0,
    tick: float = 1.0,
    speed_limit: npt.NDArray[np.float64] | None = None,
    unit_diagonal: bool = False,
) -> IntArray:
    """The duration in ticks of every move: ``ticks[cell, direction]``, 0 where not allowed.

    Parameters
    ----------
    passable
        ``(rows, cols)`` boolean mask of free cells.
    connectivity
        4 or 8.
    corner_cutting
        Whether a diagonal move may pass a blocked orthogonal neighbour (MovingAI: no).
    speed, resolution, tick
        Robot speed (m/s), cell size (m) and tick length (s).
    speed_limit
        ``(rows, cols)`` limits in m/s (``inf`` where none); a move is as slow as the slower of
        its two cells allows.
    unit_diagonal
        A diagonal move takes as long as an orthogonal one (classic 8-connected MAPF).

    Raises
    ------
    ValueError
        For a connectivity other than 4 or 8, or a non-positive speed or tick.
    """
    if connectivity not in (4, 8):
        raise ValueError(f"connectivity must be 4 or 8, not {connectivity}")
    if speed <= 0 or tick <= 0 or resolution <= 0:
        raise ValueError("speed, resolution and tick must be positive")
    rows, cols = passable.shape
    free = np.asarray(passable, dtype=bool)
    limit = np.full((rows, cols), np.inf) if speed_limit is None else np.asarray(speed_limit, float)
    vel = np.minimum(speed, np.where(limit > 0, limit, 1e-9))
    ticks = np.zeros((rows * cols, 8), dtype=np.int32)
    ndir = 4 if connectivity == 4 else 8
    padded = np.zeros((rows + 2, cols + 2), dtype=bool)
    padded[1:-1, 1:-1] = free
    vpad = np.full((rows + 2, cols + 2), 1e-9)
    vpad[1:-1, 1:-1] = vel
    for d in range(ndir):
        dr, dc = DIRECTIONS[d]
        target_free = padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
        ok = free & target_free
        if dr != 0 and dc != 0 and not corner_cutting:
            ok &= padded[1 + dr : 1 + dr + rows, 1 : 1 + cols]
            ok &= padded[1 : 1 + rows, 1 + dc : 1 + dc + cols]
        length = 1.0 if (dr == 0 or dc == 0 or unit_diagonal) else math.sqrt(2.0)
        v = np.minimum(vel, vpad[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols])
        duration = np.maximum(1, np.ceil(length * resolution / v / tick - 1e-9))
        duration = np.minimum(duration, UNREACHABLE)
        ticks[:, d] = np.where(ok, duration, 0).astype(np.int32).ravel()
    return ticks


@nb.njit(cache=True)
def _backward_dijkstra(
    rows: int, cols: int, ticks: IntArray, goal: int, dr: np.ndarray, dc: np.ndarray
) -> IntArray:
    n = rows * cols
    dist = np.full(n, UNREACHABLE, dtype=np.int32)
    dist[goal] = 0
    heap = [(np.int64(0), np.int64(goal))]
    while heap:
        d, x = heapq.heappop(heap)
        if d > dist[x]:
            continue
        xr = x // cols
        xc = x % cols
        for k in range(8):
            # predecessor y moves in direction k onto x
            yr = xr - dr[k]
            yc = xc - dc[k]
            if yr < 0 or yr >= rows or yc < 0 or yc >= cols:
                continue
            y = yr * cols + yc
            w = ticks[y, k]
            if w <= 0:
                continue
            nd = d + w
            if nd < dist[y]:
                dist[y] = nd
                heapq.heappush(heap, (np.int64(nd), np.int64(y)))
    return dist


@nb.njit(cache=True, inline="always")
def _near(a: int, b: int, cols: int, sep2: float) -> bool:
    ar = a // cols
    ac = a % cols
    br = b // cols
    bc = b % cols
    return (ar - br) * (ar - br) + (ac - bc) * (ac - bc) < sep2 - 1e-9


@nb.njit(cache=True, inline="always")
def _near_mid(a0: int, a1: int, b0: int, b1: int, cols: int, sep2: float) -> bool:
    # doubled coordinates of the two midpoints
    ar = a0 // cols + a1 // cols
    ac = a0 % cols + a1 % cols
    br = b0 // cols + b1 // cols
    bc = b0 % cols + b1 % cols
    return (ar - br) * (ar - br) + (ac - bc) * (ac - bc) < 4.0 * sep2 - 1e-9


@nb.njit(cache=True)
def _cell_free(
    cell: int,
    t: int,
    self_id: int,
    cols: int,
    occ: IntArray,
    wide_pos: IntArray,
    wide_sep2: np.ndarray,
    gate_group: IntArray,
    gate_open: np.ndarray,
) -> bool:
    horizon = occ.shape[0]
    if t >= horizon:
        return False
    o = occ[t, cell]
    if o != 0 and o != self_id:
        return False
    g = gate_group[cell]
    if g >= 0:
        tt = t if t < gate_open.shape[1] else gate_open.shape[1] - 1
        if gate_open[g, tt] == 0:
            return False
    for k in range(wide_pos.shape[0]):
        if _near(cell, wide_pos[k, t], cols, wide_sep2[k]):
            return False
    return True


@nb.njit(cache=True)
def _transition_free(
    u: int,
    v: int,
    t1: int,
    self_id: int,
    cols: int,
    occ: IntArray,
    wide_pos: IntArray,
    wide_sep2: np.ndarray,
) -> bool:
    """Moving (or staying, ``u == v``) from ``u`` at ``t1 - 1`` to ``v`` at ``t1``."""
    t0 = t1 - 1
    if u != v:
        a = occ[t0, v]
        if a != 0 and a != self_id and occ[t1, u] == a:
            return False  # swap
        ur = u // cols
        uc = u % cols
        vr = v // cols
        vc = v % cols
        if ur != vr and uc != vc:
            x = ur * cols + vc
            y = vr * cols + uc
            a = occ[t0, x]
            if a != 0 and a != self_id and occ[t1, y] == a:
                return False  # diagonal crossing
            a = occ[t0, y]
            if a != 0 and a != self_id and occ[t1, x] == a:
                return False
    for k in range(wide_pos.shape[0]):
        if _near_mid(u, v, wide_pos[k, t0], wide_pos[k, t1], cols, wide_sep2[k]):
            return False
    return True


@nb.njit(cache=True)
def _search(
    cols: int,
    ticks: IntArray,
    h: IntArray,
    occ: IntArray,
    wide_pos: IntArray,
    wide_sep2: np.ndarray,
    gate_group: IntArray,
    gate_open: np.ndarray,
    self_id: int,
    start: int,
    t_start: int,
    goal: int,
    min_arrival: int,
    dwell: int,
    goal_free_from: int,
    max_expansions: int,
    dr: np.ndarray,
    dc: np.ndarray,
    ban_t: IntArray,
    ban_u: IntArray,
    ban_v: IntArray,
    best: npt.NDArray[np.int16],
) -> tuple[IntArray, IntArray, int]:
    horizon = occ.shape[0]
    # lexicographic cost (arrival tick, number of moves): of two equally fast plans the one that
    # waits in place instead of wandering wins. best[t, cell] = fewest moves + 1 (0: not reached)
    cap = 1024
    node_cell = np.empty(cap, dtype=np.int32)
    node_t = np.empty(cap, dtype=np.int32)
    node_parent = np.empty(cap, dtype=np.int32)
    node_moves = np.empty(cap, dtype=np.int32)
    node_cell[0] = start
    node_t[0] = t_start
    node_parent[0] = -1
    node_moves[0] = 0
    count = 1
    best[t_start, start] = 1
    f0 = max(t_start + h[start], min_arrival)
    heap = [(np.int64(f0), np.int64(0), np.int64(-t_start), np.int64(0))]
    expansions = 0
    found = -1
    while heap:
        _f, moves, negt, idx = heapq.heappop(heap)
        cell = int(node_cell[idx])
        t = int(-negt)
        if moves + 1 > best[t, cell]:
            continue  # a cheaper way to this state was found after this entry was pushed
        if cell == goal and t >= min_arrival:
            ok = True
            if dwell < 0:
                ok = bool(t >= goal_free_from)
            else:
                for s in range(t + 1, t + dwell + 1):
                    if not _cell_free(
                        cell, s, self_id, cols, occ, wide_pos, wide_sep2, gate_group, gate_open
                    ) or not _transition_free(
                        cell, cell, s, self_id, cols, occ, wide_pos, wide_sep2
                    ):
                        ok = False
                        break
            if ok:
                found = int(idx)
                break
        expansions += 1
        if expansions > max_expansions:
            break
        r = cell // cols
        c = cell % cols
        for k in range(-1, 8):
            if k < 0:
                nxt = cell
                dur = 1
                m1 = moves
            else:
                dur = int(ticks[cell, k])
                if dur <= 0:
                    continue
                nxt = int((r + dr[k]) * cols + (c + dc[k]))
                m1 = moves + 1
            t1 = t + dur
            if t1 >= horizon or m1 >= 32766:
                continue
            b1 = best[t1, nxt]
            if b1 != 0 and m1 + 1 >= b1:
                continue
            if h[nxt] >= UNREACHABLE:
                continue
            ok = True
            # the source cell is held for dur - 1 ticks, then the move happens in the last tick
            for s in range(t + 1, t1):
                if not _cell_free(
                    cell, s, self_id, cols, occ, wide_pos, wide_sep2, gate_group, gate_open
                ) or not _transition_free(cell, cell, s, self_id, cols, occ, wide_pos, wide_sep2):
                    ok = False
                    break
            if not ok:
                continue
            if not _cell_free(
                nxt, t1, self_id, cols, occ, wide_pos, wide_sep2, gate_group, gate_open
            ):
                continue
            if not _transition_free(cell, nxt, t1, self_id, cols, occ, wide_pos, wide_sep2):
                continue
            banned = False
            for b in range(ban_t.shape[0]):
                if ban_t[b] == t1 and ban_u[b] == cell and ban_v[b] == nxt:
                    banned = True  # a move forbidden by a constraint (CBS)
                    break
            if banned:
                continue
            best[t1, nxt] = m1 + 1
            if count == cap:
                cap *= 2
                nc = np.empty(cap, dtype=np.int32)
                nt = np.empty(cap, dtype=np.int32)
                npar = np.empty(cap, dtype=np.int32)
                nm = np.empty(cap, dtype=np.int32)
                nc[:count] = node_cell[:count]
                nt[:count] = node_t[:count]
                npar[:count] = node_parent[:count]
                nm[:count] = node_moves[:count]
                node_cell = nc
                node_t = nt
                node_parent = npar
                node_moves = nm
            node_cell[count] = nxt
            node_t[count] = t1
            node_parent[count] = idx
            node_moves[count] = m1
            f = max(t1 + h[nxt], min_arrival)
            heapq.heappush(heap, (np.int64(f), np.int64(m1), np.int64(-t1), np.int64(count)))
            count += 1
    if found < 0:
        return np.empty(0, dtype=np.int32), np.empty(0, dtype=np.int32), expansions
    length = 0
    i = found
    while i >= 0:
        length += 1
        i = node_parent[i]
    cells = np.empty(length, dtype=np.int32)
    times = np.empty(length, dtype=np.int32)
    i = found
    j = length - 1
    while i >= 0:
        cells[j] = node_cell[i]
        times[j] = node_t[i]
        j -= 1
        i = node_parent[i]
    return cells, times, expansions


@dataclass(frozen=True)
class SpaceTimeGrid:
    """The static part of a search: the grid and the move durations of one robot class."""

    passable: npt.NDArray[np.bool_]
    ticks: IntArray

    @property
    def shape(self) -> tuple[int, int]:
        r, c = self.passable.shape
        return int(r), int(c)

    def cell(self, rc: tuple[int, int]) -> int:
        return int(rc[0]) * self.shape[1] + int(rc[1])

    def rc(self, cell: int) -> tuple[int, int]:
        return divmod(int(cell), self.shape[1])

    def distances_to(self, goal: tuple[int, int]) -> IntArray:
        """Ticks from every cell to ``goal`` ignoring other robots (the A* heuristic)."""
        rows, cols = self.shape
        return _backward_dijkstra(rows, cols, self.ticks, self.cell(goal), _DR, _DC)


@dataclass
class TickPath:
    """Positions of one robot: ``cells[i]`` reached at tick ``times[i]`` (strictly increasing)."""

    cells: IntArray
    times: IntArray

    def positions(self, horizon: int, *, until: int | None = None) -> IntArray:
        """The cell at every tick from ``times[0]`` up to ``until`` (default: the last time)."""
        end = int(self.times[-1]) if until is None else until
        t0 = int(self.times[0])
        out = np.empty(max(0, min(end, horizon - 1) - t0 + 1), dtype=np.int32)
        for i in range(len(self.cells)):
            a = int(self.times[i]) - t0
            b = (int(self.times[i + 1]) - t0) if i + 1 < len(self.cells) else len(out)
            # during a move the robot is still at the source cell until its last tick
            out[a : min(b, len(out))] = self.cells[i]
        return out


@dataclass
class ReservationTable:
    """What the robots planned so far occupy, tick by tick.

    Point robots (radius 0) are held in ``occ[t, cell]`` (agent + 1; 0 = free); robots with a
    footprint are held both in ``occ`` and as a position row, checked against the separation the
    pair needs.
    """

    n_cells: int
    horizon: int
    occ: IntArray = field(init=False)
    last_occ: IntArray = field(init=False)
    radii: dict[int, float] = field(default_factory=dict)
    rows_of: dict[int, IntArray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # calloc'd: pages nobody reserves are never written
        self.occ = np.zeros((self.horizon, self.n_cells), dtype=np.int32)
        self.last_occ = np.full(self.n_cells, -1, dtype=np.int32)

    def reserve(
        self, agent: int, path: TickPath, *, radius: float = 0.0, park: bool = True
    ) -> None:
        """Hold ``path`` for ``agent``; with ``park`` the robot stays at its last cell for good."""
        t0 = int(path.times[0])
        pos = path.positions(self.horizon)
        end = t0 + len(pos)
        ts = np.arange(t0, end)
        self.occ[ts, pos] = agent + 1
        np.maximum.at(self.last_occ, pos, ts.astype(np.int32))
        last_cell = int(path.cells[-1])
        if park and end < self.horizon:
            self.occ[end:, last_cell] = agent + 1
            self.last_occ[last_cell] = self.horizon - 1
        if radius > 0:
            row = self.rows_of.get(agent)
            if row is None:
                row = np.full(self.horizon, -1, dtype=np.int32)
            row[ts] = pos
            if park:
                row[end:] = last_cell
            self.rows_of[agent] = row
            self.radii[agent] = radius

    def wide(self, radius: float, self_id: int) -> tuple[IntArray, npt.NDArray[np.float64]]:
        """Position rows and squared separations of the footprint robots, as seen by a robot."""
        rows: list[IntArray] = []
        seps: list[float] = []
        for agent, row in self.rows_of.items():
            sep = self.radii[agent] + radius
            if agent == self_id or sep <= 0.0:
                continue  # point robots: the occupancy table is exact
            rows.append(row)
            seps.append(sep * sep)
        if not rows:
            return np.zeros((0, self.horizon), dtype=np.int32), np.zeros(0)
        return np.stack(rows).astype(np.int32), np.array(seps, dtype=np.float64)


def search_leg(
    grid: SpaceTimeGrid,
    table: ReservationTable,
    *,
    agent: int,
    start: tuple[int, int],
    goal: tuple[int, int],
    t_start: int = 0,
    min_arrival: int = 0,
    dwell: int = FOREVER,
    radius: float = 0.0,
    gate_group: IntArray | None = None,
    gate_open: npt.NDArray[np.uint8] | None = None,
    heuristic: IntArray | None = None,
    max_expansions: int = 2_000_000,
    banned_moves: list[tuple[int, int, int]] | None = None,
) -> TickPath | None:
    """One leg of one robot through the reserved space-time, or ``None`` when there is none.

    ``dwell`` is the number of ticks the robot must be able to stay at ``goal`` after arriving,
    or :data:`FOREVER` for its last leg (the goal must then stay free for good).
    ``banned_moves`` lists ``(tick, from_cell, to_cell)`` moves the robot may not make (flat cell
    indices; the tick is the one the move ends at).
    """
    rows, cols = grid.shape
    h = grid.distances_to(goal) if heuristic is None else heuristic
    s = grid.cell(start)
    g = grid.cell(goal)
    if h[s] >= UNREACHABLE:
        return None
    if gate_group is None or gate_open is None:
        gate_group = np.full(rows * cols, -1, dtype=np.int32)
        gate_open = np.ones((1, 1), dtype=np.uint8)
    wide_pos, wide_sep2 = table.wide(radius, agent)
    wide_pos = _mask_unknown(wide_pos, rows, cols)
    goal_free_from = 0
    if dwell < 0:
        goal_free_from = _free_forever_from(
            g, table, agent, wide_pos, wide_sep2, cols, gate_group, gate_open
        )
        if goal_free_from >= table.horizon:
            return None
    cells, times, expansions = _search(
        cols,
        grid.ticks,
        h,
        table.occ,
        wide_pos,
        wide_sep2,
        gate_group,
        gate_open,
        agent + 1,
        s,
        t_start,
        g,
        min_arrival,
        dwell,
        goal_free_from,
        max_expansions,
        _DR,
        _DC,
        *_bans(banned_moves),
        np.zeros((table.horizon, rows * cols), dtype=np.int16),  # calloc'd, touched lazily
    )
    logger.debug("agent %d: %d expansions, %d states", agent, expansions, len(cells))
    if len(cells) == 0:
        return None
    return TickPath(cells, times)


def _bans(moves: list[tuple[int, int, int]] | None) -> tuple[IntArray, IntArray, IntArray]:
    arr = np.array(moves or [], dtype=np.int32).reshape(-1, 3)
    return (
        np.ascontiguousarray(arr[:, 0]),
        np.ascontiguousarray(arr[:, 1]),
        np.ascontiguousarray(arr[:, 2]),
    )


def _mask_unknown(wide_pos: IntArray, rows: int, cols: int) -> IntArray:
    # ticks where a footprint robot is not on the grid: a cell far outside (never "near")
    if wide_pos.size == 0:
        return wide_pos
    far = (rows + cols + 10) * cols * 4
    out = wide_pos.astype(np.int32).copy()
    out[out < 0] = far
    return out


def _free_forever_from(
    goal: int,
    table: ReservationTable,
    agent: int,
    wide_pos: IntArray,
    wide_sep2: npt.NDArray[np.float64],
    cols: int,
    gate_group: IntArray,
    gate_open: npt.NDArray[np.uint8],
) -> int:
    """The first tick from which ``goal`` stays free of others and open for good."""
    col = table.occ[:, goal]
    busy = (col != 0) & (col != agent + 1)
    last = int(np.nonzero(busy)[0].max()) if busy.any() else -1
    if wide_pos.shape[0]:
        gr, gc = divmod(goal, cols)
        pr, pc = np.divmod(wide_pos, cols)
        d2 = (pr - gr) ** 2 + (pc - gc) ** 2
        near = (d2 < wide_sep2[:, None] - 1e-9).any(axis=0)
        # and the midpoints of their moves (doubled coordinates), between ticks t - 1 and t
        mr, mc = pr[:, 1:] + pr[:, :-1], pc[:, 1:] + pc[:, :-1]
        m2 = (mr - 2 * gr) ** 2 + (mc - 2 * gc) ** 2
        near[1:] |= (m2 < 4 * wide_sep2[:, None] - 1e-9).any(axis=0)
        if near.any():
            last = max(last, int(np.nonzero(near)[0].max()))
    grp = int(gate_group[goal])
    if grp >= 0:
        row = gate_open[grp]
        if row[-1] == 0:
            return table.horizon
        closed = np.nonzero(row == 0)[0]
        if closed.size:
            last = max(last, int(closed.max()))
    return last + 1


_warm = False


def warm_up() -> None:
    """Compile the numba kernels (cached on disk) on a tiny grid, so time limits measure search."""
    global _warm
    if _warm:
        return
    free = np.ones((3, 3), dtype=bool)
    grid = SpaceTimeGrid(free, move_ticks(free))
    table = ReservationTable(9, 8)
    first = search_leg(grid, table, agent=0, start=(0, 0), goal=(2, 2))
    assert first is not None
    table.reserve(0, first, radius=0.8)
    search_leg(grid, table, agent=1, start=(2, 0), goal=(0, 2), radius=0.8, dwell=1)
    _warm = True
