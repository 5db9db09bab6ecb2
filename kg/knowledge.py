"""One meaning of "current knowledge", for the compiler, the task-space hypergraph and nlp.

An *assertion* says something about a place (zone, region, obstacle) or a robot or task: either
site data (a direct triple such as ``:ramp intero:hasTerrain intero:Gravel``) or a fact extracted
from rationale (an ``rdf:Statement`` with the same predicate, polarity, validity interval and
provenance). The rule, stated once:

- site data always holds, and counts as the earliest assertion;
- a fact holds at ``now`` when its polarity is true (absent means true), its interval has begun
  (no beginning, or one not after ``now``) and has not ended (no end, or one after ``now``);
- a negated fact (polarity false) that holds in that sense *withdraws* the same statement
  (subject, predicate, object) asserted at or before its beginning; it asserts nothing itself.

Categories come from the ontology's data: a fact's class carries ``intero:categoryName``; a
direct-assertion property carries the ``intero:factClass`` whose facts state it. The store's
ontology is used, completed from ``ontology/intero.ttl`` when the store holds none.
"""

from __future__ import annotations

__all__ = [
    "Assertion",
    "Categories",
    "CurrentKnowledge",
    "all_assertions",
    "categories",
    "current_assertions",
    "map_assertions",
]

import datetime as dt
import logging
from collections.abc import Collection, Iterable, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from kg.store import Store
from kg.terms import IRI, Literal, Term

logger = logging.getLogger(__name__)


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


@dataclass(frozen=True, slots=True)
class Categories:
    """The ontology's categories: Fact class -> name, and assertion property -> name."""

    of_class: dict[str, str]
    of_property: dict[str, str]


def _read_categories(store: Store) -> Categories:
    of_class: dict[str, str] = {}
    of_property: dict[str, str] = {}
    for row in store.select(_query("fact_classes.rq")).rows:
        cls, cat, prop = row.get("class"), row.get("category"), row.get("property")
        if not isinstance(cat, Literal):
            continue
        of_class[str(cls)] = cat.value
        if isinstance(prop, IRI):
            of_property[str(prop)] = cat.value
    return Categories(of_class, of_property)


@cache
def _ontology_categories() -> Categories:
    from kg._oxigraph import OxigraphStore
    from ontology.loader import ontology_turtle

    private = OxigraphStore()
    private.load(ontology_turtle(), format="turtle")
    return _read_categories(private)


def categories(store: Store | None) -> Categories:
    """The categories of the store's ontology, completed from the ontology file (the file's
    alone for ``None``).

    Raises
    ------
    StoreError
        When the store fails.
    """
    base = _ontology_categories()
    if store is None:
        return base
    found = _read_categories(store)
    return Categories(base.of_class | found.of_class, base.of_property | found.of_property)


@dataclass(frozen=True, slots=True)
class Assertion:
    """One assertion (see the module docstring). ``source`` is the fact's IRI, or for site data
    the place itself; ``obj`` the object term; provenance fields are ``None`` for site data."""

    source: str
    is_fact: bool
    subject: str | None
    predicate: str
    obj: Term
    category: str
    polarity: bool = True
    begin: dt.datetime | None = None
    end: dt.datetime | None = None
    graph: str | None = None
    confidence: float | None = None
    value: float | None = None
    intervention: str | None = None
    record_id: str | None = None
    text: str | None = None
    author: str | None = None

    @property
    def statement(self) -> tuple[str | None, str, str]:
        """``(subject, predicate, object)``: what a negation withdraws."""
        return (self.subject, self.predicate, str(self.obj))

    def in_force(self, now: dt.datetime) -> bool:
        """Whether the assertion's interval holds at ``now`` (polarity aside)."""
        if not self.is_fact:
            return True
        return (self.begin is None or self.begin <= now) and (self.end is None or self.end > now)


@dataclass(frozen=True, slots=True)
class CurrentKnowledge:
    """The assertions that hold at ``now``, and the next instant at which that may change."""

    now: dt.datetime
    assertions: tuple[Assertion, ...]
    next_change: dt.datetime | None


def _when(term: Term | None) -> dt.datetime | None:
    if not isinstance(term, Literal):
        return None
    try:
        value = dt.datetime.fromisoformat(term.value.replace("Z", "+00:00"))
    except ValueError:
        logger.warning("ignoring a malformed time %r", term.value)
        return None
    return value if value.tzinfo is not None else value.replace(tzinfo=dt.UTC)


def _truth(term: Term | None) -> bool:
    if not isinstance(term, Literal):
        return True
    return term.value.strip().lower() not in ("false", "0")


def _number(term: Term | None) -> float | None:
    if not isinstance(term, Literal):
        return None
    try:
        return float(term.value)
    except ValueError:
        return None


def _text(term: Term | None) -> str | None:
    return term.value if isinstance(term, Literal) else None


def all_assertions(store: Store, *, facts_only: bool = False) -> list[Assertion]:
    """Every assertion in the store, current or not (one per source and statement); with
    ``facts_only`` the reified facts alone (no scan of the site data's own triples).

    Raises
    ------
    StoreError
        When the store fails.
    """
    query = "fact_assertions.rq" if facts_only else "assertions.rq"
    return _assertions(store, store.select(_query(query)).rows)


def map_assertions(store: Store, map_iri: str) -> list[Assertion]:
    """The assertions :func:`all_assertions` holds that shape the layers of map ``map_iri``: those
    with a layer predicate (``kg/queries/map_assertions.rq``) about the map, a region on it or a
    thing with such a region (a resolved place included), read without the rest of the store.

    Raises
    ------
    StoreError
        When the store fails.
    """
    rows = store.select(_query("map_assertions.rq"), {"map": IRI(map_iri)}).rows
    # Virtuoso 7.2, once it has evaluated this query on a store without facts, also pairs each
    # later fact with the lone BIND($map AS ?thing) branch: a fact about a small region came back
    # about the whole map too. ?about is the fact's rdf:subject read a second time; on a correct
    # engine it always equals ?thing, so dropping the rows where it does not changes nothing else.
    return _assertions(
        store, [r for r in rows if r.get("fact") is None or r.get("about") == r.get("thing")]
    )


def _assertions(store: Store, rows: Iterable[Mapping[str, Term]]) -> list[Assertion]:
    cats = categories(store)
    found: dict[tuple[str, tuple[str | None, str, str]], Assertion] = {}
    for row in rows:
        pred, obj = str(row["p"]), row["o"]
        thing = row.get("thing")
        subject = str(thing) if isinstance(thing, IRI) else None
        fact = row.get("fact")
        if fact is None:
            category = cats.of_property.get(pred)
            if category is None or subject is None:
                continue  # not a direct assertion (labels, grid data, ...), or a blank node
            a = Assertion(str(thing), False, subject, pred, obj, category)
        else:
            cls = row.get("class")
            category = cats.of_class.get(str(cls)) or cats.of_property.get(pred, "other")
            author = row.get("author")
            a = Assertion(
                source=str(fact),
                is_fact=True,
                subject=subject,
                predicate=pred,
                obj=obj,
                category=category,
                polarity=_truth(row.get("polarity")),
                begin=_when(row.get("begin")),
                end=_when(row.get("end")),
                graph=str(row["graph"]) if row.get("graph") is not None else None,
                confidence=_number(row.get("confidence")),
                value=_number(row.get("value")),
                intervention=str(row["intervention"]) if row.get("intervention") else None,
                record_id=_text(row.get("recordId")),
                text=_text(row.get("text")),
                author=_text(author),
            )
        key = (a.source, a.statement)
        old = found.get(key)
        # The same fact seen through several rows (classes, authors): keep the most specific.
        if old is None or (old.category == "other" and a.category != "other"):
            found[key] = a
    return list(found.values())


def current_assertions(
    store: Store,
    now: dt.datetime | None = None,
    *,
    only: Collection[str] | None = None,
    assertions: Iterable[Assertion] | None = None,
) -> CurrentKnowledge:
    """The assertions that hold at ``now`` (default: the current UTC time) by the rule of the
    module docstring, optionally ``only`` those of some categories.

    ``assertions`` (from :func:`all_assertions`) avoids a second query when the caller has them.

    Raises
    ------
    StoreError
        When the store fails.
    """
    moment = now or dt.datetime.now(dt.UTC)
    pool = list(all_assertions(store) if assertions is None else assertions)
    if only is not None:
        pool = [a for a in pool if a.category in only]
    next_change: dt.datetime | None = None

    def later(t: dt.datetime | None) -> None:
        nonlocal next_change
        if t is not None and t > moment and (next_change is None or t < next_change):
            next_change = t

    positives: list[Assertion] = []
    negations: dict[tuple[str | None, str, str], list[dt.datetime | None]] = {}
    for a in pool:
        later(a.begin)
        later(a.end)
        if not a.in_force(moment):
            continue
        if a.polarity:
            positives.append(a)
        else:
            negations.setdefault(a.statement, []).append(a.begin)

    def withdrawn(a: Assertion) -> bool:
        for begin in negations.get(a.statement, ()):
            if not a.is_fact or a.begin is None or begin is None or begin >= a.begin:
                return True
        return False

    kept = tuple(a for a in positives if not withdrawn(a))
    return CurrentKnowledge(moment, kept, next_change)
