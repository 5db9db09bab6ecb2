"""Planning: one robot (knowledge-aware A*, timed by its velocity profile) or several (site
robots with tasks and preconditions), always answered with the plan document."""

from __future__ import annotations

__all__ = ["MAPF_TIME_LIMIT_S", "SITE_TIME_LIMIT_S", "plan", "plan_mapf"]

import datetime as dt
import json
import logging
import threading
from collections.abc import Callable
from typing import TypeVar, cast

import numpy as np

from kg.compile import CompiledLayers, compile_layers, compile_site
from kg.grid import Cell
from kg.gridmap import GridMap, load_map, load_site_map
from kg.knowledge import all_assertions, current_assertions
from kg.robots import robot_params
from kg.store import Store
from kg.trajectory import RobotParams
from ontology.errors import InputError
from planner.knowledge import plan_path
from planner.plan import KnowledgeState, MapRef, Plan
from planner.site import PlanOptions, RobotSpec, SiteProblem, load_site_problem
from planner.tasks import plan_site_problem, plan_site_robots
from planner.timing import timed_path
from service.schemas.plan import PlanRequest

logger = logging.getLogger(__name__)

MAPF_TIME_LIMIT_S = 60.0
SITE_TIME_LIMIT_S = 60.0

StoreFactory = Callable[[], Store]


def _map(req: PlanRequest, store: StoreFactory) -> GridMap:
    if req.site is not None:
        st, site = store(), req.site
        if req.use_knowledge:
            # the layers hold the site's map (its own obstacles): one reading of its regions
            layers = site_layers(st, site)
            return GridMap(
                blocked=layers.base_blocked,
                resolution=layers.resolution,
                origin=layers.origin,
                iri=layers.map_iri,
            )
        return _per_state(st, site, "map", lambda _now: load_site_map(st, site))
    assert req.map is not None
    return load_map(req.map, resolution=req.resolution)


def _robot_params(
    store: Store | None, site: str | None, overrides: dict[str, dict[str, float]]
) -> dict[str, RobotParams]:
    """:func:`kg.robots.robot_params` of the robots ``overrides`` names, kept per store state."""
    ids = list(overrides)
    if store is None:
        return robot_params(None, ids, overrides=overrides)
    kind = "robots " + json.dumps(overrides, sort_keys=True)
    return _per_state(
        store, site or "", kind, lambda _now: robot_params(store, ids, overrides=overrides)
    )


def _map_ref(req: PlanRequest, gm: GridMap) -> MapRef:
    return MapRef(iri=gm.iri, content_hash=gm.content_hash, source=req.site or req.map)


def plan(store: StoreFactory, req: PlanRequest) -> Plan:
    """The plan document for ``req``.

    ``store`` opens the store on first use (a map file planned without knowledge needs none).

    Raises
    ------
    InputError
        For unusable cells, robots or files (exit 2 / HTTP 400).
    NoPathError, MapfUnsolvedError, UnsatisfiedPreconditionError
        When the problem is well formed but has no solution (exit 4 / HTTP 422).
    StoreError
        When the store fails or does not hold the site.
    """
    if req.robots is not None:
        return _plan_robots(store, req)
    return _plan_one(store, req)


def _plan_one(store: StoreFactory, req: PlanRequest) -> Plan:
    gm = _map(req, store)
    assert req.start is not None and req.goal is not None
    for name, cell in (("start", req.start), ("goal", req.goal)):
        if not gm.in_bounds(*cell):
            raise InputError(f"{list(cell)} is off the {gm.rows}x{gm.cols} map", source=f"--{name}")
        # An obstacle of the map itself is the caller's to fix (exit 2, as for a fleet's robots);
        # a cell closed only by a stored fact stays a planning answer (exit 4, naming the fact).
        if gm.blocked[cell]:
            raise InputError(f"{list(cell)} is an obstacle cell of the map", source=f"--{name}")
    layers: CompiledLayers | None = None
    if req.use_knowledge:
        layers = site_layers(store(), req.site) if req.site else compile_layers(store(), gm)
    overrides = {req.robot: _overrides(req.speed, req.radius_m)}
    params = _robot_params(store() if req.use_knowledge or req.site else None, req.site, overrides)[
        req.robot
    ]
    known_speed = req.speed is not None or req.robot != PlanRequest.model_fields["robot"].default
    result = plan_path(
        gm,
        req.start,
        req.goal,
        layers=layers,
        store=store() if layers is not None else None,
        connectivity=req.connectivity,
        weight=req.weight,
        objective=req.objective or ("time" if known_speed else "distance"),
        max_speed=params.max_speed,
        acceleration=params.max_acceleration,
    )
    speed_limit = None if layers is None else np.asarray(layers.speed_limit, dtype=np.float64)
    robot = timed_path(
        [Cell(r, c) for r, c in result.result.cells()], params, gm.frame, speed_limits=speed_limit
    )
    doc = result.to_json()
    explanation = tuple(doc.pop("explanation"))
    doc.pop("path")
    return Plan(
        map=_map_ref(req, gm),
        frame=gm.frame,
        knowledge=KnowledgeState(
            used=layers is not None,
            store_state=store().state_token() if layers is not None else None,
            facts=tuple(dict.fromkeys(e["iri"] for e in explanation if e.get("iri"))),
        ),
        objective=doc.get("objective", "distance"),
        robots=(robot,),
        makespan=robot.planned_arrival,
        sum_of_costs=robot.planned_arrival,
        explanation=explanation,
        search=doc,
    )


def _overrides(speed: float | None, radius: float | None) -> dict[str, float]:
    out: dict[str, float] = {}
    if speed is not None:
        out["max_speed"] = speed
    if radius is not None:
        out["footprint_radius"] = radius
    return out


# What a /plan request reads from the store (a site's grid map and task space, the robots'
# parameters: most of a request's time; kg.compile keeps the compiled layers itself) is kept while
# the store's state is the same (Store.state_token: a write changes it, and the next request reads
# everything again) and until the next instant a fact's validity window begins or ends
# (kg.knowledge's rule: only reified facts have windows, so that instant comes from them alone).
# Stores that cannot tell their state are never cached.
_site_cache: dict[tuple[str, str, str, str], tuple[dt.datetime | None, object]] = {}
_site_cache_lock = threading.Lock()
# the next fact boundary of each store's current state: one reading of its facts per state,
# shared by every kind of entry (each kind used to read all facts again)
_boundaries: dict[tuple[str, str], dt.datetime | None] = {}
_T = TypeVar("_T")


def _next_change(store: Store, now: dt.datetime) -> dt.datetime | None:
    """The next instant after ``now`` at which a fact of ``store`` begins or ends to hold."""
    facts = all_assertions(store, facts_only=True)
    return current_assertions(store, now, assertions=facts).next_change


def _state_boundary(store: Store, state: tuple[str, str], now: dt.datetime) -> dt.datetime | None:
    """:func:`_next_change` of the store ``state`` (location, token), read once per state while
    ``now`` is before it."""
    with _site_cache_lock:
        known = state in _boundaries
        until = _boundaries.get(state)
    if known and (until is None or now < until):
        return until
    until = _next_change(store, now)
    with _site_cache_lock:
        for old in [s for s in _boundaries if s[0] == state[0]]:
            del _boundaries[old]
        _boundaries[state] = until
    return until


def _per_state(store: Store, site: str, kind: str, load: Callable[[dt.datetime], _T]) -> _T:
    """``load(now)``, kept per store state, site and ``kind`` until the next fact boundary."""
    token = store.state_token()
    now = dt.datetime.now(dt.UTC)
    if token is None:
        return load(now)
    key = (store.location, token, site, kind)
    with _site_cache_lock:
        hit = _site_cache.get(key)
    if hit is not None and (hit[0] is None or now < hit[0]):
        return cast(_T, hit[1])
    value = load(now)
    until = _state_boundary(store, (key[0], key[1]), now)
    with _site_cache_lock:
        for old in [
            k
            for k, (end, _) in _site_cache.items()
            if (k[0] == key[0] and k[1] != key[1]) or (end is not None and now >= end)
        ]:
            del _site_cache[old]  # one state per store: an older one is never asked for again
        _site_cache[key] = (until, value)
    return value


def site_layers(store: Store, site: str) -> CompiledLayers:
    """:func:`kg.compile.compile_site`: it keeps the layers per store state itself, and a hit
    reads nothing from the store."""
    return compile_site(store, site)


def site_problem(store: Store, site: str) -> SiteProblem:
    """:func:`planner.site.load_site_problem` (on :func:`site_layers`), kept per store state."""
    return _per_state(
        store,
        site,
        "problem",
        lambda now: load_site_problem(store, site, now=now, layers=site_layers(store, site)),
    )


def _plan_robots(store: StoreFactory, req: PlanRequest) -> Plan:
    assert req.robots is not None
    if req.method in ("cbs", "lacam"):
        raise InputError(
            f"{req.method} plans point agents only; site robots have footprints and tasks: use pp",
            source="--method",
        )
    if req.map is not None and any(r.task for r in req.robots):
        raise InputError("robots with tasks need a site (tasks live in the store)", source="--map")
    gm = _map(req, store)
    for i, r in enumerate(req.robots):
        for name in ("start", "goal"):
            cell = getattr(r, name)
            if cell is not None and not gm.in_bounds(*cell):
                raise InputError(
                    f"{list(cell)} is off the {gm.rows}x{gm.cols} map",
                    source=f"robots[{i}].{name}",
                )
    known = store() if req.site is not None or req.use_knowledge else None
    params = _robot_params(
        known, req.site, {r.id: _overrides(r.speed, r.radius_m) for r in req.robots}
    )
    specs = [
        RobotSpec(
            id=r.id,
            start=r.start,
            goal=r.goal,
            task=r.task,
            speed=params[r.id].max_speed,
            radius_m=params[r.id].footprint_radius,
            acceleration=params[r.id].max_acceleration,
        )
        for r in req.robots
    ]
    options = PlanOptions(
        connectivity=req.connectivity,
        time_limit=req.time_limit or SITE_TIME_LIMIT_S,
    )
    if req.site is not None:
        problem = site_problem(store(), req.site)
        result = plan_site_problem(problem, specs, options=options)
        knowledge = KnowledgeState(used=True, store_state=store().state_token())
    else:
        result = plan_site_robots(~gm.blocked, specs, resolution=gm.resolution, options=options)
        knowledge = KnowledgeState()
    doc = result.to_plan(
        frame=gm.frame, map_ref=_map_ref(req, gm), params=params, knowledge=knowledge
    )
    cited = [w.precondition for r in doc.robots for w in r.waits if w.precondition]
    if cited:
        doc = doc.model_copy(
            update={
                "knowledge": knowledge.model_copy(update={"facts": tuple(dict.fromkeys(cited))})
            }
        )
    return doc.model_copy(
        update={"search": {"seconds": round(result.seconds, 6), "order": result.order}}
    )


def plan_mapf(
    map_file: str,
    scen_file: str,
    agents: int | None,
    *,
    connectivity: int = 8,
    method: str = "pp",
    time_limit: float | None = None,
) -> Plan:
    """A MovingAI MAPF instance: the first ``agents`` lines of the scenario, as a plan document
    (agent ``i`` is robot ``"i"``).

    Raises
    ------
    InputError
        For a bad map or scenario file, or an agent count outside the scenario.
    MapfUnsolvedError
        When no conflict-free plan is found within the limit.
    """
    from planner.mapf import solve_mapf
    from planner.scenario import read_scenario

    gm = load_map(map_file)
    entries = read_scenario(scen_file)
    n = len(entries) if agents is None else agents
    if n < 1 or n > len(entries):
        raise InputError(
            f"--agents must be between 1 and {len(entries)} (lines in the scenario), not {n}",
            source="--agents",
        )
    chosen = entries[:n]
    for e in chosen:
        if (e.height, e.width) != gm.shape:
            raise InputError(
                f"the scenario is for a {e.width}x{e.height} map, --map is {gm.cols}x{gm.rows}",
                source=scen_file,
                line=e.line,
            )
    if method == "lacam":
        from planner.lacam import solve_lacam

        result = solve_lacam(
            ~gm.blocked,
            [e.start for e in chosen],
            [e.goal for e in chosen],
            connectivity=connectivity,
            time_limit=MAPF_TIME_LIMIT_S if time_limit is None else time_limit,
        )
    else:
        result = solve_mapf(
            ~gm.blocked,
            [e.start for e in chosen],
            [e.goal for e in chosen],
            connectivity=connectivity,
            time_limit=MAPF_TIME_LIMIT_S if time_limit is None else time_limit,
            method=method,
        )
    logger.info(
        "%d agents: makespan %d, sum of costs %d, %.3f s",
        n,
        result.makespan,
        result.sum_of_costs,
        result.seconds,
    )
    doc = result.to_plan(
        frame=gm.frame, map_ref=MapRef(iri=gm.iri, content_hash=gm.content_hash, source=map_file)
    )
    search = dict(doc.search or {}) | {"method": method, "scenario": scen_file}
    return doc.model_copy(update={"search": search})
