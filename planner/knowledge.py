"""Knowledge-aware single-robot plans and their explanations.

A plan searches the compiled layers of the map (:mod:`kg.compile`) and, to explain itself, also
the knowledge-free map (the map's own occupancy and obstacles, unit costs). Its explanation lists
the sources (facts, or site data) whose effects changed the cost or the route:

- ``changed_route``: a blocked, costlier or discounted area that the knowledge-free route crosses
  but the plan avoids (or a discounted lane the plan takes instead);
- ``changed_cost``: a cost multiplier or discount on cells of the plan's route;
- ``speed_limit``: a speed limit on the plan's route (under the distance objective it does not
  change the path cost, but the velocity plan follows it).

Two objectives:

- ``"distance"``: costs are metres-equivalent, the sum of ``step length (m) x multiplier`` over the
  moves (the search's cell cost times the map resolution; with 1 m cells it is the MovingAI
  length).
- ``"time"``: a cell is crossed at ``v = min(robot max speed, the cell's compiled speed limit)``
  (terrain, hazard and zone limits, :mod:`kg.compile`), so the search's per-cell multiplier is
  ``cost multiplier / v`` (seconds per metre) and costs are seconds-equivalent: the cost
  multipliers (wear, risk, lane preferences) still weigh the seconds, so that what the supervisor
  asked to prefer or shun still counts; with unit multipliers the cost is the driving time. A cell
  limited to 0 m/s is impassable. The heuristic stays admissible: octile distance x the least
  multiplier, which is at most ``distance / max speed``. ``duration_s`` is the pure driving time of
  the route (per-vertex ``times``), optionally with acceleration: a trapezoidal profile that
  starts and stops at rest, slows to ``v cos(turn)`` at turns and stops for turns of 90 degrees
  or more. The search itself does not see acceleration (it would need a heading in the state); the
  constant-speed time it minimises is a lower bound of that duration.

Under ``"time"`` each speed limit near the route is explained with seconds: the route is planned
again without that one limit; ``seconds_cost`` is how much longer the trip takes with the limit in
force, and when the route without it differs (the plan goes round the limited area),
``role="changed_route"`` and ``seconds_saved`` is how much faster the plan is than driving the
unlimited route under the limit.
"""

from __future__ import annotations

__all__ = [
    "ExplanationItem",
    "KnowledgePlan",
    "Objective",
    "cell_speeds",
    "explain",
    "plan_path",
    "profile_arrival",
    "time_multipliers",
    "traversal_times",
]

import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import numpy.typing as npt

from kg.compile import CompiledLayers, Effect, category_of_predicate, source_details
from kg.gridmap import GridMap
from kg.store import Store
from planner.astar import GridSearch, PathResult
from planner.errors import NoPathError

if TYPE_CHECKING:
    from planner.plan import Wait

logger = logging.getLogger(__name__)

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]
Objective = Literal["time", "distance"]

#: Speed-limit sources re-planned one by one for their explanation (nearest the route first).
MAX_EXPLAINED_LIMITS = 16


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
    seconds_cost: float | None = None  # time objective: how much longer the trip is with it
    seconds_saved: float | None = None  # changed_route: faster than the unlimited route under it
    note: str | None = None  # one sentence a person reads

    def to_json(self) -> dict[str, Any]:
        return {
            "seconds_cost": self.seconds_cost,
            "seconds_saved": self.seconds_saved,
            "note": self.note,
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
    objective: Objective = "distance"
    max_speed: float | None = None
    times: FloatArray | None = None  # arrival time (s) at each vertex; None: speed unknown
    by_distance: PathResult | None = None  # time objective: the distance-optimal route
    by_distance_duration_s: float | None = None

    @property
    def cost(self) -> float:
        """Metres-equivalent cost (distance) or seconds-equivalent cost (time)."""
        return self.result.cost * self.resolution

    @property
    def duration_s(self) -> float | None:
        """Driving time of the route (None when the robot's speed is unknown)."""
        return None if self.times is None else float(self.times[-1])

    def to_json(self) -> dict[str, Any]:
        """``{"path", "cost", "length_m", "objective", "duration_s", "explanation", ...}``.

        ``times`` (seconds at each vertex of ``path``) is there under the time objective;
        ``by_distance`` gives the distance-optimal route's length and duration for comparison.
        """
        out: dict[str, Any] = {
            "path": self.result.cells(),
            "cost": self.cost,
            "length_m": self.result.length(self.resolution),
            "objective": self.objective,
            "duration_s": self.duration_s,
            "max_speed": self.max_speed,
            "expanded": self.result.expanded,
            "seconds": self.result.seconds,
            "explanation": [e.to_json() for e in self.explanation],
        }
        if self.objective == "time" and self.times is not None:
            out["times"] = [float(t) for t in self.times]
        if self.by_distance is not None:
            out["by_distance"] = {
                "length_m": self.by_distance.length(self.resolution),
                "duration_s": self.by_distance_duration_s,
                "route_changed": not np.array_equal(self.by_distance.path, self.result.path),
            }
        if self.baseline is not None:
            out["baseline_cost"] = self.baseline.cost * self.resolution
            out["route_changed"] = not np.array_equal(self.baseline.path, self.result.path)
        return out


# -- timing ----------------------------------------------------------------------------------------


def cell_speeds(
    speed_limit: FloatArray | None, shape: tuple[int, int], max_speed: float
) -> FloatArray:
    """Speed (m/s) at which each cell is crossed: the robot's max speed capped by the limits."""
    if not (math.isfinite(max_speed) and max_speed > 0):
        raise ValueError(f"max speed must be a positive number of m/s, got {max_speed!r}")
    if speed_limit is None:
        return np.full(shape, float(max_speed))
    return np.minimum(np.asarray(speed_limit, dtype=np.float64), float(max_speed))


def time_multipliers(
    blocked: BoolGrid, cost: FloatArray | None, speeds: FloatArray
) -> tuple[BoolGrid, FloatArray]:
    """``(blocked, cost / speed)``: the time objective's search layers (0 m/s blocks a cell)."""
    stopped = ~(speeds > 0)
    out_blocked = np.asarray(blocked, dtype=np.bool_) | stopped
    base = np.ones(speeds.shape) if cost is None else np.asarray(cost, dtype=np.float64)
    mult = np.where(out_blocked, 1.0, base / np.where(stopped, 1.0, speeds))
    return out_blocked, mult


def _segment_time(d: float, w0: float, w1: float, cap: float, a: float) -> float:
    """Seconds over ``d`` metres from speed ``w0`` to ``w1``, at most ``cap``, accel ``a``."""
    peak = min(cap, math.sqrt(max(0.0, (2.0 * a * d + w0 * w0 + w1 * w1) / 2.0)))
    if peak <= 0.0:
        return math.inf
    d_acc = max(0.0, (peak * peak - w0 * w0) / (2.0 * a))
    d_dec = max(0.0, (peak * peak - w1 * w1) / (2.0 * a))
    cruise = max(0.0, d - d_acc - d_dec)
    return (peak - w0) / a + (peak - w1) / a + cruise / peak


def traversal_times(
    path: IntArray,
    speeds: FloatArray,
    resolution: float,
    *,
    acceleration: float | None = None,
) -> FloatArray:
    """Arrival time (s) at each vertex of ``path`` (``[n, 2]``), starting at 0.

    Without ``acceleration`` a move costs ``step x resolution x (1/v_u + 1/v_v) / 2`` (half of it
    in each cell, the search's convention), so the duration equals the time objective's cost on
    unit multipliers. With it (m/s^2), a trapezoidal profile: at rest at both ends, at most
    ``min(v_u, v_v)`` on a move, ``v cos(turn)`` at a turn (a stop for 90 degrees or more).

    Raises
    ------
    ValueError
        When the path crosses a cell of speed 0 or ``acceleration`` is not positive.
    """
    p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
    n = len(p)
    out = np.zeros(n, dtype=np.float64)
    if n < 2:
        return out
    v = speeds[p[:, 0], p[:, 1]].astype(np.float64)
    if not (v > 0).all():
        raise ValueError("the path crosses a cell whose speed limit is 0")
    d = np.diff(p, axis=0).astype(np.float64)
    step = np.hypot(d[:, 0], d[:, 1]) * resolution
    if acceleration is None:
        out[1:] = np.cumsum(step * (1.0 / v[:-1] + 1.0 / v[1:]) / 2.0)
        return out
    a = float(acceleration)
    if not (math.isfinite(a) and a > 0):
        raise ValueError(f"acceleration must be positive, got {acceleration!r}")
    seg_cap = np.minimum(v[:-1], v[1:])
    w = np.empty(n)  # speed caps at the vertices
    w[0] = w[-1] = 0.0
    if n > 2:
        u0, u1 = d[:-1], d[1:]
        cos = (u0 * u1).sum(axis=1) / (np.hypot(u0[:, 0], u0[:, 1]) * np.hypot(u1[:, 0], u1[:, 1]))
        w[1:-1] = np.minimum(seg_cap[:-1], seg_cap[1:]) * np.clip(cos, 0.0, 1.0)
        w[1:-1][cos < 1e-9] = 0.0
    for i in range(n - 1):  # forward: what acceleration can reach
        w[i + 1] = min(w[i + 1], math.sqrt(w[i] * w[i] + 2.0 * a * step[i]))
    for i in range(n - 2, -1, -1):  # backward: what braking allows
        w[i] = min(w[i], math.sqrt(w[i + 1] * w[i + 1] + 2.0 * a * step[i]))
    t = 0.0
    for i in range(n - 1):
        t += _segment_time(float(step[i]), float(w[i]), float(w[i + 1]), float(seg_cap[i]), a)
        out[i + 1] = t
    return out


def profile_arrival(
    cells: Sequence[tuple[int, int]],
    times: Sequence[float],
    waits: Sequence[Wait],
    speeds: FloatArray,
    resolution: float,
    *,
    acceleration: float,
) -> float:
    """When a robot that follows ``cells`` on the trapezoidal profile of :func:`traversal_times`,
    at rest at every wait (leaving when it ends), arrives; ``times`` are the planned arrivals at
    the cells, which only say which wait belongs to which visit of a cell.

    An independent estimate of a plan's arrival, for checking a planner's timing against it.
    """
    t = 0.0
    k = 0
    n = len(cells)
    while k < n - 1:
        leave = max([w.end for w in waits if w.at == cells[k] and times[k] - 1e-6 <= w.start] + [t])
        m = k + 1
        while m < n - 1 and not any(
            w.at == cells[m] and abs(w.start - times[m]) < 1e-6 for w in waits
        ):
            m += 1
        path = np.array(cells[k : m + 1])
        t = leave + float(traversal_times(path, speeds, resolution, acceleration=acceleration)[-1])
        k = m
    return t


def _local(iri: str) -> str:
    for sep in ("#", "/"):
        if sep in iri:
            iri = iri.rsplit(sep, 1)[-1]
    return iri


@dataclass(frozen=True, eq=False)
class SpeedLimitEffect:
    """What one speed-limit source did to a time-objective plan (see the module docs)."""

    role: str  # "changed_route" | "speed_limit"
    value: float  # the least limit (m/s) the source sets
    seconds_cost: float
    seconds_saved: float | None
    route_without: IntArray  # the route planned without this source's limits


def _speed_note(label: str, info: SpeedLimitEffect) -> str:
    head = f"speed limit {info.value:g} m/s ({label})"
    if info.role == "changed_route" and info.seconds_saved is not None:
        return (
            f"{head}: the route goes round it, {info.seconds_saved:.1f} s faster than driving "
            f"through it; the limit costs {info.seconds_cost:.1f} s over an unlimited route"
        )
    return f"{head}: on the route, it costs {info.seconds_cost:.1f} s"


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
    speed_effects: Mapping[str, SpeedLimitEffect] | None = None,
) -> list[ExplanationItem]:
    """The sources that changed ``result`` compared with ``baseline`` (see the module docs).

    ``store`` adds labels, categories and rationale texts (without it only IRIs and predicates).
    ``speed_effects`` (time objective) gives the role and seconds of speed-limit sources.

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
        info = speed_effects.get(e.source) if speed_effects and e.layer == "speed" else None
        if info is not None:
            role = info.role
            on_base = e.touches(info.route_without)
        elif e.layer == "speed":
            # under the time objective only limits that bind (and so are in speed_effects) count
            if on_route and speed_effects is None:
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
        info = speed_effects.get(src) if speed_effects else None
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
                seconds_cost=info.seconds_cost if info else None,
                seconds_saved=info.seconds_saved if info else None,
                note=_speed_note(label, info) if info else None,
            )
        )
    out.sort(key=lambda x: (order[x.role], x.kind != "fact", x.iri))
    return out


def _blockers(layers: CompiledLayers, cells: IntArray) -> list[Effect]:
    return [
        e
        for e in layers.effects
        if (e.layer == "blocked" or (e.layer == "speed" and e.value <= 0)) and e.touches(cells)
    ]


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


def _speeds_without(layers: CompiledLayers, source: str, max_speed: float) -> FloatArray:
    """The speed layer with every limit except ``source``'s, capped at the robot's max speed."""
    out = np.full(layers.shape, float(max_speed))
    for e in layers.effects:
        if e.layer != "speed" or e.source == source:
            continue
        r0, r1, c0, c1 = e.box
        np.minimum(out[r0:r1, c0:c1], np.where(e.mask, e.value, math.inf), out=out[r0:r1, c0:c1])
    return out


def _speed_limit_effects(
    layers: CompiledLayers,
    result: PathResult,
    duration: float,
    speeds: FloatArray,
    search: Callable[[FloatArray], PathResult],
    max_speed: float,
    acceleration: float | None,
) -> dict[str, SpeedLimitEffect]:
    """Plan again without each speed-limit source near the route; what it cost or saved."""
    sources: dict[str, list[Effect]] = {}
    for e in layers.effects:
        if e.layer == "speed" and e.value < max_speed:
            sources.setdefault(e.source, []).append(e)
    if not sources:
        return {}
    try:
        unlimited = search(np.full(layers.shape, float(max_speed))).path
    except NoPathError:
        unlimited = np.empty((0, 2), np.int64)
    near = []
    for src, effs in sources.items():
        touched = sum(e.touches(result.path) + e.touches(unlimited) for e in effs)
        if touched:
            near.append((-touched, src))
    out: dict[str, SpeedLimitEffect] = {}
    res = layers.resolution
    for _, src in sorted(near)[:MAX_EXPLAINED_LIMITS]:
        without = _speeds_without(layers, src, max_speed)
        try:
            other = search(without)
        except NoPathError:  # pragma: no cover - removing a limit cannot disconnect
            continue
        t_without = float(traversal_times(other.path, without, res, acceleration=acceleration)[-1])
        value = min(e.value for e in sources[src])
        changed = not np.array_equal(other.path, result.path)
        if changed:
            through = traversal_times(other.path, speeds, res, acceleration=acceleration)[-1]
            saved: float | None = float(through) - duration
        elif any(e.touches(result.path) for e in sources[src]):
            saved = None
        else:
            continue
        out[src] = SpeedLimitEffect(
            role="changed_route" if changed else "speed_limit",
            value=value,
            seconds_cost=duration - t_without,
            seconds_saved=saved,
            route_without=other.path,
        )
    return out


def plan_path(
    gm: GridMap,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    layers: CompiledLayers | None = None,
    store: Store | None = None,
    connectivity: int = 8,
    weight: float = 1.0,
    objective: Objective | None = None,
    max_speed: float | None = None,
    acceleration: float | None = None,
) -> KnowledgePlan:
    """Plan from ``start`` to ``goal`` on ``gm``, with the compiled knowledge when ``layers`` given.

    ``objective`` is ``"time"`` or ``"distance"`` (default: time when ``max_speed``, the robot's
    speed in m/s, is given, else distance). ``acceleration`` (m/s^2) only shapes the reported
    times (see the module docs).

    Raises
    ------
    NoPathError
        When start or goal is blocked or outside, or they are not connected; with knowledge,
        ``facts`` names the sources that block them.
    ValueError
        On bad options, or the time objective without ``max_speed``.
    """
    if objective is None:
        objective = "time" if max_speed is not None else "distance"
    if objective not in ("time", "distance"):
        raise ValueError(f"objective must be 'time' or 'distance', got {objective!r}")
    if objective == "time" and max_speed is None:
        raise ValueError("the time objective needs the robot's max speed")
    res = gm.resolution if layers is None else layers.resolution
    blocked = gm.blocked if layers is None else layers.blocked
    cost = gm.costs if layers is None else layers.cost
    limits = None if layers is None else layers.speed_limit
    speeds = None if max_speed is None else cell_speeds(limits, gm.shape, max_speed)

    def search_on(b: BoolGrid, c: FloatArray | None, sp: FloatArray | None) -> PathResult:
        if objective == "time" and sp is not None:
            b, c = time_multipliers(b, c, sp)
        return GridSearch(b, c, connectivity=connectivity).astar(start, goal, weight=weight)

    try:
        result = search_on(blocked, cost, speeds)
    except NoPathError as exc:
        if layers is None:
            raise
        raise _no_path(layers, exc, start, goal) from exc

    def times_of(path: IntArray, sp: FloatArray | None) -> FloatArray | None:
        return None if sp is None else traversal_times(path, sp, res, acceleration=acceleration)

    times = times_of(result.path, speeds)
    by_distance = None
    by_distance_s = None
    if objective == "time" and speeds is not None:
        with np.errstate(invalid="ignore"):
            moving = blocked | ~(speeds > 0)
        by_distance = GridSearch(moving, cost, connectivity=connectivity).astar(
            start, goal, weight=weight
        )
        by_distance_s = float(
            traversal_times(by_distance.path, speeds, res, acceleration=acceleration)[-1]
        )
    common: dict[str, Any] = {
        "objective": objective,
        "max_speed": max_speed,
        "times": times,
        "by_distance": by_distance,
        "by_distance_duration_s": by_distance_s,
    }
    if layers is None:
        return KnowledgePlan(result, res, **common)
    base_speeds = None if max_speed is None else cell_speeds(None, gm.shape, max_speed)
    try:
        baseline: PathResult | None = search_on(layers.base_blocked, layers.base_cost, base_speeds)
    except NoPathError:
        baseline = None
    speed_effects = None
    if objective == "time" and speeds is not None and times is not None and max_speed is not None:
        speed_effects = _speed_limit_effects(
            layers,
            result,
            float(times[-1]),
            speeds,
            lambda sp: search_on(layers.blocked, layers.cost, sp),
            max_speed,
            acceleration,
        )
    items = explain(layers, result, baseline, store=store, speed_effects=speed_effects)
    return KnowledgePlan(result, res, baseline, items, **common)
