"""``POST /rationale``: a supervisor's rationale to facts in the store (``/preview``: not stored).

The route calls the library functions ``intero ingest`` calls (lexicon, grounding, extraction,
:func:`nlp.storage.store_extraction`); the write holds the app's write lock, so concurrent posts
are stored one after the other, each exactly once.
"""

from __future__ import annotations

__all__ = ["router"]

import datetime as dt
from typing import Any

from fastapi import APIRouter
from starlette.concurrency import run_in_threadpool

from nlp.extract import RationaleExtractor
from nlp.grounding import Grounding, ground_record
from nlp.lexicon import load_lexicon
from nlp.records import RationaleRecord, parse_record
from nlp.storage import record_iri, store_extraction
from service.api.deps import ServiceStateDep, WriteAccessDep
from service.api.schemas import RationaleIn, RationaleStored
from service.api.state import ServiceState

router = APIRouter(prefix="/rationale", tags=["rationale"])


def _extract(state: ServiceState, body: RationaleIn) -> tuple[RationaleRecord, Grounding, Any]:
    record = parse_record(body.record_fields(), source="body")
    lexicon = load_lexicon(state.store, site=record.site)
    grounding = ground_record(record, lexicon, store=state.store)
    extractor = RationaleExtractor(state.language(), lexicon)
    context = extractor.context_for(record, subject=grounding.location)
    with state.nlp_lock:  # a spaCy pipeline is not documented as thread-safe
        extraction = extractor.extract(record.text, context)
    return record, grounding, extraction


def _ingest(state: ServiceState, body: RationaleIn) -> RationaleStored:
    record, grounding, extraction = _extract(state, body)
    with state.writes:
        stored = store_extraction(
            state.store,
            record,
            extraction,
            source=body.source,
            location=grounding.location,
            robot=grounding.robot,
            extra_quads=grounding.quads,
            now=dt.datetime.now(dt.UTC),
        )
    return RationaleStored(
        record=str(stored.record),
        graph=str(stored.graph),
        facts=[f.to_json() for f in extraction.facts],
        closed=[str(c) for c in stored.closed],
        triples=stored.triples,
        reason=extraction.reason or None,
        stored=True,
    )


def _preview(state: ServiceState, body: RationaleIn) -> RationaleStored:
    record, _, extraction = _extract(state, body)
    return RationaleStored(
        record=str(record_iri(record.record_id())),
        facts=[f.to_json() for f in extraction.facts],
        reason=extraction.reason or None,
        stored=False,
    )


@router.post("", status_code=201, summary="Store a rationale's facts")
async def ingest(body: RationaleIn, state: ServiceStateDep, _: WriteAccessDep) -> RationaleStored:
    """Extract the facts of ``text`` in its context and store them with their provenance.

    Re-posting the same ``id`` replaces that record (and its facts).
    """
    return await run_in_threadpool(_ingest, state, body)


@router.post("/preview", summary="Extract a rationale's facts without storing them")
async def preview(body: RationaleIn, state: ServiceStateDep) -> RationaleStored:
    """The facts ``POST /rationale`` would store, for a supervisor to confirm first."""
    return await run_in_threadpool(_preview, state, body)
