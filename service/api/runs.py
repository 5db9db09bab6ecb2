"""``POST /runs``: execute a plan document on a sim backend (thin route over
:func:`service.usecases.simulate.simulate`); storing the run's events needs the token."""

from __future__ import annotations

__all__ = ["router"]

from fastapi import APIRouter, Request
from starlette.concurrency import run_in_threadpool

from service.api.deps import ServiceStateDep, bearer, require_write
from service.api.sites import check_site_iri
from service.api.state import ServiceState
from service.errors import ProtocolError
from service.schemas.simulate import RunSummary, SimulateRequest
from service.usecases.simulate import simulate

router = APIRouter(prefix="/runs", tags=["simulation"])


def _run(state: ServiceState, req: SimulateRequest) -> RunSummary:
    if not req.store_events:
        return simulate(lambda: state.store, req, plots=False)[1]
    with state.writes:  # the run's events are written at its end
        return simulate(lambda: state.store, req, plots=False)[1]


@router.post(
    "",
    status_code=201,
    summary="Simulate a plan with the supervisor's inputs",
    responses={400: {"description": "the plan's map is not in the store, or inputs do not fit"}},
)
async def run_plan(req: SimulateRequest, request: Request, state: ServiceStateDep) -> RunSummary:
    """The run summary; with ``store_events`` (the default, needs the token) its interventions,
    dissonance events and alerts are stored."""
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
