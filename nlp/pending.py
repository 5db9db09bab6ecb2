"""Closing the loop: facts from the interventions already in the store that nothing is derived from.

``intero simulate-control`` (``kg/events.py``) writes an ``intero:Intervention`` with its
``intero:rationaleText`` for every human input that carried text; so may any other tool. This
module finds those interventions that have no ``prov:wasDerivedFrom`` successor yet, extracts facts
from each text in the intervention's own context (its robot, author, time, override and
``prov:atLocation`` place: a zone, or a cell region on a map, which the facts are then about unless
the text names another place) and stores the facts as derived from that same intervention IRI
(:func:`nlp.storage.store_derived_facts_many`: no second intervention is made). An intervention
whose text yields no fact gets an extraction marker, so a second run finds nothing to do.

The texts are parsed and embedded in batches and the facts stored with one query for all the
contradiction checks; what is stored is what reading and storing them one at a time stores
(:meth:`RationaleExtractor.extract`, :func:`nlp.storage.store_derived_facts`).
"""

from __future__ import annotations

__all__ = ["PendingIntervention", "PendingResult", "ingest_pending", "pending_interventions"]

import datetime as dt
import logging
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from kg import Store
from nlp.errors import RationaleInputError
from nlp.extract import Context, RationaleExtractor, check_text
from nlp.facts import Extraction
from nlp.storage import DerivedToStore, StoredRecord, store_derived_facts_many

logger = logging.getLogger(__name__)

DEFAULT_SOURCE = "interventions"
"""Source of the facts read from stored interventions (graph ``.../graph/source/interventions``)."""


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


@dataclass(frozen=True, slots=True)
class PendingIntervention:
    """An intervention with rationale text and nothing derived from it yet, with its context.

    ``place`` is the IRI of its ``prov:atLocation`` (``region`` tells whether it is an
    ``intero:CellRegion``, on ``place_map``); ``site`` the site the place belongs to.
    """

    iri: str
    text: str
    record_id: str | None = None
    started_at: dt.datetime | None = None
    robot: str | None = None
    robot_id: str | None = None
    author: str | None = None
    place: str | None = None
    region: bool = False
    place_map: str | None = None
    site: str | None = None
    v_robot: float | None = None
    v_human: float | None = None

    def context(self) -> Context:
        """The extraction :class:`~nlp.extract.Context`: place, robot and override direction."""
        slowing = None
        if self.v_human is not None and self.v_human != 0:
            slowing = self.v_human < 0
        return Context(
            subject=self.place,
            robot=self.robot,
            robot_id=self.robot_id,
            zone=None if self.region else self.place,
            slowing=slowing,
            v_robot=self.v_robot,
        )

    def refused(self) -> Extraction | None:
        """The extraction of a text the extractor refuses (too long, only whitespace): no facts
        and the reason; ``None`` for a text it reads."""
        try:
            check_text(self.text)
        except RationaleInputError as exc:
            # A bad text in the store must not block the others (nor be retried forever).
            logger.warning("intervention %s: %s", self.iri, exc)
            return Extraction(text=self.text, facts=(), reason=str(exc))
        return None

    def begins(self, now: dt.datetime) -> dt.datetime:
        """When its facts begin: its time, or ``now`` when it has none or lies after ``now``."""
        moment = self.started_at or now
        if moment > now:
            logger.info(
                "intervention %s is stamped %s, after now (%s): its facts begin now",
                self.iri,
                moment.isoformat(),
                now.isoformat(),
            )
            return now
        return moment


@dataclass(frozen=True, slots=True)
class PendingResult:
    """What :func:`ingest_pending` did with one intervention (``stored`` is None on a dry run)."""

    intervention: PendingIntervention
    extraction: Extraction
    moment: dt.datetime
    stored: StoredRecord | None = None

    def to_json(self) -> dict[str, Any]:
        """``{"record": IRI, "facts": [...]}`` (and ``"reason"`` without facts), as ``--file``."""
        out: dict[str, Any] = {
            "record": self.intervention.iri,
            "facts": [f.to_json() for f in self.extraction.facts],
        }
        if self.extraction.reason:
            out["reason"] = self.extraction.reason
        return out


def _float(value: Any) -> float | None:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    return None


def _moment(value: Any) -> dt.datetime | None:
    if isinstance(value, dt.datetime):
        return value if value.tzinfo else value.replace(tzinfo=dt.UTC)
    if value is None:
        return None
    try:
        moment = dt.datetime.fromisoformat(str(value).replace("Z", "+00:00"))
    except ValueError:
        logger.warning("intervention time %r is not ISO 8601; ignored", value)
        return None
    return moment if moment.tzinfo else moment.replace(tzinfo=dt.UTC)


def pending_interventions(store: Store, *, site: str | None = None) -> list[PendingIntervention]:
    """The interventions with rationale text and nothing derived from them, oldest first.

    Parameters
    ----------
    site
        Only the interventions whose place belongs to this site (a zone it contains, or a cell
        region on its grid map); interventions without a place are then left out.

    Raises
    ------
    kg.StoreError
        When the store cannot be queried.
    """
    rows = store.select(_query("pending_interventions.rq")).python_rows()
    grouped: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        grouped.setdefault(str(row["intervention"]), []).append(row)
    out: list[PendingIntervention] = []
    for iri, group in grouped.items():

        def first(key: str, rows: list[dict[str, Any]] = group) -> Any:
            return next((r[key] for r in rows if r.get(key) is not None), None)

        sites = sorted(
            {str(r[k]) for r in group for k in ("mapSite", "zoneSite") if r.get(k) is not None}
        )
        if site is not None and site not in sites:
            continue
        places = sorted({str(r["place"]) for r in group if r.get("place") is not None})
        if len(places) > 1:
            logger.warning("intervention %s has %d places; using %s", iri, len(places), places[0])
        place = places[0] if places else None
        place_rows = [r for r in group if r.get("place") == place] or group
        chosen_site = site if site is not None else (sites[0] if sites else None)
        out.append(
            PendingIntervention(
                iri=iri,
                text=str(first("text")),
                record_id=first("recordId"),
                started_at=_moment(first("started")),
                robot=first("robot"),
                robot_id=None if first("robotId") is None else str(first("robotId")),
                author=None if first("author") is None else str(first("author")),
                place=place,
                region=bool(first("isRegion", place_rows)),
                place_map=first("placeMap", place_rows),
                site=chosen_site,
                v_robot=_float(first("vRobot")),
                v_human=_float(first("vHuman")),
            )
        )
    out.sort(key=lambda p: (p.started_at is None, p.started_at or dt.datetime.min, p.iri))
    return out


def ingest_pending(
    store: Store,
    extractor: RationaleExtractor,
    *,
    site: str | None = None,
    source: str = DEFAULT_SOURCE,
    dry_run: bool = False,
    now: dt.datetime | None = None,
    batch_size: int = 64,
) -> list[PendingResult]:
    """Extract and store the facts of every pending intervention (see the module docstring).

    Each intervention's facts begin at its ``prov:startedAtTime``, or at ``now`` when it has none
    or when it lies after ``now``: ``intero simulate-control`` stamps inputs at the run's start
    plus their simulated second, which can be minutes ahead of the wall clock, and knowledge that
    is stored now must count for plans made now.

    Parameters
    ----------
    extractor
        Its lexicon grounds the names in the texts (build it for ``site`` when one is given).
    site
        Only the interventions at this site (see :func:`pending_interventions`).
    source
        Rationale source of the facts (named graph ``GRAPH_SOURCE + slug(source)``).
    dry_run
        Extract without storing anything.
    now
        The current time (default: the clock), for the facts' beginning as above and the
        extraction marker.
    batch_size
        How many texts are parsed and embedded together.

    Returns
    -------
    list of PendingResult
        One per intervention, oldest first. A stored text the extractor refuses (longer than
        :data:`~nlp.records.MAX_TEXT_CHARS`, or only whitespace) gives no facts and its reason,
        and is marked read like any other.

    Raises
    ------
    kg.StoreError
        When the store fails (the interventions before the failing one stay stored).
    ValueError
        When ``batch_size`` is less than 1.
    """
    if batch_size < 1:
        raise ValueError(f"batch_size must be at least 1, not {batch_size}")
    moment_now = now or dt.datetime.now(dt.UTC)
    todo = pending_interventions(store, site=site)
    extractions = _extract_all(extractor, todo, batch_size=batch_size)
    moments = [p.begins(moment_now) for p in todo]
    stored: list[StoredRecord | None] = [None] * len(todo)
    if not dry_run:
        items = [
            DerivedToStore(p.iri, e, m) for p, e, m in zip(todo, extractions, moments, strict=True)
        ]
        stored = [*store_derived_facts_many(store, items, source=source, now=moment_now)]
    results = [
        PendingResult(p, e, m, s)
        for p, e, m, s in zip(todo, extractions, moments, stored, strict=True)
    ]
    logger.info("%d pending interventions read", len(results))
    return results


def _extract_all(
    extractor: RationaleExtractor, todo: list[PendingIntervention], *, batch_size: int
) -> list[Extraction]:
    """The extraction of each of ``todo``, in its order; the texts the extractor reads in
    batches of ``batch_size`` (:meth:`RationaleExtractor.extract_many` refuses a whole batch for
    one bad text, so those are set aside first)."""
    out = [p.refused() for p in todo]
    readable = [p for p, e in zip(todo, out, strict=True) if e is None]
    read: list[Extraction] = []
    for k in range(0, len(readable), batch_size):
        batch = [(p.text, p.context()) for p in readable[k : k + batch_size]]
        read += extractor.extract_many(batch, batch_size=batch_size)
    found = iter(read)
    return [e if e is not None else next(found) for e in out]
