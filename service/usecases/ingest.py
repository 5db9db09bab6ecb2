"""Ingestion: rationale records -> grounded facts in the store (or printed, for a dry run), and the
pending interventions a run stored. The language model and the per-site lexicons are loaded once
per :class:`Ingestor` and reused (the HTTP service keeps one)."""

from __future__ import annotations

__all__ = ["Ingestor", "Outcome"]

import datetime as dt
import gc
import threading
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from kg.gridmap import register_map
from kg.store import Store
from kg.terms import Quad
from nlp.extract import RationaleExtractor
from nlp.facts import Extraction
from nlp.grounding import Grounding, check_site, ground_record
from nlp.language import load_language
from nlp.lexicon import Lexicon, load_lexicon
from nlp.pending import DEFAULT_SOURCE, PendingResult, ingest_pending
from nlp.records import RationaleRecord
from nlp.semantic import DEFAULT_NOTE_PROBABILITY, DEFAULT_PROPOSAL_THRESHOLD
from nlp.storage import (
    RecordToStore,
    StoredRecord,
    record_iri,
    record_quads,
    source_graph,
    store_extractions,
)
from ontology.errors import InputError
from service.schemas.rationale import IngestedRecord

_BATCH = 64  # records parsed and embedded together (one model call per batch and site)


@dataclass(frozen=True)
class Outcome:
    """One ingested record: the response, and its quads (for ``--format turtle``)."""

    result: IngestedRecord
    quads: list[Quad]


@cache
def _freeze_loaded_models() -> None:
    """Once per process, after the first extractor loaded the language and embedding models:
    their half a million objects live as long as the process, and a full garbage collection
    walking them cost a third of a second of a 150-record ingest (``gc.freeze``). Collected first,
    so that no garbage of the loading is frozen with them (frozen cycles are never freed)."""
    gc.collect()
    gc.freeze()


@cache
def _name_count_query() -> str:
    return (Path(__file__).parent / "queries" / "name_count.rq").read_text(encoding="utf-8")


class Ingestor:
    """Extracts and stores facts; the language model is loaded on first use.

    Parameters
    ----------
    store
        Opens the store on first use.
    spacy_models, backend, stanza_dir, embedding_model, embedding_threshold, note_probability
        The NLP settings (:class:`service.settings.Settings`).
    """

    def __init__(
        self,
        store: Callable[[], Store],
        *,
        spacy_models: Sequence[str],
        backend: str = "spacy",
        stanza_dir: Path | None = None,
        embedding_model: str | None = "default",
        embedding_threshold: float = DEFAULT_PROPOSAL_THRESHOLD,
        note_probability: float = DEFAULT_NOTE_PROBABILITY,
    ) -> None:
        self._store = store
        self._embedding = (embedding_model, embedding_threshold)
        self._note_probability = note_probability
        self._models = tuple(spacy_models)
        self._backend = backend
        self._stanza_dir = stanza_dir
        self._nlp: Any = None
        self._lexicons: dict[str | None, tuple[str | None, Lexicon, RationaleExtractor | None]] = {}
        self._lock = threading.Lock()  # one writer: the embedded store allows no other
        self._seen_token: str | None = None
        self._names: str | None = None

    def _language(self) -> Any:
        if self._nlp is None:
            self._nlp = load_language(
                self._models, backend=self._backend, stanza_dir=self._stanza_dir
            )
        return self._nlp

    def _names_token(self) -> str | None:
        store = self._store()
        token = store.state_token()
        if token != self._seen_token:
            rows = store.select(_name_count_query()).rows
            self._seen_token = token
            self._names = str(rows[0]["n"]) if rows and "n" in rows[0] else token
        return self._names

    def _lexicon(self, site: str | None) -> Lexicon:
        token = self._names_token()
        cached = self._lexicons.get(site)
        if cached is None or cached[0] != token:
            lexicon = load_lexicon(self._store(), site=site)
            if cached is not None and cached[1] == lexicon:
                # New names that are none of the site's (a person's, another site's zone): the
                # extractor built for the same lexicon stays, with its warm caches.
                cached = (token, cached[1], cached[2])
            else:
                cached = (token, lexicon, None)
            self._lexicons[site] = cached
        return cached[1]

    def _extractor(self, site: str | None) -> RationaleExtractor:
        lexicon = self._lexicon(site)
        token, _, ex = self._lexicons[site]
        if ex is None:
            ex = RationaleExtractor(
                self._language(),
                lexicon,
                semantic=self._embedding[0],
                proposal_threshold=self._embedding[1],
                note_probability=self._note_probability,
            )
            _freeze_loaded_models()
            self._lexicons[site] = (token, lexicon, ex)
        return ex

    def ingest(
        self,
        records: Iterable[RationaleRecord],
        *,
        source: str,
        dry_run: bool = False,
        now: dt.datetime | None = None,
        progress: Callable[[list[RationaleRecord]], Iterable[RationaleRecord]] | None = None,
        where: Sequence[tuple[str | None, int | None]] | None = None,
        skip_bad: bool = False,
        bad: Sequence[InputError] = (),
    ) -> tuple[list[Outcome], list[InputError]]:
        """Ground every record first (nothing is stored when one fails, unless ``skip_bad``),
        then extract and store each (re-ingesting a record id replaces only that record).

        ``where`` gives each record's file and line for error messages; ``bad`` are errors of
        records that could not even be read (reported with the others). Returns the outcomes and,
        with ``skip_bad``, the errors of the records left out.

        Raises
        ------
        InputError
            For a record that cannot be grounded (unknown site, zone or map; a cell off the map),
            naming its file, line and field; with several, the first, saying how many.
        StoreError
            When the store fails (a failed record leaves the store as it was).
        """
        store = self._store()
        moment = now or dt.datetime.now(dt.UTC)
        todo = list(records)
        places = list(where) if where is not None else [(None, None)] * len(todo)
        maps: dict[str, Any] = {}
        grounded: list[tuple[RationaleRecord, Grounding]] = []
        errors: list[InputError] = list(bad)
        with self._lock:
            # Grounding is cheap and catches most bad input: it runs before the language loads.
            for rec, (file, line) in zip(todo, places, strict=True):
                try:
                    lexicon = self._lexicon(rec.site)
                    grounded.append((rec, ground_record(rec, lexicon, store=store, maps=maps)))
                except InputError as exc:
                    if file is None:
                        errors.append(exc)
                        continue
                    field = f"field {exc.source!r}: " if exc.source else ""
                    errors.append(InputError(f"{field}{exc.message}", source=file, line=line))
            errors.sort(key=lambda e: (e.source or "", e.line or 0))
            if errors and not skip_bad:
                if len(errors) == 1:
                    raise errors[0]
                lines = "\n".join(f"  {e}" for e in errors)
                raise InputError(
                    f"{len(errors)} bad records, nothing stored (--skip-bad stores the good "
                    f"ones):\n{lines}",
                    source=errors[0].source,
                ) from None
            prepared: list[tuple[RationaleRecord, Grounding, Extraction]] = []
            ordered = [rec for rec, _ in grounded]
            by_id = {id(rec): g for rec, g in grounded}
            batch: list[RationaleRecord] = []
            for rec in progress(ordered) if progress is not None else ordered:
                batch.append(rec)
                if len(batch) >= _BATCH:
                    prepared += self._extract_batch(batch, by_id)
                    batch = []
            prepared += self._extract_batch(batch, by_id)
            stored: list[StoredRecord] = []
            if not dry_run:
                # Each map once, before the records on it (later plans see the facts).
                for gm in {id(g.grid_map): g.grid_map for _, g, _ in prepared}.values():
                    if gm is not None:
                        register_map(store, gm)
                stored = store_extractions(
                    store,
                    [
                        RecordToStore(rec, extraction, g.location, g.robot, tuple(g.quads))
                        for rec, g, extraction in prepared
                    ],
                    source=source,
                    now=moment,
                )
            out = []
            for i, (rec, grounding, extraction) in enumerate(prepared):
                _, _, quads = record_quads(
                    rec,
                    extraction,
                    graph=source_graph(source),
                    moment=rec.time or moment,
                    location=grounding.location,
                    robot=grounding.robot,
                )
                iri = str(record_iri(rec.record_id()) if dry_run else stored[i].record)
                result = IngestedRecord(
                    record=iri,
                    facts=[f.to_json() for f in extraction.facts],
                    reason=extraction.reason or None,
                )
                out.append(Outcome(result, [*grounding.quads, *quads]))
        return out, errors

    def _extract_batch(
        self, batch: Sequence[RationaleRecord], by_id: dict[int, Grounding]
    ) -> list[tuple[RationaleRecord, Grounding, Extraction]]:
        """The extractions of ``batch``, in its order: parsed and embedded together per site."""
        found: dict[int, Extraction] = {}
        for site in dict.fromkeys(rec.site for rec in batch):
            ex = self._extractor(site)
            recs = [rec for rec in batch if rec.site == site]
            items = [
                (rec.text, ex.context_for(rec, subject=by_id[id(rec)].location)) for rec in recs
            ]
            for rec, extraction in zip(recs, ex.extract_many(items), strict=True):
                found[id(rec)] = extraction
        return [(rec, by_id[id(rec)], found[id(rec)]) for rec in batch]

    def pending(
        self, *, site: str | None = None, source: str | None = None, dry_run: bool = False
    ) -> list[PendingResult]:
        """Facts from the interventions already in the store that have none yet (each in its own
        context: robot, author, time, place).

        Raises
        ------
        StoreError
            When the store fails.
        """
        with self._lock:
            if site is not None:
                check_site(site, self._store())
            ex = self._extractor(site)
            return ingest_pending(
                self._store(), ex, site=site, source=source or DEFAULT_SOURCE, dry_run=dry_run
            )
