"""``POST /runs``: execute a plan document on a sim backend (thin route over
:func:`service.usecases.simulate.simulate`); storing the run's events needs the token."""

from __future__ import annotations

__all__ = ["router"]

import numpy as np
from fastapi import APIRouter, Request
from scipy import ndimage
from starlette.concurrency import run_in_threadpool

from service.api.deps import ServiceStateDep, bearer, require_write
from service.api.schemas import SERIES_POINTS, RunSeries
from service.api.sites import check_site_iri
from service.api.state import ServiceState
from service.errors import ProtocolError
from service.schemas.simulate import RunSummary, SimulateRequest
from service.usecases.simulate import simulate
from sim.run import ControlRun

router = APIRouter(prefix="/runs", tags=["simulation"])


class RunResult(RunSummary):
    """The run summary and its distance series (what the supervisors' page charts)."""

    series: RunSeries


def series(run: ControlRun) -> RunSeries:
    """Distances between robots and to the nearest blocked cell, thinned for a chart."""
    t = run.tracks.t
    step = max(1, -(-len(t) // SERIES_POINTS))
    keep = np.arange(0, len(t), step)
    obstacle: dict[str, list[float]] | None = None
    if run.blocked is not None and run.blocked.any():
        # Metres from every cell to the nearest blocked one (0 on a blocked cell).
        field = ndimage.distance_transform_edt(~run.blocked) * run.frame.resolution
        rows, cols = field.shape
        obstacle = {}
        for i, robot in enumerate(run.tracks.robots):
            cells = run.tracks.cells[i][keep]
            r = np.clip(cells[:, 0], 0, rows - 1)
            c = np.clip(cells[:, 1], 0, cols - 1)
            obstacle[robot] = [round(float(v), 3) for v in field[r, c]]
    return RunSeries(
        t=[round(float(v), 3) for v in t[keep]],
        distances_m={
            f"{a}|{b}": [round(float(v), 3) for v in d[keep]] for (a, b), d in run.distances.items()
        },
        obstacle_m=obstacle,
        threshold_m=run.params.threshold_m,
        alerts=[(round(a.start, 3), round(a.end, 3)) for a in run.alerts],
    )


def _run(state: ServiceState, req: SimulateRequest) -> RunResult:
    if not req.store_events:
        run, summary = simulate(lambda: state.store, req, plots=False)
    else:
        with state.writes:  # the run's events are written at its end
            run, summary = simulate(lambda: state.store, req, plots=False)
    return RunResult(**summary.model_dump(), series=series(run))


@router.post(
    "",
    status_code=201,
    summary="Simulate a plan with the supervisor's inputs",
    responses={400: {"description": "the plan's map is not in the store, or inputs do not fit"}},
)
async def run_plan(req: SimulateRequest, request: Request, state: ServiceStateDep) -> RunResult:
    """The run summary and its distance series; with ``store_events`` (the default, needs the
    token) its interventions, dissonance events and alerts are stored."""
    if req.map is not None:
        raise ProtocolError(
            "the service reads no files for a caller: run plans made on a site in the store",
            source="map",
        )
    if req.site is not None:
        check_site_iri(req.site, state.store)
    if req.store_events:
        require_write(state, await bearer(request))
    return await run_in_threadpool(_run, state, req)
