"""Facts into the store with PROV-O provenance and OWL-Time validity (see docs/DESIGN.md).

- The intervention is an ``intero:Intervention`` (a ``prov:Activity``) with its author, robot,
  time, place, record id and the original text as a plain literal.
- Each fact is an ``rdf:Statement`` typed with its category class, ``prov:wasDerivedFrom`` the
  intervention, with confidence, span and an open ``time:Interval`` starting at the intervention.
- Everything goes into the named graph of its source (``GRAPH_SOURCE + slug``).
- IRIs are derived from the record id: re-ingesting a record replaces what it added before in
  ONE write (:meth:`kg.Store.replace`), so the store holds one copy of each record, and a failed
  re-ingestion leaves the earlier version as it was.
- A fact that contradicts a current one (same subject and predicate, opposite polarity, or a new
  value for a speed limit, margin or preference) closes the earlier interval at the new fact's
  beginning (``time:hasEnd``, ``prov:wasInvalidatedBy``); nothing is deleted. An earlier record
  ingested late is closed by the later facts already in the store.
- A wait called off (a negated task-sequence fact: "no need to wait for amr1") closes the same
  way the current waits of its robot with the same kind of precondition, for the same awaited
  robot and place where both say.

Only :class:`kg.terms` values reach the store (``store.insert`` and bound ``.rq`` queries), so
the text of a record can never change the store other than as a literal.
"""

from __future__ import annotations

__all__ = [
    "INTERVENTION_BASE",
    "PERSON_BASE",
    "PLACE_BASE",
    "DerivedToStore",
    "RecordToStore",
    "StoredRecord",
    "accounted_for_by",
    "current_facts",
    "ends",
    "fact_quads",
    "incompatible_with",
    "place_iri",
    "place_quads",
    "record_iri",
    "record_quads",
    "region_quads",
    "source_graph",
    "store_derived_facts",
    "store_derived_facts_many",
    "store_extraction",
    "store_extractions",
]

import datetime as dt
import logging
import re
import unicodedata
import urllib.parse
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from functools import cache, partial
from pathlib import Path
from typing import Any, Protocol, TypeVar

from kg import IRI, BNode, Literal, Quad, SelectResult, Store, StoreError, literal
from kg.knowledge import current_assertions
from kg.terms import Term, n3
from nlp.facts import CATEGORY_CLASS, Extraction, Fact
from nlp.records import RationaleRecord
from ontology.namespaces import GRAPH_MAPS, GRAPH_SOURCE, INTERO, PROV, RDF, RDFS, TIME, UNIT, XSD

logger = logging.getLogger(__name__)

INTERVENTION_BASE = "https://w3id.org/intero/intervention/"
PERSON_BASE = "https://w3id.org/intero/person/"
PLACE_BASE = "https://w3id.org/intero/place/"
_UNITS = {"m/s": UNIT["M-PER-SEC"], "m": UNIT.M}
# Predicates whose new value replaces the old one whatever the values are.
_VALUED = frozenset({INTERO.speedLimit, INTERO.safetyMargin, INTERO.preferred})


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


def slug(text: str) -> str:
    """A lower-case ASCII slug (letters, digits, ``-``), never empty."""
    ascii_text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    out = re.sub(r"[^a-z0-9]+", "-", ascii_text.lower()).strip("-")
    return out[:80] or "x"


def record_iri(record_id: str) -> IRI:
    """``https://w3id.org/intero/intervention/<percent-encoded id>``: one per record id."""
    return IRI(INTERVENTION_BASE + urllib.parse.quote(record_id, safe="-._~"))


def source_graph(source: str) -> IRI:
    """The named graph of a rationale source: ``https://w3id.org/intero/graph/source/<slug>``."""
    return IRI(GRAPH_SOURCE + slug(source))


def _stamp(moment: dt.datetime) -> Literal:
    return Literal(moment.astimezone(dt.UTC).isoformat().replace("+00:00", "Z"), XSD.dateTimeStamp)


def region_quads(
    map_iri: str, cell: tuple[int, int], radius_m: float | None
) -> tuple[IRI, list[Quad]]:
    """A cell region of a map (one cell, or a disc when ``radius_m`` is given) in the maps graph."""
    r, c = cell
    g = IRI(GRAPH_MAPS)
    if radius_m:
        node = IRI(f"{map_iri}/region/disc-{r}-{c}-{radius_m:g}m")
        extent = [
            Quad(node, IRI(INTERO.centerRow), literal(r), g),
            Quad(node, IRI(INTERO.centerCol), literal(c), g),
            Quad(node, IRI(INTERO.radius), literal(float(radius_m)), g),
        ]
    else:
        node = IRI(f"{map_iri}/region/cell-{r}-{c}")
        extent = [
            Quad(node, IRI(INTERO.rowMin), literal(r), g),
            Quad(node, IRI(INTERO.rowMax), literal(r), g),
            Quad(node, IRI(INTERO.colMin), literal(c), g),
            Quad(node, IRI(INTERO.colMax), literal(c), g),
        ]
    return node, [
        Quad(node, IRI(RDF.type), IRI(INTERO.CellRegion), g),
        Quad(node, IRI(INTERO.onMap), IRI(map_iri), g),
        *extent,
    ]


def _object_term(f: Fact) -> IRI | Literal | None:
    if f.object is not None:
        return IRI(f.object)
    if isinstance(f.value, bool):
        return literal(f.value)
    if isinstance(f.value, float):
        return literal(f.value)
    if f.category in ("traffic_rule", "other") and f.evidence:
        return Literal(f.evidence)
    return None


def record_quads(
    record: RationaleRecord,
    extraction: Extraction,
    *,
    graph: IRI,
    moment: dt.datetime,
    location: str | None = None,
    robot: str | None = None,
) -> tuple[IRI, list[tuple[IRI, Fact]], list[Quad]]:
    """The quads of one record: intervention, facts, intervals, preconditions."""
    rec = record_iri(record.record_id())
    g = graph
    q: list[Quad] = [
        Quad(rec, IRI(RDF.type), IRI(INTERO.Intervention), g),
        Quad(rec, IRI(RDF.type), IRI(PROV.Activity), g),
        Quad(rec, IRI(INTERO.recordId), Literal(record.record_id()), g),
        Quad(rec, IRI(INTERO.rationaleText), Literal(record.text), g),
        Quad(rec, IRI(PROV.startedAtTime), literal(moment.astimezone(dt.UTC)), g),
    ]
    if record.author:
        person = IRI(PERSON_BASE + slug(record.author))
        q += [
            Quad(rec, IRI(PROV.wasAssociatedWith), person, g),
            Quad(person, IRI(RDF.type), IRI(PROV.Person), g),
            Quad(person, IRI(RDFS.label), Literal(record.author), g),
        ]
    if robot:
        q.append(Quad(rec, IRI(INTERO.robot), IRI(robot), g))
    if location:
        q.append(Quad(rec, IRI(PROV.atLocation), IRI(location), g))
    if record.v_robot is not None:
        q.append(Quad(rec, IRI(INTERO.robotVelocity), literal(record.v_robot), g))
    if record.v_human is not None:
        q.append(Quad(rec, IRI(INTERO.humanIncrement), literal(record.v_human), g))
    facts, fq = fact_quads(rec, extraction, graph=g, moment=moment)
    return rec, facts, q + fq


def fact_quads(
    intervention: IRI, extraction: Extraction, *, graph: IRI, moment: dt.datetime
) -> tuple[list[tuple[IRI, Fact]], list[Quad]]:
    """The quads of the facts of one extraction, ``prov:wasDerivedFrom`` ``intervention``.

    Facts are ``<intervention>/fact/<i>``, valid from ``moment`` (an open ``time:Interval``).
    """
    rec, g = intervention, graph
    q: list[Quad] = []
    facts: list[tuple[IRI, Fact]] = []
    for i, f in enumerate(extraction.facts):
        node = IRI(f"{rec}/fact/{i}")
        facts.append((node, f))
        interval, begin = IRI(f"{node}/validity"), IRI(f"{node}/begin")
        q += [
            Quad(node, IRI(RDF.type), IRI(RDF.Statement), g),
            Quad(node, IRI(RDF.type), IRI(INTERO.Fact), g),
            Quad(node, IRI(RDF.type), IRI(CATEGORY_CLASS[f.category]), g),
            Quad(node, IRI(RDF.predicate), IRI(f.predicate), g),
            Quad(node, IRI(INTERO.polarity), literal(f.polarity), g),
            Quad(node, IRI(INTERO.confidence), literal(float(f.confidence)), g),
            Quad(node, IRI(INTERO.spanStart), literal(f.span[0]), g),
            Quad(node, IRI(INTERO.spanEnd), literal(f.span[1]), g),
            Quad(node, IRI(PROV.wasDerivedFrom), rec, g),
            Quad(node, IRI(INTERO.validDuring), interval, g),
            Quad(interval, IRI(RDF.type), IRI(TIME.Interval), g),
            Quad(interval, IRI(TIME.hasBeginning), begin, g),
            Quad(begin, IRI(RDF.type), IRI(TIME.Instant), g),
            Quad(begin, IRI(TIME.inXSDDateTimeStamp), _stamp(moment), g),
        ]
        if f.subject:
            q.append(Quad(node, IRI(RDF.subject), IRI(f.subject), g))
        if f.precondition is not None:
            q += _precondition_quads(node, f, g)
        else:
            obj = _object_term(f)
            if obj is not None:
                q.append(Quad(node, IRI(RDF.object), obj, g))
        if f.detail and f.category == "traffic_rule":
            q.append(Quad(node, IRI(INTERO.ruleDetail), Literal(f.detail), g))
        if isinstance(f.value, float) and not isinstance(f.value, bool):
            q.append(Quad(node, IRI(INTERO.value), literal(f.value), g))
            if f.unit in _UNITS:
                q.append(Quad(node, IRI(INTERO.unit), IRI(_UNITS[f.unit]), g))
    return facts, q


def _precondition_quads(node: IRI, f: Fact, g: IRI) -> list[Quad]:
    p = f.precondition
    assert p is not None
    pre = IRI(f"{node}/precondition")
    q = [
        Quad(node, IRI(RDF.object), pre, g),
        Quad(pre, IRI(RDF.type), IRI(INTERO.Precondition), g),
        Quad(pre, IRI(RDF.type), IRI(INTERO[p.kind]), g),
    ]
    for prop, value in (
        (INTERO.gates, p.gates),
        (INTERO.appliesTo, p.applies_to),
        (INTERO.clearedBy, p.cleared_by),
        (INTERO.atZone, p.at_zone if p.kind == "ObjectAvailableAt" else None),
    ):
        if value:
            q.append(Quad(pre, IRI(prop), IRI(value), g))
    if p.kind == "ObjectAvailableAt":
        obj = IRI(p.requires_object) if p.requires_object else IRI(f"{node}/object")
        q.append(Quad(pre, IRI(INTERO.requiresObject), obj, g))
        if not p.requires_object:
            q += [
                Quad(obj, IRI(RDF.type), IRI(INTERO.SiteObject), g),
                Quad(obj, IRI(RDFS.label), Literal(p.object_label or "object"), g),
            ]
    if p.kind == "TaskCompleted":
        task = IRI(p.requires_task) if p.requires_task else IRI(f"{node}/task")
        q.append(Quad(pre, IRI(INTERO.requiresTask), task, g))
        if not p.requires_task:
            q += [
                Quad(task, IRI(RDF.type), IRI(INTERO.Task), g),
                Quad(task, IRI(RDFS.label), Literal(p.task_label or "task"), g),
            ]
            if p.cleared_by:
                q.append(Quad(task, IRI(INTERO.assignedTo), IRI(p.cleared_by), g))
    return q


def _contradicts(new: Fact, new_object: Any, old_polarity: bool, old_object: Any) -> bool:
    """Whether ``new`` ends an earlier fact on the same subject and predicate.

    The same statement again (from another record) corroborates it: both stay current. A new
    value for a limit, margin or preference replaces the old one; an opposite polarity ends the
    same condition; and a condition ends the current ones the ontology declares incompatible
    with it (``intero:incompatibleWith``: "dry now" ends mud and puddles, not gravel).
    """
    if new.category in ("task_sequence", "other"):
        return False
    same_object = _term_key(old_object) == _term_key(new_object)
    if same_object and old_polarity == new.polarity:
        return False
    if new.predicate in _VALUED:
        return True  # a new limit, margin or preference replaces the old one
    if new.object is None and new.category == "terrain" and not new.polarity:
        # "dry now" (no object): the wet conditions are over
        return old_polarity and str(old_object) in incompatible_with(INTERO.DryGround)
    if same_object:
        return old_polarity != new.polarity
    return (
        new.polarity
        and old_polarity
        and new.object is not None
        and str(old_object) in incompatible_with(new.object)
    )


def _term_key(term: Any) -> Any:
    """A term as its value, for comparing a term read from the store with one built here: the
    store gives literals back in its canonical form (``"1"`` for ``"1.0"^^xsd:double``,
    ``xsd:dateTime`` for ``xsd:dateTimeStamp``, ``xsd:string`` for a plain literal)."""
    if not isinstance(term, Literal):
        return term
    if term.lang:
        return ("lang", term.value, term.lang.lower())
    value = term.to_python()
    if isinstance(value, bool):
        return ("bool", value)
    if isinstance(value, int | float):
        return ("number", float(value))
    if isinstance(value, dt.datetime):
        return ("time", value)
    return ("text", term.value, term.datatype or XSD.string)


@cache
def _incompatibilities() -> dict[str, frozenset[str]]:
    from nlp.lexicon import ontology_store

    pairs: dict[str, set[str]] = {}
    for row in ontology_store().select(_query("incompatible.rq")).rows:
        a, b = str(row["a"]), str(row["b"])
        pairs.setdefault(a, set()).add(b)
        pairs.setdefault(b, set()).add(a)  # intero:incompatibleWith is symmetric
    return {k: frozenset(v) for k, v in pairs.items()}


@cache
def _accounts() -> dict[str, frozenset[str]]:
    from nlp.lexicon import ontology_store

    pairs: dict[str, set[str]] = {}
    for row in ontology_store().select(_query("accounts_for.rq")).rows:
        pairs.setdefault(str(row["b"]), set()).add(str(row["a"]))
    return {k: frozenset(v) for k, v in pairs.items()}


def accounted_for_by(condition: str) -> frozenset[str]:
    """The conditions that explain ``condition`` when stated beside it (``intero:accountsFor``):
    snow, mud, puddles... for a slippery surface."""
    return _accounts().get(str(condition), frozenset())


@cache
def _ended_by() -> dict[str, frozenset[str]]:
    from nlp.lexicon import ontology_store

    words: dict[str, set[str]] = {}
    for row in ontology_store().select(_query("ended_by.rq")).python_rows():
        words.setdefault(str(row["word"]).lower(), set()).add(str(row["condition"]))
    return {k: frozenset(v) for k, v in words.items()}


def ends(word: str, condition: str | None) -> bool:
    """Whether a word of clearing ends ``condition``: a word some conditions list
    (``intero:endedBy``: "settled" for dust) ends only those, any other ends all."""
    only = _ended_by().get(word.lower())
    return only is None or (condition is not None and str(condition) in only)


def incompatible_with(condition: str) -> frozenset[str]:
    """The conditions the ontology declares incompatible with ``condition`` (both directions)."""
    return _incompatibilities().get(str(condition), frozenset())


@dataclass(frozen=True, slots=True)
class StoredRecord:
    """What :func:`store_extraction` wrote: the intervention, its facts, and the facts it closed."""

    record: IRI
    graph: IRI
    facts: tuple[tuple[IRI, Fact], ...]
    closed: tuple[IRI, ...]
    triples: int


def _to_dt(term: Any) -> dt.datetime | None:
    if isinstance(term, Literal):
        try:
            return dt.datetime.fromisoformat(term.value.replace("Z", "+00:00"))
        except ValueError:
            return None
    return None


@dataclass(frozen=True, slots=True)
class RecordToStore:
    """One record for :func:`store_extractions`: its extraction, and where and for which robot.

    ``extra_quads`` are written in the same transaction (the record's cell region).
    """

    record: RationaleRecord
    extraction: Extraction
    location: str | None = None
    robot: str | None = None
    extra_quads: tuple[Quad, ...] = ()


def store_extraction(
    store: Store,
    record: RationaleRecord,
    extraction: Extraction,
    *,
    source: str,
    location: str | None = None,
    robot: str | None = None,
    extra_quads: Iterable[Quad] = (),
    now: dt.datetime | None = None,
) -> StoredRecord:
    """Write one record and its facts; replace an earlier version of the same record id.

    Parameters
    ----------
    source
        The rationale source (file name, ``cli``, an author): its named graph holds the record.
    location, robot
        IRIs of where the intervention happened and of the robot.
    extra_quads
        Quads to add in the same transaction (the record's cell region).
    now
        The intervention time when the record has none (default: the current time).

    The earlier version of the record (everything :func:`_stored_record_quads` finds) is removed
    and the new one added by one :meth:`kg.Store.replace`: when it fails, the earlier version is
    still there, whole. The contradiction check looks at the store as it will be, without the
    earlier version (one query per fact; :func:`store_extractions` stores many records with one
    query for all of them).

    Raises
    ------
    kg.StoreError
        When the store refuses a query or the write (the store is then unchanged).
    """
    item = RecordToStore(record, extraction, location, robot, tuple(extra_quads))
    earlier = _stored_record_quads(store, record_iri(record.record_id()))
    lookup = partial(_facts_about, store)
    stored, _ = _store_record(store, item, earlier=earlier, lookup=lookup, source=source, now=now)
    return stored


def store_extractions(
    store: Store,
    items: Sequence[RecordToStore],
    *,
    source: str,
    now: dt.datetime | None = None,
) -> list[StoredRecord]:
    """Store ``items`` in order, each as :func:`store_extraction` stores it, with fewer queries.

    Each record is still written in its own transaction (a failure leaves the records before it
    stored and the failed one as it was), and each sees the store as the records before it left
    it: the facts about every subject and predicate the records name, and which records are
    stored already, are read in one query each up front and then kept up to date with what each
    record writes (read again when something else wrote to the store in between, or when the
    store cannot tell: :meth:`kg.Store.state_token` ``None``).

    Raises
    ------
    kg.StoreError
        When the store refuses a query or a write.
    """
    facts = _FactIndex(store)
    known = _known_records(store, [record_iri(item.record.record_id()) for item in items])
    out: list[StoredRecord] = []
    for item, current in facts.in_turn(items):
        rec = record_iri(item.record.record_id())
        if current and rec not in known:
            earlier: list[Quad] = []
        else:
            earlier = _stored_record_quads(store, rec)  # asks the store whether it is there
        stored, written = _store_record(
            store, item, earlier=earlier, lookup=facts.rows, source=source, now=now
        )
        facts.written(rec, removed=bool(earlier), added=written)
        known.add(rec)
        out.append(stored)
    return out


def _store_record(
    store: Store,
    item: RecordToStore,
    *,
    earlier: Sequence[Quad],
    lookup: _Lookup,
    source: str,
    now: dt.datetime | None,
) -> tuple[StoredRecord, list[Quad]]:
    """Write one record (replacing ``earlier``, its stored version); returns what was written."""
    record = item.record
    rec = record_iri(record.record_id())
    # A record ingested again without a time keeps the time it was first stored with: the same
    # record gives the same quads, and no other record's validity moves.
    moment = record.time or _stored_time(earlier, rec) or now or dt.datetime.now(dt.UTC)
    graph = source_graph(source)
    rec, facts, quads = record_quads(
        record,
        item.extraction,
        graph=graph,
        moment=moment,
        location=item.location,
        robot=item.robot,
    )
    extra = list(item.extra_quads)
    quads += place_quads(facts, anchor=_anchor(extra, item.location), graph=graph)
    closing, closed = _closing_quads(
        lookup, rec, facts, moment=moment, graph=graph, replacing=True, store=store
    )
    written = [*extra, *quads, *closing]
    if earlier or any(isinstance(q.subject, BNode) or isinstance(q.object, BNode) for q in written):
        removed, added = store.replace(earlier, written)
    else:
        # Nothing to remove: an insert is one transaction too, without an update to parse.
        removed, added = 0, store.insert(written)
    logger.info(
        "stored record %s: %d facts, %d closed, %d triples (%d of an earlier version replaced)",
        rec,
        len(facts),
        len(closed),
        added,
        removed,
    )
    return StoredRecord(rec, graph, tuple(facts), tuple(closed), added), written


def _stored_time(quads: Sequence[Quad], rec: IRI) -> dt.datetime | None:
    for q in quads:
        if q.subject == rec and q.predicate == IRI(PROV.startedAtTime):
            return _to_dt(q.object)
    return None


def _anchor(extra: Sequence[Quad], location: str | None) -> str | None:
    """The record's cell region (from its grounding quads), else its location."""
    for q in extra:
        if q.predicate == IRI(RDF.type) and q.object == IRI(INTERO.CellRegion):
            return str(q.subject)
    return location


def place_iri(words: str, *, scope: str | None = None) -> IRI:
    """The IRI of a mentioned place: one per site (or map) and normalised words, so that two
    records naming "the tool store" share it and resolving it once serves both."""
    key = slug(scope or "any")
    return IRI(f"{PLACE_BASE}{key}/{slug(words)}")


def place_quads(facts: Sequence[tuple[IRI, Fact]], *, anchor: str | None, graph: IRI) -> list[Quad]:
    """The ``intero:MentionedPlace`` nodes the facts are about: label, anchor, not resolved,
    and the candidates of an ambiguous mention."""
    out: list[Quad] = []
    seen: set[str] = set()
    for _, f in facts:
        if not f.place_unresolved or not f.subject or f.subject in seen:
            continue
        seen.add(f.subject)
        node = IRI(f.subject)
        out += [
            Quad(node, IRI(RDF.type), IRI(INTERO.MentionedPlace), graph),
            Quad(node, IRI(RDFS.label), Literal(f.zone_label or "place"), graph),
            Quad(node, IRI(INTERO.resolved), literal(False), graph),
        ]
        if anchor:
            out.append(Quad(node, IRI(INTERO.anchor), IRI(anchor), graph))
        out += [Quad(node, IRI(INTERO.candidate), IRI(c), graph) for c in f.candidates]
    return out


def _stored_record_quads(store: Store, rec: IRI) -> list[Quad]:
    """The quads an earlier ingestion of ``rec`` wrote: about ``rec`` or ``<rec>/...``, any graph.

    Quads holding a blank node (never written by intero) cannot be named in a removal: they
    are left in place, with a warning.
    """
    if not store.ask(_query("record_known.rq"), {"record": rec}):
        return []  # a new record (the usual case): no scan of the whole store
    rows = store.select(
        _query("record_quads.rq"), {"record": Literal(str(rec)), "prefix": Literal(f"{rec}/")}
    ).rows
    quads: list[Quad] = []
    kept = 0
    for row in rows:
        s, p, o, g = row.get("s"), row.get("p"), row.get("o"), row.get("g")
        if isinstance(s, BNode) or isinstance(o, BNode):
            kept += 1
            continue
        if isinstance(s, IRI) and isinstance(p, IRI) and o is not None and isinstance(g, IRI):
            quads.append(Quad(s, p, o, g))
    if kept:
        logger.warning("record %s: %d quads with blank nodes about it are left in place", rec, kept)
    return quads


_Lookup = Callable[[IRI, IRI], list[dict[str, Any]]]
"""The stored facts about a subject and predicate, as rows of ``facts_about.rq``."""
_ROW_ORDER = ("fact", "g", "iv", "e", "end", "object", "polarity", "begin", "record")
_CHUNK = 256  # VALUES rows per query


def _facts_about(store: Store, subject: IRI, predicate: IRI) -> list[dict[str, Any]]:
    rows = store.select(_query("facts_about.rq"), {"subject": subject, "predicate": predicate})
    return list(rows.rows)


def _row_order(row: dict[str, Any]) -> tuple[str, ...]:
    # The store returns rows in no set order; the closing instants are numbered in this one.
    return tuple(repr(_term_key(row.get(k))) for k in _ROW_ORDER)


def _pairs(extraction: Extraction) -> list[tuple[IRI, IRI]]:
    """The (subject, predicate) pairs whose stored facts :func:`_closing_quads` looks at."""
    return [
        (IRI(f.subject), IRI(f.predicate))
        for f in extraction.facts
        if f.category not in ("task_sequence", "other") and f.subject
    ]


def _with_values(query: str, variables: Sequence[str], rows: Iterable[Sequence[Term]]) -> str:
    """``query`` with ``rows`` in its empty ``VALUES (?v ...) { }`` block, each term serialised
    by :func:`kg.terms.n3` (no text can change the query).

    Raises
    ------
    kg.StoreError
        For a term :func:`kg.terms.n3` refuses.
    """
    head = "VALUES (" + " ".join(f"?{v}" for v in variables) + ")"
    slot = head + " { }"
    if slot not in query:
        raise StoreError(f"the query has no empty {slot} block to fill")
    try:
        data = " ".join("(" + " ".join(n3(t) for t in row) + ")" for row in rows)
    except ValueError as exc:
        raise StoreError(str(exc)) from exc
    return query.replace(slot, f"{head} {{ {data} }}", 1)


def _select_values(
    store: Store, name: str, variables: Sequence[str], rows: Sequence[Sequence[Term]]
) -> Iterator[dict[str, Any]]:
    """The rows of query ``name`` with ``rows`` in its ``VALUES`` block, :data:`_CHUNK` of them
    per query (a long ``VALUES`` block is more than some endpoints take in one request).

    Raises
    ------
    kg.StoreError
        When a query fails.
    """
    for k in range(0, len(rows), _CHUNK):
        yield from store.select(_with_values(_query(name), variables, rows[k : k + _CHUNK])).rows


def _known_records(store: Store, records: Sequence[IRI]) -> set[IRI]:
    """Those of ``records`` that are stored (:func:`_stored_record_quads` has something to find)."""
    todo = [(r,) for r in dict.fromkeys(records)]
    return {
        IRI(str(row["record"]))
        for row in _select_values(store, "records_known.rq", ["record"], todo)
    }


def _about_record(q: Quad, rec: IRI) -> bool:
    """Whether an earlier ingestion of ``rec`` wrote ``q`` (the filter of ``record_quads.rq``;
    quads holding a blank node are never removed)."""
    if isinstance(q.subject, BNode) or isinstance(q.object, BNode):
        return False
    prefix = f"{rec}/"
    if q.subject == rec or q.subject.startswith(prefix):
        return True
    return isinstance(q.object, IRI) and (q.object == rec or q.object.startswith(prefix))


class _Extracted(Protocol):
    @property
    def extraction(self) -> Extraction: ...


_Item = TypeVar("_Item", bound=_Extracted)
_ANY = object()
_FACT_PARTS = frozenset(
    {
        RDF.subject,
        RDF.predicate,
        RDF.type,
        RDF.object,
        INTERO.polarity,
        INTERO.validDuring,
        PROV.wasDerivedFrom,
        TIME.hasBeginning,
        TIME.hasEnd,
        TIME.inXSDDateTimeStamp,
    }
)


class _FactIndex:
    """The quads ``facts_about.rq`` reads for some (subject, predicate) pairs: read from the store
    in one query (``facts_about_many.rq``) and kept as each record written leaves the store, so
    that the contradiction check of the next record is answered here as ``facts_about.rq`` would
    answer it from the store.

    The quads of a fact's own graph keep it; its object and the ends of its interval are read
    over all graphs (as the query reads them), so they are kept with graph ``None``.
    """

    def __init__(self, store: Store) -> None:
        self._store = store
        self._pairs: set[tuple[str, str]] = set()
        self._quads: set[Quad] = set()
        self._objects: dict[tuple[Any, str], set[tuple[Any, IRI | None]]] = {}
        self._facts: dict[Any, set[tuple[Any, IRI | None]]] = {}  # rdf:subject -> (fact, graph)

    def clear(self) -> None:
        self._pairs.clear()
        self._quads.clear()
        self._objects.clear()
        self._facts.clear()

    def fetch(self, pairs: Iterable[tuple[IRI, IRI]]) -> None:
        """Read the stored facts about those of ``pairs`` not read yet.

        Raises
        ------
        kg.StoreError
            When the query fails.
        """
        todo = [p for p in dict.fromkeys(pairs) if p not in self._pairs]
        for row in _select_values(
            self._store, "facts_about_many.rq", ["subject", "predicate"], todo
        ):
            self._add_row(row)
        self._pairs.update(todo)

    def in_turn(self, items: Sequence[_Item]) -> Iterator[tuple[_Item, bool]]:
        """``items`` in order, each with whether the store is as the items before it left it.

        The facts about every pair the items name are read in one query up front; before each
        item, those it needs are read again if something else wrote to the store in between
        (or the store cannot tell: :meth:`kg.Store.state_token` ``None``). The caller writes the
        item and tells :meth:`written` before asking for the next.

        Raises
        ------
        kg.StoreError
            When a query fails.
        """
        self.fetch([p for item in items for p in _pairs(item.extraction)])
        token = self._store.state_token()
        for item in items:
            current = token is not None and self._store.state_token() == token
            if not current:
                self.clear()  # written to by something else: read again what this item needs
            self.fetch(_pairs(item.extraction))
            yield item, current
            token = self._store.state_token()

    def _add_row(self, row: dict[str, Any]) -> None:
        fact, g, iv, b = row["fact"], IRI(str(row["g"])), row["iv"], row["b"]
        quads = [
            Quad(fact, IRI(RDF.subject), row["subject"], g),
            Quad(fact, IRI(RDF.predicate), row["predicate"], g),
            Quad(fact, IRI(RDF.type), IRI(INTERO.Fact), g),
            Quad(fact, IRI(INTERO.polarity), row["polarity"], g),
            Quad(fact, IRI(INTERO.validDuring), iv, g),
            Quad(fact, IRI(PROV.wasDerivedFrom), row["record"], g),
            Quad(iv, IRI(TIME.hasBeginning), b, g),
            Quad(b, IRI(TIME.inXSDDateTimeStamp), row["begin"], g),
        ]
        if row.get("object") is not None:
            quads.append(Quad(fact, IRI(RDF.object), row["object"], None))
        if row.get("e") is not None:
            quads.append(Quad(iv, IRI(TIME.hasEnd), row["e"], None))
            quads.append(Quad(row["e"], IRI(TIME.inXSDDateTimeStamp), row["end"], None))
        for q in quads:
            self._add(q)

    def _add(self, q: Quad) -> None:
        if q in self._quads:
            return
        self._quads.add(q)
        self._objects.setdefault((q.subject, q.predicate), set()).add((q.object, q.graph))
        if q.predicate == RDF.subject:
            self._facts.setdefault(q.object, set()).add((q.subject, q.graph))

    def written(self, rec: IRI, *, removed: bool, added: Iterable[Quad]) -> None:
        """Record that the store now holds ``added`` and, when ``removed``, no longer holds what
        an earlier ingestion of ``rec`` wrote."""
        if removed:
            kept = [q for q in self._quads if not _about_record(q, rec)]
            if len(kept) < len(self._quads):
                self._quads.clear()
                self._objects.clear()
                self._facts.clear()
                for q in kept:
                    self._add(q)
        for q in added:
            if q.predicate in _FACT_PARTS and (q.predicate != RDF.type or q.object == INTERO.Fact):
                self._add(q)

    def _values(self, subject: Any, predicate: str, graph: Any = _ANY) -> list[Any]:
        found = self._objects.get((subject, predicate), ())
        return list(dict.fromkeys(o for o, g in found if graph is _ANY or g == graph))

    def rows(self, subject: IRI, predicate: IRI) -> list[dict[str, Any]]:
        """The rows ``facts_about.rq`` gives for ``subject`` and ``predicate`` (in no set order).

        Raises
        ------
        kg.StoreError
            When the pair was not read yet and the query fails.
        """
        self.fetch([(subject, predicate)])
        out: list[dict[str, Any]] = []
        for fact, g in list(self._facts.get(subject, ())):
            if g is None or predicate not in self._values(fact, RDF.predicate, g):
                continue
            if INTERO.Fact not in self._values(fact, RDF.type, g):
                continue
            objects = self._values(fact, RDF.object) or [None]
            for polarity in self._values(fact, INTERO.polarity, g):
                for record in self._values(fact, PROV.wasDerivedFrom, g):
                    for iv in self._values(fact, INTERO.validDuring, g):
                        ends = [
                            (e, end)
                            for e in self._values(iv, TIME.hasEnd)
                            for end in self._values(e, TIME.inXSDDateTimeStamp)
                        ] or [(None, None)]
                        for b in self._values(iv, TIME.hasBeginning, g):
                            for begin in self._values(b, TIME.inXSDDateTimeStamp, g):
                                for obj in objects:
                                    for e, end in ends:
                                        row = {
                                            "fact": fact,
                                            "g": g,
                                            "polarity": polarity,
                                            "iv": iv,
                                            "begin": begin,
                                            "record": record,
                                            "object": obj,
                                            "e": e,
                                            "end": end,
                                        }
                                        out.append({k: v for k, v in row.items() if v is not None})
        return out


def _closing_quads(
    lookup: _Lookup,
    rec: IRI,
    facts: Sequence[tuple[IRI, Fact]],
    *,
    moment: dt.datetime,
    graph: IRI,
    replacing: bool = False,
    store: Store | None = None,
) -> tuple[list[Quad], list[IRI]]:
    """Ends for the earlier facts the new ones contradict, and for the new ones already over.

    ``lookup`` gives the stored facts about a subject and predicate. ``replacing``: ``rec``'s own
    earlier version is about to be removed, so its facts and the ends it put on other facts'
    intervals are ignored (as if it were gone already). ``store`` tells what the preconditions
    of earlier waits are, which a wait called off (a negated task-sequence fact) ends.
    """
    own = f"{rec}/" if replacing else None

    def is_own(term: Any) -> bool:
        return own is not None and isinstance(term, IRI) and str(term).startswith(own)

    quads: list[Quad] = []
    closed: list[IRI] = []
    stamp = _stamp(moment)
    earlier_in_record: list[tuple[IRI, Fact, Any]] = []
    ends: dict[IRI, list[dt.datetime]] = {}
    for node, f in facts:
        if f.until is not None:
            ends.setdefault(node, []).append(_until_moment(moment, f.until))
        if f.category == "task_sequence" and not f.polarity and f.subject and store is not None:
            rows = sorted(lookup(IRI(f.subject), IRI(f.predicate)), key=_row_order)
            rows = _waits_called_off(store, f, [r for r in rows if not is_own(r["fact"])])
            new_obj = None
        elif f.category in ("task_sequence", "other") or not f.subject:
            continue
        else:
            new_obj = _object_term(f)
            rows = sorted(lookup(IRI(f.subject), IRI(f.predicate)), key=_row_order)
        ended = {
            str(r["fact"]) for r in rows if r.get("end") is not None and not is_own(r.get("e"))
        }
        for row in rows:
            if is_own(row["fact"]) or str(row["fact"]) in closed:
                continue
            polarity = row["polarity"]
            old_pol = isinstance(polarity, Literal) and polarity.value in ("true", "1")
            if f.category == "task_sequence":
                if not old_pol:
                    continue
            elif not _contradicts(f, new_obj, old_pol, row.get("object")):
                continue
            begin = _to_dt(row["begin"])
            if begin is None:
                continue
            if begin <= moment and str(row["fact"]) not in ended:
                iv, g_old, old_fact = IRI(str(row["iv"])), IRI(str(row["g"])), IRI(str(row["fact"]))
                end = IRI(f"{rec}/closes/{len(closed)}")
                quads += [
                    Quad(iv, IRI(TIME.hasEnd), end, g_old),
                    Quad(end, IRI(RDF.type), IRI(TIME.Instant), g_old),
                    Quad(end, IRI(TIME.inXSDDateTimeStamp), stamp, g_old),
                    Quad(old_fact, IRI(PROV.wasInvalidatedBy), rec, g_old),
                ]
                closed.append(old_fact)
            elif begin > moment:
                # an earlier record ingested late: the later fact already stored ends this one
                ends.setdefault(node, []).append(begin)
        for other_node, other, other_obj in earlier_in_record:
            if (other.subject, other.predicate) == (f.subject, f.predicate) and _contradicts(
                f, new_obj, other.polarity, other_obj
            ):
                ends.setdefault(other_node, []).append(moment)
                closed.append(other_node)
        earlier_in_record.append((node, f, new_obj))
    for node, times in ends.items():
        quads += _end_quads(node, min(times), graph)
    return quads, closed


def _waits_called_off(store: Store, f: Fact, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Those of ``rows`` (stored waits of ``f``'s subject) that the wait called off in ``f`` ends:
    the same kind of precondition, for the same awaited robot and, when the text named a place,
    at the same place, wherever both say.

    Raises
    ------
    kg.StoreError
        When the store refuses the query.
    """
    pre = f.precondition
    nodes = [r["object"] for r in rows if isinstance(r.get("object"), IRI)]
    if pre is None or not nodes:
        return []
    details: dict[str, list[dict[str, Any]]] = {}
    for d in _select_values(store, "precondition_details.rq", ["pre"], [(n,) for n in nodes]):
        details.setdefault(str(d["pre"]), []).append(d)

    def fits(d: dict[str, Any]) -> bool:
        if str(d["kind"]) != INTERO[pre.kind]:
            return False
        by, gates = d.get("by"), d.get("gates")
        if pre.cleared_by and by is not None and str(by) != pre.cleared_by:
            return False
        return not (f.zone_label and pre.gates and gates is not None and str(gates) != pre.gates)

    return [r for r in rows if any(fits(d) for d in details.get(str(r.get("object")), ()))]


def store_derived_facts(
    store: Store,
    intervention: str,
    extraction: Extraction,
    *,
    source: str,
    moment: dt.datetime,
    now: dt.datetime | None = None,
) -> StoredRecord:
    """Write the facts of ``extraction`` as derived from an intervention already in the store.

    Unlike :func:`store_extraction`, the intervention is not (re)described: its own triples stay
    as they are, wherever they are. Besides the facts (``<intervention>/fact/<i>``, valid from
    ``moment``, closing the earlier facts they contradict), one ``prov:Entity``
    ``<intervention>/extraction`` ``prov:wasDerivedFrom`` the intervention records that it was
    read (``prov:generatedAtTime`` ``now``; ``rdfs:comment`` the reason when there is no fact),
    so that an intervention without facts is not read again. All in one insert.

    Parameters
    ----------
    intervention
        IRI of the ``intero:Intervention``.
    source
        The rationale source: its named graph (:func:`source_graph`) receives the facts.
    moment
        When the facts begin to hold (the intervention's time).
    now
        When the extraction happened (default: the current time).

    Raises
    ------
    kg.StoreError
        When the store refuses the query or the insert.
    """
    item = DerivedToStore(intervention, extraction, moment)
    lookup = partial(_facts_about, store)
    stored, _ = _store_derived(store, item, lookup=lookup, source=source, now=now)
    return stored


@dataclass(frozen=True, slots=True)
class DerivedToStore:
    """One intervention for :func:`store_derived_facts_many`: its extraction, and when its facts
    begin to hold."""

    intervention: str
    extraction: Extraction
    moment: dt.datetime


def store_derived_facts_many(
    store: Store, items: Sequence[DerivedToStore], *, source: str, now: dt.datetime | None = None
) -> list[StoredRecord]:
    """What :func:`store_derived_facts` stores for each of ``items``, in order, with one query
    for all the contradiction checks (as :func:`store_extractions` does for records).

    One insert per intervention: a failure leaves those before it stored and the failed one as
    it was. Each sees the store as those before it left it (a later one's fact closes an
    earlier one's): the facts about every subject and predicate the items name are read up
    front and kept up to date as each is written.

    Raises
    ------
    kg.StoreError
        When the store refuses a query or an insert.
    """
    facts = _FactIndex(store)
    out: list[StoredRecord] = []
    for item, _ in facts.in_turn(items):
        stored, written = _store_derived(store, item, lookup=facts.rows, source=source, now=now)
        facts.written(stored.record, removed=False, added=written)
        out.append(stored)
    return out


def _store_derived(
    store: Store,
    item: DerivedToStore,
    *,
    lookup: _Lookup,
    source: str,
    now: dt.datetime | None,
) -> tuple[StoredRecord, list[Quad]]:
    """Insert one intervention's facts and extraction marker; returns what was written."""
    rec, extraction, moment = IRI(item.intervention), item.extraction, item.moment
    graph = source_graph(source)
    facts, quads = fact_quads(rec, extraction, graph=graph, moment=moment)
    closing, closed = _closing_quads(lookup, rec, facts, moment=moment, graph=graph, store=store)
    marker = IRI(f"{rec}/extraction")
    quads += [
        *closing,
        Quad(marker, IRI(RDF.type), IRI(PROV.Entity), graph),
        Quad(marker, IRI(PROV.wasDerivedFrom), rec, graph),
        Quad(marker, IRI(PROV.generatedAtTime), literal(now or dt.datetime.now(dt.UTC)), graph),
    ]
    if extraction.reason:
        quads.append(Quad(marker, IRI(RDFS.comment), Literal(extraction.reason), graph))
    added = store.insert(quads)
    logger.info(
        "stored %d facts of intervention %s (%d closed, %d triples)",
        len(facts),
        rec,
        len(closed),
        added,
    )
    return StoredRecord(rec, graph, tuple(facts), tuple(closed), added), quads


def _until_moment(moment: dt.datetime, until: tuple[int, int]) -> dt.datetime:
    """The first moment after ``moment`` at ``until`` o'clock (in ``moment``'s time zone)."""
    end = moment.replace(hour=until[0], minute=until[1], second=0, microsecond=0)
    return end if end > moment else end + dt.timedelta(days=1)


def _end_quads(node: IRI, end_time: dt.datetime, graph: IRI) -> list[Quad]:
    end = IRI(f"{node}/end")
    return [
        Quad(IRI(f"{node}/validity"), IRI(TIME.hasEnd), end, graph),
        Quad(end, IRI(RDF.type), IRI(TIME.Instant), graph),
        Quad(end, IRI(TIME.inXSDDateTimeStamp), _stamp(end_time), graph),
    ]


def current_facts(store: Store, *, now: dt.datetime | None = None) -> SelectResult:
    """Facts extracted from rationale that hold at ``now`` (the one rule of
    :mod:`kg.knowledge`), with their provenance, ordered by beginning.

    Variables: ``fact category subject predicate object value confidence begin intervention
    recordId text author graph``.

    Raises
    ------
    kg.StoreError
        When the query fails.
    """
    known = current_assertions(store, now)
    facts = sorted(
        (a for a in known.assertions if a.is_fact),
        key=lambda a: (a.begin or dt.datetime.min.replace(tzinfo=dt.UTC), a.source),
    )
    rows: list[dict[str, Any]] = []
    for a in facts:
        row: dict[str, Any] = {
            "fact": IRI(a.source),
            "category": literal(a.category),
            "predicate": IRI(a.predicate),
            "object": a.obj,
        }
        optional: dict[str, Any] = {
            "subject": IRI(a.subject) if a.subject else None,
            "value": literal(a.value) if a.value is not None else None,
            "confidence": literal(a.confidence) if a.confidence is not None else None,
            "begin": literal(a.begin) if a.begin is not None else None,
            "intervention": IRI(a.intervention) if a.intervention else None,
            "recordId": literal(a.record_id) if a.record_id else None,
            "text": literal(a.text) if a.text else None,
            "author": literal(a.author) if a.author else None,
            "graph": IRI(a.graph) if a.graph else None,
        }
        row.update({k: v for k, v in optional.items() if v is not None})
        rows.append(row)
    return SelectResult(variables=list(_CURRENT_VARS), rows=rows)


_CURRENT_VARS = (
    "fact",
    "category",
    "subject",
    "predicate",
    "object",
    "value",
    "confidence",
    "begin",
    "intervention",
    "recordId",
    "text",
    "author",
    "graph",
)
