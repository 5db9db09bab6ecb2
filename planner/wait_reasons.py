"""Explanations: why a robot waits where it waits (the precondition, task or robot behind it),
and the clearest error when a leg has no plan."""

from __future__ import annotations

__all__ = [
    "arrival_time",
    "cells_per_tick",
    "collapse_states",
    "dwell_reason",
    "explain_failure",
    "merge_waits",
    "segment_waits",
    "table_users",
    "wait_reason",
]

import logging
import math
from collections.abc import Callable

import numpy as np

from kg.hypergraph import TaskSpace
from planner.errors import (
    MapfUnsolvedError,
    PlanningError,
    UnsatisfiedPreconditionError,
)
from planner.gates import Gate, Leg, PlanContext, RobotState
from planner.plan import Wait
from planner.spacetime import (
    DIRECTIONS,
    UNREACHABLE,
    ReservationTable,
    SpaceTimeGrid,
)

logger = logging.getLogger(__name__)

Cell = tuple[int, int]


def dwell_reason(leg: Leg, space: TaskSpace | None) -> tuple[str, str | None]:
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


def cells_per_tick(states: list[tuple[int, int]], grid: SpaceTimeGrid) -> list[Cell]:
    out: list[Cell] = []
    for i, (cell, t) in enumerate(states):
        nxt = states[i + 1][1] if i + 1 < len(states) else t + 1
        out.extend([grid.rc(cell)] * (nxt - t))
    return out


def collapse_states(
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


def arrival_time(states: list[tuple[int, int]], tick_s: float) -> float:
    last_cell = states[-1][0]
    k = len(states) - 1
    while k > 0 and states[k - 1][0] == last_cell:
        k -= 1
    return states[k][1] * tick_s


def segment_waits(
    seg: list[tuple[int, int]],
    robot: RobotState,
    gates: list[Gate],
    ctx: PlanContext,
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
        rest = [(c, t * tick_s) for c, t in seg[j + 1 :]]
        out.append(
            wait_reason(cell, t0 * tick_s, t1 * tick_s, rest, robot, gates, ctx, tick_s, grid.shape)
        )
        i = j
    return out


def wait_reason(
    cell: int,
    start_s: float,
    end_s: float,
    rest: list[tuple[int, float]],
    robot: RobotState,
    gates: list[Gate],
    ctx: PlanContext,
    tick_s: float,
    shape: tuple[int, int],
) -> Wait:
    """Why a robot stands at ``cell`` from ``start_s`` to ``end_s`` (s) before it drives on
    through ``rest`` (cells with the times it reaches them): a gate it would otherwise have met
    closed, a task it is held for, or the robot nearest to where it goes."""
    at = divmod(cell, shape[1])
    t0 = int(start_s / tick_s + 1e-9)
    t1 = math.ceil(end_s / tick_s - 1e-9)
    span = end_s - start_s
    causes: list[Gate] = []
    for g in gates:
        if g.task is not None and g.open[min(t0 + 1, len(g.open) - 1)] == 0:
            causes.append(g)  # held in place until a task it depends on is done
            continue
        flat = g.mask.ravel()
        entered = next((t for c, t in rest if flat[c]), None)
        if entered is None:
            continue
        # had the robot not waited it would have entered the gated zone while it was closed
        earlier = max(0, int((entered - span) / tick_s + 1e-9))
        if g.open[min(earlier, len(g.open) - 1)] == 0:
            causes.append(g)
    if causes:
        return Wait(
            at=at,
            start=start_s,
            end=end_s,
            reason="; ".join(dict.fromkeys(g.reason for g in causes)),
            precondition=next((g.precondition for g in causes if g.precondition), None),
            robot=next((g.robot for g in causes if g.robot), None),
            task=next((g.task for g in causes if g.task), None),
        )
    # otherwise: the robot nearest to where this one goes next during the wait
    nxt = rest[0][0] if rest else cell
    best: tuple[float, str] | None = None
    nr, nc = divmod(nxt, shape[1])
    cr, cc = at
    for rid, pos in ctx.positions.items():
        if rid == robot.spec.id:
            continue
        window = pos[t0 : min(t1 + 2, len(pos))]
        if window.size == 0:
            continue
        pr, pc = np.divmod(window, shape[1])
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
            start=start_s,
            end=end_s,
            reason=f"robot {best[1]}: giving way",
            robot=best[1],
        )
    return Wait(at=at, start=start_s, end=end_s, reason="no earlier conflict-free move")


def merge_waits(waits: list[Wait]) -> list[Wait]:
    out: list[Wait] = []
    for w in sorted(waits, key=lambda w: w.start):
        if out and out[-1].at == w.at and out[-1].reason == w.reason and out[-1].end >= w.start:
            out[-1] = out[-1].model_copy(update={"end": max(out[-1].end, w.end)})
        else:
            out.append(w)
    return out


def explain_failure(
    robot: RobotState,
    leg: Leg,
    here: Cell,
    target: Cell,
    t_s: float,
    gates: list[Gate],
    users: Callable[[list[Cell]], set[str]],
    tick_s: float,
) -> PlanningError:
    """The clearest error for a leg that has no plan: a gate that never opens, or the robots
    (``users`` of the cells of the static shortest route) and preconditions in the way."""
    t = int(t_s / tick_s + 1e-9)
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
    route: list[Cell] = []
    cur = grid.cell(here)
    cols = grid.shape[1]
    for _ in range(grid.passable.size):
        route.append(grid.rc(cur))
        if cur == flat_target or h[cur] >= UNREACHABLE:
            break
        r, c = divmod(cur, cols)
        best = None
        for k in range(8):
            dur = grid.ticks[cur, k]
            if dur <= 0:
                continue
            dr, dc = DIRECTIONS[k]
            nxt = (r + dr) * cols + (c + dc)
            if best is None or h[nxt] + dur < h[best[0]] + best[1]:
                best = (nxt, int(dur))
        if best is None:
            break
        cur = best[0]
    blocking = users(route)
    blocking.discard(robot.spec.id)
    for g in gates:
        if g.mask.ravel()[flat_target] and g.precondition is not None:
            blocking.add(f"precondition {g.precondition}")
    what = f"task {leg.task.iri}" if leg.task is not None else "its goal"
    return MapfUnsolvedError(
        f"robot {robot.spec.id} ({what}) finds no conflict-free way from {list(here)} at "
        f"{t_s:g} s to {list(target)}; in the way: {', '.join(sorted(blocking)) or 'none'}",
        robots=[robot.spec.id],
        blocking=sorted(blocking),
    )


def table_users(
    table: ReservationTable, ids_by_agent: dict[int, str], cols: int
) -> Callable[[list[Cell]], set[str]]:
    """The robots a tick reservation table holds on some of the given cells."""

    def users(cells: list[Cell]) -> set[str]:
        out: set[str] = set()
        for r, c in cells:
            col = table.occ[:, r * cols + c]
            out |= {ids_by_agent.get(int(a) - 1, str(a)) for a in np.unique(col[col > 0])}
        return out

    return users
