"""The plan use case keeps what it reads from the store per store state: a second request on the
same state reuses it, a write between two requests is planned with (single robot and fleet), and
a fact whose validity window opens later is used from that instant on."""

from __future__ import annotations

import datetime as dt
import time
from pathlib import Path

import pytest

from kg import OxigraphStore
from kg.gridmap import load_site_map
from service.schemas.plan import PlanRequest
from service.usecases.plan import plan, site_layers, site_problem

REPO = Path(__file__).resolve().parents[2]
S = "https://example.org/site/riverside#"
SITE = S + "riverside"
# down the west pathway (rows 6-70, cols 1-11), where a speed limit slows a robot
ONE = {"site": SITE, "start": [10, 5], "goal": [65, 5], "robot": "amr1", "use_knowledge": True}
FLEET = {
    "site": SITE,
    "use_knowledge": True,
    "robots": [
        {"id": "amr1", "start": [10, 5], "goal": [65, 5]},
        {"id": "amr2", "start": [10, 106], "goal": [60, 100]},
    ],
}
SLOW_WEST = f"""PREFIX intero: <https://w3id.org/intero/ns#>
INSERT DATA {{ <{S}westPathway> intero:speedLimit 0.1e0 }}"""


def _store() -> OxigraphStore:
    store = OxigraphStore()
    for f in sorted((REPO / "examples" / "site").glob("*.ttl")):
        store.load(f)
    return store


def _arrivals(store: OxigraphStore, body: dict[str, object]) -> list[float]:
    doc = plan(lambda: store, PlanRequest.model_validate(body))
    return [r.arrival for r in doc.robots]


@pytest.mark.parametrize("body", [ONE, FLEET], ids=["one robot", "fleet"])
def test_a_write_between_two_plans_is_planned_with(body: dict[str, object]) -> None:
    store = _store()
    before = _arrivals(store, body)
    assert _arrivals(store, body) == before  # the same state: the same plan
    store.update(SLOW_WEST)
    after = _arrivals(store, body)
    assert after[0] > before[0] + 10  # 55 cells at 0.1 m/s instead of the pathway's 0.3
    # what a store that never planned before answers on the same data
    fresh = _store()
    fresh.update(SLOW_WEST)
    assert _arrivals(fresh, body) == after


def test_the_same_state_is_read_once() -> None:
    store = _store()
    problem, layers = site_problem(store, SITE), site_layers(store, SITE)
    assert site_problem(store, SITE) is problem and site_layers(store, SITE) is layers
    store.update(SLOW_WEST)
    assert site_problem(store, SITE) is not problem and site_layers(store, SITE) is not layers
    # the site's map as the plans use it (from the layers) is the store's site map
    gm = load_site_map(store, SITE)
    doc = plan(lambda: store, PlanRequest.model_validate(ONE))
    assert doc.map.content_hash == gm.content_hash and doc.map.iri == gm.iri
    assert doc.frame == gm.frame


def test_a_fact_is_used_once_its_window_opens() -> None:
    store = _store()
    before = _arrivals(store, ONE)
    begin = dt.datetime.now(dt.UTC) + dt.timedelta(seconds=1.5)
    stamp = begin.isoformat().replace("+00:00", "Z")
    store.update(
        f"""PREFIX intero: <https://w3id.org/intero/ns#>
PREFIX rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#>
PREFIX time: <http://www.w3.org/2006/time#>
PREFIX xsd: <http://www.w3.org/2001/XMLSchema#>
INSERT DATA {{
  <{S}laterFact> a rdf:Statement, intero:Fact, intero:SpeedLimitFact ;
    rdf:subject <{S}westPathway> ; rdf:predicate intero:speedLimit ; rdf:object 0.1e0 ;
    intero:value 0.1e0 ; intero:polarity true ;
    intero:validDuring [ a time:Interval ; time:hasBeginning [ a time:Instant ;
      time:inXSDDateTimeStamp "{stamp}"^^xsd:dateTimeStamp ] ] .
}}"""
    )
    if dt.datetime.now(dt.UTC) < begin:  # (planning on a loaded machine may take longer)
        assert _arrivals(store, ONE) == before  # not yet in force, and cached as such
    time.sleep(max(0.0, (begin - dt.datetime.now(dt.UTC)).total_seconds()) + 0.1)
    assert _arrivals(store, ONE)[0] > before[0] + 10  # the same state, but the fact now holds
