"""Knowledge changes routes: "the corridor is muddy" reroutes, is cited; retracting restores."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import numpy as np
import pytest

from kg import IRI, Literal, OxigraphStore, Quad
from kg.compile import compile_site
from kg.gridmap import load_site_map
from ontology.namespaces import GRAPH_SOURCE, INTERO, PROV, RDF, TIME, XSD
from planner.errors import NoPathError
from planner.knowledge import plan_path

REPO = Path(__file__).resolve().parents[2]
SITE_TTL = REPO / "examples" / "site" / "site.ttl"
S = "https://example.org/site/riverside#"
SITE = S + "riverside"
T = "https://example.org/test/"
NOW = dt.datetime(2026, 3, 3, 12, 0, tzinfo=dt.UTC)
START, GOAL = (5, 20), (50, 20)  # north strip -> south of the excavation
TEXT = "The corridor is muddy after the rain, go round the other way."


def _mud_fact(begin: str = "2026-03-03T08:00:00Z") -> list[Quad]:
    g = IRI(GRAPH_SOURCE["test"])
    fact, inv, iv, b = IRI(T + "fact"), IRI(T + "intervention"), IRI(T + "iv"), IRI(T + "begin")
    return [
        Quad(fact, IRI(RDF.type), IRI(RDF.Statement), g),
        Quad(fact, IRI(RDF.type), IRI(INTERO.Fact), g),
        Quad(fact, IRI(RDF.type), IRI(INTERO.TerrainFact), g),
        Quad(fact, IRI(RDF.subject), IRI(S + "westPathway"), g),
        Quad(fact, IRI(RDF.predicate), IRI(INTERO.hasTerrain), g),
        Quad(fact, IRI(RDF.object), IRI(INTERO.Mud), g),
        Quad(fact, IRI(INTERO.polarity), Literal("true", XSD.boolean), g),
        Quad(fact, IRI(PROV.wasDerivedFrom), inv, g),
        Quad(inv, IRI(RDF.type), IRI(INTERO.Intervention), g),
        Quad(inv, IRI(INTERO.rationaleText), Literal(TEXT), g),
        Quad(fact, IRI(INTERO.validDuring), iv, g),
        Quad(iv, IRI(RDF.type), IRI(TIME.Interval), g),
        Quad(iv, IRI(TIME.hasBeginning), b, g),
        Quad(b, IRI(TIME.inXSDDateTimeStamp), Literal(begin, XSD.dateTimeStamp), g),
    ]


def _close_fact(end: str) -> list[Quad]:
    g = IRI(GRAPH_SOURCE["test"])
    e = IRI(T + "end")
    return [
        Quad(IRI(T + "iv"), IRI(TIME.hasEnd), e, g),
        Quad(e, IRI(TIME.inXSDDateTimeStamp), Literal(end, XSD.dateTimeStamp), g),
    ]


@pytest.fixture
def site_store() -> OxigraphStore:
    store = OxigraphStore()
    store.load(SITE_TTL)
    return store


def _plan(store: OxigraphStore, now: dt.datetime = NOW):  # type: ignore[no-untyped-def]
    gm = load_site_map(store, SITE)
    layers = compile_site(store, SITE, now=now)
    return plan_path(gm, START, GOAL, layers=layers, store=store), layers


def test_mud_on_the_corridor_reroutes_is_explained_and_retracting_restores(
    site_store: OxigraphStore,
) -> None:
    before, _ = _plan(site_store)
    west = before.result.path[:, 1] <= 11
    assert west.any(), "the knowledge-free-ish route should use the west corridor"
    assert T + "fact" not in {e.iri for e in before.explanation}

    site_store.insert(_mud_fact())
    muddy, layers = _plan(site_store)
    assert layers.recompiled_cells < layers.shape[0] * layers.shape[1]  # only the corridor
    assert not np.array_equal(muddy.result.path, before.result.path)
    assert (muddy.result.path[:, 1] > 11).all(), "the new route avoids the corridor"
    cited = {e.iri: e for e in muddy.explanation}
    assert T + "fact" in cited
    item = cited[T + "fact"]
    assert item.kind == "fact" and item.category == "terrain"
    assert item.role == "changed_route" and item.baseline_cells > 0
    assert item.source_text == TEXT
    assert item.intervention == T + "intervention"
    assert item.object == INTERO.Mud
    doc = muddy.to_json()
    assert doc["route_changed"] is True
    assert any(e["iri"] == T + "fact" for e in doc["explanation"])

    site_store.insert(_close_fact("2026-03-03T11:00:00Z"))
    after, _ = _plan(site_store)
    assert np.array_equal(after.result.path, before.result.path)
    assert after.cost == pytest.approx(before.cost)
    assert T + "fact" not in {e.iri for e in after.explanation}


def test_a_fact_counts_only_while_it_is_valid(site_store: OxigraphStore) -> None:
    site_store.insert(_mud_fact(begin="2026-03-04T08:00:00Z"))  # begins tomorrow
    today, _ = _plan(site_store)
    tomorrow, _ = _plan(site_store, now=NOW + dt.timedelta(days=1))
    assert (today.result.path[:, 1] <= 11).any()
    assert (tomorrow.result.path[:, 1] > 11).all()


def test_blocked_start_names_the_fact(site_store: OxigraphStore) -> None:
    gm = load_site_map(site_store, SITE)
    layers = compile_site(site_store, SITE, now=NOW)
    # (44, 60) is 3 m from the crane base centre: inside its 2 m radius + 2 m safety margin
    assert not gm.blocked[44, 60] and layers.blocked[44, 60]
    with pytest.raises(NoPathError) as info:
        plan_path(gm, (44, 60), GOAL, layers=layers, store=site_store)
    assert info.value.reason == "start_blocked_by_fact"
    assert S + "towerCraneBase" in info.value.facts
