"""Gates from preconditions: when a precondition lets a robot into a zone, as open/closed tables
over the planning ticks, and the state the prioritized planner builds up robot by robot."""

from __future__ import annotations

__all__ = [
    "Gate",
    "Leg",
    "PlanContext",
    "RobotState",
    "compile_gates",
    "gate_for",
    "protection_gates",
    "robot_gates",
    "task_end",
]

import logging
import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from kg.hypergraph import PreconditionInfo, TaskInfo, TaskSpace
from planner.errors import (
    UnsatisfiedPreconditionError,
)
from planner.sipp import MotionModel
from planner.site import PlanOptions, RobotSpec
from planner.spacetime import (
    SpaceTimeGrid,
)
from planner.task_chains import precondition_prerequisites

logger = logging.getLogger(__name__)

Cell = tuple[int, int]
BoolGrid = npt.NDArray[np.bool_]


@dataclass
class Leg:
    task: TaskInfo | None
    goal: Cell
    via: list[Cell] = field(default_factory=list)
    dwell_s: float = 0.0
    handover: TaskInfo | None = None  # an arm's task this robot receives from after arriving
    gates: list[PreconditionInfo] = field(default_factory=list)
    last: bool = False


@dataclass
class RobotState:
    spec: RobotSpec
    iri: str | None
    index: int
    radius_cells: float
    grid: SpaceTimeGrid
    motion: MotionModel | None = None  # continuous-time moves (SIPP)
    legs: list[Leg] = field(default_factory=list)
    tasks: list[TaskInfo] = field(default_factory=list)


@dataclass
class Gate:
    """A gate of one leg: cells it closes, open per tick, and what it stands for."""

    mask: BoolGrid
    open: npt.NDArray[np.uint8]
    reason: str
    precondition: str | None = None
    robot: str | None = None
    task: str | None = None


class PlanContext:
    """What the planning of one priority order knows so far."""

    def __init__(self, horizon: int) -> None:
        self.horizon = horizon
        self.positions: dict[str, npt.NDArray[np.int32]] = {}  # robot id -> cell per tick
        self.task_end: dict[str, int] = {}  # task IRI -> tick it completed
        self.task_end_s: dict[str, float] = {}  # the same in seconds, where known exactly
        self.task_window: dict[str, tuple[int, int, str]] = {}  # task -> (enter, leave, robot)
        self.robot_end: dict[str, int] = {}  # robot id -> tick its plan ends


def robot_gates(robot: RobotState, space: TaskSpace | None) -> list[PreconditionInfo]:
    if space is None or robot.iri is None:
        return []
    return [p for p in space.preconditions.values() if robot.iri in p.applies_to]


def _arm_task_end(task: TaskInfo, ctx: PlanContext, tick_s: float, opts: PlanOptions) -> int | None:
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


def task_end(
    task_iri: str, ctx: PlanContext, space: TaskSpace, tick_s: float, opts: PlanOptions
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


def gate_for(
    p: PreconditionInfo,
    robot: RobotState,
    ctx: PlanContext,
    space: TaskSpace,
    robots: list[RobotState],
    tick_s: float,
    opts: PlanOptions,
) -> Gate | None:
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
        return Gate(mask, opened, what, precondition=p.iri)
    if p.kind == "ObjectAvailableAt":
        t_avail = 0
        for o in p.requires_object:
            obj = space.objects.get(o)
            if obj is not None and set(obj.located_in) & set(p.at_zone):
                continue
            ends = [
                task_end(t, ctx, space, tick_s, opts) for t in precondition_prerequisites(p, space)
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
        return Gate(mask, opened, what, precondition=p.iri)
    if p.kind == "TaskCompleted":
        t_done = 0
        for t in p.requires_task:
            end = task_end(t, ctx, space, tick_s, opts)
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
        return Gate(mask, opened, what, precondition=p.iri)
    if p.kind == "WorkspaceFree":
        busy = np.zeros(horizon, dtype=bool)
        for other in robots:
            pos = ctx.positions.get(other.spec.id)
            if other is robot or pos is None:
                continue
            busy |= flat[pos]
        return Gate(mask, (~busy).astype(np.uint8), what, precondition=p.iri)
    logger.warning("precondition %s of unknown kind %s ignored", p.iri, p.kind)
    return None


def protection_gates(
    robot: RobotState, robots: list[RobotState], ctx: PlanContext, space: TaskSpace | None
) -> list[Gate]:
    """WorkspaceFree of robots planned before: keep out while they are inside during the task."""
    out: list[Gate] = []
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
                    Gate(
                        mask,
                        (~closed).astype(np.uint8),
                        f"precondition {p.iri} ({p.label}): {other.spec.id} needs the zone",
                        precondition=p.iri,
                        robot=other.spec.id,
                    )
                )
    return out


def compile_gates(
    gates: list[Gate], n_cells: int, horizon: int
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
