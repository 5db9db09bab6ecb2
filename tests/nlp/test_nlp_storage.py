"""Facts in the store: PROV-O provenance, idempotent re-ingestion, validity intervals, injection.

The injection and provenance tests run on both backends (``any_store``: Oxigraph and Virtuoso).
"""

from __future__ import annotations

import datetime as dt
from functools import cache
from pathlib import Path
from typing import Any

import pytest

from kg import IRI, Literal, Store
from nlp.extract import Context, RationaleExtractor
from nlp.language import load_language
from nlp.lexicon import Lexicon, load_lexicon
from nlp.records import RationaleRecord
from nlp.storage import current_facts, record_iri, source_graph, store_extraction
from ontology.namespaces import INTERO

REPO = Path(__file__).resolve().parents[2]
SITE = "https://example.org/site/riverside#"
T0 = dt.datetime(2026, 3, 3, 7, 0, tzinfo=dt.UTC)
NOW = dt.datetime(2026, 3, 4, 0, 0, tzinfo=dt.UTC)

PROVENANCE = """
PREFIX rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#>
PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
PREFIX prov: <http://www.w3.org/ns/prov#>
PREFIX intero: <https://w3id.org/intero/ns#>
SELECT ?fact ?cls ?object ?text ?author ?g WHERE {
  GRAPH ?g { ?fact a intero:Fact , ?cls ; rdf:object ?object ; prov:wasDerivedFrom ?act .
             ?act a prov:Activity ; intero:rationaleText ?text ;
                  prov:wasAssociatedWith ?p . ?p rdfs:label ?author . }
  FILTER (?cls != intero:Fact && ?cls != rdf:Statement)
}
"""


@cache
def _lexicon() -> Lexicon:
    from kg import OxigraphStore

    store = OxigraphStore()
    for f in sorted((REPO / "examples" / "site").glob("*.ttl")):
        store.load(f)
    return load_lexicon(store)


@cache
def _extractor() -> RationaleExtractor:
    return RationaleExtractor(load_language(), _lexicon())


def ingest(store: Store, rid: str, text: str, when: dt.datetime, **kw: Any) -> Any:
    rec = RationaleRecord(text=text, id=rid, time=when, **kw)
    ex = _extractor()
    ctx: Context = ex.context_for(rec)
    extraction = ex.extract(text, ctx)
    return store_extraction(store, rec, extraction, source="test", location=ctx.zone)


def current(store: Store) -> set[tuple[str, str, str]]:
    return {
        (str(r["category"]), str(r.get("subject")), str(r.get("object")))
        for r in current_facts(store, now=NOW).python_rows()
    }


def test_facts_are_visible_with_provenance(any_store: Store) -> None:
    ingest(any_store, "p1", "mud on the ramp", T0, author="Maria Keller", robot="amr1")
    rows = any_store.select(PROVENANCE).python_rows()
    assert len(rows) == 1
    (row,) = rows
    assert row["cls"] == INTERO.TerrainFact and row["object"] == INTERO.Mud
    assert row["text"] == "mud on the ramp" and row["author"] == "Maria Keller"
    assert row["g"] == source_graph("test")
    assert current(any_store) == {("terrain", SITE + "ramp", INTERO.Mud)}


def test_reingestion_is_idempotent(any_store: Store) -> None:
    ingest(any_store, "i1", "mud on the ramp, max 0.3 m/s", T0)
    n = any_store.count()
    ingest(any_store, "i1", "mud on the ramp, max 0.3 m/s", T0)
    assert any_store.count() == n
    # a changed text under the same id replaces the record instead of adding to it
    ingest(any_store, "i1", "potholes on the ramp", T0)
    got = current(any_store)
    assert got == {("terrain", SITE + "ramp", INTERO.Pothole)}


def test_contradiction_closes_the_earlier_interval(any_store: Store) -> None:
    ingest(any_store, "c1", "The ramp is muddy", T0)
    ingest(any_store, "c2", "ramp is no longer muddy", T0 + dt.timedelta(hours=2))
    assert current(any_store) == set()
    ask = """
    PREFIX rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#>
    PREFIX intero: <https://w3id.org/intero/ns#>
    PREFIX prov: <http://www.w3.org/ns/prov#>
    PREFIX time: <http://www.w3.org/2006/time#>
    ASK { ?f prov:wasDerivedFrom $rec ; intero:polarity true ; intero:validDuring ?iv ;
             prov:wasInvalidatedBy $later .
          ?iv time:hasEnd ?e . ?e time:inXSDDateTimeStamp ?end . }
    """
    assert any_store.ask(ask, {"rec": record_iri("c1"), "later": record_iri("c2")})
    # the earlier fact is still there, only its interval ended: it was current before
    before = current_facts(any_store, now=T0 + dt.timedelta(hours=1)).python_rows()
    assert [(r["category"], r["object"]) for r in before] == [("terrain", INTERO.Mud)]


def test_dry_closes_wet_ground_and_new_limit_replaces_old(any_store: Store) -> None:
    ingest(any_store, "d1", "ramp muddy, 0.3 m/s max on the ramp", T0)
    ingest(any_store, "d2", "The ramp is dry now, 1 m/s on the ramp", T0 + dt.timedelta(hours=3))
    rows = current_facts(any_store, now=NOW).python_rows()
    got = sorted((str(r["category"]), str(r.get("object")), r.get("value")) for r in rows)
    assert got == [("speed_limit", "1.0", 1.0), ("terrain", INTERO.DryGround, None)]


def test_late_earlier_record_is_closed_by_later_facts(any_store: Store) -> None:
    ingest(any_store, "l2", "ramp is no longer muddy", T0 + dt.timedelta(hours=2))
    ingest(any_store, "l1", "The ramp is muddy", T0)
    assert current(any_store) == set()


INJECTIONS = [
    '"} ; DROP ALL ; INSERT DATA {',
    "'} ; CLEAR ALL ; #",
    '""" } } DELETE WHERE { ?s ?p ?o } #',
    'mud \\" } INSERT DATA { <http://evil/s> <http://evil/p> <http://evil/o> } #',
    "> ; DROP GRAPH <https://w3id.org/intero/graph/source/test> ; <",
    "line one\nline two\r\n\ttabbed {braces} \\backslash\\ $now ?fact",
    "mud on the ramp \U0001f6a7 ümlaut – “quotes”",
]


@pytest.mark.parametrize("text", INJECTIONS)
def test_text_is_stored_verbatim_and_changes_nothing_else(any_store: Store, text: str) -> None:
    marker = IRI("https://example.org/marker")
    any_store.insert([])
    from kg import Quad

    any_store.insert(
        [Quad(marker, IRI(INTERO.recordId), Literal("keep me"), IRI("https://example.org/g"))]
    )
    ingest(any_store, "inj", text, T0)
    got = any_store.select(
        "PREFIX intero: <https://w3id.org/intero/ns#> "
        "SELECT ?t WHERE { $rec intero:rationaleText ?t }",
        {"rec": record_iri("inj")},
    ).rows
    assert [r["t"].value for r in got] == [text]  # type: ignore[union-attr]
    assert any_store.ask("ASK { GRAPH <https://example.org/g> { $m ?p ?o } }", {"m": marker})
    assert not any_store.ask("ASK { <http://evil/s> ?p ?o }")
    assert sorted(any_store.graphs()) == sorted(["https://example.org/g", source_graph("test")])


def test_record_id_with_odd_characters_gets_a_safe_iri(any_store: Store) -> None:
    rid = '<x> "} DROP ALL {'
    ingest(any_store, rid, "mud", T0)
    iri = record_iri(rid)
    assert "<" not in iri and '"' not in iri and " " not in iri
    assert any_store.ask("ASK { $r a <https://w3id.org/intero/ns#Intervention> }", {"r": iri})


def test_task_sequence_materialises_a_precondition(any_store: Store) -> None:
    ingest(any_store, "q1", "wait for amr1 to clear the east pathway", T0, robot="amr2")
    rows = any_store.select(
        """PREFIX intero: <https://w3id.org/intero/ns#>
        SELECT ?pre ?gates ?applies ?cleared WHERE {
          ?pre a intero:PathwayClearedBy ; intero:gates ?gates ; intero:appliesTo ?applies ;
               intero:clearedBy ?cleared . }"""
    ).python_rows()
    assert [(r["gates"], r["applies"], r["cleared"]) for r in rows] == [
        (SITE + "eastPathway", SITE + "amr2", SITE + "amr1")
    ]


def test_until_a_time_ends_the_interval(any_store: Store) -> None:
    when = dt.datetime(2026, 3, 3, 10, 12, 30, tzinfo=dt.UTC)
    ingest(
        any_store, "u1", "Crane is lifting until eleven: stay 2 m clear of the crane base.", when
    )
    during = current_facts(any_store, now=when + dt.timedelta(minutes=10)).python_rows()
    after = current_facts(any_store, now=dt.datetime(2026, 3, 3, 11, 0, 1, tzinfo=dt.UTC))
    assert {r["category"] for r in during} == {"hazard", "safety_margin"}
    assert {r["subject"] for r in during} == {SITE + "towerCraneBase"}
    assert after.rows == []


def test_dry_run_quads_have_no_blank_nodes_and_deterministic_iris() -> None:
    from nlp.storage import record_quads

    rec = RationaleRecord(text="mud on the ramp", id="det", time=T0)
    extraction = _extractor().extract(rec.text)
    a = record_quads(rec, extraction, graph=source_graph("x"), moment=T0)[2]
    b = record_quads(rec, extraction, graph=source_graph("x"), moment=T0)[2]
    assert a == b
    assert all(isinstance(q.subject, IRI) for q in a)


def _dump(store: Store) -> tuple[int, list[str]]:
    return store.count(), sorted(store.export(format="nquads").decode().splitlines())


def test_reingesting_a_contradiction_closes_the_earlier_fact_once(any_store: Store) -> None:
    ingest(any_store, "k1", "The ramp is muddy", T0)
    ingest(any_store, "k2", "ramp is no longer muddy", T0 + dt.timedelta(hours=2))
    after_first = _dump(any_store)
    # the same record again: its earlier closing of k1 is replaced, not doubled, not lost
    ingest(any_store, "k2", "ramp is no longer muddy", T0 + dt.timedelta(hours=2))
    assert _dump(any_store) == after_first
    ends = any_store.select(
        """PREFIX time: <http://www.w3.org/2006/time#>
        PREFIX prov: <http://www.w3.org/ns/prov#>
        SELECT ?e WHERE { ?f prov:wasDerivedFrom $rec ; prov:wasInvalidatedBy ?by ;
                             <https://w3id.org/intero/ns#validDuring> ?iv . ?iv time:hasEnd ?e }""",
        {"rec": record_iri("k1")},
    ).rows
    assert len(ends) == 1
    assert current(any_store) == set()


def test_a_failed_reingestion_leaves_the_earlier_record(any_store: Store) -> None:
    from kg import StoreError

    ingest(any_store, "f1", "mud on the ramp", T0, author="Maria Keller")
    before = _dump(any_store)
    ex = _extractor()
    rec = RationaleRecord(text="gravel on the ramp", id="f1", time=T0, author="Maria Keller")
    extraction = ex.extract(rec.text, ex.context_for(rec))
    assert extraction.facts  # a real new version, whose write fails on a malformed robot IRI
    with pytest.raises(StoreError):
        store_extraction(any_store, rec, extraction, source="test", robot="urn:robot amr 1")
    assert _dump(any_store) == before
    assert current(any_store) == {("terrain", SITE + "ramp", INTERO.Mud)}


@pytest.mark.endpoint
def test_a_reingestion_the_server_rejects_leaves_the_earlier_record(
    virtuoso_store: Store,
) -> None:
    # Every term passes the local checks; Virtuoso refuses the ill-typed integer in the same
    # single operation that would remove the earlier version.
    from kg import StoreError
    from kg.terms import Quad
    from ontology.namespaces import XSD

    ingest(virtuoso_store, "f2", "mud on the ramp", T0)
    before = _dump(virtuoso_store)
    ex = _extractor()
    rec = RationaleRecord(text="gravel on the ramp", id="f2", time=T0)
    extraction = ex.extract(rec.text, ex.context_for(rec))
    bad = Quad(
        IRI("https://example.org/x"),
        IRI("https://example.org/n"),
        Literal("not a number", XSD.integer),
        source_graph("test"),
    )
    with pytest.raises(StoreError):
        store_extraction(virtuoso_store, rec, extraction, source="test", extra_quads=[bad])
    assert _dump(virtuoso_store) == before
    assert current(virtuoso_store) == {("terrain", SITE + "ramp", INTERO.Mud)}


# --- knowledge integrity (issue 10, item 3) ------------------------------------------------------


def _ingest_untimed(store: Store, rid: str, text: str, now: dt.datetime) -> Any:
    rec = RationaleRecord(text=text, id=rid)
    ex = _extractor()
    ctx: Context = ex.context_for(rec)
    extraction = ex.extract(text, ctx)
    return store_extraction(store, rec, extraction, source="test", location=ctx.zone, now=now)


def _current_limits(store: Store) -> list[tuple[str, float]]:
    rows = current_facts(store, now=NOW + dt.timedelta(days=30)).python_rows()
    return sorted((str(r["recordId"]), float(r["value"])) for r in rows if r.get("value"))


def test_reingesting_a_record_without_a_time_changes_nothing(any_store: Store) -> None:
    _ingest_untimed(any_store, "demo-a", "0.3 m/s on the ramp", T0)
    _ingest_untimed(any_store, "demo-b", "ramp: 0.3 m/s max", T0 + dt.timedelta(hours=1))
    before = _dump(any_store)
    # the README's case: the same record again, later, without --time
    _ingest_untimed(any_store, "demo-a", "0.3 m/s on the ramp", T0 + dt.timedelta(days=2))
    assert _dump(any_store) == before


def test_an_identical_fact_from_another_record_corroborates(any_store: Store) -> None:
    ingest(any_store, "s1", "0.3 m/s on the ramp", T0)
    ingest(any_store, "s2", "ramp: keep it to 0.3 m/s", T0 + dt.timedelta(hours=1))
    assert _current_limits(any_store) == [("s1", 0.3), ("s2", 0.3)]
    ingest(any_store, "s3", "mud on the ramp", T0 + dt.timedelta(hours=2))
    ingest(any_store, "s4", "the ramp is muddy", T0 + dt.timedelta(hours=3))
    muds = [r for r in current_facts(any_store, now=NOW).python_rows() if r["object"] == INTERO.Mud]
    assert sorted(str(r["recordId"]) for r in muds) == ["s3", "s4"]


def test_only_a_contradicting_fact_closes_earlier_intervals(any_store: Store) -> None:
    ingest(any_store, "v1", "0.3 m/s on the ramp", T0)
    ingest(any_store, "v2", "0.3 m/s max on the ramp", T0 + dt.timedelta(hours=1))
    ingest(any_store, "v3", "ramp limit is 0.5 m/s now", T0 + dt.timedelta(hours=2))
    assert _current_limits(any_store) == [("v3", 0.5)]


def test_dry_closes_only_the_wet_conditions_the_ontology_declares(any_store: Store) -> None:
    ingest(any_store, "w1", "mud and loose gravel on the ramp", T0)
    ingest(any_store, "w2", "puddles on the ramp", T0 + dt.timedelta(minutes=5))
    ingest(any_store, "w3", "the ramp is dry now", T0 + dt.timedelta(hours=3))
    assert current(any_store) == {
        ("terrain", SITE + "ramp", INTERO.LooseGravel),
        ("terrain", SITE + "ramp", INTERO.DryGround),
    }


def test_incompatibility_is_data_in_the_ontology() -> None:
    from nlp.storage import incompatible_with

    wet = incompatible_with(INTERO.DryGround)
    assert {INTERO.Mud, INTERO.Puddle} <= wet and INTERO.Gravel not in wet
    assert INTERO.DryGround in incompatible_with(INTERO.Mud)  # symmetric
