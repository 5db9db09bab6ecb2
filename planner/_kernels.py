"""The compiled core of :mod:`planner.astar`: plain functions in the subset numba compiles.

They are compiled ahead of time into ``planner/_astar_aot*.so`` by ``python -m planner.warmup``
(numba.pycc, host CPU) and, when that module is absent or stale, just in time by numba with an
on-disk cache. They see only numpy arrays and numbers and never call back into Python.

Layout: a grid padded by one blocked cell on every side, flattened row-major; ``width`` is the
padded width, so the neighbours of flat index ``u`` are ``u +/- 1``, ``u +/- width``, ... and no
bounds check is needed. Read-only inputs: ``free`` (uint8, 1 = passable: small enough to stay in
cache for the blocked and corner tests) and ``mult`` (float64 cost multipliers). What the search
writes about cell ``v`` sits in one 16-byte record, seen through two views of one buffer::

    rec_f[2v]      g (cost so far)                                             float64
    rec_i[4v + 2]  stamp: >= 2 qid: g and parent valid; == 2 qid + 1: expanded   int32
    rec_i[4v + 3]  parent (flat index)                                         int32

Stamps make the work arrays reusable across queries without clearing them.
"""

from __future__ import annotations

__all__ = ["TIE_EPSILON", "search", "trace"]

import numpy as np
import numpy.typing as npt

FloatArr = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
I32Arr = npt.NDArray[np.int32]
U8Arr = npt.NDArray[np.uint8]

#: The heuristic is scaled by ``1 + TIE_EPSILON``: among nodes of equal f the one nearer the goal
#: is expanded first (fewer expansions on uniform maps). The returned cost is then within a
#: factor ``1 + TIE_EPSILON`` of optimal, i.e. exact far below 1e-6 for any realistic path.
TIE_EPSILON = 1e-12


def search(
    free: U8Arr,  # padded, 1 = passable
    mult: FloatArr,  # padded cost multipliers
    rec_f: FloatArr,
    rec_i: I32Arr,
    width: int,  # padded width
    start: int,  # flat padded index
    goal: int,  # flat padded index, or -1 for a full Dijkstra
    conn8: bool,
    diag: float,  # diagonal step length
    wa: float,  # weight of the source cell's multiplier in an edge cost
    wb: float,  # weight of the target cell's multiplier
    corner_cut: bool,
    hscale: float,  # heuristic scale: weight x min multiplier (0 = Dijkstra)
    qid: int,  # stamp of this query
) -> tuple[float, int]:
    n_off = 8 if conn8 else 4
    # Orthogonal moves first (k < 4), then diagonal ones.
    drs = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
    dcs = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)
    offs = drs * width + dcs
    steps = np.ones(8, dtype=np.float64)
    steps[4:] = diag
    hd = min(diag, 2.0) - 1.0
    hs = hscale * (1.0 + TIE_EPSILON)
    gr = goal // width if goal >= 0 else 0
    gc = goal % width if goal >= 0 else 0
    open_mark = np.int32(2 * qid)
    done_mark = np.int32(2 * qid + 1)

    # A 4-ary min-heap of (key, node) pairs interleaved in one float64 array: half the depth of
    # a binary heap, and the four children of an entry are adjacent in memory.
    cap = 1 << 14
    hp = np.empty(2 * cap, np.float64)
    size = 1
    hp[0] = 0.0
    hp[1] = float(start)
    rec_f[2 * start] = 0.0
    rec_i[4 * start + 2] = open_mark
    rec_i[4 * start + 3] = -1
    expanded = 0
    while size > 0:
        # -- pop: move the hole down to a leaf, then sift the last entry up (Floyd) --
        u = int(hp[1])
        size -= 1
        if size > 0:
            i = 0
            while True:
                c = 4 * i + 1
                if c >= size:
                    break
                best = c
                bk = hp[2 * c]
                last = min(c + 4, size)
                for r in range(c + 1, last):
                    kr = hp[2 * r]
                    if kr < bk:
                        best = r
                        bk = kr
                hp[2 * i] = bk
                hp[2 * i + 1] = hp[2 * best + 1]
                i = best
            key = hp[2 * size]
            node = hp[2 * size + 1]
            while i > 0:
                p = (i - 1) >> 2
                pk = hp[2 * p]
                if pk <= key:
                    break
                hp[2 * i] = pk
                hp[2 * i + 1] = hp[2 * p + 1]
                i = p
            hp[2 * i] = key
            hp[2 * i + 1] = node
        if rec_i[4 * u + 2] == done_mark:
            continue  # a stale entry: u was expanded with a smaller key
        rec_i[4 * u + 2] = done_mark
        expanded += 1
        gu = rec_f[2 * u]
        if u == goal:
            return gu, expanded
        mu = wa * mult[u]
        ur = u // width
        uc = u - ur * width
        if size + 8 > cap:
            cap *= 2
            h2 = np.empty(2 * cap, np.float64)
            h2[: 2 * size] = hp[: 2 * size]
            hp = h2
        for k in range(n_off):
            v = u + offs[k]
            if free[v] == 0:
                continue
            sv = rec_i[4 * v + 2]
            if sv == done_mark:
                continue
            if (
                k >= 4
                and not corner_cut
                and (free[u + drs[k] * width] == 0 or free[u + dcs[k]] == 0)
            ):
                continue
            ng = gu + steps[k] * (mu + wb * mult[v])
            if sv == open_mark and ng >= rec_f[2 * v]:
                continue
            rec_f[2 * v] = ng
            rec_i[4 * v + 2] = open_mark
            rec_i[4 * v + 3] = u
            if hs > 0.0:
                dy = abs(ur + drs[k] - gr)
                dx = abs(uc + dcs[k] - gc)
                h = (max(dx, dy) + hd * min(dx, dy)) if conn8 else float(dx + dy)
                key = ng + h * hs
            else:
                key = ng
            # -- push --
            i = size
            size += 1
            while i > 0:
                p = (i - 1) >> 2
                pk = hp[2 * p]
                if pk <= key:
                    break
                hp[2 * i] = pk
                hp[2 * i + 1] = hp[2 * p + 1]
                i = p
            hp[2 * i] = key
            hp[2 * i + 1] = float(v)
    return np.inf, expanded


def trace(rec_i: I32Arr, start: int, goal: int) -> IntArray:
    """Flat indices from ``start`` to ``goal`` following the parents of the last search."""
    n = 1
    v = goal
    while v != start:
        v = rec_i[4 * v + 3]
        n += 1
    out = np.empty(n, np.int64)
    v = goal
    for i in range(n - 1, -1, -1):
        out[i] = v
        if i > 0:
            v = rec_i[4 * v + 3]
    return out
