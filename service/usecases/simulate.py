"""Executing a plan document on a backend with the supervisor's inputs: the run, its summary,
its plots, and its events in the store."""

from __future__ import annotations

__all__ = ["find_map", "simulate"]

import logging
from collections.abc import Callable
from pathlib import Path

from kg.arrays import BoolGrid
from kg.gridmap import load_map
from kg.store import Store
from ontology.errors import InputError
from planner.plan import Plan
from service.schemas.simulate import RunSummary, SimulateRequest
from sim.backend import Backend
from sim.run import ControlRun, check_plan_map, simulate_control
from sim.site import SiteModel, load_site_model

logger = logging.getLogger(__name__)

StoreFactory = Callable[[], Store]


def _is_iri(text: str) -> bool:
    head, sep, _ = text.partition(":")
    return bool(sep) and head.isalpha() and len(head) > 1


def find_map(
    store: StoreFactory, plan: Plan, *, site: str | None = None, map_file: str | None = None
) -> tuple[SiteModel | None, BoolGrid | None]:
    """Where the plan's map is: a site in the store, or a map file (``site`` / ``map_file``
    override the plan's ``map.source``). Returns the site model, or the blocked grid of a file.

    Raises
    ------
    InputError
        When the map cannot be found, or it is not the map the plan was made on (names the
        plan's field).
    """
    source = site or map_file or plan.map.source
    if source is None:
        raise InputError(
            "the plan does not say where its map is: give --site IRI or --map FILE",
            source="plan: map.source",
        )
    if site is not None or (map_file is None and _is_iri(source)):
        model = load_site_model(store(), source)
        check_plan_map(plan, model.content_hash, model.frame, where=f"site {source}")
        return model, None
    path = Path(source)
    if not path.exists():
        raise InputError(
            f"the plan's map file {source} is not here: give --map FILE or --site IRI",
            source="plan: map.source",
        )
    gm = load_map(path, resolution=plan.frame.resolution)
    check_plan_map(plan, gm.content_hash, gm.frame, where=f"map {source}")
    return None, gm.blocked


def _backend(name: str) -> Backend | None:
    if name == "kinematic":
        return None
    try:
        from sim.pybullet.backend import PybulletBackend
    except ImportError as exc:
        raise InputError(
            f"backend {name!r} is not available here ({exc})", source="backend"
        ) from exc
    backend: Backend = PybulletBackend()
    return backend


def simulate(
    store: StoreFactory,
    req: SimulateRequest,
    *,
    out: Path | None = None,
    plots: bool = True,
    backend: Backend | None = None,
) -> tuple[ControlRun, RunSummary]:
    """Run ``req.plan`` (on ``backend`` when given, else the one ``req.backend`` names); with
    ``out``, save the run, ``summary.json`` and the plots there; with
    ``req.store_events``, write its interventions, dissonance events, alerts and collisions.

    Raises
    ------
    InputError
        For a plan whose map cannot be found or differs, or inputs for robots not in the plan.
    PlanningError, SimulationError
        When the plan cannot be executed.
    StoreError
        When the store fails.
    """
    req.human.check_robots(req.plan.ids, source="human inputs")
    site, blocked = find_map(store, req.plan, site=req.site, map_file=req.map)
    run = simulate_control(
        req.plan,
        human_inputs=req.human.inputs,
        params=req.control_params(),
        site=site,
        blocked=blocked,
        backend=backend if backend is not None else _backend(req.backend),
    )
    summary = run.summary()
    if out is not None:
        run.save(out)
        if plots:
            from sim.plots import render_run

            written = render_run(run, out)
            summary["plots"] = {name: str(path) for name, path in written.items()}
    if req.store_events:
        stored = run.write_events(
            store(), run_id=req.run_id, label=req.label, started_at=req.start_time
        )
        summary["store"] = {
            "run": stored.run,
            "dissonance_events": stored.dissonance,
            "alerts": stored.alerts,
            "collisions": stored.collisions,
            "interventions": list(stored.interventions.values()),
        }
    return run, RunSummary.model_validate(summary)
