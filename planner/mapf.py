"""Multi-agent path finding: prioritized space-time A* with restarts, and CBS for small teams.

:func:`solve_mapf` solves classic MAPF instances (point agents, unit-time moves, an agent stays at
its goal once it arrives), e.g. MovingAI scenarios. :func:`plan_robots` plans site robots with
footprints, speeds and task-space preconditions read from the store (see :mod:`planner.tasks`).

Prioritized planning (Silver 2005; Erdmann & Lozano-Perez 1987) plans the agents one after another
against a reservation table of those already planned. The first order puts agents with the longest
shortest paths first (they have the fewest alternatives); when an agent fails it is moved to the
front and the whole order is tried again, then random orders, until the time limit.
"""

from __future__ import annotations

__all__ = [
    "MapfResult",
    "check_instance",
    "independent_paths",
    "solve_mapf",
]

import itertools
import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from kg.grid import Cell as GridCell
from kg.grid import GridFrame
from kg.trajectory import RobotParams
from planner.errors import MapfUnsolvedError, PlanInputError
from planner.plan import MapRef, Plan, TimedPath
from planner.spacetime import (
    UNREACHABLE,
    ReservationTable,
    SpaceTimeGrid,
    TickPath,
    move_ticks,
    search_leg,
    warm_up,
)

logger = logging.getLogger(__name__)

Cell = tuple[int, int]


@dataclass
class MapfResult:
    """A MAPF solution: ``paths[i][k]`` is agent ``i``'s cell at time step ``k``, up to its arrival
    (it stays at its goal afterwards)."""

    paths: list[list[Cell]]
    arrivals: list[int]
    seconds: float
    method: str = "pp"
    attempts: int = 1
    order: list[int] = field(default_factory=list)

    @property
    def makespan(self) -> int:
        return max(self.arrivals, default=0)

    @property
    def sum_of_costs(self) -> int:
        return int(sum(self.arrivals))

    def to_plan(self, *, frame: GridFrame, map_ref: MapRef, tick_s: float = 1.0) -> Plan:
        """The plan document: agent ``i`` is robot ``"i"``, a point (footprint 0) moving one cell
        per ``tick_s`` (its top speed one cell length per tick; a high acceleration stands for the
        unit-time model's instant starts)."""
        robots = []
        for i, cells in enumerate(self.paths):
            rid = str(i)
            params = RobotParams(
                id=rid,
                max_speed=math.sqrt(2) * frame.resolution / tick_s,
                max_acceleration=10.0 * frame.resolution / tick_s**2,
                footprint_radius=0.0,
            )
            path = tuple(GridCell(int(r), int(c)) for r, c in cells)
            steps = [math.dist(a, b) for a, b in itertools.pairwise(path)]
            robots.append(
                TimedPath(
                    robot=rid,
                    params=params,
                    cells=path,
                    times=tuple(k * tick_s for k in range(len(path))),
                    arrival=self.arrivals[i] * tick_s,
                    length_m=round(frame.resolution * sum(steps), 4),
                )
            )
        return Plan(
            map=map_ref,
            frame=frame,
            robots=tuple(robots),
            makespan=self.makespan * tick_s,
            sum_of_costs=self.sum_of_costs * tick_s,
            search={"seconds": round(self.seconds, 6), "attempts": self.attempts},
        )

    def to_json(self, starts: Sequence[Cell], goals: Sequence[Cell]) -> dict[str, Any]:
        """The ``intero plan --scen`` JSON shape."""
        return {
            "agents": [
                {
                    "index": i,
                    "start": list(starts[i]),
                    "goal": list(goals[i]),
                    "path": [list(c) for c in p],
                }
                for i, p in enumerate(self.paths)
            ],
            "makespan": self.makespan,
            "sum_of_costs": self.sum_of_costs,
            "seconds": round(self.seconds, 6),
        }


def check_instance(
    passable: npt.NDArray[np.bool_], starts: Sequence[Cell], goals: Sequence[Cell]
) -> None:
    """Refuse an off-map, blocked or shared start or goal (the same check for every method).

    Raises
    ------
    PlanInputError
        Naming the agent, the cell and what is wrong with it.
    ValueError
        When ``starts`` and ``goals`` differ in length.
    """
    if len(starts) != len(goals):
        raise ValueError("starts and goals differ in length")
    rows, cols = passable.shape
    for name, cells in (("start", starts), ("goal", goals)):
        seen: dict[Cell, int] = {}
        for i, (r, c) in enumerate(cells):
            if not (0 <= r < rows and 0 <= c < cols):
                raise PlanInputError(f"agent {i}: {name} {[r, c]} is off the {rows}x{cols} map")
            if not passable[r, c]:
                raise PlanInputError(f"agent {i}: {name} {[r, c]} is a blocked cell")
            if (r, c) in seen:
                raise PlanInputError(f"agents {seen[(r, c)]} and {i} share the {name} {[r, c]}")
            seen[(r, c)] = i


def solve_mapf(
    passable: npt.NDArray[np.bool_],
    starts: Sequence[Cell],
    goals: Sequence[Cell],
    *,
    connectivity: int = 8,
    time_limit: float = 1.0,
    method: str = "pp",
    seed: int = 0,
    horizon: int | None = None,
) -> MapfResult:
    """Conflict-free paths for point agents with unit-time moves.

    Parameters
    ----------
    passable
        ``(rows, cols)`` mask of free cells.
    starts, goals
        ``(row, col)`` per agent.
    connectivity
        4 or 8 (diagonal moves never cut a blocked corner and take one step).
    time_limit
        Seconds of wall time before giving up.
    method
        ``"pp"`` (prioritized with restarts) or ``"cbs"`` (optimal for sum of costs; small teams).
    seed
        Seed of the random orders tried after the first ones.
    horizon
        Largest time step considered (default from the map size and the team size).

    Raises
    ------
    MapfUnsolvedError
        When a start or goal is blocked or shared, an agent cannot reach its goal, or no plan is
        found within ``time_limit``.
    ValueError
        For an unknown ``method`` or connectivity.
    """
    warm_up()
    t_begin = time.perf_counter()
    passable = np.asarray(passable, dtype=bool)
    check_instance(passable, starts, goals)
    grid = SpaceTimeGrid(
        passable, move_ticks(passable, connectivity=connectivity, unit_diagonal=True)
    )
    heuristics = [grid.distances_to(g) for g in goals]
    dists = [int(h[grid.cell(s)]) for h, s in zip(heuristics, starts, strict=True)]
    for i, d in enumerate(dists):
        if d >= UNREACHABLE:
            raise MapfUnsolvedError(
                f"agent {i}: goal {goals[i]} is not reachable from {starts[i]}", robots=[str(i)]
            )
    if horizon is None:
        rows, cols = passable.shape
        horizon = max(dists, default=0) + 2 * (rows + cols) + 4 * len(starts) + 16
    deadline = t_begin + time_limit
    if method == "cbs":
        from planner.cbs import solve_cbs

        paths, arrivals = solve_cbs(grid, starts, goals, heuristics, horizon, deadline)
        return MapfResult(
            paths, arrivals, time.perf_counter() - t_begin, method="cbs", order=[], attempts=1
        )
    if method != "pp":
        raise ValueError(f"unknown MAPF method {method!r}: expected 'pp' or 'cbs'")
    rng = np.random.default_rng(seed)
    order = sorted(range(len(starts)), key=lambda i: (-dists[i], i))
    tried: set[tuple[int, ...]] = set()
    attempts = 0
    last_failed: list[int] = []
    while True:
        attempts += 1
        tried.add(tuple(order))
        table = ReservationTable(grid.passable.size, horizon)
        planned: dict[int, TickPath] = {}
        failed = -1
        for agent in order:
            if time.perf_counter() > deadline:
                break
            path = search_leg(
                grid,
                table,
                agent=agent,
                start=starts[agent],
                goal=goals[agent],
                heuristic=heuristics[agent],
                max_expansions=200_000,
            )
            if path is None:
                failed = agent
                break
            table.reserve(agent, path)
            planned[agent] = path
        if len(planned) == len(starts):
            paths = [_unit_path(grid, planned[i]) for i in range(len(starts))]
            arrivals = [len(p) - 1 for p in paths]
            return MapfResult(
                paths,
                arrivals,
                time.perf_counter() - t_begin,
                method="pp",
                attempts=attempts,
                order=list(order),
            )
        if failed >= 0:
            last_failed = [failed]
        if time.perf_counter() > deadline:
            break
        if len(starts) <= 7 and len(tried) >= math.factorial(len(starts)):
            break  # every order failed
        if failed >= 0:
            # the failed agent first, the others keep their relative order
            nxt = [failed] + [a for a in order if a != failed]
            while tuple(nxt) in tried:
                nxt = [int(a) for a in rng.permutation(len(starts))]
            order = [int(a) for a in nxt]
    raise MapfUnsolvedError(
        f"no conflict-free plan for {len(starts)} agents within {time_limit:g} s by "
        "prioritized planning "
        f"({attempts} priority orders tried; last failure: agent(s) "
        f"{', '.join(map(str, last_failed)) or 'none'})",
        robots=[str(a) for a in last_failed],
    )


def _unit_path(grid: SpaceTimeGrid, path: TickPath) -> list[Cell]:
    # last arrival: the tick after which the agent never leaves its goal
    positions = path.positions(int(path.times[-1]) + 1)
    return [grid.rc(int(c)) for c in positions]


def independent_paths(
    passable: npt.NDArray[np.bool_],
    starts: Sequence[Cell],
    goals: Sequence[Cell],
    *,
    connectivity: int = 8,
) -> list[list[Cell]]:
    """Each agent's shortest path ignoring the others (the baseline the bench counts conflicts
    of).

    Raises
    ------
    MapfUnsolvedError
        When an agent cannot reach its goal.
    """
    passable = np.asarray(passable, dtype=bool)
    grid = SpaceTimeGrid(
        passable, move_ticks(passable, connectivity=connectivity, unit_diagonal=True)
    )
    out: list[list[Cell]] = []
    for i, (s, g) in enumerate(zip(starts, goals, strict=True)):
        h = grid.distances_to(g)
        horizon = int(h[grid.cell(s)]) + 2
        if h[grid.cell(s)] >= UNREACHABLE:
            raise MapfUnsolvedError(f"agent {i}: goal {g} not reachable", robots=[str(i)])
        path = search_leg(
            grid,
            ReservationTable(grid.passable.size, horizon),
            agent=i,
            start=s,
            goal=g,
            heuristic=h,
        )
        assert path is not None  # reachable and nothing reserved
        out.append(_unit_path(grid, path))
    return out
