"""``POST /rationale``: supervisors' rationale to facts in the store (``dry_run``: facts only).

A thin route over :class:`service.usecases.ingest.Ingestor` (the workflow ``intero ingest`` runs);
storing holds the app's write lock, so concurrent posts are stored one after the other, each
exactly once.
"""

from __future__ import annotations

__all__ = ["router"]

from fastapi import APIRouter, Request, Response
from starlette.concurrency import run_in_threadpool

from service.api.deps import ServiceStateDep, bearer, require_write
from service.api.state import ServiceState
from service.errors import ProtocolError
from service.schemas.rationale import IngestRequest, IngestResponse

router = APIRouter(prefix="/rationale", tags=["rationale"])


def _ingest(state: ServiceState, req: IngestRequest) -> IngestResponse:
    if req.dry_run:
        outcomes, _ = state.ingestor.ingest(req.records, source=req.source, dry_run=True)
    else:
        with state.writes:
            outcomes, _ = state.ingestor.ingest(req.records, source=req.source)
    return IngestResponse(results=[o.result for o in outcomes])


@router.post(
    "",
    status_code=201,
    summary="Store the facts of supervisors' rationale (dry_run: extract only)",
    responses={
        200: {"description": "dry run: the facts, nothing stored"},
        400: {"description": "a record that cannot be grounded (names the field)"},
    },
)
async def ingest(
    req: IngestRequest, request: Request, response: Response, state: ServiceStateDep
) -> IngestResponse:
    """Extract the facts of each record's text in its context (site, zone, cell, robot, time)
    and store them with their provenance; re-posting a record ``id`` replaces that record.

    With ``dry_run`` nothing is stored and no token is needed: the facts come back for a
    supervisor to confirm first.
    """
    for i, rec in enumerate(req.records):
        if rec.map is not None:
            raise ProtocolError(
                "the service reads no files for a caller: give map_iri or site instead",
                source=f"records[{i}].map",
            )
    if req.dry_run:
        response.status_code = 200
    else:
        require_write(state, await bearer(request))
    return await run_in_threadpool(_ingest, state, req)
