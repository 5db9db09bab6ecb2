"""Site robots with task chains and task-space preconditions, planned in continuous time.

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

A robot may occupy a cell of a gated zone only while the gate holds. Gates are compiled as a
per-cell group id and an open/closed table over ticks (0.25 s; 0.0625 s for SIPP); the default
search, safe-interval path planning in continuous time (:mod:`planner.sipp`), reads each group's
table as open intervals; ``PlanOptions(search="ticks")`` searches the tick grid itself
(:mod:`planner.spacetime`).
Robots are planned by priority: any order consistent with the precondition dependencies (the one
given first, then others), each against the reservations of those before it. A robot an arm
serves (it delivers to or receives from the arm's task) stops where the arm reaches it.
"""

from __future__ import annotations

__all__ = [
    "plan_site_problem",
    "plan_site_robots",
]

import itertools
import logging
import math
import time
from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from kg.hypergraph import TaskInfo, TaskSpace
from kg.reach import within_reach
from planner.errors import (
    MapfUnsolvedError,
    PlanInputError,
    PlanningError,
    UnsatisfiedPreconditionError,
)
from planner.footprint import inflate
from planner.gates import (
    Gate,
    Leg,
    PlanContext,
    RobotState,
    compile_gates,
    gate_for,
    protection_gates,
    robot_gates,
    task_end,
)
from planner.plan import Wait
from planner.sipp import REST, Reservations, SippPath, SippSearch, motion_model
from planner.sipp import warm_up as sipp_warm_up
from planner.site import PlanOptions, RobotPlan, RobotPlanSet, RobotSpec, SiteProblem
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
from planner.task_chains import precondition_prerequisites, robot_iri_of, task_chain
from planner.wait_reasons import (
    arrival_time,
    cells_per_tick,
    collapse_states,
    dwell_reason,
    explain_failure,
    merge_waits,
    segment_waits,
    table_users,
    wait_reason,
)

logger = logging.getLogger(__name__)

Cell = tuple[int, int]
BoolGrid = npt.NDArray[np.bool_]

_SERVICE_KINDS = frozenset({"DeliverTask", "PickTask", "PlaceTask"})
_GATE_SAMPLES = 4  # SIPP: gate tables sample the robots planned before 4 times per planning tick


def plan_site_problem(
    problem: SiteProblem, robots: Sequence[RobotSpec], *, options: PlanOptions | None = None
) -> RobotPlanSet:
    """:func:`plan_site_robots` on a site loaded from the store
    (:func:`planner.site.load_site_problem`): its passable cells, resolution, tasks, speed
    limits and arms' reach. Raises what :func:`plan_site_robots` raises."""
    return plan_site_robots(
        problem.passable,
        robots,
        resolution=problem.resolution,
        task_space=problem.task_space,
        speed_limit=problem.speed_limit,
        options=options,
        arm_reach=problem.arm_reach,
    )


def plan_site_robots(
    passable: BoolGrid,
    robots: Sequence[RobotSpec],
    *,
    resolution: float = 1.0,
    task_space: TaskSpace | None = None,
    speed_limit: npt.NDArray[np.float64] | None = None,
    options: PlanOptions | None = None,
    arm_reach: Mapping[str, float] | None = None,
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
    arm_reach
        ``intero:reach`` (m) of the arms by IRI (:attr:`SiteProblem.arm_reach`): a robot an arm
        serves stops within it.

    Raises
    ------
    PlanInputError
        When a start or goal is unusable, or no free cell of a zone lies within the reach of the
        arm that serves a robot there (names the arm and the zone).
    UnsatisfiedPreconditionError
        When a precondition can never hold (names it and the robots involved).
    PlanningError
        When a start, goal or task is unusable, or no conflict-free plan is found within the
        limits (:class:`planner.mapf.MapfUnsolvedError` naming the robots).
    """
    opts = options or PlanOptions()
    warm_up()
    if opts.search == "sipp":
        sipp_warm_up()
    t_begin = time.perf_counter()
    passable = np.asarray(passable, dtype=bool)
    if not robots:
        raise PlanInputError("no robots to plan")
    ids = [r.id for r in robots]
    if len(set(ids)) != len(ids):
        raise PlanInputError(f"robot ids repeat: {ids}")
    vmax = max(r.speed for r in robots)
    tick_s = resolution / (vmax * opts.ticks_per_cell)
    specs: list[RobotState] = []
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
        motion = None
        if opts.search == "sipp":
            motion = motion_model(
                free,
                connectivity=opts.connectivity,
                speed=spec.speed,
                resolution=resolution,
                speed_limit=speed_limit,
                acceleration=spec.acceleration,
            )
        specs.append(
            RobotState(
                spec,
                robot_iri_of(spec, task_space),
                i,
                spec.radius_m / resolution,
                SpaceTimeGrid(free, ticks),
                motion,
            )
        )
    _check_separation(specs, "start", [r.spec.start for r in specs])
    if all(r.spec.goal is not None for r in specs):
        _check_separation(specs, "goal", [r.spec.goal for r in specs if r.spec.goal is not None])
    arms = _static_arms(task_space, passable, resolution, {r.iri for r in specs})
    reach = _arm_reach_cells(task_space, arms, arm_reach or {}, resolution)
    final_goals: list[Cell] = []
    for r in specs:
        _build_itinerary(r, task_space, r.grid.passable, arms, reach, final_goals, opts, resolution)
    must_precede = _robot_precedence(specs, task_space)
    horizon = _horizon(specs, tick_s, opts)
    orders = _orders(specs, must_precede, opts.max_orders, opts.seed)
    deadline = t_begin + opts.time_limit
    last_error: PlanningError | None = None
    for attempt, order in enumerate(orders, 1):
        if time.perf_counter() > deadline:
            break
        try:
            if opts.search == "sipp":
                # gates and task ends are sampled at a finer tick than the tick search moves on
                result = _plan_order_sipp(
                    order,
                    specs,
                    arms,
                    task_space,
                    horizon * _GATE_SAMPLES,
                    tick_s / _GATE_SAMPLES,
                    opts,
                    deadline,
                    margin_cells=opts.robot_margin_m / resolution,
                )
            else:
                result = _plan_order(
                    order, specs, arms, task_space, horizon, tick_s, opts, deadline
                )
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


def _check_separation(robots: list[RobotState], what: str, cells: list[Cell]) -> None:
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


def _arm_reach_cells(
    space: TaskSpace | None,
    arms: list[tuple[str, Cell, float]],
    reach_m: Mapping[str, float],
    resolution: float,
) -> dict[str, float]:
    """The reach of each static arm in cells, by the arm's robot id (where the store gives it)."""
    out: dict[str, float] = {}
    if space is None:
        return out
    for iri, info in space.robots.items():
        if info.is_arm and iri in reach_m and any(a[0] == info.robot_id for a in arms):
            out[info.robot_id] = reach_m[iri] / resolution
    return out


def _serving_arm(
    task: TaskInfo, space: TaskSpace, arms: list[tuple[str, Cell, float]]
) -> tuple[str, Cell, float] | None:
    """The static arm whose task depends on ``task`` (it takes over or hands over what the
    robot brings or receives there), if any."""
    by_iri = {iri: info.robot_id for iri, info in space.robots.items() if info.is_arm}
    for other in space.tasks.values():
        if task.iri not in other.depends_on:
            continue
        for r in other.assigned_to:
            arm = next((a for a in arms if a[0] == by_iri.get(r)), None)
            if arm is not None:
                return arm
    return None


def _zone_goal(
    robot: RobotState,
    zone: str,
    space: TaskSpace,
    passable: BoolGrid,
    arms: list[tuple[str, Cell, float]],
    avoid: list[Cell],
    *,
    final: bool,
    served_by: tuple[str, Cell, float] | None = None,
    reach: Mapping[str, float] | None = None,
    resolution: float = 1.0,
) -> Cell:
    """A cell of ``zone`` to drive to.

    For a robot an arm serves there (``served_by``): the free cell, clear of the arm's footprint,
    where the arm reaches the robot's deck (:func:`kg.reach.within_reach`: the nearest point of
    its footprint lies within the arm's reach of the base; ``reach`` in cells by arm id), nearest
    to the arm and then to the
    robot's start (its approach side). Otherwise the robot's start when it lies in the zone
    (home), else next to an arm in the zone, else the free cell nearest the zone's centre.

    Raises
    ------
    PlanInputError
        When no free cell of the zone lies within the serving arm's reach (names arm and zone).
    PlanningError
        When the zone has no free cell at all.
    """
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
    arm_reach = (reach or {}).get(served_by[0]) if served_by is not None else None
    if served_by is not None and arm_reach is not None:
        aid, (ar, ac), _ = served_by
        d = np.hypot(rr - ar, cc - ac)
        within = within_reach(d, robot.radius_cells, arm_reach)
        if not within.any():
            raise PlanInputError(
                f"arm {aid}: no free cell of zone {space.label(zone)} ({zone}) lies within its "
                f"reach ({arm_reach * resolution:g} m from its base {[ar, ac]}) for robot "
                f"{robot.spec.id} (footprint {robot.spec.radius_m:g} m)",
                source=zone,
            )
        rr, cc, d = rr[within], cc[within], d[within]
        best = np.lexsort(((rr - sr) ** 2 + (cc - sc) ** 2, d))[0]
        return (int(rr[best]), int(cc[best]))
    if served_by is not None:
        logger.warning("arm %s: no intero:reach in the store; hand-over next to it", served_by[0])
    if cells[sr, sc] and (not final or (sr, sc) not in avoid):
        return (sr, sc)
    arm_here = [
        (ar, ac) for _a, (ar, ac), _r in arms if cells[ar, ac] or space.zone_mask(zone)[ar, ac]
    ]
    if served_by is not None:
        arm_here = [served_by[1]]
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
    robot: RobotState,
    space: TaskSpace | None,
    passable: BoolGrid,
    arms: list[tuple[str, Cell, float]],
    reach: Mapping[str, float],
    final_goals: list[Cell],
    opts: PlanOptions,
    resolution: float,
) -> None:
    spec = robot.spec
    if spec.task is None:
        assert spec.goal is not None
        robot.legs = [Leg(None, spec.goal, last=True, gates=robot_gates(robot, space))]
        final_goals.append(spec.goal)
        return
    if space is None:
        raise PlanInputError(f"robot {spec.id}: a task needs the store's task space (--site)")
    chain = task_chain(spec.task, robot.iri, space)
    robot.tasks = chain
    legs: list[Leg] = []
    for k, task in enumerate(chain):
        last = k == len(chain) - 1
        if task.to_zone is None:
            goal = spec.start  # e.g. clearing a pathway with nowhere named: back to the start
        else:
            goal = _zone_goal(
                robot,
                task.to_zone,
                space,
                passable,
                arms,
                final_goals,
                final=last,
                served_by=_serving_arm(task, space, arms),
                reach=reach,
                resolution=resolution,
            )
        handover = next(
            (
                h
                for h in space.tasks.values()
                if task.iri in h.depends_on and robot.iri in h.recipient
            ),
            None,
        )
        dwell = opts.service_s if task.kind in _SERVICE_KINDS and not last else 0.0
        gates = robot_gates(robot, space) + [
            space.preconditions[p]
            for p in sorted(
                set(task.preconditions)
                | {q.iri for q in space.preconditions.values() if task.iri in q.applies_to}
            )
            if p in space.preconditions
        ]
        legs.append(Leg(task, goal, dwell_s=dwell, handover=handover, gates=gates, last=last))
        if task.via_zones:
            legs[-1].via = _via_cells(robot, task.via_zones, space, passable, legs, goal)
    robot.legs = legs
    final_goals.append(legs[-1].goal)


def _via_cells(
    robot: RobotState,
    via: Sequence[str],
    space: TaskSpace,
    passable: BoolGrid,
    legs: list[Leg],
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


def _robot_precedence(robots: list[RobotState], space: TaskSpace | None) -> set[tuple[int, int]]:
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
                for needed in precondition_prerequisites(p, space):
                    for o in task_owners(needed, set()):
                        out.add((o, r.index))
            if leg.task is not None:
                for d in leg.task.depends_on:
                    for o in task_owners(d, set()):
                        out.add((o, r.index))
    return {(a, b) for a, b in out if a != b}


def _orders(
    robots: list[RobotState], precede: set[tuple[int, int]], limit: int, seed: int
) -> list[list[RobotState]]:
    """Priority orders that respect ``precede``: the request's own order first, then all others
    (up to 7 robots) or ``limit * 4`` random ones drawn with ``seed``."""
    n = len(robots)
    out: list[list[RobotState]] = []
    perms: itertools.permutations[tuple[int, ...]] | list[tuple[int, ...]]
    if n <= 7:
        perms = itertools.permutations(range(n))
    else:
        rng = np.random.default_rng(seed)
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


def _horizon(robots: list[RobotState], tick_s: float, opts: PlanOptions) -> int:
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
    order: list[RobotState],
    robots: list[RobotState],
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
    ctx = PlanContext(horizon)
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
    return _plan_set(plans, robots, order, arms, ctx, task_times, tick_s)


def _plan_set(
    plans: dict[str, RobotPlan],
    robots: list[RobotState],
    order: list[RobotState],
    arms: list[tuple[str, Cell, float]],
    ctx: PlanContext,
    task_times: dict[str, tuple[float, float]],
    tick_s: float,
) -> RobotPlanSet:
    """The planned set of one priority order; a task with no window of its own ends at its tick."""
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


def _plan_robot(
    robot: RobotState,
    robots: list[RobotState],
    table: ReservationTable,
    ctx: PlanContext,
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
    protections = protection_gates(robot, robots, ctx, space)
    for leg in robot.legs:
        gates = list(protections)
        if space is not None:
            for p in leg.gates:
                g = gate_for(p, robot, ctx, space, robots, tick_s, opts)
                if g is not None:
                    gates.append(g)
        hold_until = t
        hold_task: str | None = None
        if leg.task is not None and space is not None:
            for d in leg.task.depends_on:
                end = task_end(d, ctx, space, tick_s, opts)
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
                Gate(
                    hold_mask,
                    opened,
                    f"task {hold_task} ({label}) not completed",
                    task=hold_task,
                )
            )
        group, open_table = compile_gates(gates, n, horizon)
        min_arrival = 0
        dwell = FOREVER if leg.last else math.ceil(leg.dwell_s / tick_s)
        if leg.handover is not None and space is not None:
            others = [
                task_end(d, ctx, space, tick_s, opts)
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
                raise explain_failure(
                    robot,
                    leg,
                    here,
                    target,
                    t * tick_s,
                    gates,
                    table_users(table, ids_by_agent, cols),
                    tick_s,
                )
            seg = list(zip(path.cells.tolist(), path.times.tolist(), strict=True))
            leg_states.extend(seg[1:])
            here = grid.rc(seg[-1][0])
            t = seg[-1][1]
        waits.extend(segment_waits(leg_states, robot, gates, ctx, tick_s, grid))
        states.extend(leg_states[1:])
        arrival = t
        if leg.task is not None:
            ctx.task_window[leg.task.iri] = (t_leg_start, arrival, robot.spec.id)
        if dwell > 0 and not leg.last:
            reason, task_ref = dwell_reason(leg, space)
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
    ticks = cells_per_tick(states, grid)
    cells, times = collapse_states(states, grid, tick_s)
    return RobotPlan(
        id=robot.spec.id,
        cells=cells,
        times_s=times,
        waits=merge_waits(waits),
        arrival_s=arrival_time(states, tick_s),
        ticks=ticks,
        radius_cells=robot.radius_cells,
        task_windows=windows,
    )


# -- continuous time: safe-interval path planning (planner.sipp) ---------------------------------


def _gate_intervals(row: npt.NDArray[np.uint8], tick_s: float) -> list[tuple[float, float]]:
    """The open intervals (s) of one gate group's tick table; the last tick holds for good.

    A closed tick closes its neighbours too: the table samples the robots planned before at
    ticks, and one may be in the zone a little before or after a sample.
    """
    closed = row == 0
    grown = closed.copy()
    grown[1:] |= closed[:-1]
    grown[:-1] |= closed[1:]
    out: list[tuple[float, float]] = []
    k = 0
    n = len(row)
    while k < n:
        if grown[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and not grown[j + 1]:
            j += 1
        end = math.inf if j == n - 1 else (j + 1) * tick_s
        out.append((k * tick_s, end))
        k = j + 1
    return out


def _waypoint_track(
    stops: list[tuple[int, float, float]], cols: int
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Times and centre positions (cells) of a plan given as (cell, arrival, departure)."""
    times: list[float] = []
    points: list[tuple[float, float]] = []
    for cell, arrive, depart in stops:
        r, c = divmod(cell, cols)
        times.append(arrive)
        points.append((r, c))
        if depart > arrive:
            times.append(depart)
            points.append((r, c))
    return np.asarray(times), np.asarray(points, dtype=np.float64)


def _sample(
    times: npt.NDArray[np.float64],
    points: npt.NDArray[np.float64],
    n: int,
    tick_s: float,
    cols: int,
) -> npt.NDArray[np.int32]:
    """The cell the centre is in at each of ``n`` ticks."""
    at = np.arange(n) * tick_s
    r = np.rint(np.interp(at, times, points[:, 0])).astype(np.int64)
    c = np.rint(np.interp(at, times, points[:, 1])).astype(np.int64)
    return np.asarray(r * cols + c, dtype=np.int32)


def _margin(robot: RobotState, robots: list[RobotState], margin: float) -> float:
    """``margin`` (cells), less where another robot starts (or has its goal) closer than the
    footprints and ``margin`` need: the request's own positions must stay feasible."""
    for other in robots:
        if other is robot:
            continue
        sep = robot.radius_cells + other.radius_cells
        for a, b in ((robot.spec.start, other.spec.start), (robot.spec.goal, other.spec.goal)):
            if a is not None and b is not None:
                margin = min(margin, max(0.0, math.dist(a, b) - sep - 1e-6))
    return margin


def _plan_order_sipp(
    order: list[RobotState],
    robots: list[RobotState],
    arms: list[tuple[str, Cell, float]],
    space: TaskSpace | None,
    horizon: int,
    tick_s: float,
    opts: PlanOptions,
    deadline: float,
    *,
    margin_cells: float = 0.0,
) -> RobotPlanSet:
    cols = robots[0].grid.shape[1]
    reserved = Reservations()
    ctx = PlanContext(horizon)
    for aid, cell, rad in arms:
        reserved.add_static(aid, cell, max(rad, 1e-6))
        ctx.positions[aid] = np.full(horizon, cell[0] * cols + cell[1], dtype=np.int32)
    plans: dict[str, RobotPlan] = {}
    task_times: dict[str, tuple[float, float]] = {}
    for robot in order:
        if time.perf_counter() > deadline:
            raise MapfUnsolvedError("time limit reached", robots=[robot.spec.id])
        plan, stops = _plan_robot_sipp(robot, robots, reserved, ctx, space, tick_s, opts)
        plans[robot.spec.id] = plan
        times, points = _waypoint_track(stops, cols)
        ctx.positions[robot.spec.id] = _sample(times, points, horizon, tick_s, cols)
        ctx.robot_end[robot.spec.id] = math.ceil(float(times[-1]) / tick_s - 1e-9)
        reserved.add(
            robot.spec.id,
            times,
            points,
            robot.radius_cells,
            margin=_margin(robot, robots, margin_cells),
        )
        task_times.update(plan.task_windows)
    return _plan_set(plans, robots, order, arms, ctx, task_times, tick_s)


def _plan_robot_sipp(
    robot: RobotState,
    robots: list[RobotState],
    reserved: Reservations,
    ctx: PlanContext,
    space: TaskSpace | None,
    tick_s: float,
    opts: PlanOptions,
) -> tuple[RobotPlan, list[tuple[int, float, float]]]:
    """One robot's legs in continuous time; its plan and its stops ``(cell, arrive, depart)``."""
    model = robot.motion
    assert model is not None
    grid = robot.grid
    rows, cols = grid.shape
    n = rows * cols
    horizon = ctx.horizon
    here = robot.spec.start
    t = 0.0
    heading = REST
    stops: list[tuple[int, float, float]] = [(grid.cell(here), 0.0, 0.0)]
    waits: list[Wait] = []
    windows: dict[str, tuple[float, float]] = {}
    protections = protection_gates(robot, robots, ctx, space)

    def users(cells: list[Cell]) -> set[str]:
        return reserved.near(cells, robot.radius_cells)

    for leg in robot.legs:
        gates = list(protections)
        if space is not None:
            for p in leg.gates:
                g = gate_for(p, robot, ctx, space, robots, tick_s, opts)
                if g is not None:
                    gates.append(g)
        hold_until = 0
        hold_task: str | None = None
        if leg.task is not None and space is not None:
            for d in leg.task.depends_on:
                end = task_end(d, ctx, space, tick_s, opts)
                if end is None and not any(d == x.iri for x in robot.tasks):
                    raise UnsatisfiedPreconditionError(
                        f"task {leg.task.iri} depends on {d}, which no planned robot carries out",
                        robots=[robot.spec.id],
                    )
                if end is not None and end > hold_until:
                    hold_until, hold_task = end, d
        hold_s = 0.0
        if hold_task is not None:
            hold_s = ctx.task_end_s.get(hold_task, hold_until * tick_s)
        if hold_s > t:
            hold_mask = np.ones((rows, cols), dtype=bool)
            hold_mask[here] = False
            opened = np.zeros(horizon, dtype=np.uint8)
            opened[hold_until:] = 1
            label = space.label(hold_task) if space is not None and hold_task else ""
            gates.append(
                Gate(hold_mask, opened, f"task {hold_task} ({label}) not completed", task=hold_task)
            )
        # the hold is kept by starting the search at its end; its gate only explains the wait
        group, open_table = compile_gates([g for g in gates if g.task is None], n, horizon)
        search = SippSearch(
            model,
            reserved,
            robot.radius_cells,
            gate_group=group,
            gate_open=[_gate_intervals(row, tick_s) for row in open_table],
            horizon_s=horizon * tick_s,
        )
        min_arrival = 0.0
        dwell = math.inf if leg.last else leg.dwell_s
        if leg.handover is not None and space is not None:
            others = [
                task_end(d, ctx, space, tick_s, opts)
                for d in leg.handover.depends_on
                if leg.task is None or d != leg.task.iri
            ]
            min_arrival = max((e for e in others if e is not None), default=0) * tick_s
            if not leg.last:
                dwell = max(dwell, opts.handover_s)
        t_leg_start = t
        first_stop = len(stops) - 1
        if hold_s > t:
            # held at its cell until the task it depends on is done
            cell = grid.cell(here)
            k = search.interval_at(cell, t)
            if k < 0 or search.intervals(cell)[k].end < hold_s:
                raise explain_failure(robot, leg, here, here, t, gates, users, tick_s)
            c0, a0, _ = stops[-1]
            stops[-1] = (c0, a0, hold_s)
            t = hold_s
        targets = [*leg.via, leg.goal]
        k = 0
        prev: tuple[Cell, float, int, int] | None = None  # a via passed through, to redo at rest
        arrival = t
        while k < len(targets):
            target = targets[k]
            is_goal = k == len(targets) - 1
            path = search.search(
                here,
                target,
                t_start=t,
                heading=heading,
                min_arrival=min_arrival if is_goal else 0.0,
                dwell=dwell if is_goal else 0.0,
                stop=is_goal,
            )
            if path is None and heading != REST and prev is not None:
                # passing the via point left no way on: stop there instead
                here, t, heading, keep = prev
                del stops[keep + 1 :]
                c0, a0, _ = stops[-1]
                stops[-1] = (c0, a0, t)
                k -= 1
                path = search.search(here, targets[k], t_start=t, heading=heading, stop=True)
                prev = None
                if path is not None:
                    here, t, heading = _append(stops, path, grid, stop=True)
                    k += 1
                    continue
            if path is None:
                raise explain_failure(robot, leg, here, target, t, gates, users, tick_s)
            prev = (here, t, heading, len(stops) - 1)
            arrival = path.arrive[-1]
            here, t, heading = _append(stops, path, grid, stop=is_goal)
            k += 1
        # the waits of this leg: every stop before its goal, with its cause
        for q in range(first_stop, len(stops) - 1):
            cell, arrive, depart = stops[q]
            begin = t_leg_start if q == first_stop else arrive
            if depart - begin > 1e-6:
                rest = [(c, a) for c, a, _ in stops[q + 1 :]]
                waits.append(
                    wait_reason(cell, begin, depart, rest, robot, gates, ctx, tick_s, grid.shape)
                )
        if t - arrival > 1e-6 and leg.handover is not None and space is not None:
            # at the hand-over cell before the arm can start: it waits for the other deliveries
            others_iri = [
                d for d in leg.handover.depends_on if leg.task is None or d != leg.task.iri
            ]
            waits.append(
                Wait(
                    at=here,
                    start=arrival,
                    end=t,
                    reason=f"task {leg.handover.iri} ({leg.handover.label}): waits for "
                    + ", ".join(others_iri),
                    task=leg.handover.iri,
                )
            )
        if leg.task is not None:
            ctx.task_window[leg.task.iri] = (
                int(t_leg_start / tick_s + 1e-9),
                math.ceil(t / tick_s - 1e-9),
                robot.spec.id,
            )
        if dwell > 0 and not leg.last:
            reason, task_ref = dwell_reason(leg, space)
            waits.append(Wait(at=here, start=t, end=t + dwell, reason=reason, task=task_ref))
            c0, a0, _ = stops[-1]
            stops[-1] = (c0, a0, t + dwell)
            t += dwell
        if leg.task is not None:
            ctx.task_end[leg.task.iri] = math.ceil(t / tick_s - 1e-9)
            ctx.task_end_s[leg.task.iri] = t
            windows[leg.task.iri] = (t_leg_start, t)
            if leg.handover is not None:
                ctx.task_end[leg.handover.iri] = math.ceil(t / tick_s - 1e-9)
                ctx.task_end_s[leg.handover.iri] = t
                windows[leg.handover.iri] = (t - dwell, t)
            ctx.task_window[leg.task.iri] = (
                int(t_leg_start / tick_s + 1e-9),
                math.ceil(t / tick_s - 1e-9),
                robot.spec.id,
            )
    times, points = _waypoint_track(stops, cols)
    last_arrival = stops[-1][1]
    n_ticks = math.floor(last_arrival / tick_s + 1e-9) + 1
    sampled = _sample(times, points, n_ticks, tick_s, cols)
    plan = RobotPlan(
        id=robot.spec.id,
        cells=[grid.rc(c) for c, _, _ in stops],
        times_s=[a for _, a, _ in stops],
        waits=merge_waits(waits),
        arrival_s=last_arrival,
        ticks=[grid.rc(int(c)) for c in sampled],
        radius_cells=robot.radius_cells,
        task_windows=windows,
    )
    return plan, stops


def _append(
    stops: list[tuple[int, float, float]], path: SippPath, grid: SpaceTimeGrid, *, stop: bool
) -> tuple[Cell, float, int]:
    """Add a searched segment to ``stops``; where the robot is, when, and its heading."""
    c0, a0, _ = stops[-1]
    stops[-1] = (c0, a0, path.depart[0])
    for i in range(1, len(path.cells)):
        stops.append((path.cells[i], path.arrive[i], path.depart[i]))
    if len(path.cells) == 1:
        stops[-1] = (c0, a0, max(path.depart[0], a0))
    heading = REST if stop else path.heading
    return grid.rc(path.cells[-1]), path.depart[-1], heading
