"""Compilation reads only the compiled map's assertions (``map_assertions.rq``) and compiles the
same layers, effects and cited facts as from every assertion of the store."""

from __future__ import annotations

import datetime as dt
import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest

import kg.compile
from kg import OxigraphStore, Store
from kg.compile import CompiledLayers, compile_site
from kg.knowledge import all_assertions, map_assertions

REPO = Path(__file__).resolve().parents[2]
S = "https://example.org/site/riverside#"
OTHER = "https://example.org/site/other#"
P = "https://example.org/place/"

# Facts on the riverside's zones with intervals that begin and end around the instants compiled
# below, negations (one withdrawing site data, one withdrawing an ended fact), a place named in
# rationale and resolved to a zone, one resolved by a region on the map, one not resolved (its
# facts apply nowhere), and another site whose facts and site data must not leak into ours.
EXTRA = f"""
@prefix site: <{S}> . @prefix o: <{OTHER}> . @prefix pl: <{P}> .
@prefix intero: <https://w3id.org/intero/ns#> . @prefix bot: <https://w3id.org/bot#> .
@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix time: <http://www.w3.org/2006/time#> . @prefix xsd: <http://www.w3.org/2001/XMLSchema#> .

site:later a rdf:Statement, intero:Fact, intero:HazardFact ;
    rdf:subject site:dropZone ; rdf:predicate intero:hasHazard ; rdf:object intero:Excavation ;
    intero:validDuring [ time:hasBeginning [ time:inXSDDateTimeStamp
        "2026-03-03T12:00:00Z"^^xsd:dateTimeStamp ] ;
      time:hasEnd [ time:inXSDDateTimeStamp "2026-03-03T15:00:00Z"^^xsd:dateTimeStamp ] ] .
site:noRamp a rdf:Statement, intero:Fact, intero:SpeedLimitFact ;
    rdf:subject site:ramp ; rdf:predicate intero:speedLimit ; rdf:object 0.3e0 ;
    intero:polarity false ;
    intero:validDuring [ time:hasBeginning [ time:inXSDDateTimeStamp
        "2026-03-03T11:00:00Z"^^xsd:dateTimeStamp ] ] .
site:closedMargin a rdf:Statement, intero:Fact, intero:SafetyMarginFact ;
    rdf:subject site:workspace ; rdf:predicate intero:safetyMargin ; rdf:object 1.0e0 ;
    intero:validDuring [ time:hasBeginning [ time:inXSDDateTimeStamp
        "2026-03-03T06:00:00Z"^^xsd:dateTimeStamp ] ;
      time:hasEnd [ time:inXSDDateTimeStamp "2026-03-03T10:00:00Z"^^xsd:dateTimeStamp ] ] .
site:keepOutNow a rdf:Statement, intero:Fact ;
    rdf:subject site:looseGravelPatch ; rdf:predicate intero:keepOut ; rdf:object true .

pl:byTheSkip intero:refersTo site:laydownYard ; intero:resolved true .
site:skipSlow a rdf:Statement, intero:Fact, intero:SpeedLimitFact ;
    rdf:subject pl:byTheSkip ; rdf:predicate intero:speedLimit ; rdf:object 0.15e0 .
pl:thePatch intero:hasRegion site:westPathwayRegion ; intero:resolved true .
site:patchMud a rdf:Statement, intero:Fact, intero:TerrainFact ;
    rdf:subject pl:thePatch ; rdf:predicate intero:hasHazard ; rdf:object intero:WorkersPresent .
pl:nowhere intero:resolved false .
site:nowhereSlow a rdf:Statement, intero:Fact, intero:SpeedLimitFact ;
    rdf:subject pl:nowhere ; rdf:predicate intero:speedLimit ; rdf:object 0.05e0 .

o:site a intero:Site ; intero:hasGridMap o:map ; bot:containsZone o:yard .
o:map a intero:GridMap ; intero:rows 10 ; intero:cols 10 ; intero:resolution 1.0 .
o:yard a intero:Zone ; intero:hasTerrain intero:Mud ; intero:hasRegion o:yardRegion .
o:yardRegion a intero:CellRegion ; intero:onMap o:map ; intero:rowMin 0 ;
    intero:rowMax 1 ; intero:colMin 0 ; intero:colMax 1 .
o:yardSlow a rdf:Statement, intero:Fact, intero:SpeedLimitFact ;
    rdf:subject o:yard ; rdf:predicate intero:speedLimit ; rdf:object 0.2e0 .
o:noRamp a rdf:Statement, intero:Fact ;
    rdf:subject o:yard ; rdf:predicate intero:hasTerrain ; rdf:object intero:Mud ;
    intero:polarity false .
"""

INSTANTS = [
    dt.datetime(2026, 3, 3, h, m, tzinfo=dt.UTC) for h, m in ((7, 0), (9, 0), (12, 30), (16, 0))
]


def _bench_triples(n: int) -> bytes:
    spec = importlib.util.spec_from_file_location("bench_store", REPO / "bench" / "store.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    data: bytes = module.site_ntriples(n)
    return data


def _fill(store: Store, bench_triples: int) -> None:
    for f in sorted((REPO / "examples" / "site").glob("*.ttl")):
        store.load(f)
    store.load(EXTRA.encode(), format="turtle")
    if bench_triples:
        store.load(_bench_triples(bench_triples), format="ntriples")


def _whole_store(
    monkeypatch: pytest.MonkeyPatch, store: Store, site: str, now: dt.datetime
) -> CompiledLayers:
    """The old path: every assertion of the store, fed to the same compiler."""
    with monkeypatch.context() as m:
        m.setattr(kg.compile, "map_assertions", lambda st, _map: all_assertions(st))
        return compile_site(store, site, now=now, use_cache=False)


def _same(a: CompiledLayers, b: CompiledLayers) -> None:
    for name in ("base_blocked", "base_cost", "blocked", "cost", "speed_limit"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert sorted(e.key for e in a.effects) == sorted(e.key for e in b.effects)
    assert sorted({e.source for e in a.effects}) == sorted({e.source for e in b.effects})
    assert a.labels == b.labels


@pytest.fixture(scope="module")
def store() -> OxigraphStore:
    st = OxigraphStore()
    _fill(st, 20_000)
    return st


@pytest.mark.parametrize("now", INSTANTS, ids=lambda t: t.strftime("%H%M"))
@pytest.mark.parametrize("site", [S + "riverside", OTHER + "site"])
def test_the_map_s_assertions_compile_as_the_whole_store(
    store: OxigraphStore, monkeypatch: pytest.MonkeyPatch, site: str, now: dt.datetime
) -> None:
    new = compile_site(store, site, now=now, use_cache=False)
    _same(new, _whole_store(monkeypatch, store, site, now))
    assert new.effects


def test_what_the_map_reads_and_cites(store: OxigraphStore) -> None:
    mine = {(a.source, a.subject) for a in map_assertions(store, S + "map")}
    # resolved places (by zone, by region) are read; the unresolved one and other sites are not
    assert (S + "skipSlow", P + "byTheSkip") in mine
    assert (S + "patchMud", P + "thePatch") in mine
    assert not any(s.startswith(OTHER) or s == S + "nowhereSlow" for s, _ in mine)
    # the bench generator's zones and regions (no map of their own) are not read either
    assert not any(str(t).startswith("https://example.org/bench/") for _, t in mine)
    assert len(mine) < len(all_assertions(store)) / 10
    at = {t: compile_site(store, S + "riverside", now=t, use_cache=False) for t in INSTANTS}
    cited = {t: {e.source for e in c.effects} for t, c in at.items()}
    noon, later = INSTANTS[2], INSTANTS[3]
    assert S + "later" in cited[noon] and S + "later" not in cited[later]  # an interval ends
    assert S + "closedMargin" in cited[INSTANTS[0]] and S + "closedMargin" not in cited[noon]
    assert S + "ramp" in {
        e.source for e in at[INSTANTS[1]].effects if e.predicate.endswith("speedLimit")
    }
    # the negation (11:00) withdraws the ramp's own speed limit
    assert S + "ramp" not in {
        e.source for e in at[noon].effects if e.predicate.endswith("speedLimit")
    }
    assert {S + "skipSlow", S + "patchMud", S + "keepOutNow"} <= cited[noon]
    assert S + "nowhereSlow" not in cited[noon]


def test_the_query_compiles_the_compiler_s_predicates() -> None:
    text = (REPO / "kg" / "queries" / "map_assertions.rq").read_text(encoding="utf-8")
    values = re.search(r"VALUES \?p \{([^}]*)\}", text)
    assert values is not None
    listed = {"https://w3id.org/intero/ns#" + n for n in re.findall(r"intero:(\w+)", values[1])}
    assert listed == set(kg.compile._COMPILED)


@pytest.mark.endpoint
def test_virtuoso_compiles_the_same_layers(
    virtuoso_store: Store, store: OxigraphStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    _fill(virtuoso_store, 2_000)
    small = OxigraphStore()
    _fill(small, 2_000)
    for site in (S + "riverside", OTHER + "site"):
        for now in INSTANTS:
            got = compile_site(virtuoso_store, site, now=now, use_cache=False)
            # Virtuoso writes doubles in its own lexical form: compare the layers and the sources
            want = compile_site(small, site, now=now, use_cache=False)
            for name in ("base_blocked", "base_cost", "blocked", "cost", "speed_limit"):
                assert np.array_equal(getattr(got, name), getattr(want, name)), (site, now, name)
            assert {e.source for e in got.effects} == {e.source for e in want.effects}
            _same(got, _whole_store(monkeypatch, virtuoso_store, site, now))


# region_extents.rq before its regions came first (the extents as OPTIONALs after the parts): the
# reference the current shape must read the same regions from.
REGION_EXTENTS_BEFORE = """
PREFIX intero: <https://w3id.org/intero/ns#>
PREFIX bot: <https://w3id.org/bot#>
SELECT DISTINCT ?region ?part ?rowMin ?rowMax ?colMin ?colMax ?centerRow ?centerCol ?radius WHERE {
  {
    ?region intero:onMap $map .
  } UNION {
    ?site intero:hasGridMap $map ;
          (bot:containsZone|bot:containsElement|bot:hasElement|bot:hasSpace)+ ?thing .
    ?thing intero:hasRegion ?region .
    FILTER NOT EXISTS { ?region intero:onMap ?other . FILTER(?other != $map) }
  }
  ?region intero:hasPart* ?part .
  OPTIONAL {
    ?part intero:rowMin ?rowMin ; intero:rowMax ?rowMax ;
          intero:colMin ?colMin ; intero:colMax ?colMax .
  }
  OPTIONAL {
    ?part intero:centerRow ?centerRow ; intero:centerCol ?centerCol ; intero:radius ?radius .
  }
}
"""

PARTS = f"""
@prefix site: <{S}> . @prefix o: <{OTHER}> . @prefix intero: <https://w3id.org/intero/ns#> .
@prefix bot: <https://w3id.org/bot#> .
site:riverside bot:containsZone site:composite, site:bare, site:both .
site:composite a intero:Zone ; intero:hasRegion site:compositeRegion .
site:compositeRegion intero:hasPart site:partA, site:partB .
site:partA intero:rowMin 1 ; intero:rowMax 2 ; intero:colMin 1 ; intero:colMax 2 ;
    intero:hasPart site:partC .
site:partB intero:centerRow 10 ; intero:centerCol 10 ; intero:radius 1.0e0 .
site:partC intero:rowMin 5 ; intero:rowMax 5 ; intero:colMin 7 ; intero:colMax 9 .
site:bare a intero:Zone ; intero:hasRegion site:bareRegion .
site:both a intero:Zone ; intero:hasRegion site:bothRegion, o:yardRegion .
site:bothRegion intero:rowMin 20 ; intero:rowMax 21 ; intero:colMin 3 ; intero:colMax 4 ;
    intero:centerRow 30 ; intero:centerCol 30 ; intero:radius 0.5e0 .
"""


def test_region_extents_reads_the_regions_it_read_before(
    store: OxigraphStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    import kg.regions
    from kg.gridmap import map_header

    st = OxigraphStore()
    _fill(st, 3_000)
    st.load(PARTS.encode(), format="turtle")
    real = kg.regions._query

    def before(name: str) -> str:
        return REGION_EXTENTS_BEFORE if name == "region_extents.rq" else real(name)

    for subject in (S + "riverside", OTHER + "site"):
        h = map_header(st, subject)
        new = kg.regions.load_regions(st, h.iri, shape=(h.rows, h.cols), res=h.resolution)
        with monkeypatch.context() as m:
            m.setattr(kg.regions, "_query", before)
            old = kg.regions.load_regions(st, h.iri, shape=(h.rows, h.cols), res=h.resolution)
        assert new.masks.keys() == old.masks.keys()
        assert all(np.array_equal(new.masks[k], old.masks[k]) for k in new.masks)
        assert new.boxes == old.boxes and new.regions_of == old.regions_of
        assert new.labels == old.labels and new.obstacle_iris == old.obstacle_iris
    # the parts' union (rectangle, disc, a part's part) and a region without cells
    assert new.masks  # the other site's yard
    riverside = map_header(st, S + "riverside")
    got = kg.regions.load_regions(
        st, riverside.iri, shape=(riverside.rows, riverside.cols), res=riverside.resolution
    )
    assert riverside.resolution == 0.5  # a 1 m disc: 13 cells; a 0.5 m disc: 5
    assert int(got.mask(S + "compositeRegion").sum()) == 4 + 13 + 3
    assert S + "bareRegion" not in got.masks and got.regions_of[S + "bare"] == (S + "bareRegion",)
    # a region both a rectangle and a disc; the other map's region stays off this one
    assert int(got.mask(S + "both").sum()) == 4 + 5
