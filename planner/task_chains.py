"""Task chains: the tasks a robot carries out for a request, ordered by their links
(``dependsOn``, hand-overs, ``TaskCompleted`` / ``ObjectAvailableAt`` preconditions)."""

from __future__ import annotations

__all__ = [
    "precondition_prerequisites",
    "robot_iri_of",
    "task_chain",
]

import graphlib
import heapq
import logging

from kg.hypergraph import PreconditionInfo, TaskInfo, TaskSpace
from planner.errors import (
    PlanInputError,
    UnsatisfiedPreconditionError,
)
from planner.site import RobotSpec

logger = logging.getLogger(__name__)


def robot_iri_of(spec: RobotSpec, space: TaskSpace | None) -> str | None:
    if space is None:
        return None
    for iri, info in space.robots.items():
        if spec.id in (info.robot_id, iri):
            return iri
    return None


def task_chain(task_iri: str, robot_iri: str | None, space: TaskSpace) -> list[TaskInfo]:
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
            for r in precondition_prerequisites(space.preconditions.get(p), space):
                edges.add((r, t.iri))
    for pre in space.preconditions.values():
        for target in pre.applies_to:
            if target in space.tasks:
                for r in precondition_prerequisites(pre, space):
                    edges.add((r, target))
    return {(a, b) for a, b in edges if a != b and a in space.tasks and b in space.tasks}


def precondition_prerequisites(p: PreconditionInfo | None, space: TaskSpace) -> list[str]:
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
    """``tasks`` (one robot's) in an order that respects ``before``, also through other robots'
    tasks (an arm's hand-over between two of them); ties go to the smaller IRI.

    Raises
    ------
    UnsatisfiedPreconditionError
        When the tasks wait for each other.
    """
    after: dict[str, set[str]] = {}
    for a, b in before:
        after.setdefault(a, set()).add(b)

    def reachable(start: str) -> set[str]:
        seen: set[str] = set()
        todo = list(after.get(start, ()))
        while todo:
            x = todo.pop()
            if x not in seen:
                seen.add(x)
                todo.extend(after.get(x, ()))
        return seen

    by_iri = {t.iri: t for t in tasks}
    reach = {iri: reachable(iri) for iri in by_iri}
    sorter: graphlib.TopologicalSorter[str] = graphlib.TopologicalSorter(
        {t: {a for a in by_iri if a != t and t in reach[a]} for t in by_iri}
    )
    try:
        sorter.prepare()
    except graphlib.CycleError as exc:
        cycle = sorted(set(exc.args[1]))
        raise UnsatisfiedPreconditionError(
            "the tasks " + ", ".join(cycle) + " wait for each other", precondition=None
        ) from exc
    ready = sorted(sorter.get_ready())
    heapq.heapify(ready)
    order: list[TaskInfo] = []
    while ready:
        iri = heapq.heappop(ready)
        order.append(by_iri[iri])
        sorter.done(iri)
        for nxt in sorter.get_ready():
            heapq.heappush(ready, nxt)
    return order
