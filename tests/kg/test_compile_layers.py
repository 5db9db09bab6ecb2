"""Knowledge compilation: layers from site data and facts, validity, caching, increments."""

from __future__ import annotations

import datetime as dt
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

import kg.regions
from kg import IRI, Literal, OxigraphStore, Quad, SelectResult, Term
from kg.compile import DEFAULT_PREFERENCE_FACTOR, compile_layers, compile_site, condition_types
from kg.gridmap import GridMap, register_map
from ontology.namespaces import INTERO, RDF, TIME, XSD

NOW = dt.datetime(2026, 5, 1, 12, 0, tzinfo=dt.UTC)
EX = "https://example.org/c#"

SITE = """
@prefix intero: <https://w3id.org/intero/ns#> .
@prefix bot: <https://w3id.org/bot#> .
@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix time: <http://www.w3.org/2006/time#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix ex: <https://example.org/c#> .

ex:site a intero:Site ; intero:hasGridMap ex:map ; bot:containsZone ex:A, ex:B, ex:K, ex:H, ex:L .
ex:map a intero:GridMap ; intero:rows 10 ; intero:cols 12 ; intero:resolution 0.5e0 .

ex:Sludge a intero:TerrainType ; rdfs:label "sludge" ;
    intero:costMultiplier 4.0e0 ; intero:speedLimit 0.25e0 .
ex:Sparks a intero:HazardType ; rdfs:label "sparks" ;
    intero:costMultiplier 1.0e0 ; intero:avoid true ; intero:safetyMargin 0.5e0 .

ex:A a intero:Zone ; rdfs:label "zone A" ; intero:hasTerrain ex:Sludge ; intero:hasRegion ex:rA .
ex:rA a intero:CellRegion ; intero:onMap ex:map ;
    intero:rowMin 0 ; intero:rowMax 1 ; intero:colMin 0 ; intero:colMax 3 .
ex:B a intero:Zone ; intero:hasTerrain intero:Mud ; intero:hasRegion ex:rB .
ex:rB a intero:CellRegion ; intero:onMap ex:map ;
    intero:rowMin 0 ; intero:rowMax 1 ; intero:colMin 2 ; intero:colMax 5 .
ex:post a intero:Obstacle ; intero:safetyMargin 0.5e0 ; intero:hasRegion ex:rPost .
ex:rPost a intero:CellRegion ; intero:onMap ex:map ;
    intero:centerRow 5 ; intero:centerCol 6 ; intero:radius 0.5e0 .
ex:K a intero:Zone ; intero:keepOut true ; intero:hasRegion ex:rK .
ex:rK a intero:CellRegion ; intero:onMap ex:map ;
    intero:rowMin 8 ; intero:rowMax 9 ; intero:colMin 0 ; intero:colMax 1 .
ex:H a intero:Zone ; intero:hasHazard ex:Sparks ; intero:hasRegion ex:rH .
ex:rH a intero:CellRegion ; intero:onMap ex:map ;
    intero:rowMin 8 ; intero:rowMax 8 ; intero:colMin 10 ; intero:colMax 10 .
ex:L a intero:Pathway ; intero:preferred true ; intero:preferenceFactor 0.5e0 ;
    intero:speedLimit 0.7e0 ; intero:hasRegion ex:rL .
ex:rL a intero:CellRegion ; intero:onMap ex:map ;
    intero:rowMin 3 ; intero:rowMax 3 ; intero:colMin 0 ; intero:colMax 11 .

# current: B is limited to 0.1 m/s
ex:f1 a rdf:Statement, intero:Fact, intero:SpeedLimitFact ;
    rdf:subject ex:B ; rdf:predicate intero:speedLimit ; rdf:object 0.1e0 ; intero:polarity true ;
    intero:validDuring [ time:hasBeginning [
        time:inXSDDateTimeStamp "2026-05-01T08:00:00Z"^^xsd:dateTimeStamp ] ] .
# ended: L was sludge this morning
ex:f2 a rdf:Statement, intero:Fact, intero:TerrainFact ;
    rdf:subject ex:L ; rdf:predicate intero:hasTerrain ; rdf:object ex:Sludge ;
    intero:polarity true ;
    intero:validDuring [
        time:hasBeginning [ time:inXSDDateTimeStamp "2026-05-01T06:00:00Z"^^xsd:dateTimeStamp ] ;
        time:hasEnd [ time:inXSDDateTimeStamp "2026-05-01T09:00:00Z"^^xsd:dateTimeStamp ] ] .
"""


@pytest.fixture
def store() -> OxigraphStore:
    s = OxigraphStore()
    s.load(SITE, format="turtle")
    return s


def test_layers_hand_computed(store: OxigraphStore) -> None:
    layers = compile_site(store, EX + "site", now=NOW)
    mud = condition_types(store)[INTERO.Mud]
    assert mud.multiplier > 1  # from the ontology data, not from code
    cost, speed, blocked = layers.cost, layers.speed_limit, layers.blocked
    # zone A: sludge x4; A and B overlap on cols 2-3: the worst (4) wins; B alone: mud
    assert cost[0, 0] == 4.0 and cost[1, 3] == 4.0
    assert cost[0, 4] == mud.multiplier and cost[1, 5] == mud.multiplier
    # speed: A sludge 0.25; B min(mud, fact 0.1) = 0.1; overlap min(0.25, 0.1) = 0.1
    assert speed[0, 0] == 0.25 and speed[0, 2] == 0.1 and speed[0, 5] == 0.1
    # preferred lane: factor 0.5 from its preferenceFactor, speed 0.7; f2 has ended
    assert (cost[3] == 0.5).all() and (speed[3] == 0.7).all()
    # post: a disc of 1 cell radius (5 cells) + 1 cell margin = the diamond |dr| + |dc| <= 2
    rr, cc = np.ogrid[0:10, 0:12]
    diamond = (np.abs(rr - 5) + np.abs(cc - 6)) <= 2
    plus = (np.abs(rr - 5) + np.abs(cc - 6)) <= 1
    assert (blocked[diamond]).all()
    assert layers.base_blocked[plus].all() and not layers.base_blocked[diamond & ~plus].any()
    # keep-out zone K (4 cells), hazard H avoided and inflated by its 0.5 m margin (5 cells)
    assert blocked[8:10, 0:2].all()
    spark = np.zeros((10, 12), bool)
    spark[8, 10] = spark[7, 10] = spark[9, 10] = spark[8, 9] = spark[8, 11] = True
    assert blocked[spark].all()
    assert int(blocked.sum()) == int(diamond.sum()) + 4 + 5
    # elsewhere: unit cost, no limit
    assert cost[6, 0] == 1.0 and np.isinf(speed[6, 0])
    assert DEFAULT_PREFERENCE_FACTOR < 1


def test_provenance_names_the_sources(store: OxigraphStore) -> None:
    layers = compile_site(store, EX + "site", now=NOW)
    assert layers.sources_at(0, 2) == sorted([EX + "A", EX + "B", EX + "f1"])
    assert EX + "f2" not in layers.provenance()
    prov = layers.provenance()
    assert prov[EX + "f1"].sum() == 8  # zone B: 2 x 4 cells
    assert prov[EX + "post"].sum() == 13


def test_cache_and_incremental_recompilation(store: OxigraphStore) -> None:
    first = compile_site(store, EX + "site", now=NOW)
    assert first.recompiled_cells == 120
    assert compile_site(store, EX + "site", now=NOW) is first
    # a new current fact on zone A: only A's box is recomputed
    f, iv, b = IRI(EX + "f3"), IRI(EX + "iv3"), IRI(EX + "b3")
    store.insert(
        [
            Quad(f, IRI(RDF.type), IRI(RDF.Statement)),
            Quad(f, IRI(RDF.subject), IRI(EX + "A")),
            Quad(f, IRI(RDF.predicate), IRI(INTERO.speedLimit)),
            Quad(f, IRI(RDF.object), Literal("0.05", XSD.double)),
            Quad(f, IRI(INTERO.validDuring), iv),
            Quad(iv, IRI(TIME.hasBeginning), b),
            Quad(
                b, IRI(TIME.inXSDDateTimeStamp), Literal("2026-05-01T10:00:00Z", XSD.dateTimeStamp)
            ),
        ]
    )
    second = compile_site(store, EX + "site", now=NOW)
    assert second is not first
    assert second.recompiled_cells == 8  # zone A: 2 x 4 cells
    assert second.speed_limit[0, 0] == 0.05
    full = compile_site(store, EX + "site", now=NOW, use_cache=False)
    for name in ("blocked", "cost", "speed_limit"):
        assert np.array_equal(getattr(second, name), getattr(full, name))
    assert first.speed_limit[0, 0] == 0.25  # earlier results are not changed in place


REGIONS_QUERY = (Path(kg.regions.__file__).parent / "queries" / "region_extents.rq").read_text(
    encoding="utf-8"
)


class _CountingStore(OxigraphStore):
    """A real store that records the SELECT queries it answers."""

    def __init__(self) -> None:
        super().__init__()
        self.selects: list[str] = []

    def select(self, query: str, bindings: Mapping[str, Term] | None = None) -> SelectResult:
        self.selects.append(query)
        return super().select(query, bindings)


def test_a_cache_hit_reads_nothing_and_a_write_invalidates() -> None:
    s = _CountingStore()
    s.load(SITE, format="turtle")
    first = compile_site(s, EX + "site", now=NOW)
    assert REGIONS_QUERY in s.selects  # the miss read the map's regions
    s.selects.clear()
    assert compile_site(s, EX + "site", now=NOW) is first
    assert s.selects == []  # neither the map header nor the regions again
    s.update(f"PREFIX intero: <{INTERO}> INSERT DATA {{ <{EX}A> intero:speedLimit 0.05e0 }}")
    second = compile_site(s, EX + "site", now=NOW)
    assert second is not first and second.speed_limit[0, 0] == 0.05
    assert REGIONS_QUERY in s.selects  # the new state is read again
    full = compile_site(s, EX + "site", now=NOW, use_cache=False)
    for name in ("blocked", "cost", "speed_limit"):
        assert np.array_equal(getattr(second, name), getattr(full, name))
    s.selects.clear()
    assert compile_site(s, EX + "site", now=NOW) is second and s.selects == []


def test_time_passing_invalidates_the_cache(store: OxigraphStore) -> None:
    store.load(
        """@prefix intero: <https://w3id.org/intero/ns#> .
        @prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
        @prefix time: <http://www.w3.org/2006/time#> .
        @prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
        <https://example.org/c#f4> a rdf:Statement ; rdf:subject <https://example.org/c#K> ;
          rdf:predicate intero:speedLimit ; rdf:object 0.2e0 ;
          intero:validDuring [ time:hasEnd [ time:inXSDDateTimeStamp
            "2026-05-01T13:00:00Z"^^xsd:dateTimeStamp ] ] .""",
        format="turtle",
    )
    noon = compile_site(store, EX + "site", now=NOW)
    assert noon.speed_limit[8, 0] == 0.2
    later = compile_site(store, EX + "site", now=NOW + dt.timedelta(hours=2))
    assert np.isinf(later.speed_limit[8, 0])


def test_a_negated_fact_withdraws_site_data(store: OxigraphStore) -> None:
    store.load(
        """@prefix intero: <https://w3id.org/intero/ns#> .
        @prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
        <https://example.org/c#f5> a rdf:Statement ; rdf:subject <https://example.org/c#A> ;
          rdf:predicate intero:hasTerrain ; rdf:object <https://example.org/c#Sludge> ;
          intero:polarity false .""",
        format="turtle",
    )
    layers = compile_site(store, EX + "site", now=NOW)
    assert layers.cost[0, 0] == 1.0 and np.isinf(layers.speed_limit[0, 0])


class _NoTokenStore(OxigraphStore):
    def state_token(self) -> str | None:
        return None


def test_no_state_token_means_no_cache() -> None:
    s = _NoTokenStore()
    s.load(SITE, format="turtle")
    a = compile_site(s, EX + "site", now=NOW)
    b = compile_site(s, EX + "site", now=NOW)
    assert a is not b and a.state_token is None
    assert np.array_equal(a.cost, b.cost)


def test_facts_about_a_registered_map_file() -> None:
    s = OxigraphStore()
    gm = GridMap(blocked=np.zeros((6, 6), bool))
    iri = register_map(s, gm)
    assert register_map(s, gm) == iri  # idempotent
    s.load(
        f"""@prefix intero: <https://w3id.org/intero/ns#> .
        <https://example.org/c#r> a intero:CellRegion ; intero:onMap <{iri}> ;
            intero:rowMin 0 ; intero:rowMax 5 ; intero:colMin 3 ; intero:colMax 3 ;
            intero:keepOut true .""",
        format="turtle",
    )
    layers = compile_layers(s, gm, now=NOW)
    assert layers.blocked[:, 3].all() and layers.blocked.sum() == 6
    assert not layers.base_blocked.any()
