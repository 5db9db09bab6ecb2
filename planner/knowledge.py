"""Knowledge-aware single-robot plans and their explanations.

A plan searches the compiled layers of the map (:mod:`kg.compile`) and, to explain itself, also
the knowledge-free map (the map's own occupancy and obstacles, unit costs). Its explanation lists
the sources (facts, or site data) whose effects changed the cost or the route:

- ``changed_route``: a blocked, costlier or discounted area that the knowledge-free route crosses
  but the plan avoids (or a discounted lane the plan takes instead);
- ``changed_cost``: a cost multiplier or discount on cells of the plan's route;
- ``speed_limit``: a speed limit on the plan's route (it does not change the path cost, but the
  velocity plan follows it).

Costs in results are metres-equivalent: the sum of ``step length (m) x multiplier`` over the moves
(the search's cell cost times the map resolution; with 1 m cells it is the MovingAI length).
"""

from __future__ import annotations

__all__ = [
    "ExplanationItem",
    "KnowledgePlan",
    "explain",
    "plan_path",
]

import logging
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from kg.compile import CompiledLayers, Effect, category_of_predicate, source_details
from kg.gridmap import GridMap
from kg.store import Store
from planner.astar import GridSearch, PathResult
from planner.errors import NoPathError

logger = logging.getLogger(__name__)

IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class ExplanationItem:
    """One source that changed a plan."""

    iri: str
    kind: str  # "fact" | "site"
    role: str  # "changed_route" | "changed_cost" | "speed_limit"
    label: str
    category: str
    subject: str
    predicate: str
    object: str
    layers: tuple[str, ...]
    route_cells: int
    baseline_cells: int
    source_text: str | None = None
    intervention: str | None = None
    record_id: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "iri": self.iri,
            "kind": self.kind,
            "role": self.role,
            "label": self.label,
            "category": self.category,
            "subject": self.subject,
            "predicate": self.predicate,
            "object": self.object,
            "layers": list(self.layers),
            "route_cells": self.route_cells,
            "baseline_cells": self.baseline_cells,
            "source_text": self.source_text,
            "intervention": self.intervention,
            "record_id": self.record_id,
        }


@dataclass(frozen=True, eq=False)
class KnowledgePlan:
    """A plan, the knowledge-free plan it is compared with, and why they differ."""

    result: PathResult
    resolution: float
    baseline: PathResult | None = None
    explanation: list[ExplanationItem] = field(default_factory=list)

    @property
    def cost(self) -> float:
        """Metres-equivalent cost."""
        return self.result.cost * self.resolution

    def to_json(self) -> dict[str, Any]:
        """``{"path", "cost", "length_m", "expanded", "seconds", "explanation", ...}``."""
        out: dict[str, Any] = {
            "path": self.result.cells(),
            "cost": self.cost,
            "length_m": self.result.length(self.resolution),
            "expanded": self.result.expanded,
            "seconds": self.result.seconds,
            "explanation": [e.to_json() for e in self.explanation],
        }
        if self.baseline is not None:
            out["baseline_cost"] = self.baseline.cost * self.resolution
            out["route_changed"] = not np.array_equal(self.baseline.path, self.result.path)
        return out


def _local(iri: str) -> str:
    for sep in ("#", "/"):
        if sep in iri:
            iri = iri.rsplit(sep, 1)[-1]
    return iri


def _changes(e: Effect) -> bool:
    if e.layer in ("cost", "discount"):
        return e.value != 1.0
    return e.layer == "blocked"


def explain(
    layers: CompiledLayers,
    result: PathResult,
    baseline: PathResult | None,
    *,
    store: Store | None = None,
) -> list[ExplanationItem]:
    """The sources that changed ``result`` compared with ``baseline`` (see the module docs).

    ``store`` adds labels, categories and rationale texts (without it only IRIs and predicates).

    Raises
    ------
    StoreError
        When the store fails while looking up details.
    """
    route = result.path
    base_path = baseline.path if baseline is not None else np.empty((0, 2), np.int64)
    route_changed = baseline is not None and not np.array_equal(base_path, route)
    found: dict[str, dict[str, Any]] = {}
    order = {"changed_route": 0, "changed_cost": 1, "speed_limit": 2}
    for e in layers.effects:
        on_route = e.touches(route)
        on_base = e.touches(base_path) if route_changed else 0
        role = None
        if e.layer == "speed":
            if on_route:
                role = "speed_limit"
        elif _changes(e):
            attracts = e.layer == "discount" and e.value < 1.0
            if route_changed and (on_route > on_base if attracts else on_base > on_route):
                role = "changed_route"
            elif on_route and e.layer != "blocked":
                role = "changed_cost"
        if role is None:
            continue
        item = found.setdefault(
            e.source,
            {"effect": e, "role": role, "layers": [], "route": 0, "base": 0},
        )
        if order[role] < order[item["role"]]:
            item["role"] = role
        if e.layer not in item["layers"]:
            item["layers"].append(e.layer)
        item["route"] = max(item["route"], on_route)
        item["base"] = max(item["base"], on_base)
    details = source_details(store, found) if store is not None else {}
    out: list[ExplanationItem] = []
    for src, item in found.items():
        e = item["effect"]
        d = details.get(src)
        subject_label = layers.labels.get(e.thing, _local(e.thing))
        object_label = layers.labels.get(e.obj, _local(e.obj))
        label = (d.label if d and d.label and e.is_fact else None) or (
            f"{subject_label}: {_local(e.predicate)} {object_label}"
        )
        category = (d.category if d and d.category else None) or category_of_predicate(e.predicate)
        out.append(
            ExplanationItem(
                iri=src,
                kind="fact" if e.is_fact else "site",
                role=item["role"],
                label=label,
                category=category,
                subject=e.thing,
                predicate=e.predicate,
                object=e.obj,
                layers=tuple(item["layers"]),
                route_cells=item["route"],
                baseline_cells=item["base"],
                source_text=d.source_text if d else None,
                intervention=d.intervention if d else None,
                record_id=d.record_id if d else None,
            )
        )
    out.sort(key=lambda x: (order[x.role], x.kind != "fact", x.iri))
    return out


def _blockers(layers: CompiledLayers, cells: IntArray) -> list[Effect]:
    return [e for e in layers.effects if e.layer == "blocked" and e.touches(cells)]


def _no_path(
    layers: CompiledLayers, exc: NoPathError, start: tuple[int, int], goal: tuple[int, int]
) -> NoPathError:
    """Name the facts that block a start, a goal or every route."""
    if exc.reason in ("start_blocked", "goal_blocked"):
        cell = start if exc.reason == "start_blocked" else goal
        if not layers.base_blocked[cell]:
            blockers = _blockers(layers, np.array([cell], dtype=np.int64))
            names = sorted({b.source for b in blockers})
            return NoPathError(
                f"{exc} by {', '.join(names)}", reason=f"{exc.reason}_by_fact", facts=names
            )
        return exc
    if exc.reason == "disconnected":
        try:
            base = GridSearch(layers.base_blocked, layers.base_cost).astar(start, goal)
        except NoPathError:
            return exc
        names = sorted({b.source for b in _blockers(layers, base.path)})
        return NoPathError(
            f"goal {goal} cannot be reached from {start}: every route is blocked by "
            + ", ".join(names),
            reason="blocked_by_fact",
            facts=names,
        )
    return exc


def plan_path(
    gm: GridMap,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    layers: CompiledLayers | None = None,
    store: Store | None = None,
    connectivity: int = 8,
    weight: float = 1.0,
) -> KnowledgePlan:
    """Plan from ``start`` to ``goal`` on ``gm``, with the compiled knowledge when ``layers`` given.

    Raises
    ------
    NoPathError
        When start or goal is blocked or outside, or they are not connected; with knowledge,
        ``facts`` names the sources that block them.
    ValueError
        On bad options.
    """
    if layers is None:
        search = GridSearch(gm.blocked, gm.costs, connectivity=connectivity)
        return KnowledgePlan(search.astar(start, goal, weight=weight), gm.resolution)
    search = GridSearch(layers.blocked, layers.cost, connectivity=connectivity)
    try:
        result = search.astar(start, goal, weight=weight)
    except NoPathError as exc:
        raise _no_path(layers, exc, start, goal) from exc
    try:
        baseline: PathResult | None = GridSearch(
            layers.base_blocked, layers.base_cost, connectivity=connectivity
        ).astar(start, goal, weight=weight)
    except NoPathError:
        baseline = None
    items = explain(layers, result, baseline, store=store)
    return KnowledgePlan(result, layers.resolution, baseline, items)
