"""LaCAM*-class MAPF for large teams: PIBT configurations, LaCAM* search, LNS refinement.

:func:`solve_lacam` solves the classic MAPF instances :func:`planner.mapf.solve_mapf` solves
(point agents, unit-time moves, an agent stays at its goal once it has arrived) and returns the
same :class:`planner.mapf.MapfResult` (``method="lacam"``), so the validator and the CLI output
work unchanged. It scales to hundreds of agents where prioritized planning and CBS do not.

The search (Okumura: LaCAM, AAAI 2023; LaCAM*, IJCAI 2023; LaCAM3, AAMAS 2024):

1. *PIBT* (priority inheritance with backtracking) turns a configuration (one cell per agent)
   into a next one in which every agent moves to a neighbour or stays, each preferring the
   neighbour nearest its goal; an agent that wants a cell held by another pushes it away first.
   LaCAM3's swap emulation lets two agents pass each other in corridors.
2. *LaCAM*'s high level searches over configurations depth first; each configuration holds a
   lazily grown tree of *low-level constraints* ("agent i goes to cell v next"), and PIBT
   generates the successor under the next constraint, so a configuration is revisited with a
   different successor whenever the search comes back to it (which makes the search complete:
   it finds a solution when one exists, given time and memory).
3. *LaCAM** keeps searching after the first solution and rewires the explored graph so that
   the known path to every configuration is the cheapest found; then a *large neighbourhood
   search* (replan a few random agents by space-time A* against the rest, keep the paths when
   the sum of costs does not grow; LaCAM3's refiner) improves the sum of costs until the
   refinement time is used up.

Conflict model (the same as :mod:`planner.mapf` and the independent validator
:mod:`planner.validate_plan`): *vertex* conflicts (two agents in one cell at one step) and
*swap* conflicts (two agents exchanging cells in one step) are forbidden, and with 8-connected
moves (no corner cutting) also *crossings* (two diagonal moves across one 2 x 2 block).
*Following* (entering a cell whose occupant leaves it in the same step, which lets a train of
agents or a full cycle move at once) is allowed by default, as in LaCAM3 and the rest of
intero; ``allow_following=False`` forbids it (an agent may then enter only cells that are free
at the start of the step).

The hot loops are numba kernels in :mod:`planner._lacam_kernels` on arrays only;
``python -m planner.warmup`` compiles them at install time.
"""

from __future__ import annotations

__all__ = ["LacamRun", "lacam_graph", "run_lacam", "solve_lacam", "warm_up"]

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planner import _lacam_kernels as kern
from planner.errors import MapfUnsolvedError
from planner.mapf import MapfResult, check_instance

logger = logging.getLogger(__name__)

Cell = tuple[int, int]
I32Arr = npt.NDArray[np.int32]

_ORTHOGONAL = ((-1, 0), (1, 0), (0, -1), (0, 1))
_DIAGONAL = ((-1, -1), (-1, 1), (1, -1), (1, 1))
#: The node store of the configuration search holds at most this many cells (x 12 bytes).
_MAX_ENTRIES = 1 << 24
#: How much longer than its shortest path an agent's scatter path may be (LaCAM3's default).
_SCATTER_MARGIN = 10
#: PIBT runs per successor when agents fill more than 1 / _DENSE_SHARE of the free cells.
_DENSE_PIBT_RUNS = 10
_DENSE_SHARE = 4
#: Share of the refinement time spent in LaCAM* before the neighbourhood search takes over.
_STAR_SHARE = 0.25


@dataclass(frozen=True)
class LacamGraph:
    """The free cells of a grid as a graph: see :mod:`planner._lacam_kernels` for the layout."""

    cells: I32Arr  # (V, 2): row, col of vertex v
    index: I32Arr  # (rows, cols): vertex of a cell, -1 where blocked
    nbr: I32Arr
    deg: I32Arr
    cross_a: I32Arr
    cross_b: I32Arr


@dataclass(frozen=True)
class LacamRun:
    """A solution with how it was found: ``first_seconds`` and ``first_cost`` are the time and
    sum of costs of the first solution (before refinement); ``nodes`` the configurations
    explored; ``status`` the search's ending (see :func:`planner._lacam_kernels.lacam_search`);
    ``lns_rounds`` / ``lns_improved`` the refinement rounds run / that lowered the cost."""

    result: MapfResult
    first_seconds: float
    first_cost: int
    nodes: int
    status: int
    lns_rounds: int
    lns_improved: int


def lacam_graph(passable: npt.NDArray[np.bool_], *, connectivity: int = 4) -> LacamGraph:
    """The graph of the free cells; diagonal moves (``connectivity=8``) never cut a corner.

    Raises
    ------
    ValueError
        For a connectivity other than 4 or 8.
    """
    if connectivity not in (4, 8):
        raise ValueError(f"connectivity must be 4 or 8, not {connectivity}")
    free = np.asarray(passable, dtype=bool)
    rows, cols = free.shape
    cells = np.argwhere(free).astype(np.int32)
    index = np.full((rows, cols), -1, dtype=np.int32)
    index[cells[:, 0], cells[:, 1]] = np.arange(len(cells), dtype=np.int32)
    pad = np.full((rows + 2, cols + 2), -1, dtype=np.int32)
    pad[1:-1, 1:-1] = index
    r = cells[:, 0] + 1
    c = cells[:, 1] + 1
    k_max = connectivity
    nbr = np.full((len(cells), k_max), -1, dtype=np.int32)
    cross_a = np.full((len(cells), k_max), -1, dtype=np.int32)
    cross_b = np.full((len(cells), k_max), -1, dtype=np.int32)
    deg = np.zeros(len(cells), dtype=np.int32)
    rows_idx = np.arange(len(cells))
    moves = _ORTHOGONAL + (_DIAGONAL if connectivity == 8 else ())
    for dr, dc in moves:
        target = pad[r + dr, c + dc]
        ok = target >= 0
        a = b = None
        if dr and dc:
            a = pad[r + dr, c]
            b = pad[r, c + dc]
            ok &= (a >= 0) & (b >= 0)
        slot = deg[ok]
        nbr[rows_idx[ok], slot] = target[ok]
        if a is not None and b is not None:
            cross_a[rows_idx[ok], slot] = a[ok]
            cross_b[rows_idx[ok], slot] = b[ok]
        deg[ok] += 1
    return LacamGraph(cells, index, nbr, deg, cross_a, cross_b)


def _vertices(graph: LacamGraph, cells: Sequence[Cell]) -> I32Arr:
    # the cells passed check_instance: every one is a vertex of the graph
    return np.array([int(graph.index[r, c]) for r, c in cells], dtype=np.int32)


def run_lacam(
    passable: npt.NDArray[np.bool_],
    starts: Sequence[Cell],
    goals: Sequence[Cell],
    *,
    connectivity: int = 4,
    time_limit: float = 10.0,
    refine_seconds: float = 1.0,
    allow_following: bool = True,
    seed: int = 0,
    pibt_runs: int | None = None,
    star_share: float = _STAR_SHARE,
    scatter: bool = True,
    lns_group: int = 8,
) -> LacamRun:
    """:func:`solve_lacam` with statistics of the search (for the bench).

    The tuning knobs: ``pibt_runs`` PIBT successors per expansion, the cheapest kept (default:
    10 where agents fill a quarter of the free cells or more, else 1); ``star_share`` of
    ``refine_seconds`` spent in LaCAM* before the neighbourhood search; ``scatter`` (SUO paths
    as PIBT's first choice); ``lns_group`` the largest group replanned at once.
    """
    warm_up()
    check_instance(np.asarray(passable, dtype=bool), starts, goals)
    t0 = time.perf_counter()
    graph = lacam_graph(passable, connectivity=connectivity)
    s = _vertices(graph, starts)
    g = _vertices(graph, goals)
    n = len(s)
    if n == 0:
        empty = MapfResult([], [], time.perf_counter() - t0, method="lacam")
        return LacamRun(empty, 0.0, 0, 0, 2, 0, 0)
    dist = kern.bfs_distances(graph.nbr, graph.deg, g)
    d0 = dist[np.arange(n), s]
    for i in (int(x) for x in np.flatnonzero(d0 >= kern.INF)):
        raise MapfUnsolvedError(
            f"agent {i}: goal {goals[i]} is not reachable from {starts[i]}", robots=[str(i)]
        )
    deadline = t0 + time_limit
    refine = max(0.0, refine_seconds)
    if pibt_runs is None:
        # LaCAM3 keeps the best of 10 PIBT successors; that pays off (the bench: about 8 %
        # lower sums of costs at 400 agents on random-32-32-20) only in crowded maps
        runs = _DENSE_PIBT_RUNS if n * _DENSE_SHARE >= len(graph.cells) else 1
    else:
        runs = max(1, pibt_runs)
    if scatter and n > 1:
        # paths that keep out of each other's way, PIBT's first choice (LaCAM3's SUO)
        half = time.perf_counter() + (deadline - time.perf_counter()) / 2
        snext = kern.scatter_paths(s, g, graph.nbr, graph.deg, dist, _SCATTER_MARGIN, seed, half)
    else:
        snext = np.full((1, 1), -1, dtype=np.int32)
    configs, first_cost, first_time, nodes, status = kern.lacam_search(
        s,
        g,
        graph.nbr,
        graph.deg,
        graph.cross_a,
        graph.cross_b,
        dist,
        allow_following,
        True,
        runs,
        snext,
        seed,
        deadline,
        refine * star_share,
        _MAX_ENTRIES,
    )
    if configs.shape[0] == 0:
        why = {
            0: f"no solution within {time_limit:g} s",
            3: "the configuration store is full",
            4: "the search space is exhausted: no solution exists under this conflict model",
        }.get(status, "no solution")
        raise MapfUnsolvedError(f"LaCAM found no plan for {n} agents: {why}")
    first_seconds = first_time - t0
    paths_v, costs = _agent_paths(configs, g)
    rounds: int = 0
    improved: int = 0
    lns_deadline = min(deadline, first_time + refine)
    if refine > 0 and n > 1 and time.perf_counter() < lns_deadline:
        horizon = paths_v.shape[1] + max(16, paths_v.shape[1] // 2)
        padded = np.empty((n, horizon), dtype=np.int32)
        padded[:, : paths_v.shape[1]] = paths_v
        padded[:, paths_v.shape[1] :] = g[:, None]
        rounds, improved = kern.lns_refine(
            padded,
            costs,
            graph.nbr,
            graph.deg,
            graph.cross_a,
            graph.cross_b,
            dist,
            allow_following,
            seed,
            lns_deadline,
            max(200, 10 * n),
            max(1, lns_group),
        )
        paths_v = padded
    cells = graph.cells
    paths: list[list[Cell]] = []
    for i in range(n):
        cols = cells[paths_v[i, : int(costs[i]) + 1]]
        paths.append([(int(r), int(c)) for r, c in cols])
    arrivals = [int(x) for x in costs]
    seconds = time.perf_counter() - t0
    logger.debug(
        "LaCAM: %d agents, first solution %.3f s (cost %d), final cost %d, %d nodes, "
        "status %d, %d LNS rounds (%d improved)",
        n,
        first_seconds,
        first_cost,
        sum(arrivals),
        nodes,
        status,
        rounds,
        improved,
    )
    result = MapfResult(paths, arrivals, seconds, method="lacam", attempts=1, order=[])
    return LacamRun(result, first_seconds, first_cost, nodes, status, rounds, improved)


def _agent_paths(configs: I32Arr, goals: I32Arr) -> tuple[I32Arr, I32Arr]:
    """Per-agent positions ``(N, T)`` and arrival times (the step after the last one away from
    the goal)."""
    paths = np.ascontiguousarray(configs.T)
    away = paths != goals[:, None]
    steps = paths.shape[1]
    last_away = np.where(away.any(axis=1), steps - 1 - np.argmax(away[:, ::-1], axis=1), -1)
    return paths, (last_away + 1).astype(np.int32)


def solve_lacam(
    passable: npt.NDArray[np.bool_],
    starts: Sequence[Cell],
    goals: Sequence[Cell],
    *,
    connectivity: int = 4,
    time_limit: float = 10.0,
    refine_seconds: float = 1.0,
    allow_following: bool = True,
    seed: int = 0,
) -> MapfResult:
    """Conflict-free paths for many point agents with unit-time moves (LaCAM*).

    Parameters
    ----------
    passable
        ``(rows, cols)`` mask of free cells.
    starts, goals
        ``(row, col)`` per agent.
    connectivity
        4 (the MovingAI MAPF benchmark) or 8 (diagonal moves never cut a blocked corner).
    time_limit
        Seconds of wall time to find a first solution (and the bound on everything).
    refine_seconds
        Seconds spent improving the first solution (LaCAM*, then neighbourhood search; ends
        earlier when the search proves the solution optimal or stops improving it).
    allow_following
        Whether an agent may enter a cell its occupant leaves in the same step (module doc).
    seed
        Seed of PIBT's tie-breaks and the refinement's random choices.

    Raises
    ------
    MapfUnsolvedError
        When a start or goal is blocked, off the map or shared, a goal is unreachable, or no
        plan is found within ``time_limit`` (or none exists under the conflict model).
    ValueError
        For a connectivity other than 4 or 8, or starts and goals of different lengths.

    Examples
    --------
    >>> import numpy as np
    >>> free = np.ones((1, 4), dtype=bool)
    >>> r = solve_lacam(free, [(0, 0), (0, 1)], [(0, 2), (0, 3)], refine_seconds=0)
    >>> r.paths[1], r.sum_of_costs
    ([(0, 1), (0, 2), (0, 3)], 4)
    """
    return run_lacam(
        passable,
        starts,
        goals,
        connectivity=connectivity,
        time_limit=time_limit,
        refine_seconds=refine_seconds,
        allow_following=allow_following,
        seed=seed,
    ).result


_warm = False


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel on a tiny instance."""
    global _warm
    if _warm:
        return
    _warm = True
    free = np.ones((3, 3), dtype=bool)
    free[1, 1] = False
    for conn in (4, 8):
        for following in (True, False):
            run_lacam(
                free,
                [(0, 0), (2, 2)],
                [(2, 2), (0, 0)],
                connectivity=conn,
                time_limit=60.0,
                refine_seconds=0.05,
                allow_following=following,
            )
