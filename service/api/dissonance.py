"""``POST /dissonance``: a robot's report of a control run (dissonance, interventions, alerts)."""

from __future__ import annotations

__all__ = ["router"]

from fastapi import APIRouter
from starlette.concurrency import run_in_threadpool

from kg.events import (
    AlertRecord,
    CellBox,
    DissonanceRecord,
    InterventionRecord,
    write_control_events,
)
from service.api.deps import WriteAccess, WriteAccessDep
from service.api.schemas import CellBoxIn, EventReport, EventsStored

router = APIRouter(prefix="/dissonance", tags=["events"])


def _box(region: CellBoxIn | None) -> CellBox | None:
    return None if region is None else CellBox(**region.model_dump())


def _write(access: WriteAccess, report: EventReport) -> EventsStored:
    interventions = [
        InterventionRecord(**i.model_dump(exclude={"region"}), region=_box(i.region))
        for i in report.interventions
    ]
    dissonance = [
        DissonanceRecord(**d.model_dump(exclude={"region"}), region=_box(d.region))
        for d in report.dissonance
    ]
    alerts = [
        AlertRecord(**a.model_dump(exclude={"region"}), region=_box(a.region))
        for a in report.alerts
    ]
    with access.lock:
        written = write_control_events(
            access.store,
            run_id=report.run_id,
            started_at=report.started_at,
            interventions=interventions,
            dissonance=dissonance,
            alerts=alerts,
            map_iri=report.map_iri,
            label=report.label,
        )
    return EventsStored(
        run=written.run,
        interventions=written.interventions,
        dissonance=written.dissonance,
        alerts=written.alerts,
        triples=written.triples,
    )


@router.post("", status_code=201, summary="Store a control run's events")
async def report_events(report: EventReport, access: WriteAccessDep) -> EventsStored:
    """Write the run's events to the events graph in one insert; the same report twice adds
    nothing the second time."""
    return await run_in_threadpool(_write, access, report)
