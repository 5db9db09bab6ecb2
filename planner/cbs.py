"""Conflict-Based Search (Sharon et al. 2015) for small teams of point agents.

The high level keeps a tree of constraint sets ordered by sum of costs; the low level is the
space-time A* of :mod:`planner.spacetime` with the agent's vertex constraints stamped into a
private reservation table and its move constraints passed as banned moves. Conflicts split as in
the paper: a vertex conflict bans the cell at that tick for one agent or the other; a swap or a
diagonal crossing bans each agent's own move. The first solution popped is optimal for the sum of
costs (agents stay at their goals; a constraint on a goal after arrival delays the arrival).
"""

from __future__ import annotations

__all__ = ["solve_cbs"]

import heapq
import itertools
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from planner.errors import MapfUnsolvedError
from planner.spacetime import (
    IntArray,
    ReservationTable,
    SpaceTimeGrid,
    search_leg,
)

logger = logging.getLogger(__name__)

Cell = tuple[int, int]
_BLOCK = 2**30  # the id stamped where a vertex constraint forbids the agent


@dataclass
class _Node:
    cost: int
    vertex: list[set[tuple[int, int]]]  # per agent: (tick, cell)
    moves: list[set[tuple[int, int, int]]]  # per agent: (tick, from, to)
    paths: list[list[int]] = field(default_factory=list)  # per agent: cell per tick


def _low_level(
    grid: SpaceTimeGrid,
    agent: int,
    start: Cell,
    goal: Cell,
    heuristic: IntArray,
    horizon: int,
    vertex: set[tuple[int, int]],
    moves: set[tuple[int, int, int]],
) -> list[int] | None:
    table = ReservationTable(grid.passable.size, horizon)
    for t, cell in vertex:
        if t < horizon:
            table.occ[t, cell] = _BLOCK
    path = search_leg(
        grid,
        table,
        agent=agent,
        start=start,
        goal=goal,
        heuristic=heuristic,
        banned_moves=sorted(moves),
        max_expansions=200_000,
    )
    if path is None:
        return None
    return [int(c) for c in path.positions(int(path.times[-1]) + 1)]


def _at(path: list[int], t: int) -> int:
    return path[t] if t < len(path) else path[-1]


def _first_conflict(
    paths: list[list[int]], cols: int
) -> tuple[str, int, int, int, tuple[int, ...]] | None:
    """``(kind, a, b, tick, cells)`` of the earliest conflict, or None."""
    length = max(len(p) for p in paths)
    for t in range(length):
        seen: dict[int, int] = {}
        for a, p in enumerate(paths):
            c = _at(p, t)
            if c in seen:
                return ("vertex", seen[c], a, t, (c,))
            seen[c] = a
        if t == 0:
            continue
        for a, b in itertools.combinations(range(len(paths)), 2):
            a0, a1 = _at(paths[a], t - 1), _at(paths[a], t)
            b0, b1 = _at(paths[b], t - 1), _at(paths[b], t)
            if a0 == a1 or b0 == b1:
                continue
            if a0 == b1 and a1 == b0:
                return ("move", a, b, t, (a0, a1, b0, b1))
            ar0, ac0 = divmod(a0, cols)
            ar1, ac1 = divmod(a1, cols)
            br0, bc0 = divmod(b0, cols)
            br1, bc1 = divmod(b1, cols)
            if (
                ar0 != ar1
                and ac0 != ac1
                and {ar0, ar1} == {br0, br1}
                and {ac0, ac1} == {bc0, bc1}
                and (ar1 - ar0) * (ac1 - ac0) == -(br1 - br0) * (bc1 - bc0)
            ):
                return ("move", a, b, t, (a0, a1, b0, b1))
    return None


def _cost(path: list[int]) -> int:
    return len(path) - 1


def solve_cbs(
    grid: SpaceTimeGrid,
    starts: Sequence[Cell],
    goals: Sequence[Cell],
    heuristics: Sequence[IntArray],
    horizon: int,
    deadline: float,
) -> tuple[list[list[Cell]], list[int]]:
    """Optimal (sum of costs) conflict-free paths, one cell per time step.

    Raises
    ------
    MapfUnsolvedError
        When the time is up or the tree runs out (names the agents of the last conflict).
    """

    n = len(starts)
    cols = grid.shape[1]
    root = _Node(0, [set() for _ in range(n)], [set() for _ in range(n)])
    for i in range(n):
        p = _low_level(grid, i, starts[i], goals[i], heuristics[i], horizon, set(), set())
        if p is None:
            raise MapfUnsolvedError(f"agent {i} cannot reach its goal", robots=[str(i)])
        root.paths.append(p)
    root.cost = sum(_cost(p) for p in root.paths)
    counter = itertools.count()
    queue: list[tuple[int, int, int, _Node]] = [(root.cost, 0, next(counter), root)]
    last: tuple[int, int] | None = None
    expanded = 0
    while queue:
        if time.perf_counter() > deadline:
            break
        _c, _k, _i, node = heapq.heappop(queue)
        conflict = _first_conflict(node.paths, cols)
        if conflict is None:
            logger.debug("CBS: %d nodes expanded", expanded)
            paths = [[grid.rc(c) for c in p] for p in node.paths]
            return paths, [_cost(p) for p in node.paths]
        expanded += 1
        kind, a, b, t, cells = conflict
        last = (a, b)
        for agent in (a, b):
            vertex = [set(v) for v in node.vertex]
            moves = [set(m) for m in node.moves]
            if kind == "vertex":
                vertex[agent].add((t, cells[0]))
            else:
                src, dst = (cells[0], cells[1]) if agent == a else (cells[2], cells[3])
                moves[agent].add((t, src, dst))
            p = _low_level(
                grid,
                agent,
                starts[agent],
                goals[agent],
                heuristics[agent],
                horizon,
                vertex[agent],
                moves[agent],
            )
            if p is None:
                continue
            child_paths = list(node.paths)
            child_paths[agent] = p
            child = _Node(sum(_cost(q) for q in child_paths), vertex, moves, child_paths)
            n_conf = 0 if _first_conflict(child_paths, cols) is None else 1
            heapq.heappush(queue, (child.cost, n_conf, next(counter), child))
    names = [str(x) for x in last] if last else []
    raise MapfUnsolvedError(
        f"CBS found no conflict-free plan for {n} agents in time "
        f"({expanded} nodes expanded; last conflict between agents {', '.join(names) or '-'})",
        robots=names,
    )
