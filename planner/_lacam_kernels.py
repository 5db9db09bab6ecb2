"""The compiled core of :mod:`planner.lacam`: PIBT, the LaCAM* search and an LNS refiner.

Plain functions in the subset numba compiles (``cache=True``: compiled once, at install time by
``python -m planner.warmup``). They see only numpy arrays and numbers.

Layout: the free cells of the map are numbered ``0 .. V-1``; ``nbr[v, k]`` is the ``k``-th
neighbour of ``v`` (``-1`` pads rows of cells with fewer neighbours) and ``deg[v]`` their number.
For a diagonal move ``v -> nbr[v, k]``, ``cross_a[v, k]`` and ``cross_b[v, k]`` are the two other
cells of the 2 x 2 block (a move between them in the same step is a *crossing*); ``-1`` for
orthogonal moves. ``dist[i, v]`` is agent ``i``'s distance from ``v`` to its goal. A
*configuration* is one cell per agent (an ``int32`` row of length ``N``).

Conflicts (all forbidden): two agents in one cell (*vertex*), two agents exchanging cells
(*swap*), two diagonal moves across one 2 x 2 block (*crossing*). With ``following = False``
an agent may also not enter a cell another agent occupies at the start of the step (so no
trains and no rotations of cycles); with ``following = True`` it may, which is LaCAM3's model.
"""

from __future__ import annotations

__all__ = ["bfs_distances", "lacam_search", "lns_refine", "pibt_step", "scatter_paths"]

import time

import numba as nb
import numpy as np
import numpy.typing as npt

I32Arr = npt.NDArray[np.int32]
I64Arr = npt.NDArray[np.int64]
F32Arr = npt.NDArray[np.float32]

NO_AGENT = -1
INF = 2**30


@nb.njit(cache=True)
def _now() -> float:
    with nb.objmode(t="float64"):
        t = time.perf_counter()
    return t


@nb.njit(cache=True)
def bfs_distances(nbr: I32Arr, deg: I32Arr, goals: I32Arr) -> I32Arr:
    """``dist[i, v]``: unit-cost distance from ``v`` to ``goals[i]`` (``INF`` if unreachable)."""
    n_cells = nbr.shape[0]
    n = goals.shape[0]
    dist = np.full((n, n_cells), INF, dtype=np.int32)
    queue = np.empty(n_cells, dtype=np.int32)
    for i in range(n):
        d = dist[i]
        d[goals[i]] = 0
        queue[0] = goals[i]
        head = 0
        tail = 1
        while head < tail:
            u = queue[head]
            head += 1
            du = d[u] + 1
            for k in range(deg[u]):
                w = nbr[u, k]
                if d[w] > du:
                    d[w] = du
                    queue[tail] = w
                    tail += 1
    return dist


# --------------------------------------------------------------------------------------------
# PIBT (Okumura et al. 2022) with LaCAM3's swap emulation
# --------------------------------------------------------------------------------------------


@nb.njit(cache=True)
def _swap_required(
    pusher: int,
    puller: int,
    v_pusher0: int,
    v_puller0: int,
    nbr: I32Arr,
    deg: I32Arr,
    dist: I32Arr,
    goals: I32Arr,
    occ_now: I32Arr,
) -> bool:
    v_pusher = v_pusher0
    v_puller = v_puller0
    tmp = -1
    while dist[pusher, v_puller] < dist[pusher, v_pusher]:
        n = deg[v_puller]
        for k in range(deg[v_puller]):
            u = nbr[v_puller, k]
            a = occ_now[u]
            if u == v_pusher or (deg[u] == 1 and a != NO_AGENT and goals[a] == u):
                n -= 1
            else:
                tmp = u
        if n >= 2:
            return False  # the puller can step aside at v_puller
        if n <= 0:
            break
        v_pusher = v_puller
        v_puller = tmp
    return bool(dist[puller, v_pusher] < dist[puller, v_puller]) and bool(
        dist[pusher, v_pusher] == 0 or dist[pusher, v_puller] < dist[pusher, v_pusher]
    )


@nb.njit(cache=True)
def _swap_possible(
    v_pusher0: int,
    v_puller0: int,
    nbr: I32Arr,
    deg: I32Arr,
    goals: I32Arr,
    occ_now: I32Arr,
) -> bool:
    v_pusher = v_pusher0
    v_puller = v_puller0
    tmp = -1
    while v_puller != v_pusher0:
        n = deg[v_puller]
        for k in range(deg[v_puller]):
            u = nbr[v_puller, k]
            a = occ_now[u]
            if u == v_pusher or (deg[u] == 1 and a != NO_AGENT and goals[a] == u):
                n -= 1
            else:
                tmp = u
        if n >= 2:
            return True
        if n <= 0:
            return False
        v_pusher = v_puller
        v_puller = tmp
    return False


@nb.njit(cache=True)
def _crosses(
    u: int, k: int, cross_a: I32Arr, cross_b: I32Arr, occ_now: I32Arr, q_to: I32Arr
) -> bool:
    """Whether the diagonal move ``k`` out of ``u`` crosses a move already decided."""
    if k < 0:
        return False
    x = cross_a[u, k]
    if x < 0:
        return False
    y = cross_b[u, k]
    j = occ_now[x]
    if j != NO_AGENT and q_to[j] == y:
        return True
    j = occ_now[y]
    return bool(j != NO_AGENT and q_to[j] == x)


@nb.njit(cache=True)
def _direction(u: int, v: int, nbr: I32Arr, deg: I32Arr) -> int:
    for k in range(deg[u]):
        if nbr[u, k] == v:
            return k
    return -1


@nb.njit(cache=True)
def _pibt(
    i: int,
    q_from: I32Arr,
    q_to: I32Arr,
    occ_now: I32Arr,
    occ_next: I32Arr,
    nbr: I32Arr,
    deg: I32Arr,
    cross_a: I32Arr,
    cross_b: I32Arr,
    dist: I32Arr,
    goals: I32Arr,
    cand_v: I32Arr,
    cand_k: I32Arr,
    cand_key: npt.NDArray[np.float64],
    following: bool,
    swap: bool,
    snext: I32Arr,
) -> bool:
    u0 = q_from[i]
    # the next cell of the agent's scatter path (SUO), tried first when there is one
    pref = snext[i, u0] if snext.shape[0] > 1 else -1
    n_c = deg[u0] + 1
    # candidates: the neighbours and staying, by distance to the goal, random tie-breaks
    for k in range(deg[u0]):
        v = nbr[u0, k]
        cand_v[i, k] = v
        cand_k[i, k] = k
        cand_key[i, k] = -1.0 if v == pref else dist[i, v] + np.random.random()
    cand_v[i, n_c - 1] = u0
    cand_k[i, n_c - 1] = -1
    cand_key[i, n_c - 1] = dist[i, u0] + np.random.random()
    for a in range(1, n_c):
        kv = cand_v[i, a]
        kk = cand_k[i, a]
        ky = cand_key[i, a]
        b = a - 1
        while b >= 0 and cand_key[i, b] > ky:
            cand_v[i, b + 1] = cand_v[i, b]
            cand_k[i, b + 1] = cand_k[i, b]
            cand_key[i, b + 1] = cand_key[i, b]
            b -= 1
        cand_v[i, b + 1] = kv
        cand_k[i, b + 1] = kk
        cand_key[i, b + 1] = ky

    swap_agent = NO_AGENT
    if swap and following:
        # LaCAM3: emulate a swap with the agent in the way when only a swap gets both through
        j = occ_now[cand_v[i, 0]]
        if (
            j != NO_AGENT
            and j != i
            and q_to[j] == NO_AGENT
            and _swap_required(i, j, u0, q_from[j], nbr, deg, dist, goals, occ_now)
            and _swap_possible(q_from[j], u0, nbr, deg, goals, occ_now)
        ):
            swap_agent = j
        elif cand_v[i, 0] != u0:
            for k in range(deg[u0]):
                w = nbr[u0, k]
                a = occ_now[w]
                if (
                    a != NO_AGENT
                    and cand_v[i, 0] != q_from[a]
                    and _swap_required(a, i, u0, cand_v[i, 0], nbr, deg, dist, goals, occ_now)
                    and _swap_possible(cand_v[i, 0], u0, nbr, deg, goals, occ_now)
                ):
                    swap_agent = a
                    break
        if swap_agent != NO_AGENT:
            for a in range(n_c // 2):
                b = n_c - 1 - a
                tv = cand_v[i, a]
                tk = cand_k[i, a]
                cand_v[i, a] = cand_v[i, b]
                cand_k[i, a] = cand_k[i, b]
                cand_v[i, b] = tv
                cand_k[i, b] = tk

    for c in range(n_c):
        v = cand_v[i, c]
        if occ_next[v] != NO_AGENT:
            continue  # vertex conflict
        j = occ_now[v]
        if j != NO_AGENT and j != i:
            if not following:
                if c == 0 and q_to[j] == NO_AGENT:
                    # i may not enter v this step: push its occupant away so that it can next
                    # step (v marked taken, so j must leave or fail)
                    occ_next[v] = i
                    q_to[i] = u0  # i counts as decided while j moves: j must not push i
                    _pibt(
                        j,
                        q_from,
                        q_to,
                        occ_now,
                        occ_next,
                        nbr,
                        deg,
                        cross_a,
                        cross_b,
                        dist,
                        goals,
                        cand_v,
                        cand_k,
                        cand_key,
                        following,
                        swap,
                        snext,
                    )
                    q_to[i] = NO_AGENT
                    if occ_next[v] == i:
                        occ_next[v] = NO_AGENT
                continue
            if q_to[j] == u0:
                continue  # swap conflict
        if _crosses(u0, cand_k[i, c], cross_a, cross_b, occ_now, q_to):
            continue
        occ_next[v] = i
        q_to[i] = v
        if (
            j != NO_AGENT
            and j != i
            and q_to[j] == NO_AGENT
            and not _pibt(
                j,
                q_from,
                q_to,
                occ_now,
                occ_next,
                nbr,
                deg,
                cross_a,
                cross_b,
                dist,
                goals,
                cand_v,
                cand_k,
                cand_key,
                following,
                swap,
                snext,
            )
        ):
            continue  # priority inheritance failed: j could not make room; v stays reserved
        if swap_agent != NO_AGENT and c == 0:
            s = swap_agent
            if (
                q_to[s] == NO_AGENT
                and occ_next[u0] == NO_AGENT
                and q_to[i] != q_from[s]
                and not _crosses(
                    q_from[s],
                    _direction(q_from[s], u0, nbr, deg),
                    cross_a,
                    cross_b,
                    occ_now,
                    q_to,
                )
            ):
                occ_next[u0] = s
                q_to[s] = u0
        return True
    # no candidate: stay (the caller's configuration is then checked and may be rejected)
    occ_next[u0] = i
    q_to[i] = u0
    return False


@nb.njit(cache=True)
def pibt_step(
    q_from: I32Arr,
    q_to: I32Arr,
    order: I32Arr,
    occ_now: I32Arr,
    occ_next: I32Arr,
    nbr: I32Arr,
    deg: I32Arr,
    cross_a: I32Arr,
    cross_b: I32Arr,
    dist: I32Arr,
    goals: I32Arr,
    cand_v: I32Arr,
    cand_k: I32Arr,
    cand_key: npt.NDArray[np.float64],
    following: bool,
    swap: bool,
    snext: I32Arr,
) -> bool:
    """Fill the undecided entries (``-1``) of ``q_to`` by PIBT in ``order``; False when the
    constraints already in ``q_to`` conflict or an agent finds no cell. ``occ_now`` and
    ``occ_next`` must be all ``-1`` on entry and are so again on return."""
    n = q_from.shape[0]
    ok = True
    for i in range(n):
        occ_now[q_from[i]] = i
    for i in range(n):
        v = q_to[i]
        if v == NO_AGENT:
            continue
        if occ_next[v] != NO_AGENT:
            ok = False
            break
        j = occ_now[v]
        if j != NO_AGENT and j != i and (not following or q_to[j] == q_from[i]):
            ok = False
            break
        occ_next[v] = i
    if ok:
        for idx in range(n):
            i = order[idx]
            if q_to[i] == NO_AGENT and not _pibt(
                i,
                q_from,
                q_to,
                occ_now,
                occ_next,
                nbr,
                deg,
                cross_a,
                cross_b,
                dist,
                goals,
                cand_v,
                cand_k,
                cand_key,
                following,
                swap,
                snext,
            ):
                ok = False
                break
    if ok:
        ok = _valid_step(q_from, q_to, occ_now, occ_next, nbr, deg, cross_a, cross_b, following)
    for i in range(n):
        occ_now[q_from[i]] = NO_AGENT
        if q_to[i] != NO_AGENT:
            occ_next[q_to[i]] = NO_AGENT
    return ok


@nb.njit(cache=True)
def _valid_step(
    q_from: I32Arr,
    q_to: I32Arr,
    occ_now: I32Arr,
    occ_next: I32Arr,
    nbr: I32Arr,
    deg: I32Arr,
    cross_a: I32Arr,
    cross_b: I32Arr,
    following: bool,
) -> bool:
    """The whole step once more (constraints may have pinned agents PIBT could not check)."""
    n = q_from.shape[0]
    for i in range(n):
        occ_next[q_to[i]] = NO_AGENT
    for i in range(n):
        u = q_from[i]
        v = q_to[i]
        if v == NO_AGENT or occ_next[v] != NO_AGENT:
            return False
        occ_next[v] = i
        if u == v:
            continue
        k = _direction(u, v, nbr, deg)
        if k < 0:
            return False
        j = occ_now[v]
        if j != NO_AGENT and (not following or q_to[j] == u):
            return False
        if _crosses(u, k, cross_a, cross_b, occ_now, q_to):
            return False
    return True


# --------------------------------------------------------------------------------------------
# LaCAM* (Okumura 2023, 2024): a search over configurations, PIBT as the successor generator
# --------------------------------------------------------------------------------------------


@nb.njit(cache=True)
def _hash(q: I32Arr) -> np.uint64:
    h = np.uint64(1469598103934665603)
    for x in q:
        h ^= np.uint64(x + 1)
        h *= np.uint64(1099511628211)
        h ^= h >> np.uint64(29)
    return h


@nb.njit(cache=True)
def _grow_i32(a: I32Arr, n: int) -> I32Arr:
    b = np.empty(max(n, 2 * a.shape[0]), dtype=np.int32)
    b[: a.shape[0]] = a
    return b


@nb.njit(cache=True)
def _grow_f32(a: F32Arr, n: int) -> F32Arr:
    b = np.empty(max(n, 2 * a.shape[0]), dtype=np.float32)
    b[: a.shape[0]] = a
    return b


@nb.njit(cache=True)
def scatter_paths(
    starts: I32Arr,
    goals: I32Arr,
    nbr: I32Arr,
    deg: I32Arr,
    dist: I32Arr,
    margin: int,
    seed: int,
    deadline: float,
) -> I32Arr:
    """SUO (Han & Yu 2022, as in LaCAM3): ``snext[i, v]``, the cell after ``v`` on a path of
    agent ``i`` at most ``margin`` longer than its shortest one that meets the others' paths
    least (``-1`` off the path).

    Each agent's path minimises (collisions, length) against the paths of the others; rounds
    over all agents in random order repeat while the collision count falls.
    """
    np.random.seed(seed)
    n = starts.shape[0]
    n_cells = nbr.shape[0]
    horizon = 0
    for i in range(n):
        horizon = max(horizon, dist[i, starts[i]] + margin + 2)
    cnt = np.zeros((horizon, n_cells), dtype=np.int16)
    who = np.full((horizon, n_cells), -1, dtype=np.int32)
    goal_owner = np.full(n_cells, -1, dtype=np.int32)
    goal_t = np.full(n_cells, -1, dtype=np.int32)
    paths = np.full((n, horizon), -1, dtype=np.int32)
    plen = np.zeros(n, dtype=np.int32)  # number of cells, 0 = none yet
    parent = np.full(n_cells, -1, dtype=np.int32)
    closed = np.zeros(n_cells, dtype=np.int32)
    stamp = 0
    cap = 1 << 12
    hk = np.empty(cap, dtype=np.int64)
    hv = np.empty(cap, dtype=np.int32)
    pool_v = np.empty(cap, dtype=np.int32)
    pool_g = np.empty(cap, dtype=np.int32)
    pool_c = np.empty(cap, dtype=np.int32)
    pool_p = np.empty(cap, dtype=np.int32)
    last_cc = -1
    loop = 0
    while True:
        loop += 1
        order = np.random.permutation(n)
        expired = False
        for idx in range(n):
            if (idx & 15) == 0 and _now() > deadline:
                expired = True
                break
            i = order[idx]
            # take the agent's own path out
            for t in range(plen[i]):
                v = paths[i, t]
                cnt[t, v] -= 1
                if who[t, v] == i:
                    who[t, v] = -1
            if plen[i] > 0:
                goal_owner[goals[i]] = -1
                goal_t[goals[i]] = -1
            stamp += 1
            ub = dist[i, starts[i]] + margin
            size = 0
            n_pool = 1
            pool_v[0] = starts[i]
            pool_g[0] = 0
            pool_c[0] = 0
            pool_p[0] = -1
            _heap_push(hk, hv, size, int(dist[i, starts[i]]) << 21, 0)
            size += 1
            found = -1
            while size > 0:
                x = _heap_pop(hk, hv, size)
                size -= 1
                v = pool_v[x]
                if closed[v] == stamp:
                    continue
                closed[v] = stamp
                parent[v] = pool_p[x]
                if v == goals[i]:
                    found = x
                    break
                gv = pool_g[x]
                t1 = gv + 1
                if n_pool + 8 > cap or size + 8 > cap:
                    cap *= 2
                    hv = _grow_i32(hv, cap)
                    pool_v = _grow_i32(pool_v, cap)
                    pool_g = _grow_i32(pool_g, cap)
                    pool_c = _grow_i32(pool_c, cap)
                    pool_p = _grow_i32(pool_p, cap)
                    hk2 = np.empty(cap, dtype=np.int64)
                    hk2[:size] = hk[:size]
                    hk = hk2
                for k in range(deg[v]):
                    u = nbr[v, k]
                    if u == starts[i] or closed[u] == stamp or dist[i, u] + t1 > ub:
                        continue
                    c = pool_c[x]
                    if t1 < horizon:
                        c += cnt[t1, u]
                        a = who[t1, v]
                        if a >= 0 and who[gv, u] == a:
                            c += 1  # would swap with agent a
                    o = goal_owner[u]
                    if o >= 0 and t1 > goal_t[u]:
                        c += 1  # through another agent's goal after it arrived
                    pool_v[n_pool] = u
                    pool_g[n_pool] = t1
                    pool_c[n_pool] = c
                    pool_p[n_pool] = v
                    key = (int(min(c, (1 << 20) - 1)) << 42) | (int(t1 + dist[i, u]) << 21) | u
                    _heap_push(hk, hv, size, key, n_pool)
                    size += 1
                    n_pool += 1
            if found >= 0:
                length = pool_g[found] + 1
                v = goals[i]
                for t in range(length - 1, -1, -1):
                    paths[i, t] = v
                    v = parent[v]
                plen[i] = length
            for t in range(plen[i]):
                v = paths[i, t]
                cnt[t, v] += 1
                who[t, v] = i
            if plen[i] > 0:
                goal_owner[goals[i]] = i
                goal_t[goals[i]] = plen[i] - 1
        cc = 0
        for i in range(n):
            for t in range(plen[i]):
                cc += cnt[t, paths[i, t]] - 1
        if expired or cc == 0 or (loop >= 2 and cc >= last_cc):
            break
        last_cc = cc
    snext = np.full((n, n_cells), -1, dtype=np.int32)
    for i in range(n):
        for t in range(plen[i] - 1):
            snext[i, paths[i, t]] = paths[i, t + 1]
    return snext


@nb.njit(cache=True)
def _chain_soc(node_c: I32Arr, node_parent: I32Arr, last: int, goals: I32Arr) -> int:
    """The sum of costs (arrival times) of the configurations from the root to ``last``."""
    n = goals.shape[0]
    arrival = np.zeros(n, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    depth = 0
    x = last
    while x >= 0:
        depth += 1
        x = node_parent[x]
    t = depth - 1
    x = last
    while x >= 0:
        for i in range(n):
            if not done[i] and node_c[x * n + i] != goals[i]:
                done[i] = True
                arrival[i] = t + 1
        t -= 1
        x = node_parent[x]
    return int(arrival.sum())


@nb.njit(cache=True)
def lacam_search(
    starts: I32Arr,
    goals: I32Arr,
    nbr: I32Arr,
    deg: I32Arr,
    cross_a: I32Arr,
    cross_b: I32Arr,
    dist: I32Arr,
    following: bool,
    swap: bool,
    pibt_num: int,
    snext: I32Arr,
    seed: int,
    deadline: float,
    star_seconds: float,
    max_entries: int,
) -> tuple[I32Arr, int, float, int, int]:
    """LaCAM*: ``(configs, first_cost, first_time, nodes, status)``, ``first_cost`` the sum of
    costs of the first solution.

    ``configs`` is the best solution found, one configuration per row from the starts to the
    goals (no rows when none was found). After the first solution the search goes on improving
    it (LaCAM*) for ``star_seconds`` (not beyond ``deadline``), until it has proved it optimal
    for its edge cost (status 2), or until the node store holds ``max_entries`` cells (status
    3). Status 1: a solution and time is up;
    0: no solution within ``deadline``; 4: the search space is exhausted without a solution.
    """
    np.random.seed(seed)
    n = starts.shape[0]
    n_cells = nbr.shape[0]
    kmax = nbr.shape[1] + 1
    # high-level nodes
    cap = 1024
    node_c = np.empty(cap * n, dtype=np.int32)
    node_order = np.empty(cap * n, dtype=np.int32)
    node_prio = np.empty(cap * n, dtype=np.float32)
    node_parent = np.empty(cap, dtype=np.int32)
    node_g = np.empty(cap, dtype=np.int32)
    node_h = np.empty(cap, dtype=np.int32)
    node_lhead = np.empty(cap, dtype=np.int32)
    node_ltail = np.empty(cap, dtype=np.int32)
    node_ehead = np.empty(cap, dtype=np.int32)
    n_nodes = 0
    # neighbour edges between high-level nodes (singly linked lists)
    e_to = np.empty(4096, dtype=np.int32)
    e_next = np.empty(4096, dtype=np.int32)
    n_edges = 0
    # low-level nodes: constraint "agent who at where", chained to the parent constraint
    l_parent = np.empty(4096, dtype=np.int32)
    l_who = np.empty(4096, dtype=np.int32)
    l_where = np.empty(4096, dtype=np.int32)
    l_depth = np.empty(4096, dtype=np.int32)
    l_next = np.empty(4096, dtype=np.int32)
    n_l = 0
    # configuration -> node (open addressing)
    tcap = 4096
    table = np.full(tcap, -1, dtype=np.int32)
    # open list used as a stack (LaCAM's depth-first order)
    open_ = np.empty(1024, dtype=np.int32)
    n_open = 0
    # work arrays
    occ_now = np.full(n_cells, NO_AGENT, dtype=np.int32)
    occ_next = np.full(n_cells, NO_AGENT, dtype=np.int32)
    cand_v = np.empty((n, kmax), dtype=np.int32)
    cand_k = np.empty((n, kmax), dtype=np.int32)
    cand_key = np.empty((n, kmax), dtype=np.float64)
    q_to = np.empty(n, dtype=np.int32)
    q_best = np.empty(n, dtype=np.int32)
    bfs = np.empty(1024, dtype=np.int32)

    first_cost = -1
    first_time = -1.0
    goal_node = -1
    status = 0

    # the root
    node_c[:n] = starts
    h0 = 0
    for i in range(n):
        h0 += dist[i, starts[i]]
        node_prio[i] = np.float32(dist[i, starts[i]] / 10000.0)
    node_order[:n] = np.argsort(-node_prio[:n], kind="mergesort").astype(np.int32)
    node_parent[0] = -1
    node_g[0] = 0
    node_h[0] = h0
    l_parent[0] = -1
    l_who[0] = -1
    l_where[0] = -1
    l_depth[0] = 0
    l_next[0] = -1
    n_l = 1
    node_lhead[0] = 0
    node_ltail[0] = 0
    node_ehead[0] = -1
    n_nodes = 1
    table[_hash(starts) & np.uint64(tcap - 1)] = 0
    open_[0] = 0
    n_open = 1

    it = 0
    star_end = np.inf
    exhausted = True
    while n_open > 0:
        it += 1
        if (it & 63) == 0:
            now = _now()
            if now > deadline or now > star_end:
                exhausted = False
                break
        if goal_node >= 0 and n_nodes * n >= max_entries:
            status = 3
            exhausted = False
            break
        h_id = open_[n_open - 1]
        if goal_node >= 0 and np.random.random() < 0.01:
            h_id = open_[np.random.randint(0, n_open)]  # LaCAM3's random restart point
        if goal_node >= 0 and node_g[h_id] + node_h[h_id] >= node_g[goal_node]:
            if h_id == open_[n_open - 1]:
                n_open -= 1
            continue
        base = h_id * n
        if goal_node < 0:
            at_goal = True
            for i in range(n):
                if node_c[base + i] != goals[i]:
                    at_goal = False
                    break
            if at_goal:
                goal_node = h_id
                first_cost = _chain_soc(node_c, node_parent, goal_node, goals)
                first_time = _now()
                star_end = first_time + star_seconds
                if star_seconds <= 0.0 or first_time > deadline:
                    status = 1
                    exhausted = False
                    break
                continue
        # next low-level node of this configuration
        lid = node_lhead[h_id]
        if lid < 0:
            if h_id == open_[n_open - 1]:
                n_open -= 1
            continue
        node_lhead[h_id] = l_next[lid]
        if node_lhead[h_id] < 0:
            node_ltail[h_id] = -1
        depth = l_depth[lid]
        if depth < n:
            i = node_order[base + depth]
            u = node_c[base + i]
            m = deg[u] + 1
            if n_l + m > l_parent.shape[0]:
                l_parent = _grow_i32(l_parent, n_l + m)
                l_who = _grow_i32(l_who, n_l + m)
                l_where = _grow_i32(l_where, n_l + m)
                l_depth = _grow_i32(l_depth, n_l + m)
                l_next = _grow_i32(l_next, n_l + m)
            perm = np.random.permutation(m)
            for c in range(m):
                pc = perm[c]
                w = u if pc == m - 1 else nbr[u, pc]
                l_parent[n_l] = lid
                l_who[n_l] = i
                l_where[n_l] = w
                l_depth[n_l] = depth + 1
                l_next[n_l] = -1
                if node_ltail[h_id] >= 0:
                    l_next[node_ltail[h_id]] = n_l
                else:
                    node_lhead[h_id] = n_l
                node_ltail[h_id] = n_l
                n_l += 1
        # successors by PIBT under the constraints of lid; the best of pibt_num runs
        q_from = node_c[base : base + n]
        order = node_order[base : base + n]
        best_f = INF
        for _r in range(pibt_num):
            q_to[:] = NO_AGENT
            x = lid
            while x >= 0 and l_depth[x] > 0:
                q_to[l_who[x]] = l_where[x]
                x = l_parent[x]
            if not pibt_step(
                q_from,
                q_to,
                order,
                occ_now,
                occ_next,
                nbr,
                deg,
                cross_a,
                cross_b,
                dist,
                goals,
                cand_v,
                cand_k,
                cand_key,
                following,
                swap,
                snext,
            ):
                continue
            f = 0
            for i in range(n):
                f += dist[i, q_to[i]]
                if not (q_from[i] == goals[i] and q_to[i] == goals[i]):
                    f += 1
            if f < best_f:
                best_f = f
                q_best[:] = q_to
        if best_f == INF:
            continue
        # known configuration?
        hq = _hash(q_best)
        slot = hq & np.uint64(tcap - 1)
        found = -1
        while table[slot] >= 0:
            cand = table[slot]
            same = True
            cb = cand * n
            for i in range(n):
                if node_c[cb + i] != q_best[i]:
                    same = False
                    break
            if same:
                found = cand
                break
            slot = (slot + np.uint64(1)) & np.uint64(tcap - 1)
        if n_open + 2 > open_.shape[0]:
            open_ = _grow_i32(open_, n_open + 2)
        if found >= 0:
            # LaCAM*: a new edge may shorten known paths; relax g through the graph
            if n_edges + 2 > e_to.shape[0]:
                e_to = _grow_i32(e_to, n_edges + 2)
                e_next = _grow_i32(e_next, n_edges + 2)
            e_to[n_edges] = found
            e_next[n_edges] = node_ehead[h_id]
            node_ehead[h_id] = n_edges
            n_edges += 1
            e_to[n_edges] = h_id
            e_next[n_edges] = node_ehead[found]
            node_ehead[found] = n_edges
            n_edges += 1
            bfs[0] = h_id
            bh = 0
            bt = 1
            while bh < bt:
                a = bfs[bh]
                bh += 1
                e = node_ehead[a]
                while e >= 0:
                    b = e_to[e]
                    cost = 0
                    ab = a * n
                    bb = b * n
                    for i in range(n):
                        if not (node_c[ab + i] == goals[i] and node_c[bb + i] == goals[i]):
                            cost += 1
                    if node_g[a] + cost < node_g[b]:
                        node_g[b] = node_g[a] + cost
                        node_parent[b] = a
                        if bt >= bfs.shape[0]:
                            bfs = _grow_i32(bfs, bt + 1)
                        bfs[bt] = b
                        bt += 1
                        if goal_node >= 0 and node_g[b] + node_h[b] < node_g[goal_node]:
                            if n_open + 1 >= open_.shape[0]:
                                open_ = _grow_i32(open_, n_open + 2)
                            open_[n_open] = b
                            n_open += 1
                    e = e_next[e]
            if n_open + 1 >= open_.shape[0]:
                open_ = _grow_i32(open_, n_open + 2)
            open_[n_open] = found if np.random.random() >= 0.001 else 0
            n_open += 1
            continue
        # a new node
        if n_nodes >= cap:
            if goal_node < 0 and n_nodes * n >= max_entries:
                status = 3
                exhausted = False
                break
            cap2 = 2 * cap
            node_c = _grow_i32(node_c, cap2 * n)
            node_order = _grow_i32(node_order, cap2 * n)
            node_prio = _grow_f32(node_prio, cap2 * n)
            node_parent = _grow_i32(node_parent, cap2)
            node_g = _grow_i32(node_g, cap2)
            node_h = _grow_i32(node_h, cap2)
            node_lhead = _grow_i32(node_lhead, cap2)
            node_ltail = _grow_i32(node_ltail, cap2)
            node_ehead = _grow_i32(node_ehead, cap2)
            cap = cap2
        if 2 * (n_nodes + 1) > tcap:
            tcap *= 2
            table = np.full(tcap, -1, dtype=np.int32)
            for z in range(n_nodes):
                s2 = _hash(node_c[z * n : (z + 1) * n]) & np.uint64(tcap - 1)
                while table[s2] >= 0:
                    s2 = (s2 + np.uint64(1)) & np.uint64(tcap - 1)
                table[s2] = z
            slot = hq & np.uint64(tcap - 1)
            while table[slot] >= 0:
                slot = (slot + np.uint64(1)) & np.uint64(tcap - 1)
        k_id = n_nodes
        n_nodes += 1
        table[slot] = k_id
        kb = k_id * n
        node_c[kb : kb + n] = q_best
        g = node_g[h_id]
        hv = 0
        for i in range(n):
            if not (q_from[i] == goals[i] and q_best[i] == goals[i]):
                g += 1
            d = dist[i, q_best[i]]
            hv += d
            pp = node_prio[base + i]
            node_prio[kb + i] = pp + 1.0 if d != 0 else pp - np.floor(pp)
        node_order[kb : kb + n] = np.argsort(-node_prio[kb : kb + n], kind="mergesort").astype(
            np.int32
        )
        node_parent[k_id] = h_id
        node_g[k_id] = g
        node_h[k_id] = hv
        if n_l + 1 > l_parent.shape[0]:
            l_parent = _grow_i32(l_parent, n_l + 1)
            l_who = _grow_i32(l_who, n_l + 1)
            l_where = _grow_i32(l_where, n_l + 1)
            l_depth = _grow_i32(l_depth, n_l + 1)
            l_next = _grow_i32(l_next, n_l + 1)
        l_parent[n_l] = -1
        l_who[n_l] = -1
        l_where[n_l] = -1
        l_depth[n_l] = 0
        l_next[n_l] = -1
        node_lhead[k_id] = n_l
        node_ltail[k_id] = n_l
        n_l += 1
        if n_edges + 2 > e_to.shape[0]:
            e_to = _grow_i32(e_to, n_edges + 2)
            e_next = _grow_i32(e_next, n_edges + 2)
        e_to[n_edges] = k_id
        e_next[n_edges] = node_ehead[h_id]
        node_ehead[h_id] = n_edges
        n_edges += 1
        e_to[n_edges] = h_id
        e_next[n_edges] = -1
        node_ehead[k_id] = n_edges
        n_edges += 1
        open_[n_open] = k_id
        n_open += 1
    if exhausted:
        status = 2 if goal_node >= 0 else 4
    if goal_node >= 0 and status == 0:
        status = 1
    if goal_node < 0:
        return np.empty((0, n), dtype=np.int32), -1, -1.0, n_nodes, status
    length = 0
    x = goal_node
    while x >= 0:
        length += 1
        x = node_parent[x]
    out = np.empty((length, n), dtype=np.int32)
    x = goal_node
    for t in range(length - 1, -1, -1):
        out[t] = node_c[x * n : (x + 1) * n]
        x = node_parent[x]
    return out, first_cost, first_time, n_nodes, status


# --------------------------------------------------------------------------------------------
# Large neighbourhood search: replan a few agents at a time by space-time A* against the rest
# --------------------------------------------------------------------------------------------


@nb.njit(cache=True)
def _heap_push(keys: I64Arr, vals: I32Arr, size: int, key: int, val: int) -> None:
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= key:
            break
        keys[i] = keys[p]
        vals[i] = vals[p]
        i = p
    keys[i] = key
    vals[i] = val


@nb.njit(cache=True)
def _heap_pop(keys: I64Arr, vals: I32Arr, size: int) -> int:
    top = vals[0]
    size -= 1
    key = keys[size]
    val = vals[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and keys[c + 1] < keys[c]:
            c += 1
        if keys[c] >= key:
            break
        keys[i] = keys[c]
        vals[i] = vals[c]
        i = c
    if size > 0:
        keys[i] = key
        vals[i] = val
    return int(top)


@nb.njit(cache=True)
def _st_astar(
    i: int,
    start: int,
    goal: int,
    occ: I32Arr,  # (horizon, cells): agent at (t, v), -1 if none
    nbr: I32Arr,
    deg: I32Arr,
    cross_a: I32Arr,
    cross_b: I32Arr,
    dist: I32Arr,
    following: bool,
    bound: int,  # largest acceptable arrival time
    seen: I32Arr,  # (horizon * cells) stamps
    stamp: int,
    out: I32Arr,  # (horizon,) positions, filled on success
) -> int:
    """Earliest arrival (staying at the goal for good) of agent ``i`` avoiding ``occ``; -1 if
    none arrives by ``bound``."""
    horizon, n_cells = occ.shape
    last = -1  # the last time another agent is at the goal
    for t in range(horizon - 1, -1, -1):
        if occ[t, goal] >= 0:
            last = t
            break
    if last >= horizon - 1:
        return -1
    if bound > horizon - 1:
        bound = horizon - 1
    if dist[i, start] > bound:
        return -1
    cap = 1 << 12
    nv = np.empty(cap, dtype=np.int32)
    nt = np.empty(cap, dtype=np.int32)
    npar = np.empty(cap, dtype=np.int32)
    hk = np.empty(cap, dtype=np.int64)
    hv = np.empty(cap, dtype=np.int32)
    size = 0
    n_nodes = 1
    nv[0] = start
    nt[0] = 0
    npar[0] = -1
    tie = 1 << 20
    _heap_push(hk, hv, size, int(dist[i, start]) * tie + (tie - 1), 0)
    size += 1
    seen[start] = stamp
    while size > 0:
        x = _heap_pop(hk, hv, size)
        size -= 1
        u = nv[x]
        t = nt[x]
        if u == goal and t > last:
            for z in range(t + 1, horizon):
                out[z] = goal
            y = x
            while y >= 0:
                out[nt[y]] = nv[y]
                y = npar[y]
            return int(t)
        t1 = t + 1
        if t1 >= horizon:
            continue
        if n_nodes + 9 > cap or size + 9 > cap:
            cap *= 2
            nv = _grow_i32(nv, cap)
            nt = _grow_i32(nt, cap)
            npar = _grow_i32(npar, cap)
            hv = _grow_i32(hv, cap)
            hk2 = np.empty(cap, dtype=np.int64)
            hk2[:size] = hk[:size]
            hk = hk2
        for c in range(deg[u] + 1):
            v = u if c == deg[u] else nbr[u, c]
            f = t1 + dist[i, v]
            if f > bound:
                continue
            key = t1 * n_cells + v
            if seen[key] == stamp:
                continue
            if occ[t1, v] >= 0:
                continue  # vertex
            if v != u:
                a = occ[t, v]
                if a >= 0 and (not following or occ[t1, u] == a):
                    continue  # swap, or following when that is off
                if not following and occ[t1, u] >= 0:
                    continue  # someone would follow this agent
                xa = cross_a[u, c]
                if xa >= 0:
                    xb = cross_b[u, c]
                    a = occ[t, xa]
                    if a >= 0 and occ[t1, xb] == a:
                        continue
                    a = occ[t, xb]
                    if a >= 0 and occ[t1, xa] == a:
                        continue
            seen[key] = stamp
            nv[n_nodes] = v
            nt[n_nodes] = t1
            npar[n_nodes] = x
            _heap_push(hk, hv, size, int(f) * tie + (tie - 1 - t1), n_nodes)
            size += 1
            n_nodes += 1
    return -1


@nb.njit(cache=True)
def _stamp_path(occ: I32Arr, path: I32Arr, value: int) -> None:
    for t in range(occ.shape[0]):
        occ[t, path[t]] = value


@nb.njit(cache=True)
def lns_refine(
    paths: I32Arr,  # (N, horizon): positions, padded with the goal
    costs: I32Arr,  # (N,) arrival times
    nbr: I32Arr,
    deg: I32Arr,
    cross_a: I32Arr,
    cross_b: I32Arr,
    dist: I32Arr,
    following: bool,
    seed: int,
    deadline: float,
    patience: int,
    max_group: int,
) -> tuple[int, int]:
    """Improve ``paths``/``costs`` in place: ``(rounds, improved rounds)``.

    Each round takes a random group of agents out, replans them one by one (random order) by
    space-time A* against all others, and keeps the new paths when their sum of costs is not
    larger (as LaCAM3's refiner). Stops at ``deadline`` or after ``patience`` rounds in a row
    that did not lower the sum of costs.
    """
    np.random.seed(seed)
    n, horizon = paths.shape
    n_cells = nbr.shape[0]
    occ = np.full((horizon, n_cells), -1, dtype=np.int32)
    for i in range(n):
        _stamp_path(occ, paths[i], i)
    seen = np.zeros(horizon * n_cells, dtype=np.int32)
    stamp = 0
    new_paths = np.empty((max_group, horizon), dtype=np.int32)
    new_costs = np.empty(max_group, dtype=np.int32)
    rounds = 0
    improved = 0
    idle = 0
    gmax = max(1, min(max_group, n // 4 if n >= 16 else n))
    while idle < patience:
        if (rounds & 7) == 0 and _now() > deadline:
            break
        rounds += 1
        k = np.random.randint(1, gmax + 1)
        group = np.random.choice(n, k, replace=False)
        old = 0
        for a in range(k):
            old += costs[group[a]]
            _stamp_path(occ, paths[group[a]], -1)
        new = 0
        ok = True
        done = 0
        for a in range(k):
            i = group[a]
            stamp += 1
            if stamp >= 2**30:
                seen[:] = 0
                stamp = 1
            c = _st_astar(
                i,
                paths[i, 0],
                paths[i, horizon - 1],
                occ,
                nbr,
                deg,
                cross_a,
                cross_b,
                dist,
                following,
                old - new,
                seen,
                stamp,
                new_paths[a],
            )
            if c < 0:
                ok = False
                break
            new_costs[a] = c
            new += c
            _stamp_path(occ, new_paths[a], i)
            done += 1
        if ok and new <= old:
            for a in range(k):
                paths[group[a]] = new_paths[a]
                costs[group[a]] = new_costs[a]
            if new < old:
                improved += 1
                idle = 0
            else:
                idle += 1
        else:
            for a in range(done):
                _stamp_path(occ, new_paths[a], -1)
            for a in range(k):
                _stamp_path(occ, paths[group[a]], group[a])
            idle += 1
    return rounds, improved
