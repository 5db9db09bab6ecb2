"""A map's assertions on a Virtuoso that planned the site before it learned anything.

Virtuoso 7.2 (Debian's 7.2.5.1) answered ``map_assertions.rq`` wrongly once it had evaluated it on
a store without facts and then got some: a fact about a disc region on the map came back a second
time with ``?thing`` = the map (the branch that bound the map with a lone ``BIND($map AS ?thing)``),
so the fact covered every cell. A learned keep-out closed the whole harbour yard and the episodes
on a SPARQL server stopped at "robot tug1: start [3, 9] is a blocked cell". It needs a server
that has seen the site without facts first, hence a private, fresh one (the session server's
history depends on the tests before).
"""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import pytest

from kg import OxigraphStore, Store, ensure_ontology
from kg._sparql_endpoint import SparqlEndpointStore
from kg._virtuoso import VirtuosoServer
from kg.compile import compile_site
from kg.knowledge import map_assertions

REPO = Path(__file__).resolve().parents[2]
HY = "https://example.org/site/harbour-yard#"
SITE, MAP = HY + "yard", HY + "map"
DISC = MAP + "/region/disc-12-28-1.5m"
FACT = "https://example.org/test/debris/fact/"
# Fixed instants: the fact begins at BEGIN and the layers are compiled at NOW, so the answer does
# not depend on the day the test runs.
BEGIN = "2026-12-15T10:00:00Z"
NOW = dt.datetime(2026, 12, 24, 8, 0, tzinfo=dt.UTC)

# What the supervisor's "debris by the reefers" becomes (nlp.storage's shapes): a disc region on
# the map and two facts about it, a terrain and a keep-out.
LEARNED = f"""
@prefix intero: <https://w3id.org/intero/ns#> .
@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix time: <http://www.w3.org/2006/time#> . @prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
<{DISC}> a intero:CellRegion ; intero:onMap <{MAP}> ;
    intero:centerRow 12 ; intero:centerCol 28 ; intero:radius 1.5e0 .
<{FACT}0> a rdf:Statement, intero:Fact, intero:TerrainFact ;
    rdf:subject <{DISC}> ; rdf:predicate intero:hasTerrain ; rdf:object intero:Debris ;
    intero:polarity true ; intero:validDuring <{FACT}0/validity> .
<{FACT}0/validity> a time:Interval ; time:hasBeginning <{FACT}0/begin> .
<{FACT}0/begin> time:inXSDDateTimeStamp "{BEGIN}"^^xsd:dateTimeStamp .
<{FACT}1> a rdf:Statement, intero:Fact, intero:TrafficRuleFact ;
    rdf:subject <{DISC}> ; rdf:predicate intero:keepOut ; rdf:object true ;
    intero:polarity true ; intero:validDuring <{FACT}1/validity> .
<{FACT}1/validity> a time:Interval ; time:hasBeginning <{FACT}1/begin> .
<{FACT}1/begin> time:inXSDDateTimeStamp "{BEGIN}"^^xsd:dateTimeStamp .
"""


def _learn_after_planning(store: Store) -> None:
    ensure_ontology(store)
    store.load(REPO / "tests" / "data" / "harbour_yard.ttl")
    before = compile_site(store, SITE, now=NOW, use_cache=False)
    assert not any(e.is_fact for e in before.effects)
    store.load(LEARNED.encode(), format="turtle", graph="https://example.org/test/graph/learned")


def _about(store: Store) -> set[tuple[str, str | None, str]]:
    return {(a.source, a.subject, a.predicate) for a in map_assertions(store, MAP) if a.is_fact}


@pytest.mark.slow
@pytest.mark.endpoint
def test_a_fact_about_a_region_stays_on_the_region_on_a_fresh_virtuoso(tmp_path: Path) -> None:
    reference = OxigraphStore()
    _learn_after_planning(reference)
    expected = {
        (f"{FACT}0", DISC, "https://w3id.org/intero/ns#hasTerrain"),
        (f"{FACT}1", DISC, "https://w3id.org/intero/ns#keepOut"),
    }
    assert _about(reference) == expected
    ox_layers = compile_site(reference, SITE, now=NOW, use_cache=False)

    with VirtuosoServer(tmp_path / "virtuoso") as server:
        store = SparqlEndpointStore(server.sparql_url, timeout=120.0)
        try:
            _learn_after_planning(store)
            assert _about(store) == expected  # no copy of the facts about the map itself
            layers = compile_site(store, SITE, now=NOW, use_cache=False)
        finally:
            store.close()
    learned = [e for e in layers.effects if e.is_fact]
    assert {e.thing for e in learned} == {DISC}
    assert {(e.layer, e.box) for e in learned} == {
        (e.layer, e.box) for e in ox_layers.effects if e.is_fact
    }
    assert not layers.blocked[3, 9]  # tug1's start, far from the debris
    assert layers.blocked[12, 28]
    assert (layers.blocked == ox_layers.blocked).all()
