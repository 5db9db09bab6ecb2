"""``POST /plan``: the plan document for a site in the store (thin route over
:func:`service.usecases.plan.plan`)."""

from __future__ import annotations

__all__ = ["router"]

from fastapi import APIRouter
from starlette.concurrency import run_in_threadpool

from planner.plan import Plan
from service.api.deps import StoreDep
from service.api.sites import check_site_iri
from service.errors import ProtocolError
from service.schemas.plan import PlanRequest
from service.usecases.plan import plan as plan_usecase

router = APIRouter(prefix="/plan", tags=["planning"])


@router.post(
    "",
    summary="Plan one robot or several, with the store's knowledge",
    responses={
        400: {"description": "unusable cells, robots or site"},
        422: {"description": "well formed, but no plan exists (no path, unmet precondition)"},
    },
)
async def make_plan(req: PlanRequest, store: StoreDep) -> Plan:
    """The plan document: paths with timing, and explanations citing the facts that shaped it."""
    if req.map is not None:
        raise ProtocolError(
            "the service reads no files for a caller: plan on a site in the store (site IRI)",
            source="map",
        )
    if req.site is not None:
        check_site_iri(req.site, store)
    return await run_in_threadpool(plan_usecase, lambda: store, req)
