"""Site robots with task chains and task-space preconditions, planned in space-time.

Each robot of a request has a goal cell or a task. A task expands into the chain of tasks assigned
to the same robot that are linked to it (``dependsOn``, hand-overs, ``TaskCompleted``), ordered by
those links; each task is a *leg*: a drive to a cell of its ``toZone`` (through its ``viaZone``),
then a dwell (service time, or a hand-over by an arm to this robot as recipient).

Preconditions (from the store, compiled in :class:`kg.hypergraph.TaskSpace`) become *time
functions* over the plans of the robots planned before:

- ``PathwayClearedBy``: holds from the tick after the clearing robot was last in the pathway;
- ``ObjectAvailableAt``: holds from the end of the task that brings the object to the zone (always,
  when the object is already located there);
- ``TaskCompleted``: holds from the end of the task (a hand-over: when its dependencies are done
  and its recipient has arrived, plus the hand-over time);
- ``WorkspaceFree``: holds while no other mobile robot is in the zone (both ways: robots planned
  later keep out while the protected robot is inside).

A robot may occupy a cell of a gated zone at tick ``t`` only while the gate holds at ``t``; the
search (:mod:`planner.spacetime`) sees the gates as a per-cell group id and an open/closed table.
Robots are planned by priority: any order consistent with the precondition dependencies (the one
given first, then others), each against the reservations of those before it.
"""

from __future__ import annotations

__all__ = [
    "PlanOptions",
    "RobotPlan",
    "RobotPlanSet",
    "RobotSpec",
    "SiteProblem",
    "load_site_problem",
    "plan_site_robots",
]

import datetime as dt
import itertools
import logging
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from kg.grid import Cell as GridCell
from kg.grid import GridFrame
from kg.hypergraph import PreconditionInfo, TaskInfo, TaskSpace
from kg.store import Store
from kg.trajectory import RobotParams
from planner.errors import (
    MapfUnsolvedError,
    PlanInputError,
    PlanningError,
    UnsatisfiedPreconditionError,
)
from planner.footprint import inflate
from planner.plan import KnowledgeState, MapRef, Plan, TimedPath, Wait
from planner.spacetime import (
    FOREVER,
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
BoolGrid = npt.NDArray[np.bool_]

_SERVICE_KINDS = frozenset({"DeliverTask", "PickTask", "PlaceTask"})


@dataclass(frozen=True)
class RobotSpec:
    """One robot of a request (``robots.json``): a goal cell or a task IRI."""

    id: str
    start: Cell
    goal: Cell | None = None
    task: str | None = None
    speed: float = 1.0
    radius_m: float = 0.0


@dataclass(frozen=True)
class PlanOptions:
    """Tunable parameters of site planning."""

    service_s: float = 2.0  # dwell at the goal of a deliver / pick / place task
    handover_s: float = 10.0  # an arm's hand-over
    connectivity: int = 8
    time_limit: float = 30.0
    ticks_per_cell: int = 2  # the fastest robot crosses a cell in this many ticks
    max_orders: int = 24


@dataclass
class RobotPlan:
    id: str
    cells: list[Cell]
    times_s: list[float]
    waits: list[Wait]
    arrival_s: float
    ticks: list[Cell]  # the cell at every tick from 0 to arrival
    radius_cells: float
    task_windows: dict[str, tuple[float, float]] = field(default_factory=dict)

    def length_m(self, resolution: float) -> float:
        """The length of the path through the cell centres (m)."""
        return resolution * sum(
            math.dist(a, b) for a, b in itertools.pairwise(self.cells) if a != b
        )

    def timed_path(self, params: RobotParams, resolution: float) -> TimedPath:
        """This robot's part of the plan document."""
        return TimedPath(
            robot=self.id,
            params=params,
            cells=tuple(GridCell(*c) for c in self.cells),
            times=tuple(round(t, 3) for t in self.times_s),
            waits=tuple(self.waits),
            arrival=round(self.arrival_s, 3),
            length_m=round(self.length_m(resolution), 4),
        )


@dataclass
class RobotPlanSet:
    robots: list[RobotPlan]
    tick_s: float
    order: list[str]
    seconds: float
    task_times: dict[str, tuple[float, float]] = field(default_factory=dict)
    static: list[tuple[str, Cell, float]] = field(default_factory=list)  # arms: id, cell, radius

    @property
    def makespan(self) -> float:
        return max((r.arrival_s for r in self.robots), default=0.0)

    @property
    def sum_of_costs(self) -> float:
        return float(sum(r.arrival_s for r in self.robots))

    def plan(self, robot_id: str) -> RobotPlan:
        return next(r for r in self.robots if r.id == robot_id)

    def to_plan(
        self,
        *,
        frame: GridFrame,
        map_ref: MapRef,
        params: Mapping[str, RobotParams],
        knowledge: KnowledgeState | None = None,
    ) -> Plan:
        """The plan document; ``params`` gives every robot's kinematic limits."""
        return Plan(
            map=map_ref,
            frame=frame,
            knowledge=knowledge or KnowledgeState(),
            robots=tuple(r.timed_path(params[r.id], frame.resolution) for r in self.robots),
            makespan=round(self.makespan, 3),
            sum_of_costs=round(self.sum_of_costs, 3),
        )


@dataclass(frozen=True)
class SiteProblem:
    """What the store says a site is, compiled for planning."""

    passable: BoolGrid
    resolution: float
    speed_limit: npt.NDArray[np.float64]
    task_space: TaskSpace
    map_iri: str


def load_site_problem(store: Store, site: str, *, now: dt.datetime | None = None) -> SiteProblem:
    """Compile the site's map layers (blocked cells, speed limits) and its task space, with the
    facts current at ``now`` (default: the current UTC time).

    Raises
    ------
    StoreError
        When the store holds no usable grid map for ``site`` or malformed data.
    """
    from kg.compile import compile_site
    from kg.hypergraph import compile_task_space, load_hypergraph
    from kg.regions import load_regions

    layers = compile_site(store, site, now=now)
    regions = load_regions(store, layers.map_iri, shape=layers.shape, res=layers.resolution)
    space = compile_task_space(load_hypergraph(store, now=now), regions)
    return SiteProblem(
        passable=~layers.blocked,
        resolution=layers.resolution,
        speed_limit=layers.speed_limit,
        task_space=space,
        map_iri=layers.map_iri,
    )


# -- itineraries -----------------------------------------------------------------------------------


@dataclass
class _Leg:
    task: TaskInfo | None
    goal: Cell
    via: list[Cell] = field(default_factory=list)
    dwell_s: float = 0.0
    handover: TaskInfo | None = None  # an arm's task this robot receives from after arriving
    gates: list[PreconditionInfo] = field(default_factory=list)
    last: bool = False


@dataclass
class _Robot:
    spec: RobotSpec
    iri: str | None
    index: int
    radius_cells: float
    grid: SpaceTimeGrid
    legs: list[_Leg] = field(default_factory=list)
    tasks: list[TaskInfo] = field(default_factory=list)


@dataclass
class _Gate:
    """A gate of one leg: cells it closes, open per tick, and what it stands for."""

    mask: BoolGrid
    open: npt.NDArray[np.uint8]
    reason: str
    precondition: str | None = None
    robot: str | None = None
    task: str | None = None


class _Context:
    """What the planning of one priority order knows so far."""

    def __init__(self, horizon: int) -> None:
        self.horizon = horizon
        self.positions: dict[str, npt.NDArray[np.int32]] = {}  # robot id -> cell per tick
        self.task_end: dict[str, int] = {}  # task IRI -> tick it completed
        self.task_window: dict[str, tuple[int, int, str]] = {}  # task -> (enter, leave, robot)
        self.robot_end: dict[str, int] = {}  # robot id -> tick its plan ends


def _robot_iri(spec: RobotSpec, space: TaskSpace | None) -> str | None:
    if space is None:
        return None
    for iri, info in space.robots.items():
        if spec.id in (info.robot_id, iri):
            return iri
    return None


def _task_chain(task_iri: str, robot_iri: str | None, space: TaskSpace) -> list[TaskInfo]:
    """The tasks of the same robot linked to ``task_iri``, in dependency order."""
    if task_iri not in space.tasks:
        raise PlanInputError(f"task {task_iri} is not in the store")
    first = space.tasks[task_iri]
    owner = robot_iri or next(iter(first.assigned_to), None)
    if owner is None:
        raise PlanInputError(f"task {task_iri} is assigned to no robot")
    mine = {t.iri: t for t in space.tasks.values() if owner in t.assigned_to}
    if task_iri not in mine:
        raise PlanInputError(f"task {task_iri} is not assigned to robot {owner}")
    before = _task_order_edges(space)
    # the connected part (over all tasks, so links through an arm's task count) holding task_iri
    adj: dict[str, set[str]] = {t: set() for t in space.tasks}
    for a, b in before:
        adj.setdefault(a, set()).add(b)
        adj.setdefault(b, set()).add(a)
    seen = {task_iri}
    todo = [task_iri]
    while todo:
        x = todo.pop()
        for y in adj.get(x, ()):
            if y not in seen:
                seen.add(y)
                todo.append(y)
    chain = [mine[t] for t in sorted(seen) if t in mine]
    return _toposort_tasks(chain, before)


def _task_order_edges(space: TaskSpace) -> set[tuple[str, str]]:
    """``(a, b)``: task ``a`` must end before task ``b`` starts (or may enter its gate)."""
    edges: set[tuple[str, str]] = set()
    for t in space.tasks.values():
        for d in t.depends_on:
            edges.add((d, t.iri))
        for p in t.preconditions:
            for r in _precondition_prerequisites(space.preconditions.get(p), space):
                edges.add((r, t.iri))
    for pre in space.preconditions.values():
        for target in pre.applies_to:
            if target in space.tasks:
                for r in _precondition_prerequisites(pre, space):
                    edges.add((r, target))
    return {(a, b) for a, b in edges if a != b and a in space.tasks and b in space.tasks}


def _precondition_prerequisites(p: PreconditionInfo | None, space: TaskSpace) -> list[str]:
    if p is None:
        return []
    if p.kind == "TaskCompleted":
        return list(p.requires_task)
    if p.kind == "ObjectAvailableAt":
        return [
            t.iri
            for t in space.tasks.values()
            if set(t.handles) & set(p.requires_object) and t.to_zone in p.at_zone
        ]
    return []


def _toposort_tasks(tasks: list[TaskInfo], before: set[tuple[str, str]]) -> list[TaskInfo]:
    # order within the robot: direct edges, and edges through other robots' (arms') tasks
    closure: dict[str, set[str]] = {}
    for a, b in before:
        closure.setdefault(a, set()).add(b)
    reach: dict[str, set[str]] = {}

    def successors(x: str) -> set[str]:
        if x in reach:
            return reach[x]
        reach[x] = set()
        out: set[str] = set()
        for y in closure.get(x, ()):
            out.add(y)
            out |= successors(y)
        reach[x] = out
        return out

    order: list[TaskInfo] = []
    remaining = sorted(tasks, key=lambda t: t.iri)
    while remaining:
        ready = [
            t
            for t in remaining
            if not any(t.iri in successors(o.iri) for o in remaining if o is not t)
        ]
        if not ready:
            raise UnsatisfiedPreconditionError(
                "the tasks " + ", ".join(t.iri for t in remaining) + " wait for each other",
                precondition=None,
            )
        order.append(ready[0])
        remaining.remove(ready[0])
    return order


# -- the planner ----------------------------------------------------------------------------------


def plan_site_robots(
    passable: BoolGrid,
    robots: Sequence[RobotSpec],
    *,
    resolution: float = 1.0,
    task_space: TaskSpace | None = None,
    speed_limit: npt.NDArray[np.float64] | None = None,
    options: PlanOptions | None = None,
) -> RobotPlanSet:
    """Plan ``robots`` on the grid with their tasks and the store's preconditions.

    Parameters
    ----------
    passable
        ``(rows, cols)`` cells a robot may be on.
    robots
        The request.
    resolution
        Cell size in metres.
    task_space
        Tasks, preconditions, zones and arms compiled from the store (needed for tasks).
    speed_limit
        ``(rows, cols)`` m/s (``inf`` where none).
    options
        Service times, tick size, limits.

    Raises
    ------
    UnsatisfiedPreconditionError
        When a precondition can never hold (names it and the robots involved).
    PlanningError
        When a start, goal or task is unusable, or no conflict-free plan is found within the
        limits (:class:`planner.mapf.MapfUnsolvedError` naming the robots).
    """
    warm_up()
    t_begin = time.perf_counter()
    opts = options or PlanOptions()
    passable = np.asarray(passable, dtype=bool)
    if not robots:
        raise PlanInputError("no robots to plan")
    ids = [r.id for r in robots]
    if len(set(ids)) != len(ids):
        raise PlanInputError(f"robot ids repeat: {ids}")
    vmax = max(r.speed for r in robots)
    tick_s = resolution / (vmax * opts.ticks_per_cell)
    specs: list[_Robot] = []
    clear: dict[float, BoolGrid] = {}
    for i, spec in enumerate(robots):
        _check_cell(passable, spec.start, f"robot {spec.id}: start")
        if spec.goal is not None:
            _check_cell(passable, spec.goal, f"robot {spec.id}: goal")
        if spec.goal is None and spec.task is None:
            raise PlanInputError(f"robot {spec.id}: neither a goal nor a task")
        # Where the robot's centre may be: no part of its footprint over a blocked cell. Its
        # start stays usable (a robot parked tight must be able to leave).
        if spec.radius_m not in clear:
            clear[spec.radius_m] = ~inflate(~passable, spec.radius_m, resolution)
        free = clear[spec.radius_m].copy()
        free[spec.start] = True
        if spec.goal is not None and not free[spec.goal]:
            raise PlanInputError(
                f"robot {spec.id}: goal {list(spec.goal)} is too close to a blocked cell for its "
                f"footprint ({spec.radius_m:g} m)"
            )
        ticks = move_ticks(
            free,
            connectivity=opts.connectivity,
            speed=spec.speed,
            resolution=resolution,
            tick=tick_s,
            speed_limit=speed_limit,
        )
        specs.append(
            _Robot(
                spec,
                _robot_iri(spec, task_space),
                i,
                spec.radius_m / resolution,
                SpaceTimeGrid(free, ticks),
            )
        )
    _check_separation(specs, "start", [r.spec.start for r in specs])
    if all(r.spec.goal is not None for r in specs):
        _check_separation(specs, "goal", [r.spec.goal for r in specs if r.spec.goal is not None])
    arms = _static_arms(task_space, passable, resolution, {r.iri for r in specs})
    final_goals: list[Cell] = []
    for r in specs:
        _build_itinerary(r, task_space, r.grid.passable, arms, final_goals, opts)
    must_precede = _robot_precedence(specs, task_space)
    horizon = _horizon(specs, tick_s, opts)
    orders = _orders(specs, must_precede, opts.max_orders)
    deadline = t_begin + opts.time_limit
    last_error: PlanningError | None = None
    for attempt, order in enumerate(orders, 1):
        if time.perf_counter() > deadline:
            break
        try:
            result = _plan_order(order, specs, arms, task_space, horizon, tick_s, opts, deadline)
        except UnsatisfiedPreconditionError:
            raise
        except MapfUnsolvedError as exc:
            last_error = exc
            logger.info("order %s failed (%s); trying another", [r.spec.id for r in order], exc)
            continue
        result.seconds = time.perf_counter() - t_begin
        logger.info("planned %d robots in %.3f s (order %d)", len(specs), result.seconds, attempt)
        return result
    if last_error is not None:
        raise last_error
    raise MapfUnsolvedError(f"no plan within {opts.time_limit:g} s", robots=ids)


def _check_cell(passable: BoolGrid, cell: Cell, what: str) -> None:
    r, c = cell
    if not (0 <= r < passable.shape[0] and 0 <= c < passable.shape[1]):
        raise PlanInputError(
            f"{what} {list(cell)} is off the {passable.shape[0]}x{passable.shape[1]} map"
        )
    if not passable[r, c]:
        raise PlanInputError(f"{what} {list(cell)} is a blocked cell")


def _check_separation(robots: list[_Robot], what: str, cells: list[Cell]) -> None:
    for i, j in itertools.combinations(range(len(robots)), 2):
        sep = robots[i].radius_cells + robots[j].radius_cells
        d = math.dist(cells[i], cells[j])
        if d < max(sep, 1e-9) - 1e-9 or cells[i] == cells[j]:
            a, b = robots[i].spec.id, robots[j].spec.id
            need = f"their footprints need {sep:.2f}" if sep > 1e-9 else "they cannot share a cell"
            raise PlanInputError(
                f"robots {a} and {b}: their {what} cells {list(cells[i])} and {list(cells[j])} "
                f"are {d:.2f} cells apart, {need}"
            )


def _static_arms(
    space: TaskSpace | None, passable: BoolGrid, resolution: float, mobile: set[str | None]
) -> list[tuple[str, Cell, float]]:
    out: list[tuple[str, Cell, float]] = []
    if space is None:
        return out
    for iri, info in sorted(space.robots.items()):
        if not info.is_arm or info.start is None or iri in mobile:
            continue
        r, c = info.start
        if 0 <= r < passable.shape[0] and 0 <= c < passable.shape[1]:
            out.append((info.robot_id, (r, c), (info.radius_m or 0.0) / resolution))
    return out


def _zone_cells(space: TaskSpace, zone: str, passable: BoolGrid) -> BoolGrid:
    mask = space.zone_mask(zone)
    if mask.shape != passable.shape:
        raise PlanningError(f"zone {zone} has no cells on this map (compile the task space)")
    return mask & passable


def _zone_goal(
    robot: _Robot,
    zone: str,
    space: TaskSpace,
    passable: BoolGrid,
    arms: list[tuple[str, Cell, float]],
    avoid: list[Cell],
    *,
    final: bool,
) -> Cell:
    """A cell of ``zone`` to drive to: the robot's start when it lies there (home), else next to
    an arm in the zone (hand-overs), else the free cell nearest the zone's centre."""
    cells = _zone_cells(space, zone, passable)
    if not cells.any():
        raise PlanningError(f"zone {space.label(zone)} ({zone}) has no free cell")
    rr, cc = np.nonzero(cells)
    keep = np.ones(len(rr), dtype=bool)
    for _aid, (ar, ac), arad in arms:
        sep = arad + robot.radius_cells
        keep &= (rr - ar) ** 2 + (cc - ac) ** 2 >= sep * sep
    if final:
        for gr, gc in avoid:
            sep = max(1.0, 2 * robot.radius_cells)
            keep &= (rr - gr) ** 2 + (cc - gc) ** 2 >= sep * sep
    rr, cc = rr[keep], cc[keep]
    if len(rr) == 0:
        raise PlanningError(f"zone {space.label(zone)} ({zone}) has no cell free of arms")
    sr, sc = robot.spec.start
    if cells[sr, sc] and (not final or (sr, sc) not in avoid):
        return (sr, sc)
    arm_here = [
        (ar, ac) for _a, (ar, ac), _r in arms if cells[ar, ac] or space.zone_mask(zone)[ar, ac]
    ]
    if arm_here:
        ar, ac = arm_here[0]
        d2 = (rr - ar) ** 2 + (cc - ac) ** 2
        # nearest to the arm; among those the one nearest the robot's start (its approach side)
        best = np.lexsort(((rr - sr) ** 2 + (cc - sc) ** 2, d2))[0]
    else:
        mr, mc = float(np.mean(rr)), float(np.mean(cc))
        best = int(np.argmin((rr - mr) ** 2 + (cc - mc) ** 2))
    return (int(rr[best]), int(cc[best]))


def _build_itinerary(
    robot: _Robot,
    space: TaskSpace | None,
    passable: BoolGrid,
    arms: list[tuple[str, Cell, float]],
    final_goals: list[Cell],
    opts: PlanOptions,
) -> None:
    spec = robot.spec
    if spec.task is None:
        assert spec.goal is not None
        robot.legs = [_Leg(None, spec.goal, last=True, gates=_robot_gates(robot, space))]
        final_goals.append(spec.goal)
        return
    if space is None:
        raise PlanInputError(f"robot {spec.id}: a task needs the store's task space (--site)")
    chain = _task_chain(spec.task, robot.iri, space)
    robot.tasks = chain
    legs: list[_Leg] = []
    for k, task in enumerate(chain):
        last = k == len(chain) - 1
        if task.to_zone is None:
            goal = spec.start  # e.g. clearing a pathway with nowhere named: back to the start
        else:
            goal = _zone_goal(robot, task.to_zone, space, passable, arms, final_goals, final=last)
        handover = next(
            (
                h
                for h in space.tasks.values()
                if task.iri in h.depends_on and robot.iri in h.recipient
            ),
            None,
        )
        dwell = opts.service_s if task.kind in _SERVICE_KINDS and not last else 0.0
        gates = _robot_gates(robot, space) + [
            space.preconditions[p]
            for p in sorted(
                set(task.preconditions)
                | {q.iri for q in space.preconditions.values() if task.iri in q.applies_to}
            )
            if p in space.preconditions
        ]
        legs.append(_Leg(task, goal, dwell_s=dwell, handover=handover, gates=gates, last=last))
        if task.via_zones:
            legs[-1].via = _via_cells(robot, task.via_zones, space, passable, legs, goal)
    robot.legs = legs
    final_goals.append(legs[-1].goal)


def _robot_gates(robot: _Robot, space: TaskSpace | None) -> list[PreconditionInfo]:
    if space is None or robot.iri is None:
        return []
    return [p for p in space.preconditions.values() if robot.iri in p.applies_to]


def _via_cells(
    robot: _Robot,
    via: Sequence[str],
    space: TaskSpace,
    passable: BoolGrid,
    legs: list[_Leg],
    goal: Cell,
) -> list[Cell]:
    """Waypoints that make the route cross the via zone: the zone's cell nearest the leg's start
    (where the robot enters, so that a gate on the zone makes it wait there rather than take
    another way) and its cell nearest the goal (where it leaves)."""
    src = legs[-2].goal if len(legs) > 1 else robot.spec.start
    mask = np.zeros(passable.shape, dtype=bool)
    for z in via:
        mask |= _zone_cells(space, z, passable)
    if not mask.any():
        return []
    out: list[Cell] = []
    for anchor in (src, goal):
        d = robot.grid.distances_to(anchor).reshape(passable.shape).astype(np.int64)
        d = np.where(mask, d, np.int64(UNREACHABLE) * 4)
        k = int(np.argmin(d))
        if d.flat[k] >= UNREACHABLE:
            raise PlanningError(
                f"robot {robot.spec.id}: the via zone {', '.join(via)} cannot be reached"
            )
        cell = (k // passable.shape[1], k % passable.shape[1])
        if cell not in out and cell not in (src, goal):
            out.append(cell)
    return out


def _robot_precedence(robots: list[_Robot], space: TaskSpace | None) -> set[tuple[int, int]]:
    """``(a, b)``: robot ``a`` must be planned before robot ``b``."""
    out: set[tuple[int, int]] = set()
    if space is None:
        return out
    owner: dict[str, int] = {}
    for r in robots:
        for t in r.tasks:
            owner[t.iri] = r.index
    by_iri = {r.iri: r.index for r in robots if r.iri}

    def task_owners(task: str, seen: set[str]) -> set[int]:
        if task in owner:
            return {owner[task]}
        if task in seen or task not in space.tasks:
            return set()
        seen.add(task)
        found: set[int] = set()
        for d in space.tasks[task].depends_on:
            found |= task_owners(d, seen)
        info = space.tasks[task]
        if not found and not (info.from_zone or info.to_zone):
            found = {by_iri[r] for r in info.assigned_to if r in by_iri}
        return found

    for r in robots:
        for leg in r.legs:
            for p in leg.gates:
                if p.kind == "PathwayClearedBy":
                    for c in p.cleared_by:
                        if c in by_iri:
                            out.add((by_iri[c], r.index))
                for needed in _precondition_prerequisites(p, space):
                    for o in task_owners(needed, set()):
                        out.add((o, r.index))
            if leg.task is not None:
                for d in leg.task.depends_on:
                    for o in task_owners(d, set()):
                        out.add((o, r.index))
    return {(a, b) for a, b in out if a != b}


def _orders(robots: list[_Robot], precede: set[tuple[int, int]], limit: int) -> list[list[_Robot]]:
    """Priority orders that respect ``precede``: the request's own order first."""
    n = len(robots)
    out: list[list[_Robot]] = []
    perms: itertools.permutations[tuple[int, ...]] | list[tuple[int, ...]]
    if n <= 7:
        perms = itertools.permutations(range(n))
    else:
        rng = np.random.default_rng(0)
        perms = [tuple(range(n))] + [
            tuple(int(x) for x in rng.permutation(n)) for _ in range(limit * 4)
        ]
    for perm in perms:
        pos = {r: k for k, r in enumerate(perm)}
        if all(pos[a] < pos[b] for a, b in precede):
            out.append([robots[i] for i in perm])
            if len(out) >= limit:
                break
    if not out:
        names = sorted(
            {robots[a].spec.id for a, _ in precede} | {robots[b].spec.id for _, b in precede}
        )
        raise UnsatisfiedPreconditionError(
            f"the preconditions make robots {', '.join(names)} wait for each other in a cycle",
            robots=names,
        )
    return out


def _horizon(robots: list[_Robot], tick_s: float, opts: PlanOptions) -> int:
    total = 0
    for r in robots:
        here = r.spec.start
        for leg in r.legs:
            for target in [*leg.via, leg.goal]:
                d = int(r.grid.distances_to(target)[r.grid.cell(here)])
                if d >= UNREACHABLE:
                    raise PlanningError(
                        f"robot {r.spec.id}: {list(target)} cannot be reached from {list(here)}"
                    )
                total += d
                here = target
            total += math.ceil((leg.dwell_s + opts.handover_s) / tick_s)
    return 2 * total + 400


def _plan_order(
    order: list[_Robot],
    robots: list[_Robot],
    arms: list[tuple[str, Cell, float]],
    space: TaskSpace | None,
    horizon: int,
    tick_s: float,
    opts: PlanOptions,
    deadline: float,
) -> RobotPlanSet:
    passable = robots[0].grid.passable
    rows, cols = passable.shape
    table = ReservationTable(rows * cols, horizon)
    ctx = _Context(horizon)
    for k, (aid, cell, rad) in enumerate(arms):
        path = TickPath(np.array([cell[0] * cols + cell[1]], np.int32), np.array([0], np.int32))
        table.reserve(len(robots) + k, path, radius=max(rad, 1e-6))
        ctx.positions[aid] = np.full(horizon, cell[0] * cols + cell[1], dtype=np.int32)
    ids_by_agent = {r.index: r.spec.id for r in robots}
    ids_by_agent.update({len(robots) + k: a[0] for k, a in enumerate(arms)})
    plans: dict[str, RobotPlan] = {}
    task_times: dict[str, tuple[float, float]] = {}
    for robot in order:
        if time.perf_counter() > deadline:
            raise MapfUnsolvedError("time limit reached", robots=[robot.spec.id])
        plan = _plan_robot(robot, robots, table, ctx, space, tick_s, opts, ids_by_agent)
        plans[robot.spec.id] = plan
        positions = np.array([r * cols + c for r, c in plan.ticks], dtype=np.int32)
        full = np.empty(horizon, dtype=np.int32)
        full[: len(positions)] = positions
        full[len(positions) :] = positions[-1]
        ctx.positions[robot.spec.id] = full
        ctx.robot_end[robot.spec.id] = len(positions) - 1
        path = TickPath(positions, np.arange(len(positions), dtype=np.int32))
        table.reserve(robot.index, path, radius=robot.radius_cells)
        task_times.update(plan.task_windows)
    for task, end in ctx.task_end.items():
        if task not in task_times:
            task_times[task] = (end * tick_s, end * tick_s)
    return RobotPlanSet(
        robots=[plans[r.spec.id] for r in robots],
        tick_s=tick_s,
        order=[r.spec.id for r in order],
        seconds=0.0,
        task_times=task_times,
        static=list(arms),
    )


def _arm_task_end(task: TaskInfo, ctx: _Context, tick_s: float, opts: PlanOptions) -> int | None:
    """When an arm's task ends, if all it depends on is known."""
    if task.iri in ctx.task_end:
        return ctx.task_end[task.iri]
    starts = [0]
    for d in task.depends_on:
        if d not in ctx.task_end:
            return None
        starts.append(ctx.task_end[d])
    end = max(starts) + math.ceil(opts.handover_s / tick_s)
    ctx.task_end[task.iri] = end
    return end


def _task_end(
    task_iri: str, ctx: _Context, space: TaskSpace, tick_s: float, opts: PlanOptions
) -> int | None:
    if task_iri in ctx.task_end:
        return ctx.task_end[task_iri]
    t = space.tasks.get(task_iri)
    if t is None:
        return None
    if any(space.robots.get(r) is not None and space.robots[r].is_arm for r in t.assigned_to):
        return _arm_task_end(t, ctx, tick_s, opts)
    # a task nobody's chain carries out (e.g. "until amr1 is done" from a supervisor's text):
    # done when its robot's whole plan is
    ends = [
        ctx.robot_end[space.robots[r].robot_id]
        for r in t.assigned_to
        if r in space.robots and space.robots[r].robot_id in ctx.robot_end
    ]
    return max(ends) if ends else None


def _gate_for(
    p: PreconditionInfo,
    robot: _Robot,
    ctx: _Context,
    space: TaskSpace,
    robots: list[_Robot],
    tick_s: float,
    opts: PlanOptions,
) -> _Gate | None:
    passable = robot.grid.passable
    mask = np.zeros(passable.shape, dtype=bool)
    for z in p.gates:
        mask |= space.zone_mask(z)
    if not mask.any():
        logger.warning("precondition %s gates no cells on this map; ignored", p.iri)
        return None
    sr, sc = robot.spec.start
    if mask[sr, sc]:
        logger.warning(
            "robot %s starts inside the zone gated by %s; gate ignored", robot.spec.id, p.iri
        )
        return None
    horizon = ctx.horizon
    what = f"precondition {p.iri} ({p.label})"
    flat = mask.ravel()
    if p.kind == "PathwayClearedBy":
        last = -1
        for c in p.cleared_by:
            info = space.robots.get(c)
            rid = info.robot_id if info else c
            pos = ctx.positions.get(rid)
            if pos is None:
                start = info.start if info else None
                if start is not None and mask[start]:
                    raise UnsatisfiedPreconditionError(
                        f"{what} can never hold: {rid} is in the pathway and is not planned",
                        precondition=p.iri,
                        robots=[rid, robot.spec.id],
                    )
                continue
            inside = np.nonzero(flat[pos])[0]
            if inside.size:
                if inside.max() >= horizon - 1 or flat[pos[-1]]:
                    raise UnsatisfiedPreconditionError(
                        f"{what} can never hold: {rid} ends its plan inside the pathway",
                        precondition=p.iri,
                        robots=[rid, robot.spec.id],
                    )
                last = max(last, int(inside.max()))
        opened = np.zeros(horizon, dtype=np.uint8)
        opened[last + 1 :] = 1
        return _Gate(mask, opened, what, precondition=p.iri)
    if p.kind == "ObjectAvailableAt":
        t_avail = 0
        for o in p.requires_object:
            obj = space.objects.get(o)
            if obj is not None and set(obj.located_in) & set(p.at_zone):
                continue
            ends = [
                _task_end(t, ctx, space, tick_s, opts)
                for t in _precondition_prerequisites(p, space)
            ]
            known = [e for e in ends if e is not None]
            if not known:
                raise UnsatisfiedPreconditionError(
                    f"{what} can never hold: no planned task brings {space.label(o)} to "
                    f"{', '.join(space.label(z) for z in p.at_zone) or 'its zone'}",
                    precondition=p.iri,
                    robots=[robot.spec.id],
                )
            t_avail = max(t_avail, min(known))
        opened = np.zeros(horizon, dtype=np.uint8)
        opened[t_avail:] = 1
        return _Gate(mask, opened, what, precondition=p.iri)
    if p.kind == "TaskCompleted":
        t_done = 0
        for t in p.requires_task:
            end = _task_end(t, ctx, space, tick_s, opts)
            if end is None:
                raise UnsatisfiedPreconditionError(
                    f"{what} can never hold: task {t} is not planned before {robot.spec.id} "
                    "needs it",
                    precondition=p.iri,
                    robots=[robot.spec.id],
                )
            t_done = max(t_done, end)
        opened = np.zeros(horizon, dtype=np.uint8)
        opened[t_done:] = 1
        return _Gate(mask, opened, what, precondition=p.iri)
    if p.kind == "WorkspaceFree":
        busy = np.zeros(horizon, dtype=bool)
        for other in robots:
            pos = ctx.positions.get(other.spec.id)
            if other is robot or pos is None:
                continue
            busy |= flat[pos]
        return _Gate(mask, (~busy).astype(np.uint8), what, precondition=p.iri)
    logger.warning("precondition %s of unknown kind %s ignored", p.iri, p.kind)
    return None


def _protections(
    robot: _Robot, robots: list[_Robot], ctx: _Context, space: TaskSpace | None
) -> list[_Gate]:
    """WorkspaceFree of robots planned before: keep out while they are inside during the task."""
    out: list[_Gate] = []
    if space is None:
        return out
    for other in robots:
        if other is robot or other.spec.id not in ctx.positions:
            continue
        for leg in other.legs:
            for p in leg.gates:
                if p.kind != "WorkspaceFree" or leg.task is None:
                    continue
                window = ctx.task_window.get(leg.task.iri)
                if window is None:
                    continue
                mask = np.zeros(robot.grid.passable.shape, dtype=bool)
                for z in p.gates:
                    mask |= space.zone_mask(z)
                pos = ctx.positions[other.spec.id]
                inside = mask.ravel()[pos]
                t0, t1, _ = window
                closed = np.zeros(ctx.horizon, dtype=bool)
                closed[t0 : t1 + 1] = inside[t0 : t1 + 1]
                out.append(
                    _Gate(
                        mask,
                        (~closed).astype(np.uint8),
                        f"precondition {p.iri} ({p.label}): {other.spec.id} needs the zone",
                        precondition=p.iri,
                        robot=other.spec.id,
                    )
                )
    return out


def _compile_gates(
    gates: list[_Gate], n_cells: int, horizon: int
) -> tuple[npt.NDArray[np.int32], npt.NDArray[np.uint8]]:
    """Per-cell group ids and the open table of each group (the AND of its gates)."""
    if not gates:
        return np.full(n_cells, -1, dtype=np.int32), np.ones((1, 1), dtype=np.uint8)
    bits = np.zeros(n_cells, dtype=np.int64)
    for k, g in enumerate(gates):
        bits[g.mask.ravel()] |= np.int64(1) << k
    keys, inverse = np.unique(bits, return_inverse=True)
    group = np.full(n_cells, -1, dtype=np.int32)
    table = np.ones((len(keys), horizon), dtype=np.uint8)
    for gi, key in enumerate(keys):
        if key == 0:
            continue
        for k, g in enumerate(gates):
            if key >> k & 1:
                table[gi] &= g.open[:horizon]
    group[bits != 0] = inverse[bits != 0].astype(np.int32)
    return group, table


def _plan_robot(
    robot: _Robot,
    robots: list[_Robot],
    table: ReservationTable,
    ctx: _Context,
    space: TaskSpace | None,
    tick_s: float,
    opts: PlanOptions,
    ids_by_agent: dict[int, str],
) -> RobotPlan:
    grid = robot.grid
    rows, cols = grid.shape
    n = rows * cols
    horizon = ctx.horizon
    here = robot.spec.start
    t = 0
    states: list[tuple[int, int]] = [(grid.cell(here), 0)]
    waits: list[Wait] = []
    windows: dict[str, tuple[float, float]] = {}
    protections = _protections(robot, robots, ctx, space)
    for leg in robot.legs:
        gates = list(protections)
        if space is not None:
            for p in leg.gates:
                g = _gate_for(p, robot, ctx, space, robots, tick_s, opts)
                if g is not None:
                    gates.append(g)
        hold_until = t
        hold_task: str | None = None
        if leg.task is not None and space is not None:
            for d in leg.task.depends_on:
                end = _task_end(d, ctx, space, tick_s, opts)
                if end is None and not any(d == x.iri for x in robot.tasks):
                    raise UnsatisfiedPreconditionError(
                        f"task {leg.task.iri} depends on {d}, which no planned robot carries out",
                        robots=[robot.spec.id],
                    )
                if end is not None and end > hold_until:
                    hold_until, hold_task = end, d
        if hold_until > t:
            hold_mask = np.ones((rows, cols), dtype=bool)
            hold_mask[here] = False
            opened = np.zeros(horizon, dtype=np.uint8)
            opened[hold_until:] = 1
            label = space.label(hold_task) if space is not None and hold_task else ""
            gates.append(
                _Gate(
                    hold_mask,
                    opened,
                    f"task {hold_task} ({label}) not completed",
                    task=hold_task,
                )
            )
        group, open_table = _compile_gates(gates, n, horizon)
        min_arrival = 0
        dwell = FOREVER if leg.last else math.ceil(leg.dwell_s / tick_s)
        if leg.handover is not None and space is not None:
            others = [
                _task_end(d, ctx, space, tick_s, opts)
                for d in leg.handover.depends_on
                if leg.task is None or d != leg.task.iri
            ]
            known = [e for e in others if e is not None]
            min_arrival = max(known, default=0)
            if not leg.last:
                dwell = max(dwell, math.ceil(opts.handover_s / tick_s))
        t_leg_start = t
        # a hold (dependencies not done) is a first sub-leg that must stay put until it ends
        targets = ([here] if hold_until > t else []) + [*leg.via, leg.goal]
        leg_states: list[tuple[int, int]] = [(grid.cell(here), t)]
        for k, target in enumerate(targets):
            is_goal = k == len(targets) - 1
            earliest = min_arrival if is_goal else 0
            if k == 0 and hold_until > t:
                earliest = hold_until
            grp = int(group[grid.cell(target)])
            if grp >= 0:
                # the target cannot be reached before its gate opens: a sharper bound for A*
                row = open_table[grp, min(t, open_table.shape[1] - 1) :]
                if row.any():
                    earliest = max(earliest, t + int(np.argmax(row > 0)))
            path = search_leg(
                grid,
                table,
                agent=robot.index,
                start=here,
                goal=target,
                t_start=t,
                min_arrival=earliest,
                dwell=dwell if is_goal else 0,
                radius=robot.radius_cells,
                gate_group=group,
                gate_open=open_table,
            )
            if path is None:
                raise _explain_failure(
                    robot,
                    leg,
                    here,
                    target,
                    t,
                    gates,
                    table,
                    ids_by_agent,
                    MapfUnsolvedError,
                    tick_s,
                )
            seg = list(zip(path.cells.tolist(), path.times.tolist(), strict=True))
            leg_states.extend(seg[1:])
            here = grid.rc(seg[-1][0])
            t = seg[-1][1]
        waits.extend(_waits(leg_states, robot, gates, ctx, tick_s, grid))
        states.extend(leg_states[1:])
        arrival = t
        if leg.task is not None:
            ctx.task_window[leg.task.iri] = (t_leg_start, arrival, robot.spec.id)
        if dwell > 0 and not leg.last:
            reason, task_ref = _dwell_reason(leg, space)
            waits.append(
                Wait(
                    at=here,
                    start=arrival * tick_s,
                    end=(arrival + dwell) * tick_s,
                    reason=reason,
                    task=task_ref,
                )
            )
            t = arrival + dwell
            states.append((grid.cell(here), t))
        if leg.task is not None:
            ctx.task_end[leg.task.iri] = t
            windows[leg.task.iri] = (t_leg_start * tick_s, t * tick_s)
            if leg.handover is not None:
                ctx.task_end[leg.handover.iri] = t
                windows[leg.handover.iri] = ((t - dwell) * tick_s, t * tick_s)
        if leg.task is not None:
            ctx.task_window[leg.task.iri] = (t_leg_start, t, robot.spec.id)
    ticks = _per_tick(states, grid)
    cells, times = _collapse(states, grid, tick_s)
    return RobotPlan(
        id=robot.spec.id,
        cells=cells,
        times_s=times,
        waits=_merge_waits(waits),
        arrival_s=_arrival(states, tick_s),
        ticks=ticks,
        radius_cells=robot.radius_cells,
        task_windows=windows,
    )


def _dwell_reason(leg: _Leg, space: TaskSpace | None) -> tuple[str, str | None]:
    if leg.handover is not None:
        arm = ", ".join(
            space.robots[r].robot_id if space and r in space.robots else r
            for r in leg.handover.assigned_to
        )
        return (
            f"task {leg.handover.iri} ({leg.handover.label}): hand-over by {arm}",
            leg.handover.iri,
        )
    assert leg.task is not None
    return f"task {leg.task.iri} ({leg.task.label}): service at the goal", leg.task.iri


def _per_tick(states: list[tuple[int, int]], grid: SpaceTimeGrid) -> list[Cell]:
    out: list[Cell] = []
    for i, (cell, t) in enumerate(states):
        nxt = states[i + 1][1] if i + 1 < len(states) else t + 1
        out.extend([grid.rc(cell)] * (nxt - t))
    return out


def _collapse(
    states: list[tuple[int, int]], grid: SpaceTimeGrid, tick_s: float
) -> tuple[list[Cell], list[float]]:
    cells: list[Cell] = []
    times: list[float] = []
    for cell, t in states:
        rc = grid.rc(cell)
        if cells and cells[-1] == rc:
            continue
        cells.append(rc)
        times.append(t * tick_s)
    return cells, times


def _arrival(states: list[tuple[int, int]], tick_s: float) -> float:
    last_cell = states[-1][0]
    k = len(states) - 1
    while k > 0 and states[k - 1][0] == last_cell:
        k -= 1
    return states[k][1] * tick_s


def _waits(
    seg: list[tuple[int, int]],
    robot: _Robot,
    gates: list[_Gate],
    ctx: _Context,
    tick_s: float,
    grid: SpaceTimeGrid,
) -> list[Wait]:
    """The waits of one searched segment, each with its reason."""
    out: list[Wait] = []
    i = 0
    while i < len(seg) - 1:
        if seg[i + 1][0] != seg[i][0]:
            i += 1
            continue
        j = i
        while j < len(seg) - 1 and seg[j + 1][0] == seg[i][0]:
            j += 1
        cell, t0 = seg[i]
        t1 = seg[j][1]
        if j == len(seg) - 1:
            break  # waiting at the goal of the segment: part of the arrival, not a wait
        out.append(_wait_reason(cell, t0, t1, seg[j + 1 :], robot, gates, ctx, tick_s, grid))
        i = j
    return out


def _wait_reason(
    cell: int,
    t0: int,
    t1: int,
    rest: list[tuple[int, int]],
    robot: _Robot,
    gates: list[_Gate],
    ctx: _Context,
    tick_s: float,
    grid: SpaceTimeGrid,
) -> Wait:
    at = grid.rc(cell)
    span = t1 - t0
    causes: list[_Gate] = []
    for g in gates:
        if g.task is not None and g.open[min(t0 + 1, len(g.open) - 1)] == 0:
            causes.append(g)  # held in place until a task it depends on is done
            continue
        flat = g.mask.ravel()
        entered = next((t for c, t in rest if flat[c]), None)
        if entered is None:
            continue
        # had the robot not waited it would have entered the gated zone while it was closed
        earlier = max(0, entered - span)
        if g.open[min(earlier, len(g.open) - 1)] == 0:
            causes.append(g)
    if causes:
        return Wait(
            at=at,
            start=t0 * tick_s,
            end=t1 * tick_s,
            reason="; ".join(dict.fromkeys(g.reason for g in causes)),
            precondition=next((g.precondition for g in causes if g.precondition), None),
            robot=next((g.robot for g in causes if g.robot), None),
            task=next((g.task for g in causes if g.task), None),
        )
    # otherwise: the robot nearest to where this one goes next during the wait
    nxt = rest[0][0] if rest else cell
    best: tuple[float, str] | None = None
    nr, nc = grid.rc(nxt)
    cr, cc = at
    for rid, pos in ctx.positions.items():
        if rid == robot.spec.id:
            continue
        window = pos[t0 : min(t1 + 2, len(pos))]
        if window.size == 0:
            continue
        pr, pc = np.divmod(window, grid.shape[1])
        d = float(
            min(
                np.min(np.hypot(pr - nr, pc - nc)),
                np.min(np.hypot(pr - cr, pc - cc)),
            )
        )
        if best is None or d < best[0]:
            best = (d, rid)
    if best is not None and best[0] <= 4.0 + 2 * robot.radius_cells:
        return Wait(
            at=at,
            start=t0 * tick_s,
            end=t1 * tick_s,
            reason=f"robot {best[1]}: giving way",
            robot=best[1],
        )
    return Wait(at=at, start=t0 * tick_s, end=t1 * tick_s, reason="no earlier conflict-free move")


def _merge_waits(waits: list[Wait]) -> list[Wait]:
    out: list[Wait] = []
    for w in sorted(waits, key=lambda w: w.start):
        if out and out[-1].at == w.at and out[-1].reason == w.reason and out[-1].end >= w.start:
            out[-1] = out[-1].model_copy(update={"end": max(out[-1].end, w.end)})
        else:
            out.append(w)
    return out


def _explain_failure(
    robot: _Robot,
    leg: _Leg,
    here: Cell,
    target: Cell,
    t: int,
    gates: list[_Gate],
    table: ReservationTable,
    ids_by_agent: dict[int, str],
    unsolved: type[PlanningError],
    tick_s: float,
) -> PlanningError:
    """The clearest error for a leg that has no plan: a gate that never opens, or the robots."""
    flat_target = target[0] * robot.grid.shape[1] + target[1]
    for g in gates:
        if g.mask.ravel()[flat_target] and not g.open[t:].any() and g.precondition is not None:
            return UnsatisfiedPreconditionError(
                f"robot {robot.spec.id} cannot reach {list(target)}: {g.reason} never holds "
                "within the planning horizon",
                precondition=g.precondition,
                robots=[robot.spec.id] + ([g.robot] if g.robot else []),
            )
    # robots whose reservations lie on the static shortest route
    grid = robot.grid
    h = grid.distances_to(target)
    blocking: set[str] = set()
    cur = grid.cell(here)
    cols = grid.shape[1]
    for _ in range(grid.passable.size):
        if cur == flat_target or h[cur] >= UNREACHABLE:
            break
        users = table.occ[:, cur]
        blocking |= {ids_by_agent.get(int(a) - 1, str(a)) for a in np.unique(users[users > 0])}
        r, c = divmod(cur, cols)
        best = None
        for k in range(8):
            dur = grid.ticks[cur, k]
            if dur <= 0:
                continue
            from planner.spacetime import DIRECTIONS

            dr, dc = DIRECTIONS[k]
            nxt = (r + dr) * cols + (c + dc)
            if best is None or h[nxt] + dur < h[best[0]] + best[1]:
                best = (nxt, int(dur))
        if best is None:
            break
        cur = best[0]
    blocking.discard(robot.spec.id)
    for g in gates:
        if g.mask.ravel()[flat_target] and g.precondition is not None:
            blocking.add(f"precondition {g.precondition}")
    what = f"task {leg.task.iri}" if leg.task is not None else "its goal"
    assert unsolved is MapfUnsolvedError
    return MapfUnsolvedError(
        f"robot {robot.spec.id} ({what}) finds no conflict-free way from {list(here)} at "
        f"{t * tick_s:g} s to {list(target)}; in the way: {', '.join(sorted(blocking)) or 'none'}",
        robots=[robot.spec.id],
        blocking=sorted(blocking),
    )
