"""Fast replanning after a fact changes a region: D* Lite on the planner's grid, in numba.

A :class:`Replanner` keeps one goal's search between queries. :meth:`Replanner.path` gives the
optimal path from any start (the robot may have moved: the D* Lite key modifier ``km`` accounts
for it); :meth:`Replanner.update` changes the cost multipliers of some cells (``inf`` blocks a
cell) and the next :meth:`~Replanner.path` repairs only the part of the search the change reaches
(Koenig & Likhachev, *D* Lite*, AAAI 2002, the optimised version with a key modifier).

The graph is :mod:`planner.astar`'s with its default conventions, so a repaired path costs exactly
what a fresh :class:`~planner.astar.GridSearch` A* finds: 8-connected (or 4), orthogonal step 1,
diagonal sqrt(2), no corner cutting, a move costs ``step x (m[u] + m[v]) / 2``. The search runs
backwards from the goal (those costs are symmetric), which is what lets the start move.

The heuristic is the octile distance times the least multiplier the replanner has seen
(admissible and consistent); an update that brings a multiplier below it restarts the search
with the new least multiplier (the heuristic must not change under a running D* Lite).

Arrays are the padded, flattened layout of :mod:`planner._kernels` (a blocked border, so no
bounds checks). The kernels are JIT-compiled with numba's on-disk cache and warmed up by
``python -m planner.warmup``.
"""

from __future__ import annotations

__all__ = ["FieldReplanner", "Replanner", "RouteReplanner", "warm_up"]

import contextlib
import math
import threading
import time

import numba as nb
import numpy as np
import numpy.typing as npt

from planner.astar import SQRT2, PathResult
from planner.errors import NoPathError

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
U8Array = npt.NDArray[np.uint8]

_INF = math.inf

# Orthogonal moves first (k < 4), then diagonal ones (the order of planner/_kernels.py). Tuples,
# not arrays: numba would materialise a global array at every use inside an inlined helper.
_DRS = (-1, 1, 0, 0, -1, -1, 1, 1)
_DCS = (0, 0, -1, 1, -1, 1, -1, 1)


# -- the compiled core -----------------------------------------------------------------------------
# State: g, rhs (float64 per padded cell); a binary min-heap of (k1, k2, node) entries;
# ``kc[2v], kc[2v + 1]`` = v's current key (k1 < 0: not in the open list); ``meta`` (int64) =
# [heap size, done]. The heap is lazy (an update pushes a new entry, older ones are skipped
# when popped): an indexed heap's position updates cost a cache miss per sift step.


@nb.njit(cache=True, inline="always")
def _less(a1: float, a2: float, b1: float, b2: float) -> bool:
    return a1 < b1 or (a1 == b1 and a2 < b2)


@nb.njit(cache=True)
def _sift_down(hk1: FloatArray, hk2: FloatArray, hn: IntArray, i: int, size: int) -> None:
    k1, k2, v = hk1[i], hk2[i], hn[i]
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and _less(hk1[c + 1], hk2[c + 1], hk1[c], hk2[c]):
            c += 1
        if not _less(hk1[c], hk2[c], k1, k2):
            break
        hk1[i], hk2[i], hn[i] = hk1[c], hk2[c], hn[c]
        i = c
    hk1[i], hk2[i], hn[i] = k1, k2, v


@nb.njit(cache=True)
def _compact(hk1: FloatArray, hk2: FloatArray, hn: IntArray, kc: FloatArray, size: int) -> int:
    """Drop stale entries (not the node's current key) and re-heapify; the new size."""
    j = 0
    for i in range(size):
        v = hn[i]
        if kc[2 * v] == hk1[i] and kc[2 * v + 1] == hk2[i]:
            hk1[j], hk2[j], hn[j] = hk1[i], hk2[i], v
            kc[2 * v] = -2.0  # keep one entry per node: later copies become stale
            j += 1
    for i in range(j):
        kc[2 * hn[i]] = hk1[i]
    for i in range(j // 2 - 1, -1, -1):
        _sift_down(hk1, hk2, hn, i, j)
    return j


@nb.njit(cache=True)
def _heap_set(
    hk1: FloatArray,
    hk2: FloatArray,
    hn: IntArray,
    kc: FloatArray,
    meta: IntArray,
    v: int,
    k1: float,
    k2: float,
) -> None:
    """Make (k1, k2) ``v``'s key in the open list: a lazy heap, whose older entries for ``v``
    are recognised as stale when popped (``kc`` holds each node's current key, k1 < 0: none)."""
    if kc[2 * v] == k1 and kc[2 * v + 1] == k2:
        return
    kc[2 * v] = k1
    kc[2 * v + 1] = k2
    size = meta[0]
    if size == hk1.shape[0]:
        size = _compact(hk1, hk2, hn, kc, size)
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if not _less(k1, k2, hk1[p], hk2[p]):
            break
        hk1[i], hk2[i], hn[i] = hk1[p], hk2[p], hn[p]
        i = p
    hk1[i], hk2[i], hn[i] = k1, k2, v
    meta[0] = size + 1


@nb.njit(cache=True)
def _heap_pop(hk1: FloatArray, hk2: FloatArray, hn: IntArray, meta: IntArray) -> None:
    """Remove the root entry."""
    size = meta[0] - 1
    meta[0] = size
    if size > 0:
        hk1[0], hk2[0], hn[0] = hk1[size], hk2[size], hn[size]
        _sift_down(hk1, hk2, hn, 0, size)


@nb.njit(cache=True, inline="always")
def _h_from(sr: int, sc: int, b: int, width: int, conn8: bool, hd: float, hscale: float) -> float:
    """The heuristic from the cell at row ``sr``, column ``sc`` (padded) to flat index ``b``."""
    br = b // width
    dy = abs(sr - br)
    dx = abs(sc - (b - br * width))
    if conn8:
        return (max(dx, dy) + hd * min(dx, dy)) * hscale
    return float(dx + dy) * hscale


@nb.njit(cache=True, inline="always")
def _h(a: int, b: int, width: int, conn8: bool, hd: float, hscale: float) -> float:
    ar = a // width
    br = b // width
    dy = abs(ar - br)
    dx = abs((a - ar * width) - (b - br * width))
    if conn8:
        return (max(dx, dy) + hd * min(dx, dy)) * hscale
    return float(dx + dy) * hscale


@nb.njit(cache=True, inline="always")
def _edge(free: U8Array, mult: FloatArray, u: int, k: int, width: int, diag: float) -> float:
    """Cost of move ``k`` out of ``u`` (inf when the target is blocked or a corner is cut)."""
    dr = _DRS[k]
    dc = _DCS[k]
    v = u + dr * width + dc
    if free[v] == 0 or free[u] == 0:
        return np.inf
    if k >= 4:
        if free[u + dr * width] == 0 or free[u + dc] == 0:
            return np.inf
        return float(diag * (0.5 * mult[u] + 0.5 * mult[v]))
    return float(0.5 * mult[u] + 0.5 * mult[v])


@nb.njit(cache=True)
def _best_rhs(
    free: U8Array, mult: FloatArray, g: FloatArray, u: int, width: int, n_off: int, diag: float
) -> float:
    best = np.inf
    for k in range(n_off):
        c = _edge(free, mult, u, k, width, diag)
        if c < np.inf:
            v = u + _DRS[k] * width + _DCS[k]
            t = c + g[v]
            if t < best:
                best = t
    return best


@nb.njit(cache=True)
def _update_vertex(
    g: FloatArray,
    rhs: FloatArray,
    hk1: FloatArray,
    hk2: FloatArray,
    hn: IntArray,
    kc: FloatArray,
    meta: IntArray,
    u: int,
    start: int,
    km: float,
    width: int,
    conn8: bool,
    hd: float,
    hscale: float,
) -> None:
    if g[u] != rhs[u]:
        m = min(g[u], rhs[u])
        sr = start // width
        h = _h_from(sr, start - sr * width, u, width, conn8, hd, hscale)
        _heap_set(hk1, hk2, hn, kc, meta, u, m + h + km, m)
    else:
        kc[2 * u] = -1.0  # consistent: out of the open list


@nb.njit(cache=True)
def compute(
    free: U8Array,
    mult: FloatArray,
    g: FloatArray,
    rhs: FloatArray,
    hk1: FloatArray,
    hk2: FloatArray,
    hn: IntArray,
    kc: FloatArray,
    meta: IntArray,
    start: int,
    goal: int,
    km: float,
    width: int,
    conn8: bool,
    diag: float,
    hscale: float,
    budget: int,
) -> int:
    """D* Lite's ComputeShortestPath from ``goal`` towards ``start``; returns expansions.

    Stops after ``budget`` heap pops (< 0: no limit) with ``meta[1] = 0``; ``meta[1] = 1`` when
    done. Stopping early leaves a valid state: a later call continues where this one stopped.
    """
    n_off = 8 if conn8 else 4
    hd = min(diag, 2.0) - 1.0
    expanded = 0
    pops = 0
    meta[1] = 0
    s_row = start // width
    s_col = start - s_row * width
    while meta[0] > 0:
        if pops == budget:
            return expanded
        pops += 1
        k1, k2, u = hk1[0], hk2[0], hn[0]
        if kc[2 * u] != k1 or kc[2 * u + 1] != k2:
            _heap_pop(hk1, hk2, hn, meta)  # stale: u has a newer key or left the list
            continue
        ms = min(g[start], rhs[start])
        s1 = ms + km  # the heuristic from the start to itself is 0
        if not (_less(k1, k2, s1, ms) or rhs[start] > g[start]):
            break
        _heap_pop(hk1, hk2, hn, meta)
        kc[2 * u] = -1.0
        mu = min(g[u], rhs[u])
        n1 = mu + _h_from(s_row, s_col, u, width, conn8, hd, hscale) + km
        if _less(k1, k2, n1, mu):
            _heap_set(hk1, hk2, hn, kc, meta, u, n1, mu)
            continue
        expanded += 1
        if g[u] > rhs[u]:
            g[u] = rhs[u]
            gu = g[u]
            for k in range(n_off):
                c = _edge(free, mult, u, k, width, diag)
                if c == np.inf:
                    continue
                s = u + _DRS[k] * width + _DCS[k]
                if s != goal and c + gu < rhs[s]:
                    rhs[s] = c + gu
                    _update_vertex(
                        g, rhs, hk1, hk2, hn, kc, meta, s, start, km, width, conn8, hd, hscale
                    )
        else:
            g_old = g[u]
            g[u] = np.inf
            for k in range(n_off):
                s = u + _DRS[k] * width + _DCS[k]
                if free[s] == 0 or s == goal:
                    continue
                c = _edge(free, mult, u, k, width, diag)
                if c < np.inf and rhs[s] == c + g_old:
                    best = _best_rhs(free, mult, g, s, width, n_off, diag)
                    if best != rhs[s]:  # only a changed rhs changes s's place in the heap
                        rhs[s] = best
                        _update_vertex(
                            g, rhs, hk1, hk2, hn, kc, meta, s, start, km, width, conn8, hd, hscale
                        )
            if u != goal:
                rhs[u] = _best_rhs(free, mult, g, u, width, n_off, diag) if free[u] else np.inf
            _update_vertex(g, rhs, hk1, hk2, hn, kc, meta, u, start, km, width, conn8, hd, hscale)
    meta[1] = 1
    return expanded


@nb.njit(cache=True)
def apply_changes(
    free: U8Array,
    mult: FloatArray,
    g: FloatArray,
    rhs: FloatArray,
    hk1: FloatArray,
    hk2: FloatArray,
    hn: IntArray,
    kc: FloatArray,
    meta: IntArray,
    cells: IntArray,  # flat padded indices
    values: FloatArray,  # new multipliers, inf = blocked
    start: int,
    goal: int,
    km: float,
    width: int,
    conn8: bool,
    diag: float,
    hscale: float,
) -> int:
    """Set the cells' multipliers; re-derive rhs around them (every move whose cost may change
    starts in the 3 x 3 block of a changed cell). Returns how many cells changed."""
    n_off = 8 if conn8 else 4
    hd = min(diag, 2.0) - 1.0
    changed = 0
    for i in range(cells.shape[0]):
        x = cells[i]
        v = values[i]
        f = np.uint8(0) if v == np.inf else np.uint8(1)
        if f == free[x] and (f == 0 or mult[x] == v):
            continue
        changed += 1
        free[x] = f
        mult[x] = 1.0 if f == 0 else v
        for dr in range(-1, 2):
            for dc in range(-1, 2):
                y = x + dr * width + dc
                if y == goal:
                    continue
                if free[y] == 0:
                    rhs[y] = np.inf
                else:
                    rhs[y] = _best_rhs(free, mult, g, y, width, n_off, diag)
                _update_vertex(
                    g, rhs, hk1, hk2, hn, kc, meta, y, start, km, width, conn8, hd, hscale
                )
    return changed


@nb.njit(cache=True)
def extract(
    free: U8Array,
    mult: FloatArray,
    g: FloatArray,
    start: int,
    goal: int,
    width: int,
    conn8: bool,
    diag: float,
) -> tuple[IntArray, float]:
    """Follow the least ``c(s, s') + g(s')`` from ``start`` to ``goal``: the path and its cost."""
    n_off = 8 if conn8 else 4
    cap = 1024
    out = np.empty(cap, np.int64)
    out[0] = start
    n = 1
    u = start
    total = 0.0
    limit = g.shape[0]
    while u != goal:
        best = np.inf
        best_c = 0.0
        nxt = -1
        for k in range(n_off):
            c = _edge(free, mult, u, k, width, diag)
            if c == np.inf:
                continue
            v = u + _DRS[k] * width + _DCS[k]
            t = c + g[v]
            if t < best:
                best = t
                best_c = c
                nxt = v
        if nxt < 0 or best == np.inf or n >= limit:
            return out[:0], np.inf
        if n >= cap:
            cap *= 2
            o2 = np.empty(cap, np.int64)
            o2[:n] = out[:n]
            out = o2
        out[n] = nxt
        n += 1
        total += best_c
        u = nxt
    return out[:n].copy(), total


@nb.njit(cache=True)
def field_astar(
    free: U8Array,
    mult: FloatArray,
    hfield: FloatArray,  # an admissible, consistent cost-to-go (padded, inf = cannot reach)
    g: FloatArray,
    parent: IntArray,
    stamp: IntArray,  # == 2 qid: g and parent valid; == 2 qid + 1: expanded
    start: int,
    goal: int,
    width: int,
    conn8: bool,
    diag: float,
    qid: int,
) -> tuple[float, int]:
    """A* from ``start`` to ``goal`` guided by ``hfield``; (cost, expansions), inf cost: none.

    The heuristic is scaled by ``1 + 1e-12`` so that among equal f the deeper node goes first
    (as in planner/_kernels.py): the cost is within that factor of optimal.
    """
    n_off = 8 if conn8 else 4
    tie = 1.0 + 1e-12
    open_mark = 2 * qid
    done_mark = 2 * qid + 1
    hk = np.empty(4096, np.float64)
    hn = np.empty(4096, np.int64)
    hk, hn, size = _push(hk, hn, 0, hfield[start] * tie, start)
    g[start] = 0.0
    stamp[start] = open_mark
    parent[start] = -1
    expanded = 0
    while size > 0:
        _, u, size = _pop(hk, hn, size)
        if stamp[u] == done_mark:
            continue
        stamp[u] = done_mark
        expanded += 1
        gu = g[u]
        if u == goal:
            return gu, expanded
        for k in range(n_off):
            c = _edge(free, mult, u, k, width, diag)
            if c == np.inf:
                continue
            v = u + _DRS[k] * width + _DCS[k]
            sv = stamp[v]
            if sv == done_mark:
                continue
            hv = hfield[v]
            if hv == np.inf:
                continue  # the goal cannot be reached from v
            ng = gu + c
            if sv == open_mark and ng >= g[v]:
                continue
            g[v] = ng
            stamp[v] = open_mark
            parent[v] = u
            hk, hn, size = _push(hk, hn, size, ng + hv * tie, v)
    return np.inf, expanded


@nb.njit(cache=True)
def field_trace(parent: IntArray, start: int, goal: int) -> IntArray:
    """Flat indices from ``start`` to ``goal`` following the parents of the last search."""
    n = 1
    v = goal
    while v != start:
        v = parent[v]
        n += 1
    out = np.empty(n, np.int64)
    v = goal
    for i in range(n - 1, -1, -1):
        out[i] = v
        if i > 0:
            v = parent[v]
    return out


@nb.njit(cache=True)
def _push(
    hk: FloatArray, hn: IntArray, size: int, key: float, node: int
) -> tuple[FloatArray, IntArray, int]:
    """Push onto a binary min-heap of (key, node), growing it when full."""
    if size == hk.shape[0]:
        k2 = np.empty(2 * size, np.float64)
        n2 = np.empty(2 * size, np.int64)
        k2[:size] = hk[:size]
        n2[:size] = hn[:size]
        hk = k2
        hn = n2
    j = size
    while j > 0:
        p = (j - 1) >> 1
        if hk[p] <= key:
            break
        hk[j] = hk[p]
        hn[j] = hn[p]
        j = p
    hk[j] = key
    hn[j] = node
    return hk, hn, size + 1


@nb.njit(cache=True)
def _pop(hk: FloatArray, hn: IntArray, size: int) -> tuple[float, int, int]:
    """Pop the least (key, node) of a binary min-heap of ``size`` entries; (key, node, size)."""
    ku = hk[0]
    u = hn[0]
    size -= 1
    if size > 0:
        key = hk[size]
        node = hn[size]
        j = 0
        while True:
            c = 2 * j + 1
            if c >= size:
                break
            if c + 1 < size and hk[c + 1] < hk[c]:
                c += 1
            if hk[c] >= key:
                break
            hk[j] = hk[c]
            hn[j] = hn[c]
            j = c
        hk[j] = key
        hn[j] = node
    return ku, u, size


@nb.njit(cache=True)
def lower_field(
    free: U8Array,
    mult: FloatArray,
    hfield: FloatArray,
    seeds: IntArray,
    goal: int,
    width: int,
    conn8: bool,
    diag: float,
) -> int:
    """Lower ``hfield`` where moves got cheaper: Dijkstra from ``seeds`` (every cell next to a
    cell whose cost fell or that opened) until no move gives a smaller cost-to-go. The field
    stays consistent and admissible; returns how many times a cell was lowered."""
    n_off = 8 if conn8 else 4
    hk = np.empty(1024, np.float64)
    hn = np.empty(1024, np.int64)
    size = 0
    lowered = 0
    for i in range(seeds.shape[0]):
        y = seeds[i]
        if free[y] == 0 or y == goal:
            continue
        best = _best_rhs(free, mult, hfield, y, width, n_off, diag)
        if best < hfield[y]:
            hfield[y] = best
            lowered += 1
            hk, hn, size = _push(hk, hn, size, best, y)
    while size > 0:
        ku, u, size = _pop(hk, hn, size)
        if ku > hfield[u]:
            continue  # stale: u was lowered again since
        for k in range(n_off):
            c = _edge(free, mult, u, k, width, diag)
            if c == np.inf:
                continue
            v = u + _DRS[k] * width + _DCS[k]
            nv = c + ku
            if v != goal and nv < hfield[v]:
                hfield[v] = nv
                lowered += 1
                hk, hn, size = _push(hk, hn, size, nv, v)
    return lowered


# -- the Python face -------------------------------------------------------------------------------


class Replanner:
    """D* Lite towards one goal on a grid of cost multipliers, repaired after changes.

    Parameters
    ----------
    costs
        ``[rows, cols]`` per-cell cost multipliers (> 0); ``inf`` marks a blocked cell.
    goal
        The goal cell ``(row, col)``.
    blocked
        Optional ``[rows, cols]`` mask of further blocked cells.
    connectivity
        8 (default) or 4.

    Raises
    ------
    ValueError
        On a non-2-D array, a multiplier that is not positive (or nan), a mask of another
        shape or a connectivity other than 4 or 8.
    NoPathError
        When the goal is outside the map (``reason="goal_outside"``).

    Examples
    --------
    >>> import numpy as np
    >>> costs = np.ones((3, 4))
    >>> rp = Replanner(costs, (0, 3))
    >>> rp.path((2, 0)).cells()
    [[2, 0], [1, 1], [1, 2], [0, 3]]
    >>> rp.update([[1, 1], [1, 2]], [np.inf, np.inf])
    2
    >>> rp.path((2, 0)).cost  # round the wall: five orthogonal steps
    5.0
    """

    def __init__(
        self,
        costs: FloatArray,
        goal: tuple[int, int],
        *,
        blocked: npt.NDArray[np.bool_] | None = None,
        connectivity: int = 8,
    ) -> None:
        m = np.asarray(costs, dtype=np.float64)
        if m.ndim != 2:
            raise ValueError("costs must be a 2-D array")
        if connectivity not in (4, 8):
            raise ValueError(f"connectivity must be 4 or 8, got {connectivity!r}")
        if np.isnan(m).any() or (m <= 0).any():
            r, c = np.argwhere(np.isnan(m) | (m <= 0))[0]
            raise ValueError(f"cost multiplier at cell ({r}, {c}) is {m[r, c]!r}: need > 0")
        passable = np.isfinite(m)
        if blocked is not None:
            b = np.asarray(blocked, dtype=np.bool_)
            if b.shape != m.shape:
                raise ValueError(f"blocked shape {b.shape} differs from costs {m.shape}")
            passable &= ~b
        rows, cols = m.shape
        self.shape: tuple[int, int] = (rows, cols)
        self.connectivity = connectivity
        self._width: int = int(cols) + 2
        free = np.zeros((rows + 2, cols + 2), dtype=np.uint8)
        free[1:-1, 1:-1] = passable
        padded = np.ones((rows + 2, cols + 2), dtype=np.float64)
        padded[1:-1, 1:-1] = np.where(passable, m, 1.0)
        self._free = free.ravel()
        self._mult = padded.ravel()
        self._hscale = float(m[passable].min()) if passable.any() else 1.0
        gr, gc = int(goal[0]), int(goal[1])
        if not (0 <= gr < rows and 0 <= gc < cols):
            raise NoPathError(
                f"goal ({gr}, {gc}) is outside the {rows}x{cols} map", reason="goal_outside"
            )
        self.goal = (gr, gc)
        self._goal = self._flat(self.goal)
        n = self._free.size
        self._g = np.empty(n, dtype=np.float64)
        self._rhs = np.empty(n, dtype=np.float64)
        # room for every cell's current entry and a few more: stale entries fill the rest until
        # a compaction (amortised O(1) a push, as the open list is far smaller than the map)
        self._hk1 = np.empty(n + 64, dtype=np.float64)
        self._hk2 = np.empty(n + 64, dtype=np.float64)
        self._hn = np.empty(n + 64, dtype=np.int64)
        self._kc = np.empty(2 * n, dtype=np.float64)
        self._meta = np.zeros(2, dtype=np.int64)  # heap size, done
        self._lock = threading.Lock()
        self._reset()

    def _reset(self) -> None:
        self._g.fill(_INF)
        self._rhs.fill(_INF)
        self._kc.fill(-1.0)
        self._meta[0] = 0
        self._km = 0.0
        self._last: int | None = None  # the start the keys are relative to

    def _flat(self, cell: tuple[int, int]) -> int:
        return (int(cell[0]) + 1) * self._width + int(cell[1]) + 1

    def _args(
        self,
    ) -> tuple[
        U8Array, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, IntArray, FloatArray,
        IntArray,
    ]:  # fmt: skip
        return (
            self._free, self._mult, self._g, self._rhs,
            self._hk1, self._hk2, self._hn, self._kc, self._meta,
        )  # fmt: skip

    def _check_start(self, start: tuple[int, int]) -> int:
        r, c = int(start[0]), int(start[1])
        if not (0 <= r < self.shape[0] and 0 <= c < self.shape[1]):
            raise NoPathError(
                f"start ({r}, {c}) is outside the {self.shape[0]}x{self.shape[1]} map",
                reason="start_outside",
            )
        s = self._flat((r, c))
        if not self._free[s]:
            raise NoPathError(f"start ({r}, {c}) is blocked", reason="start_blocked")
        if not self._free[self._goal]:
            raise NoPathError(f"goal {self.goal} is blocked", reason="goal_blocked")
        return s

    def path(self, start: tuple[int, int]) -> PathResult:
        """The optimal path from ``start`` to the goal under the current costs.

        Raises
        ------
        NoPathError
            When the start or goal is outside or blocked, or no path connects them.
        """
        with self._lock:
            t0 = time.perf_counter()
            s = self._prepare(start)
            expanded, _ = self._advance(s, -1)
            return self._result(s, start, expanded, t0)

    def _prepare(self, start: tuple[int, int]) -> int:
        """Check ``start``; seed the search or move its keys' origin (D* Lite's ``km``)."""
        s = self._check_start(start)
        conn8 = self.connectivity == 8
        if self._last is None:
            self._last = s
            self._rhs[self._goal] = 0.0
            h = _h(s, self._goal, self._width, conn8, SQRT2 - 1.0, self._hscale)
            _heap_set(self._hk1, self._hk2, self._hn, self._kc, self._meta, self._goal, h, 0.0)
        elif s != self._last:
            self._km += _h(self._last, s, self._width, conn8, SQRT2 - 1.0, self._hscale)
            self._last = s
        return s

    def _advance(self, s: int, budget: int) -> tuple[int, bool]:
        """Run the search for at most ``budget`` pops (< 0: to the end); (expansions, done)."""
        expanded = compute(
            *self._args(), s, self._goal, self._km, self._width, self.connectivity == 8,
            SQRT2, self._hscale, budget,
        )  # fmt: skip
        return int(expanded), bool(self._meta[1])

    def _result(self, s: int, start: tuple[int, int], expanded: int, t0: float) -> PathResult:
        # D* Lite stops once the start's rhs is right: its g may stay unexpanded (inf)
        if not math.isfinite(self._rhs[s] if s != self._goal else 0.0):
            raise NoPathError(
                f"goal {self.goal} cannot be reached from start {tuple(start)}: "
                "they are not connected by free cells",
                reason="disconnected",
            )
        flat, cost = extract(
            self._free, self._mult, self._g, s, self._goal, self._width,
            self.connectivity == 8, SQRT2,
        )  # fmt: skip
        seconds = time.perf_counter() - t0
        r, c = np.divmod(flat, self._width)
        cells = np.stack([r - 1, c - 1], axis=1).astype(np.int64)
        return PathResult(path=cells, cost=float(cost), expanded=expanded, seconds=seconds)

    def _validate(
        self,
        cells: IntArray | list[list[int]] | list[tuple[int, int]],
        new_costs: FloatArray | list[float] | float,
    ) -> tuple[IntArray, FloatArray, IntArray]:
        """``(cells [k, 2], new multipliers [k], flat padded indices [k])``, checked."""
        p = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        v = np.broadcast_to(np.asarray(new_costs, dtype=np.float64), (len(p),)).copy()
        rows, cols = self.shape
        if len(p) and ((p[:, 0] < 0).any() or (p[:, 0] >= rows).any() or (p[:, 1] < 0).any()):
            raise ValueError("a changed cell is outside the map")
        if len(p) and (p[:, 1] >= cols).any():
            raise ValueError("a changed cell is outside the map")
        if np.isnan(v).any() or (v <= 0).any():
            raise ValueError("new cost multipliers must be > 0 (inf blocks a cell)")
        flat = (p[:, 0] + 1) * self._width + p[:, 1] + 1
        return p, v, flat

    def update(
        self,
        cells: IntArray | list[list[int]] | list[tuple[int, int]],
        new_costs: FloatArray | list[float] | float,
    ) -> int:
        """Give ``cells`` (``[k, 2]`` row, col) new multipliers (``inf``: blocked); cells changed.

        The search is repaired by the next :meth:`path`. A multiplier below the least one seen
        so far restarts the search (see the module docs).

        Raises
        ------
        ValueError
            When a cell is outside the map or a multiplier is not positive (or nan).
        """
        p, v, flat = self._validate(cells, new_costs)
        finite = v[np.isfinite(v)]
        with self._lock:
            if len(finite) and float(finite.min()) < self._hscale:
                self._free[flat] = np.where(np.isfinite(v), 1, 0).astype(np.uint8)
                self._mult[flat] = np.where(np.isfinite(v), v, 1.0)
                self._hscale = float(finite.min())
                self._reset()
                return len(p)
            if self._last is None:  # nothing searched yet: just set the costs
                before = self._free[flat].copy(), self._mult[flat].copy()
                self._free[flat] = np.where(np.isfinite(v), 1, 0).astype(np.uint8)
                self._mult[flat] = np.where(np.isfinite(v), v, 1.0)
                return int(
                    np.count_nonzero(
                        (before[0] != self._free[flat]) | (before[1] != self._mult[flat])
                    )
                )
            return int(
                apply_changes(
                    *self._args(),
                    flat,
                    v,
                    self._last,
                    self._goal,
                    self._km,
                    self._width,
                    self.connectivity == 8,
                    SQRT2,
                    self._hscale,
                )
            )


class FieldReplanner:
    """A* guided by the goal's exact cost-to-go field, which is kept admissible across changes.

    The field is one full backward Dijkstra (the fast kernel of :mod:`planner.astar`). A cost
    that rises leaves it admissible and consistent as it is (the old distance is a lower bound
    of the new one), so after a region turns to mud or keep-out :meth:`path` is an A* that
    expands little more than the detour: nodes whose old estimate beats the new optimum. A cost
    that falls (a fact withdrawn, a cell opened) lowers the field by a Dijkstra from the changed
    cells until no move offers a shorter cost-to-go (generalised adaptive A*, Sun, Koenig and Yeoh
    2008), which keeps it consistent. Any start is served, so every robot with this goal shares
    one field. :meth:`refresh` makes the field exact again (it only grows less informed as
    costs rise).

    Parameters and errors as :class:`Replanner`.

    Examples
    --------
    >>> import numpy as np
    >>> fr = FieldReplanner(np.ones((3, 4)), (0, 3))
    >>> fr.update([[1, 1], [1, 2]], np.inf)
    2
    >>> fr.path((2, 0)).cost
    5.0
    """

    def __init__(
        self,
        costs: FloatArray,
        goal: tuple[int, int],
        *,
        blocked: npt.NDArray[np.bool_] | None = None,
        connectivity: int = 8,
    ) -> None:
        self._core = Replanner(costs, goal, blocked=blocked, connectivity=connectivity)
        self.shape = self._core.shape
        self.goal = self._core.goal
        self.connectivity = connectivity
        n = self._core._free.size
        self._g = np.empty(n, dtype=np.float64)
        self._parent = np.empty(n, dtype=np.int64)
        self._stamp = np.zeros(n, dtype=np.int64)
        self._qid = 0
        self._h = np.full(n, _INF)
        self._lock = threading.Lock()
        self.refresh()

    def refresh(self) -> None:
        """Recompute the cost-to-go field exactly (a full backward Dijkstra)."""
        from planner.astar import GridSearch

        rows, cols = self.shape
        core = self._core
        free = core._free.reshape(rows + 2, cols + 2)[1:-1, 1:-1].astype(np.bool_)
        mult = core._mult.reshape(rows + 2, cols + 2)[1:-1, 1:-1]
        h = np.full((rows + 2, cols + 2), _INF)
        if free[self.goal]:
            search = GridSearch(~free, mult, connectivity=self.connectivity)
            h[1:-1, 1:-1] = search.cost_to_go(self.goal)
        with self._lock:
            self._h[:] = h.ravel()
            self._h[core._goal] = 0.0

    def path(self, start: tuple[int, int]) -> PathResult:
        """The optimal path from ``start`` to the goal under the current costs.

        Raises
        ------
        NoPathError
            When the start or goal is outside or blocked, or no path connects them.
        """
        core = self._core
        with self._lock:
            s = core._check_start(start)
            t0 = time.perf_counter()
            self._qid += 1
            cost, expanded = field_astar(
                core._free, core._mult, self._h, self._g, self._parent, self._stamp, s,
                core._goal, core._width, self.connectivity == 8, SQRT2, self._qid,
            )  # fmt: skip
            if not math.isfinite(cost):
                raise NoPathError(
                    f"goal {self.goal} cannot be reached from start {tuple(start)}: "
                    "they are not connected by free cells",
                    reason="disconnected",
                )
            flat = field_trace(self._parent, s, core._goal)
            seconds = time.perf_counter() - t0
        r, c = np.divmod(flat, core._width)
        cells = np.stack([r - 1, c - 1], axis=1).astype(np.int64)
        return PathResult(path=cells, cost=float(cost), expanded=int(expanded), seconds=seconds)

    def update(
        self,
        cells: IntArray | list[list[int]] | list[tuple[int, int]],
        new_costs: FloatArray | list[float] | float,
    ) -> int:
        """Give ``cells`` new multipliers (``inf``: blocked); lowers the field where they fell.

        Raises
        ------
        ValueError
            When a cell is outside the map or a multiplier is not positive (or nan).
        """
        core = self._core
        _, v, flat = core._validate(cells, new_costs)
        with self._lock:
            old = np.where(core._free[flat] == 1, core._mult[flat], _INF)
            core._free[flat] = np.where(np.isfinite(v), 1, 0).astype(np.uint8)
            core._mult[flat] = np.where(np.isfinite(v), v, 1.0)
            fell = flat[v < old]
            if len(fell):
                w = core._width
                around = (
                    fell[:, None] + np.array([-w - 1, -w, -w + 1, -1, 0, 1, w - 1, w, w + 1])
                ).ravel()
                lower_field(
                    core._free, core._mult, self._h, np.unique(around), core._goal, w,
                    self.connectivity == 8, SQRT2,
                )  # fmt: skip
            return int(np.count_nonzero(v != old))


class RouteReplanner:
    """One robot's route, repaired after changes by two D* Lite searches raced against each other.

    A :class:`Replanner` towards the goal (it follows the robot as it moves) and one towards the
    route's start (``anchor``, searching the reversed route: the costs are symmetric). A change
    near the goal is cheap to repair for the second and costly for the first, and the other way
    round near the start, so :meth:`path` runs both in growing slices of heap pops and takes the
    first that finishes (at most about twice the work of the better one); the other keeps its
    partial repair for next time. Once the robot has left the anchor, only the first is used
    until :meth:`reanchor` (a full search from the robot's new cell).

    Raises
    ------
    ValueError, NoPathError
        As :class:`Replanner`.
    """

    #: Heap pops of the first slice; each round doubles it.
    FIRST_SLICE = 2048

    def __init__(
        self,
        costs: FloatArray,
        start: tuple[int, int],
        goal: tuple[int, int],
        *,
        blocked: npt.NDArray[np.bool_] | None = None,
        connectivity: int = 8,
    ) -> None:
        self.to_goal = Replanner(costs, goal, blocked=blocked, connectivity=connectivity)
        self.anchor = (int(start[0]), int(start[1]))
        self.to_anchor = Replanner(costs, self.anchor, blocked=blocked, connectivity=connectivity)
        self.goal = self.to_goal.goal

    def reanchor(self, start: tuple[int, int]) -> None:
        """Root the second search at ``start`` (the robot's cell now): a full search."""
        self.anchor = (int(start[0]), int(start[1]))
        self.to_anchor = Replanner(
            np.where(self._free_grid(), self._mult_grid(), np.inf),
            self.anchor,
            connectivity=self.to_goal.connectivity,
        )
        # the search is seeded even when there is no path; path() will say why
        with contextlib.suppress(NoPathError):
            self.to_anchor.path(self.goal)

    def _free_grid(self) -> npt.NDArray[np.bool_]:
        rows, cols = self.to_goal.shape
        return self.to_goal._free.reshape(rows + 2, cols + 2)[1:-1, 1:-1].astype(np.bool_)

    def _mult_grid(self) -> FloatArray:
        rows, cols = self.to_goal.shape
        return self.to_goal._mult.reshape(rows + 2, cols + 2)[1:-1, 1:-1].copy()

    def update(
        self,
        cells: IntArray | list[list[int]] | list[tuple[int, int]],
        new_costs: FloatArray | list[float] | float,
    ) -> int:
        """Change cells in both searches (see :meth:`Replanner.update`); cells changed."""
        self.to_anchor.update(cells, new_costs)
        return self.to_goal.update(cells, new_costs)

    def path(self, start: tuple[int, int] | None = None) -> PathResult:
        """The optimal path from ``start`` (default: the anchor) to the goal.

        Raises
        ------
        NoPathError
            When the start or goal is outside or blocked, or no path connects them.
        """
        start = self.anchor if start is None else (int(start[0]), int(start[1]))
        if start != self.anchor:
            return self.to_goal.path(start)
        t0 = time.perf_counter()
        back, fore = self.to_goal, self.to_anchor
        with back._lock, fore._lock:
            sb = back._prepare(start)
            sf = fore._prepare(self.goal)
            budget = self.FIRST_SLICE
            spent = 0
            while True:
                for rp, s, reverse in ((back, sb, False), (fore, sf, True)):
                    expanded, done = rp._advance(s, budget)
                    spent += expanded
                    if done:
                        q = self.goal if reverse else start
                        r = rp._result(s, q, spent, t0)
                        if reverse:
                            r = PathResult(r.path[::-1].copy(), r.cost, r.expanded, r.seconds)
                        return r
                budget *= 2


def warm_up() -> float:
    """Compile (or load from numba's cache) the replanning kernels; seconds taken."""
    t0 = time.perf_counter()
    costs = np.ones((6, 6))
    costs[2, 1:5] = np.inf
    for conn in (8, 4):
        rp = Replanner(costs, (5, 5), connectivity=conn)
        rp.path((0, 0))
        rp.update([[3, 3]], [np.inf])
        rp.path((1, 0))
        fr = FieldReplanner(costs, (5, 5), connectivity=conn)
        fr.path((0, 0))
        fr.update([[3, 3], [2, 2]], [np.inf, 1.0])
        fr.path((1, 0))
        route = RouteReplanner(costs, (0, 0), (5, 5), connectivity=conn)
        route.path()
        route.update([[3, 3]], [np.inf])
        route.path()
    return time.perf_counter() - t0
