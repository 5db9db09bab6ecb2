"""The geometry and the search loop of :mod:`planner.sipp` in numba: when a robot standing on a
cell, or moving along an edge, comes too close to a reserved motion segment (exact, from
quadratics); every cell's safe intervals; and the safe-interval A* itself.

The search is the one :mod:`planner.sipp` describes, operation for operation (the same float
expressions in the same order, the same heap order): its plans are identical to the pure-Python
loop it replaced (``tests/planner/test_sipp_regression.py``)."""

from __future__ import annotations

__all__ = [
    "cell_index",
    "cell_unsafe",
    "edge_bad",
    "edge_conflict",
    "quad_below",
    "safe_intervals",
    "search",
    "seconds_to",
]

import heapq
import math

import numba as nb
import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]
_INF = np.inf


@nb.njit(cache=True, inline="always")
def quad_below(mx: float, my: float, nx: float, ny: float, r2: float) -> tuple[float, float, bool]:
    """The open interval of ``x`` where ``|m + n x|^2 < r2`` (``ok`` False: none)."""
    a = nx * nx + ny * ny
    b = 2.0 * (mx * nx + my * ny)
    c = mx * mx + my * my - r2
    if a <= 1e-18:
        if c < 0:
            return -_INF, _INF, True
        return 0.0, 0.0, False
    disc = b * b - 4.0 * a * c
    if disc <= 0:
        return 0.0, 0.0, False
    s = math.sqrt(disc)
    return (-b - s) / (2.0 * a), (-b + s) / (2.0 * a), True


@nb.njit(cache=True)
def edge_conflict(
    ux: float,
    uy: float,
    ax: float,
    ay: float,
    d: float,
    s0: float,
    s1: float,
    qx: float,
    qy: float,
    wx: float,
    wy: float,
    r2: float,
) -> tuple[float, float, bool]:
    """Departure times ``tau`` at which the move ``p(t) = u + a (t - tau)``, ``tau <= t <= tau +
    d``, comes closer than ``sqrt(r2)`` to the segment ``q(t) = q0 + w (t - s0)``, ``s0 <= t <=
    s1``: one interval (the projection of a convex set onto ``tau``)."""
    if not math.isfinite(s1):
        # a parked robot: too close iff some point of the move is, once the robot is there
        lo, hi, ok = quad_below(ux - qx, uy - qy, ax, ay, r2)
        lo, hi = max(lo, 0.0), min(hi, d)
        if not ok or lo > hi:
            return 0.0, 0.0, False
        return s0 - hi, _INF, True
    kx = ux - qx + wx * s0
    ky = uy - qy + wy * s0
    bx = ax - wx
    by = ay - wy
    found_lo = _INF
    found_hi = -_INF
    # the four edges of the region  tau <= t <= tau + d,  s0 <= t <= s1
    for e in range(4):
        if e == 0:  # t = tau
            mx, my, nx, ny, lo_e, hi_e = kx, ky, -wx, -wy, s0, s1
        elif e == 1:  # t = tau + d
            mx, my, nx, ny, lo_e, hi_e = kx + bx * d, ky + by * d, -wx, -wy, s0 - d, s1 - d
        elif e == 2:  # t = s0
            mx, my, nx, ny, lo_e, hi_e = kx + bx * s0, ky + by * s0, -ax, -ay, s0 - d, s0
        else:  # t = s1
            mx, my, nx, ny, lo_e, hi_e = kx + bx * s1, ky + by * s1, -ax, -ay, s1 - d, s1
        lo, hi, ok = quad_below(mx, my, nx, ny, r2)
        lo, hi = max(lo, lo_e), min(hi, hi_e)
        if ok and lo <= hi:
            found_lo = min(found_lo, lo)
            found_hi = max(found_hi, hi)
    # points inside the region where the closeness boundary is tangent to a constant tau
    bb = bx * bx + by * by
    cross_ab = ax * by - ay * bx
    if bb > 1e-18 and abs(cross_ab) > 1e-12:
        cross_kb = kx * by - ky * bx
        rb = math.sqrt(r2 * bb)
        for sign in (-1.0, 1.0):
            tau = (cross_kb + sign * rb) / cross_ab
            t_star = -((kx - ax * tau) * bx + (ky - ay * tau) * by) / bb
            if max(tau, s0) <= t_star <= min(tau + d, s1):
                found_lo = min(found_lo, tau)
                found_hi = max(found_hi, tau)
    if found_lo > found_hi:
        return 0.0, 0.0, False
    return found_lo, found_hi, True


@nb.njit(cache=True)
def edge_bad(
    cand: IntArray,
    t0: FloatArray,
    t1: FloatArray,
    p0: FloatArray,
    w: FloatArray,
    rad: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    radius: float,
    ur: float,
    uc: float,
    vr: float,
    vc: float,
    d: float,
) -> FloatArray:
    """``(k, 2)`` departure intervals (unmerged) at which the move ``u -> v`` of ``d`` seconds
    comes too close to one of the segments ``cand``."""
    out = np.empty((len(cand), 2))
    m = 0
    elo_r, ehi_r = min(ur, vr), max(ur, vr)
    elo_c, ehi_c = min(uc, vc), max(uc, vc)
    ax = (vr - ur) / d
    ay = (vc - uc) / d
    for j in range(len(cand)):
        i = cand[j]
        sep = rad[i] + radius
        gr = max(0.0, max(lo[i, 0] - ehi_r, elo_r - hi[i, 0]))
        gc = max(0.0, max(lo[i, 1] - ehi_c, elo_c - hi[i, 1]))
        if gr * gr + gc * gc >= sep * sep:
            continue
        a, b, ok = edge_conflict(
            ur, uc, ax, ay, d, t0[i], t1[i], p0[i, 0], p0[i, 1], w[i, 0], w[i, 1], sep * sep
        )
        if ok:
            out[m, 0] = a
            out[m, 1] = b
            m += 1
    return out[:m]


@nb.njit(cache=True)
def cell_unsafe(
    cand: IntArray,
    t0: FloatArray,
    t1: FloatArray,
    p0: FloatArray,
    w: FloatArray,
    rad: FloatArray,
    radius: float,
    r: float,
    c: float,
) -> FloatArray:
    """``(k, 2)`` time intervals (unmerged) during which a robot standing at ``(r, c)`` is too
    close to one of the segments ``cand``."""
    out = np.empty((len(cand), 2))
    m = 0
    for j in range(len(cand)):
        i = cand[j]
        sep = rad[i] + radius
        span = t1[i] - t0[i]
        a, b, ok = quad_below(p0[i, 0] - r, p0[i, 1] - c, w[i, 0], w[i, 1], sep * sep)
        a, b = max(a, 0.0), min(b, span)
        if ok and a <= b:
            out[m, 0] = t0[i] + a
            out[m, 1] = t0[i] + b
            m += 1
    return out[:m]


@nb.njit(cache=True)
def merged(found: FloatArray) -> FloatArray:
    """The union of the intervals ``found`` (rows ``(a, b)``), sorted (``planner.sipp._merge``)."""
    m = len(found)
    out = np.empty((m, 2))
    if m == 0:
        return out
    order = np.argsort(found[:, 0], kind="mergesort")
    k = 0
    for q in range(m):
        a = found[order[q], 0]
        b = found[order[q], 1]
        if k > 0 and a <= out[k - 1, 1]:
            out[k - 1, 1] = max(out[k - 1, 1], b)
        else:
            out[k, 0] = a
            out[k, 1] = b
            k += 1
    return out[:k]


@nb.njit(cache=True)
def cell_index(
    rows: int, cols: int, lo: FloatArray, hi: FloatArray, rad: FloatArray, radius: float
) -> tuple[npt.NDArray[np.int64], IntArray]:
    """Per cell (CSR: ``ptr``, ``idx``), the segments that may come within the separation of a
    robot of ``radius`` on that cell or on any move from it (a move stays within 1.5 cells)."""
    n = rows * cols
    ptr = np.zeros(n + 1, dtype=np.int64)
    m = len(rad)
    bounds = np.empty((m, 4), dtype=np.int64)
    for j in range(m):
        reach = rad[j] + radius + 1.5
        bounds[j, 0] = max(0, math.ceil(lo[j, 0] - reach))
        bounds[j, 1] = min(rows - 1, math.floor(hi[j, 0] + reach))
        bounds[j, 2] = max(0, math.ceil(lo[j, 1] - reach))
        bounds[j, 3] = min(cols - 1, math.floor(hi[j, 1] + reach))
        for r in range(bounds[j, 0], bounds[j, 1] + 1):
            for c in range(bounds[j, 2], bounds[j, 3] + 1):
                ptr[r * cols + c + 1] += 1
    for q in range(n):
        ptr[q + 1] += ptr[q]
    idx = np.empty(ptr[n], dtype=np.int32)
    fill = ptr[:n].copy()
    for j in range(m):
        for r in range(bounds[j, 0], bounds[j, 1] + 1):
            for c in range(bounds[j, 2], bounds[j, 3] + 1):
                q = r * cols + c
                idx[fill[q]] = j
                fill[q] += 1
    return ptr, idx


@nb.njit(cache=True)
def safe_intervals(
    cols: int,
    cand_ptr: npt.NDArray[np.int64],
    cand_idx: IntArray,
    t0: FloatArray,
    t1: FloatArray,
    p0: FloatArray,
    w: FloatArray,
    rad: FloatArray,
    radius: float,
    gate_group: IntArray,
    gate_ptr: npt.NDArray[np.int64],
    gate_lo: FloatArray,
    gate_hi: FloatArray,
) -> tuple[npt.NDArray[np.int64], FloatArray]:
    """Every cell's safe intervals (CSR: ``ptr``, rows ``(start, end, gate_start, gate_end)``):
    the gaps between the times a robot standing there is too close to a segment, cut by the
    open periods of the cell's gate group, in order of start (``SippSearch.intervals``)."""
    n = len(cand_ptr) - 1
    ptr = np.zeros(n + 1, dtype=np.int64)
    cap = n + 16
    out = np.empty((cap, 4))
    k = 0
    for cell in range(n):
        r = cell // cols
        c = cell % cols
        a0 = cand_ptr[cell]
        a1 = cand_ptr[cell + 1]
        if a1 > a0:
            unsafe = merged(
                cell_unsafe(cand_idx[a0:a1], t0, t1, p0, w, rad, radius, float(r), float(c))
            )
        else:
            unsafe = np.empty((0, 2))
        free = np.empty((len(unsafe) + 1, 2))
        nf = 0
        t = 0.0
        for q in range(len(unsafe)):
            a = unsafe[q, 0]
            b = unsafe[q, 1]
            if a > t:
                free[nf, 0] = t
                free[nf, 1] = a
                nf += 1
            t = max(t, b)
        if t < _INF:
            free[nf, 0] = t
            free[nf, 1] = _INF
            nf += 1
        g = gate_group[cell]
        need = nf if g < 0 else nf * (gate_ptr[g + 1] - gate_ptr[g])
        if k + need > cap:
            cap = 2 * (k + need)
            grown = np.empty((cap, 4))
            grown[:k] = out[:k]
            out = grown
        if g < 0:
            for q in range(nf):
                out[k, 0] = free[q, 0]
                out[k, 1] = free[q, 1]
                out[k, 2] = 0.0
                out[k, 3] = _INF
                k += 1
        else:
            first = k
            for gi in range(gate_ptr[g], gate_ptr[g + 1]):
                ga = gate_lo[gi]
                gb = gate_hi[gi]
                for q in range(nf):
                    lo_ = max(free[q, 0], ga)
                    hi_ = min(free[q, 1], gb)
                    if lo_ < hi_:
                        out[k, 0] = lo_
                        out[k, 1] = hi_
                        out[k, 2] = ga
                        out[k, 3] = gb
                        k += 1
            # a stable sort by start (list.sort in the Python version); lists are short
            for q in range(first + 1, k):
                row = out[q].copy()
                p = q - 1
                while p >= first and out[p, 0] > row[0]:
                    out[p + 1] = out[p]
                    p -= 1
                out[p + 1] = row
        ptr[cell + 1] = k
    return ptr, out[:k].copy()


@nb.njit(cache=True)
def _depart(bad: FloatArray, lo: float, hi: float, eps: float) -> tuple[float, bool]:
    """The earliest departure in ``[lo, hi]`` outside the (merged) ``bad`` intervals."""
    tau = lo
    for q in range(len(bad)):
        a = bad[q, 0]
        b = bad[q, 1]
        if b < tau:
            continue
        if a <= tau:
            tau = b + eps
        else:
            break
    return tau, tau <= hi and math.isfinite(tau)


@nb.njit(cache=True)
def search(
    durations: FloatArray,
    speeds: FloatArray,
    h: FloatArray,
    h_rest: FloatArray,
    cos_table: FloatArray,
    dr: npt.NDArray[np.int64],
    dc: npt.NDArray[np.int64],
    cols: int,
    accel: float,
    iv_ptr: npt.NDArray[np.int64],
    ivs: FloatArray,
    cand_ptr: npt.NDArray[np.int64],
    cand_idx: IntArray,
    t0: FloatArray,
    t1: FloatArray,
    p0: FloatArray,
    w: FloatArray,
    rad: FloatArray,
    lo_box: FloatArray,
    hi_box: FloatArray,
    radius: float,
    s: int,
    g: int,
    i0: int,
    t_start: float,
    heading: int,
    min_arrival: float,
    dwell: float,
    stop: bool,
    horizon_s: float,
    max_expansions: int,
    eps: float,
) -> tuple[int, int, int, npt.NDArray[np.int64], FloatArray, FloatArray]:
    """SIPP from cell ``s`` (in its safe interval ``i0``; -1: leaving at once) to ``g``, as
    ``SippSearch.search`` describes (``accel`` 0: none; headings -1 at rest).

    Returns ``(status, expansions, heading, cells, arrive, depart)``: status 1 when found (the
    waypoints, and the heading it arrives with), 0 when not, -1 when it gave up."""
    has_accel = accel > 0.0
    n_cell = [s]
    n_iv = [i0]
    n_t = [t_start]
    n_head = [heading]
    n_parent = [-1]
    n_dep = [t_start]
    best = {(s, i0, 1 if heading == -1 else 0): t_start}
    h0 = h_rest[s] if heading == -1 else h[s]
    heap = [(max(t_start + h0, min_arrival), -t_start, 0)]
    expansions = 0
    found = -1
    done = -1.0
    while len(heap) > 0:
        item = heapq.heappop(heap)
        t = -item[1]
        idx = item[2]
        cell = n_cell[idx]
        iv = n_iv[idx]
        head = n_head[idx]
        rest = 1 if head == -1 else 0
        if best.get((cell, iv, rest), _INF) < t - 1e-12:
            continue
        if iv >= 0:
            here_end = ivs[iv_ptr[cell] + iv, 1]
            here_gate_end = ivs[iv_ptr[cell] + iv, 3]
        else:  # leaving at once a cell whose gate has just closed
            here_end = t_start
            here_gate_end = _INF
        if cell == g:
            if not stop:
                found = idx
                break
            if head == -1:
                done_at = max(t, min_arrival)
                if here_end >= done_at + dwell and (math.isfinite(dwell) or here_gate_end == _INF):
                    found = idx
                    done = done_at
                    break
        expansions += 1
        if expansions > max_expansions:
            return -1, expansions, -1, np.empty(0, np.int64), np.empty(0), np.empty(0)
        r = cell // cols
        c = cell % cols
        for k in range(8):
            base = durations[cell, k]
            if base <= 0:
                continue
            nxt = (r + dr[k]) * cols + (c + dc[k])
            if not math.isfinite(h[nxt]):
                continue
            v = speeds[cell, k]
            start_extra = v / (2.0 * accel) if has_accel else 0.0
            if head == -1:
                d_move = base + start_extra
                dep_lo = t
                dep_hi = here_end
            else:
                v_in = speeds[n_cell[n_parent[idx]], head] if idx else v
                if head == k or not has_accel:
                    extra = 0.0
                else:
                    cos = cos_table[head, k]
                    if cos < 1e-9:
                        continue  # a turn that needs a stop
                    vm = min(v_in, v)
                    wm = vm * cos
                    extra = (vm - wm) ** 2 / (accel * vm)
                d_move = base + extra
                dep_lo = t
                dep_hi = t
            # arrive moving (pass through), or to rest (then it may wait); without an
            # acceleration both are the same
            n_var = 2 if has_accel else 1
            bad_d = -1.0
            bad = np.empty((0, 2))
            for variant in range(n_var):
                if has_accel and variant == 0:
                    d = d_move
                    arrive_head = k
                elif has_accel:
                    d = d_move + start_extra
                    arrive_head = -1
                else:
                    d = d_move
                    arrive_head = -1
                for j in range(iv_ptr[nxt + 1] - iv_ptr[nxt]):
                    row = iv_ptr[nxt] + j
                    nv_start = ivs[row, 0]
                    nv_end = ivs[row, 1]
                    if nv_start - d > dep_hi or nv_end <= t + d:
                        continue
                    lo = max(dep_lo, nv_start - d, ivs[row, 2])
                    hi = min(dep_hi, nv_end - d, here_gate_end - d)
                    if lo > hi:
                        continue
                    if bad_d != d:  # the move's conflicts, once per duration
                        a0 = cand_ptr[cell]
                        a1 = cand_ptr[cell + 1]
                        if a1 > a0:
                            bad = merged(
                                edge_bad(
                                    cand_idx[a0:a1],
                                    t0,
                                    t1,
                                    p0,
                                    w,
                                    rad,
                                    lo_box,
                                    hi_box,
                                    radius,
                                    float(r),
                                    float(c),
                                    float(r + dr[k]),
                                    float(c + dc[k]),
                                    d,
                                )
                            )
                        bad_d = d
                    tau, ok = _depart(bad, lo, hi, eps)
                    if not ok:
                        continue
                    t_arr = tau + d
                    if t_arr > horizon_s:
                        continue
                    nrest = 1 if arrive_head == -1 else 0
                    if best.get((nxt, j, nrest), _INF) <= t_arr:
                        continue
                    best[(nxt, j, nrest)] = t_arr
                    n_cell.append(nxt)
                    n_iv.append(j)
                    n_t.append(t_arr)
                    n_head.append(arrive_head)
                    n_parent.append(idx)
                    n_dep.append(tau)
                    hn = h_rest[nxt] if arrive_head == -1 else h[nxt]
                    heapq.heappush(heap, (max(t_arr + hn, min_arrival), -t_arr, len(n_cell) - 1))
    if found < 0:
        return 0, expansions, -1, np.empty(0, np.int64), np.empty(0), np.empty(0)
    length = 0
    i = found
    while i >= 0:
        length += 1
        i = n_parent[i]
    chain = np.empty(length, np.int64)
    i = found
    for q in range(length - 1, -1, -1):
        chain[q] = i
        i = n_parent[i]
    cells = np.empty(length, np.int64)
    arrive = np.empty(length)
    depart = np.empty(length)
    for q in range(length):
        cells[q] = n_cell[chain[q]]
        arrive[q] = n_t[chain[q]]
        # a waypoint's departure is the departure of the move to the next one
        depart[q] = n_dep[chain[q + 1]] if q + 1 < length else n_t[found]
    if stop:  # at rest at the goal from then on (or for the dwell)
        depart[length - 1] = done
    return 1, expansions, n_head[found], cells, arrive, depart


@nb.njit(cache=True)
def seconds_to(
    durations: FloatArray,
    dr: npt.NDArray[np.int64],
    dc: npt.NDArray[np.int64],
    rows: int,
    cols: int,
    goal: int,
) -> FloatArray:
    """Dijkstra from ``goal`` along reversed moves: every cell's least cruise seconds to it.

    A cell's value is the least ``dist[u] + duration`` over its moves, one addition each, as in
    any Dijkstra: the same numbers as ``scipy.sparse.csgraph.dijkstra`` on the same graph."""
    n = rows * cols
    dist = np.full(n, _INF)
    done = np.zeros(n, dtype=np.bool_)
    dist[goal] = 0.0
    heap = [(0.0, goal)]
    while len(heap) > 0:
        d, v = heapq.heappop(heap)
        if done[v]:
            continue
        done[v] = True
        vr = v // cols
        vc = v % cols
        for k in range(8):
            sr = vr - dr[k]
            sc = vc - dc[k]
            if sr < 0 or sr >= rows or sc < 0 or sc >= cols:
                continue
            src = sr * cols + sc
            step = durations[src, k]
            if step > 0 and not done[src]:
                nd = d + step
                if nd < dist[src]:
                    dist[src] = nd
                    heapq.heappush(heap, (nd, src))
    return dist
