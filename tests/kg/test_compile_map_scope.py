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
