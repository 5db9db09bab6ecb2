"""The task-space hypergraph: RDF -> hypergraph -> RDF without loss, HIF JSON, compiled tables."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg import IRI, BNode, Literal, OxigraphStore, Store, Triple
from kg.gridmap import load_site_map
from kg.hypergraph import (
    build_hypergraph,
    compile_task_space,
    from_hif,
    hypergraph_triples,
    load_hypergraph,
    load_task_space,
    to_hif,
)
from kg.regions import load_regions
from ontology.namespaces import INTERO, RDF, RDFS, XSD

REPO = Path(__file__).resolve().parents[2]
S = "https://example.org/site/riverside#"
QUERY = (REPO / "kg" / "queries" / "task_space.rq").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def site_store() -> OxigraphStore:
    store = OxigraphStore()
    for f in sorted((REPO / "examples" / "site").glob("*.ttl")):
        store.load(f)
    return store


def test_site_round_trips_through_the_hypergraph_and_hif(site_store: OxigraphStore) -> None:
    triples = set(site_store.construct(QUERY))
    assert len(triples) > 100
    # a current task-sequence fact from a supervisor's rationale counts like site data
    fact8 = Triple(IRI(S + "approachWorkspace"), IRI(INTERO.dependsOn), IRI(S + "clearEastPathway"))
    assert fact8 not in triples
    triples.add(fact8)
    hg = load_hypergraph(site_store)
    assert hypergraph_triples(hg) == triples
    text = json.dumps(to_hif(hg))
    again = from_hif(json.loads(text))
    assert hypergraph_triples(again) == triples
    # and back into a fresh store: the same graph
    other = OxigraphStore()
    from kg import Quad

    other.insert(Quad(t.subject, t.predicate, t.object) for t in hypergraph_triples(again))
    assert set(other.construct(QUERY)) == triples
    # the fact is in force only while current: at a moment before it began it is not there
    import datetime as dt

    before = load_hypergraph(site_store, now=dt.datetime(2026, 3, 3, 10, 0, tzinfo=dt.UTC))
    assert fact8 not in hypergraph_triples(before)
    assert hypergraph_triples(before) == triples - {fact8}  # and nothing else is lost


def test_hyperedges_and_their_members(site_store: OxigraphStore) -> None:
    hg = load_hypergraph(site_store)
    hif = to_hif(hg)
    assert hif["network-type"] == "undirected"
    edges = {e["edge"]: e["attrs"] for e in hif["edges"]}
    assert edges[S + "workspace"]["kind"] == "workspace"
    assert edges[S + "eastPathway"]["kind"] == "pathway"
    assert edges[S + "deliverTiles"]["kind"] == "task"
    assert edges[S + "eastPathwayClearedByAmr1"]["kind"] == "precondition"
    # state: the tiles start in the drop zone; nothing is completed, nothing holds yet
    assert S + "tilePallet" in edges[S + "dropZone"]["state:objects"]
    assert edges[S + "deliverTiles"]["state:completed"] is False
    members = {(i["edge"], i["node"]): i["attrs"] for i in hif["incidences"]}
    roles = members[(S + "eastPathwayClearedByAmr1", S + "amr1")]["roles"]
    assert roles == [INTERO.clearedBy]
    assert INTERO.gates in members[(S + "eastPathwayClearedByAmr1", S + "eastPathway")]["roles"]
    # robots using a zone are derived members, not written back to RDF
    derived = members[(S + "workspace", S + "amr2")]
    assert derived["derived_roles"] == ["state:usedBy"] and derived["roles"] == []


def test_compiled_gate_tables(site_store: OxigraphStore) -> None:
    gm = load_site_map(site_store, S + "riverside")
    regions = load_regions(site_store, gm.iri, shape=gm.shape, res=gm.resolution)
    space = compile_task_space(load_hypergraph(site_store), regions)
    gates = {p.iri for p in space.gates_of(S + "workspace")}
    assert gates == {S + "workspaceFreeForDelivery", S + "tilesAvailableAtWorkspace"}
    assert [p.iri for p in space.gates_of(S + "eastPathway")] == [S + "eastPathwayClearedByAmr1"]
    assert space.gate_table.shape == (len(space.zone_order), len(space.precondition_order))
    assert int(space.gate_table.sum()) == 4
    # east pathway: rows 19..50 x cols 96..101 = 32 x 6 cells
    assert int(space.zone_mask(S + "eastPathway").sum()) == 32 * 6
    k = space.zone_order.index(S + "eastPathway") + 1
    assert space.zone_ids[30, 98] == k and space.zone_ids[30, 94] != k
    task = space.tasks[S + "handoverTiles"]
    assert task.kind == "HandoverTask" and task.recipient == (S + "amr2",)
    assert set(task.depends_on) == {S + "deliverTiles", S + "approachWorkspace"}
    assert space.robots[S + "panda1"].is_arm and space.robots[S + "amr1"].start == (10, 90)
    assert space.objects[S + "tilePallet"].located_in == (S + "dropZone",)


_iris = st.sampled_from([f"https://example.org/t#{n}" for n in "abcdefg"])
_terms = st.one_of(
    _iris.map(IRI),
    st.sampled_from(["b1", "b2"]).map(BNode),
    st.text(max_size=8).map(lambda v: Literal(v)),
    st.integers(-5, 5).map(lambda v: Literal(str(v), XSD.integer)),
    st.text(alphabet="xyz", max_size=4).map(lambda v: Literal(v, lang="en")),
)
_classes = st.sampled_from(
    [
        INTERO.Workspace,
        INTERO.Pathway,
        INTERO.TransportTask,
        INTERO.PathwayClearedBy,
        INTERO.Robot,
        INTERO.Material,
    ]
)
_preds = st.sampled_from(
    [INTERO.gates, INTERO.appliesTo, INTERO.locatedIn, RDFS.label, INTERO.dependsOn]
)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(_iris, _classes), min_size=1, max_size=6),
    st.lists(st.tuples(_iris, _preds, _terms), max_size=15),
)
def test_any_task_space_round_trips(
    types: list[tuple[str, str]], facts: list[tuple[str, str, object]]
) -> None:
    triples = {Triple(IRI(s), IRI(RDF.type), IRI(c)) for s, c in types}
    triples |= {Triple(IRI(s), IRI(p), o) for s, p, o in facts}  # type: ignore[arg-type]
    hg = build_hypergraph(triples)
    assert hypergraph_triples(hg) == triples
    assert hypergraph_triples(from_hif(json.loads(json.dumps(to_hif(hg))))) == triples


def test_empty_task_space() -> None:
    hg = build_hypergraph([])
    assert hypergraph_triples(hg) == set()
    space = compile_task_space(hg)
    assert space.tasks == {} and space.gate_table.shape == (0, 0)
    assert np.asarray(space.zone_mask("x")).size == 0


def test_a_site_s_task_space_leaves_other_sites_zones_out(site_store: OxigraphStore) -> None:
    # on the example store (one site) the site's task space is the whole store's
    whole = load_hypergraph(site_store)
    mine = load_hypergraph(site_store, site=S + "riverside")
    assert hypergraph_triples(mine) == hypergraph_triples(whole)
    assert to_hif(mine) == to_hif(whole)
    # a zone of another site (with a region on that site's map) and a zone no site holds are not
    # the riverside's; its own zones and their regions stay
    other = OxigraphStore()
    for f in sorted((REPO / "examples" / "site").glob("*.ttl")):
        other.load(f)
    o = "https://example.org/site/other#"
    other.load(
        f"""@prefix o: <{o}> . @prefix intero: <{INTERO}> . @prefix bot: <https://w3id.org/bot#> .
        o:site a intero:Site ; intero:hasGridMap o:map ; bot:containsZone o:yard .
        o:map a intero:GridMap ; intero:rows 10 ; intero:cols 10 ; intero:resolution 1.0 .
        o:yard a intero:LaydownYard ; intero:hasRegion o:yardRegion .
        o:yardRegion a intero:CellRegion ; intero:onMap o:map ; intero:rowMin 0 ;
            intero:rowMax 1 ; intero:colMin 0 ; intero:colMax 1 .
        o:loose a intero:Zone ; intero:hasRegion o:looseRegion .
        o:looseRegion a intero:CellRegion ; intero:rowMin 0 ; intero:rowMax 1 .
        """.encode(),
        format="turtle",
    )
    edges = {e["edge"] for e in to_hif(load_hypergraph(other, site=S + "riverside"))["edges"]}
    assert S + "eastPathway" in edges and S + "deliverTiles" in edges
    assert o + "yard" not in edges and o + "loose" not in edges
    theirs = load_hypergraph(other, site=o + "site")
    triples = hypergraph_triples(theirs)
    assert Triple(IRI(o + "yardRegion"), IRI(INTERO.rowMax), Literal("1", XSD.integer)) in triples
    subjects = {str(t.subject) for t in triples}
    assert S + "eastPathway" not in subjects and S + "eastPathwayRegion" not in subjects
    assert S + "eastPathwayClearedByAmr1" in subjects  # preconditions belong to no one site
    # the map IRI names the site's map as well as the site does (the zone has a region on it)
    by_map = {e["edge"] for e in to_hif(load_hypergraph(other, site=o + "map"))["edges"]}
    assert o + "yard" in by_map and S + "eastPathway" not in by_map
    # the whole store still has them all
    everything = {e["edge"] for e in to_hif(load_hypergraph(other))["edges"]}
    assert {o + "yard", o + "loose", S + "eastPathway"} <= everything
    # the map's regions and the things that have them (read for that map alone) are the same
    # with the other site in the store
    gm = load_site_map(site_store, S + "riverside")
    mine_r = load_regions(site_store, gm.iri, shape=gm.shape, res=gm.resolution)
    with_other = load_regions(other, gm.iri, shape=gm.shape, res=gm.resolution)
    assert with_other.regions_of == mine_r.regions_of and with_other.labels == mine_r.labels
    assert S + "eastPathway" in mine_r.regions_of and o + "yard" not in with_other.regions_of
    theirs_r = load_regions(other, o + "map", shape=(10, 10), res=1.0)
    assert theirs_r.regions_of == {o + "yard": (o + "yardRegion",)}
    assert int(theirs_r.mask(o + "yard").sum()) == 4


def test_facts_only_are_the_facts_of_all_assertions(site_store: OxigraphStore) -> None:
    from kg.knowledge import all_assertions

    facts = all_assertions(site_store, facts_only=True)
    assert facts and all(a.is_fact for a in facts)
    assert sorted(facts, key=repr) == sorted(
        (a for a in all_assertions(site_store) if a.is_fact), key=repr
    )


def test_the_task_space_compiled_without_hypernetx_is_the_hypergraph_s(
    site_store: OxigraphStore,
) -> None:
    gm = load_site_map(site_store, S + "riverside")
    regions = load_regions(site_store, gm.iri, shape=gm.shape, res=gm.resolution)
    for site in (None, S + "riverside"):
        a = compile_task_space(load_hypergraph(site_store, site=site), regions)
        b = load_task_space(site_store, site=site, regions=regions)
        for name in ("zones", "preconditions", "tasks", "robots", "objects", "zone_order"):
            assert getattr(a, name) == getattr(b, name), name
        assert a.precondition_order == b.precondition_order and a.tasks
        for name in ("zone_ids", "zone_masks", "gate_table"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_both_backends_read_the_same_task_space(
    any_store: Store, site_store: OxigraphStore
) -> None:
    for f in sorted((REPO / "examples" / "site").glob("*.ttl")):
        any_store.load(f)
    for site in (None, S + "riverside", S + "map"):
        got = hypergraph_triples(load_hypergraph(any_store, site=site))
        want = hypergraph_triples(load_hypergraph(site_store, site=site))
        # (Virtuoso writes doubles in its own lexical form: the same things, not the same text)
        assert {t[:2] for t in got} == {t[:2] for t in want}, site
        assert len(got) == len(want) > 100
