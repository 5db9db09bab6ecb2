"""Closing the loop: stored interventions -> facts -> plans; and cells on a site's grid map.

All real parts: an on-disk Oxigraph store driven through ``service.cli.main`` (load,
simulate-control, ingest --pending, plan), or an in-memory one through the Python API. The
batched reading and storing of :func:`nlp.ingest_pending` is held against reading and storing
each intervention alone (:meth:`RationaleExtractor.extract`, :func:`nlp.store_derived_facts`).
"""

from __future__ import annotations

import datetime as dt
import json
from collections.abc import Iterable, Iterator
from functools import cache
from pathlib import Path
from typing import Any, NamedTuple

import hypothesis.strategies as st
import pytest
from hypothesis import HealthCheck, given, settings

from kg import IRI, Literal, OxigraphStore, Quad, Store, StoreError, literal
from kg.events import CellBox, InterventionRecord, write_control_events
from nlp import (
    Context,
    Extraction,
    PendingResult,
    RationaleExtractor,
    RationaleInputError,
    ingest_pending,
    load_language,
    load_lexicon,
    pending_interventions,
    store_derived_facts,
)
from nlp.extract import robot_iri
from nlp.storage import StoredRecord
from ontology.namespaces import GRAPH_EVENTS, INTERO, PROV, RDF, RDFS
from service.cli import main

REPO = Path(__file__).resolve().parents[2]
SITE_DIR = REPO / "examples" / "site"
MOTION = REPO / "examples" / "motion"
ONTOLOGY = REPO / "ontology" / "intero.ttl"
RIVERSIDE = "https://example.org/site/riverside#riverside"
SITE_MAP = "https://example.org/site/riverside#map"
NS = "https://example.org/site/riverside#"
GRAVEL_CELL = (57, 59)  # where amr2 is when Tom slows it (examples/motion/human_inputs.json)


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def rows(
    store_dir: Path, query: str, bindings: dict[str, Any] | None = None
) -> list[dict[str, Any]]:
    st = OxigraphStore(store_dir)
    try:
        return st.select(query, bindings).python_rows()
    finally:
        st.close()


@pytest.fixture
def site_store(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    d = tmp_path / "store"
    files = [str(ONTOLOGY), *(str(p) for p in sorted(SITE_DIR.glob("*.ttl")))]
    assert main(["--store", str(d), "load", *files]) == 0
    capsys.readouterr()
    return d


def plan(store_dir: Path, capsys: pytest.CaptureFixture[str]) -> dict[str, Any]:
    # Along row 57, north of the loose-gravel patch: the straight route is the cheapest and
    # crosses the intervention's cell GRAVEL_CELL.
    code, out, err = run(
        [
            "--store",
            str(store_dir),
            "plan",
            "--site",
            RIVERSIDE,
            "--start",
            "57,54",
            "--goal",
            "57,64",
        ],
        capsys,
    )
    assert code == 0, err
    doc: dict[str, Any] = json.loads(out)
    return doc


# -- the loop, end to end --------------------------------------------------------------------------


def test_simulated_intervention_becomes_a_fact_the_next_plan_cites(
    site_store: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    store = ["--store", str(site_store)]
    before = plan(site_store, capsys)
    assert all(e["kind"] == "site" for e in before["explanation"])  # no rationale facts yet

    code, out, err = run(
        [
            *store,
            "simulate-control",
            "--plan",
            str(MOTION / "handover_plan.json"),
            "--human",
            str(MOTION / "human_inputs.json"),
            "--site",
            RIVERSIDE,
            "--out",
            str(tmp_path / "run"),
            "--no-plots",  # the plots are not what this test is about, and cost seconds
        ],
        capsys,
    )
    assert code == 0, err
    stored_run = json.loads(out)["store"]
    assert len(stored_run["interventions"]) == 1  # the input with text; the nudge has none
    intervention = stored_run["interventions"][0]
    gravel_text = json.loads((MOTION / "human_inputs.json").read_text(encoding="utf-8"))["inputs"][
        1
    ]["text"]

    # The intervention's place, and the dissonance event it caused, as simulate-control wrote them.
    where = rows(
        site_store,
        """PREFIX intero: <https://w3id.org/intero/ns#>
        PREFIX prov: <http://www.w3.org/ns/prov#>
        SELECT ?place ?map ?r0 ?r1 ?c0 ?c1 ?event WHERE {
          $iv prov:atLocation ?place .
          ?place intero:onMap ?map ; intero:rowMin ?r0 ; intero:rowMax ?r1 ;
                 intero:colMin ?c0 ; intero:colMax ?c1 .
          ?event a intero:DissonanceEvent ; prov:wasInfluencedBy $iv .
        }""",
        {"iv": IRI(intervention)},
    )
    assert len(where) == 1
    place = where[0]
    assert place["map"] == SITE_MAP
    assert (place["r0"], place["c0"]) <= GRAVEL_CELL <= (place["r1"], place["c1"])

    code, out, err = run([*store, "ingest", "--pending"], capsys)
    assert code == 0, err
    lines = [json.loads(line) for line in out.splitlines()]
    assert [line["record"] for line in lines] == [intervention]  # the examples' others have facts
    facts = lines[0]["facts"]
    gravel = [f for f in facts if f["object"] == str(INTERO.LooseGravel)]
    assert len(gravel) == 1
    assert gravel[0]["category"] == "terrain" and gravel[0]["polarity"] is True
    assert gravel[0]["subject"] == place["place"]  # the text's "between A and B": the event's place
    start, end = gravel[0]["span"]
    assert gravel_text[start:end].lower() == "loose gravel"

    stored = rows(
        site_store,
        """PREFIX rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#>
        PREFIX intero: <https://w3id.org/intero/ns#>
        PREFIX prov: <http://www.w3.org/ns/prov#>
        SELECT ?fact ?subject WHERE {
          ?fact a intero:TerrainFact ; rdf:predicate intero:hasTerrain ;
                rdf:object intero:LooseGravel ; rdf:subject ?subject ; prov:wasDerivedFrom $iv .
        }""",
        {"iv": IRI(intervention)},
    )
    assert [r["subject"] for r in stored] == [place["place"]]
    fact_iri = stored[0]["fact"]
    # still one intervention with that text: the facts hang on the one simulate-control wrote
    same_text = rows(
        site_store,
        "PREFIX intero: <https://w3id.org/intero/ns#> "
        "SELECT ?iv WHERE { ?iv a intero:Intervention ; intero:rationaleText $text }",
        {"text": Literal(gravel_text)},
    )
    assert [r["iv"] for r in same_text] == [intervention]

    # idempotent: a second run finds nothing and changes nothing
    st = OxigraphStore(site_store)
    count = st.count()
    st.close()
    code, out, _ = run([*store, "ingest", "--pending"], capsys)
    assert code == 0 and out == ""
    st = OxigraphStore(site_store)
    assert st.count() == count
    st.close()

    after = plan(site_store, capsys)
    assert list(GRAVEL_CELL) in after["robots"][0]["path"]
    cited = [e for e in after["explanation"] if e["iri"] == fact_iri]
    assert len(cited) == 1
    assert cited[0]["kind"] == "fact" and cited[0]["role"] == "changed_cost"
    assert cited[0]["intervention"] == intervention
    assert cited[0]["source_text"] == gravel_text


# -- the Python API on an in-memory store ----------------------------------------------------------


@cache
def _nlp() -> Any:
    return load_language()


@pytest.fixture
def mem_store() -> Iterator[OxigraphStore]:
    st = OxigraphStore()
    for p in sorted(SITE_DIR.glob("*.ttl")):
        st.load(p)
    yield st
    st.close()


def extractor(store: OxigraphStore) -> RationaleExtractor:
    return RationaleExtractor(_nlp(), load_lexicon(store, site=RIVERSIDE))


NOW = dt.datetime(2026, 5, 4, 12, 0, tzinfo=dt.UTC)


def _zone_intervention(
    store: Store,
    iri: str,
    text: str,
    zone: str,
    *,
    robot: str = "amr1",
    started: dt.datetime | None = NOW - dt.timedelta(hours=1),
) -> None:
    g = IRI(GRAPH_EVENTS)
    node = IRI(iri)
    store.insert(
        [
            Quad(node, IRI(RDF.type), IRI(INTERO.Intervention), g),
            Quad(node, IRI(INTERO.rationaleText), literal(text), g),
            Quad(node, IRI(INTERO.robot), IRI(NS + robot), g),
            Quad(node, IRI(PROV.atLocation), IRI(zone), g),
            Quad(node, IRI(PROV.wasAssociatedWith), IRI(NS + "tomOkafor"), g),
            Quad(node, IRI(INTERO.humanIncrement), literal(-0.4), g),
            *(
                []
                if started is None
                else [Quad(node, IRI(PROV.startedAtTime), literal(started), g)]
            ),
        ]
    )


def test_zone_place_robot_and_time_ground_the_text(mem_store: OxigraphStore) -> None:
    iv = "https://example.org/test/iv-zone"
    _zone_intervention(mem_store, iv, "puddles everywhere, go slow", NS + "westPathway")
    results = ingest_pending(mem_store, extractor(mem_store), now=NOW)
    assert [r.intervention.iri for r in results] == [iv]
    p = results[0].intervention
    assert p.place == NS + "westPathway" and not p.region and p.site == RIVERSIDE
    assert p.robot == NS + "amr1" and p.robot_id == "amr1"
    assert p.author == "Tom Okafor (ground-works supervisor)"
    assert results[0].moment == NOW - dt.timedelta(hours=1)
    puddle = [f for f in results[0].extraction.facts if f.object == INTERO.Puddle]
    assert [f.subject for f in puddle] == [NS + "westPathway"]
    begin = mem_store.select(
        """PREFIX rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#>
        PREFIX prov: <http://www.w3.org/ns/prov#>
        PREFIX intero: <https://w3id.org/intero/ns#>
        PREFIX time: <http://www.w3.org/2006/time#>
        SELECT ?b WHERE { ?f prov:wasDerivedFrom $iv ; rdf:object intero:Puddle ;
                          intero:validDuring/time:hasBeginning/time:inXSDDateTimeStamp ?b }""",
        {"iv": IRI(iv)},
    ).python_rows()
    assert [str(r["b"]) for r in begin] == ["2026-05-04 11:00:00+00:00"]
    assert ingest_pending(mem_store, extractor(mem_store), now=NOW) == []


def test_text_without_facts_is_marked_read_and_not_read_again(mem_store: OxigraphStore) -> None:
    iv = "https://example.org/test/iv-nothing"
    _zone_intervention(mem_store, iv, "ok, carry on", NS + "westPathway")
    first = ingest_pending(mem_store, extractor(mem_store), now=NOW)
    assert len(first) == 1 and first[0].extraction.facts == () and first[0].extraction.reason
    assert first[0].to_json() == {"record": iv, "facts": [], "reason": first[0].extraction.reason}
    assert ingest_pending(mem_store, extractor(mem_store), now=NOW) == []


def test_dry_run_stores_nothing_and_site_filter(mem_store: OxigraphStore) -> None:
    here = "https://example.org/test/iv-here"
    _zone_intervention(mem_store, here, "mud on the ramp", NS + "westPathway")
    # a zone of another site, which the riverside filter leaves out
    other_zone = "https://example.org/site/elsewhere#yard"
    mem_store.insert(
        [
            Quad(IRI("https://example.org/site/elsewhere"), IRI(INTERO.hasGridMap), IRI(SITE_MAP)),
            Quad(IRI(other_zone), IRI(RDF.type), IRI(INTERO.Zone)),
            Quad(IRI(other_zone), IRI(RDFS.label), literal("far yard")),
        ]
    )
    mem_store.insert(
        [
            Quad(
                IRI("https://example.org/site/elsewhere"),
                IRI("https://w3id.org/bot#containsZone"),
                IRI(other_zone),
            )
        ]
    )
    _zone_intervention(mem_store, "https://example.org/test/iv-there", "mud", other_zone)
    count = mem_store.count()
    dry = ingest_pending(mem_store, extractor(mem_store), site=RIVERSIDE, dry_run=True, now=NOW)
    assert [r.intervention.iri for r in dry] == [here] and dry[0].stored is None
    assert mem_store.count() == count
    both = ingest_pending(mem_store, extractor(mem_store), dry_run=True, now=NOW)
    assert len(both) == 2


def test_future_stamp_begins_now_and_hostile_text_stays_a_literal(
    mem_store: OxigraphStore,
) -> None:
    hostile = '"} ; DROP ALL ; INSERT DATA { <a:b> <a:b> <a:b> } # \\ mud on the ramp'
    started = NOW + dt.timedelta(minutes=4)  # a simulated run's clock ahead of the wall clock
    written = write_control_events(
        mem_store,
        run_id="pending-test",
        started_at=started,
        interventions=[
            InterventionRecord(
                key="k",
                robot="amr2",
                started_at=started,
                duration_s=2.0,
                increment_mps=-0.5,
                text=hostile,
                region=CellBox(62, 62, 61, 61),
            )
        ],
        map_iri=SITE_MAP,
    )
    before = mem_store.count()
    (result,) = ingest_pending(mem_store, extractor(mem_store), now=NOW)
    assert result.intervention.iri == written.interventions["k"]
    assert result.intervention.region and result.intervention.place_map == SITE_MAP
    assert result.moment == NOW
    assert mem_store.count() > before  # nothing dropped
    assert not mem_store.ask("ASK { <a:b> ?p ?o }")
    text = mem_store.select(
        "PREFIX intero: <https://w3id.org/intero/ns#> "
        "SELECT ?t WHERE { $iv intero:rationaleText ?t }",
        {"iv": IRI(result.intervention.iri)},
    ).python_rows()
    assert [r["t"] for r in text] == [hostile]
    mud = [f for f in result.extraction.facts if f.object == INTERO.Mud]
    assert [f.subject for f in mud] == [NS + "ramp"]  # a place the text names wins


# -- "between A and B" -----------------------------------------------------------------------------


def test_between_two_places_is_the_records_place(mem_store: OxigraphStore) -> None:
    ex = extractor(mem_store)
    region = SITE_MAP + "/region/cell-62-61"
    text = "Loose gravel between the ramp and the laydown yard, take it slow here."
    for reversed_text in (text, "loose gravel between the laydown yard and the ramp"):
        facts = ex.extract(reversed_text, Context(subject=region)).facts
        assert [f.subject for f in facts if f.object == INTERO.LooseGravel] == [region]
    # without a place of its own the record keeps the named one; "on the ramp" is the ramp
    facts = ex.extract(text, Context()).facts
    assert [f.subject for f in facts if f.object == INTERO.LooseGravel] == [NS + "ramp"]
    facts = ex.extract("loose gravel on the ramp", Context(subject=region)).facts
    assert [f.subject for f in facts if f.object == INTERO.LooseGravel] == [NS + "ramp"]
    assert robot_iri("amr2", ex.lexicon) == NS + "amr2"


@pytest.mark.parametrize(
    "text",
    [
        "Rough uneven ground north of the ramp, go slow here.",
        "uneven ground just south of the ramp",
        "uneven ground beyond the ramp",
    ],
)
def test_a_landmark_is_not_the_place(mem_store: OxigraphStore, text: str) -> None:
    ex = extractor(mem_store)
    region = SITE_MAP + "/region/cell-57-60"
    facts = ex.extract(text, Context(subject=region)).facts
    assert [f.subject for f in facts if f.object == INTERO.UnevenGround] == [region]
    facts = ex.extract("uneven ground on the ramp", Context(subject=region)).facts
    assert [f.subject for f in facts if f.object == INTERO.UnevenGround] == [NS + "ramp"]


# -- a cell on the site's grid map (issue 3: [--map FILE|--site IRI] [--cell R,C]) ---------------


def test_cell_with_site_is_on_the_sites_grid_map(
    site_store: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    store = ["--store", str(site_store)]
    base = [*store, "ingest", "--site", RIVERSIDE, "--time", "2026-05-04T10:00:00Z"]
    code, out, err = run(
        [*base, "--text", "mud here", "--cell", "62,61", "--radius", "3", "--id", "s1"], capsys
    )
    assert code == 0, err
    (fact,) = json.loads(out)["facts"]
    disc = SITE_MAP + "/region/disc-62-61-3m"
    assert fact["subject"] == disc and fact["object"] == str(INTERO.Mud)
    extent = rows(
        site_store,
        "PREFIX intero: <https://w3id.org/intero/ns#> "
        "SELECT ?map ?r ?c ?m WHERE { $d intero:onMap ?map ; intero:centerRow ?r ; "
        "intero:centerCol ?c ; intero:radius ?m }",
        {"d": IRI(disc)},
    )
    assert extent == [{"map": SITE_MAP, "r": 62, "c": 61, "m": 3.0}]

    # a pose on the site's map: x = 30.75 m -> col floor(30.75 / 0.5) = 61,
    # y = 8.75 m -> row 80 - 1 - floor(8.75 / 0.5) = 62
    code, out, err = run([*base, "--text", "mud here", "--pose", "30.75,8.75", "--dry-run"], capsys)
    assert code == 0, err
    # no zone named: the fact is about the zone holding cell (62, 61), the loose-gravel patch
    assert json.loads(out)["facts"][0]["subject"] == NS + "looseGravelPatch"

    st = OxigraphStore(site_store)
    count = st.count()
    st.close()
    code, _, err = run([*base, "--text", "mud here", "--cell", "80,3"], capsys)
    assert code == 2
    assert "cell [80, 3] is outside the grid map" in err and "80 x 120 cells" in err
    code, _, err = run([*base, "--text", "mud", "--pose=-1,3"], capsys)
    assert code == 2 and "outside the grid map" in err
    # the same map named by its IRI is checked too
    code, _, err = run(
        [*store, "ingest", "--map-iri", SITE_MAP, "--text", "mud", "--cell", "3,120"], capsys
    )
    assert code == 2 and f"cell [3, 120] is outside the grid map {SITE_MAP}" in err
    nowhere = "https://example.org/site/nowhere"
    code, _, err = run(
        [*store, "ingest", "--site", nowhere, "--text", "mud", "--cell", "1,1"], capsys
    )
    assert code == 2 and nowhere in err and "the store knows no site" in err
    st = OxigraphStore(site_store)
    assert st.count() == count  # the refused records left the store as it was
    st.close()


def test_pending_refuses_record_flags(site_store: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(["--store", str(site_store), "ingest", "--pending", "--cell", "1,1"], capsys)
    assert code == 2 and "--cell" in err


def test_pending_on_both_backends(any_store: Store) -> None:
    # site data for the site filter and lexicon: the example site itself
    any_store.load(SITE_DIR / "site.ttl")
    any_store.load(SITE_DIR / "robots.ttl")
    hostile = 'loose gravel here "} ; DROP ALL ; INSERT DATA { <a:b> <a:b> <a:b> } #'
    written = write_control_events(
        any_store,
        run_id="pending-backends",
        started_at=NOW - dt.timedelta(minutes=5),
        interventions=[
            InterventionRecord(
                key="k",
                robot="amr2",
                started_at=NOW - dt.timedelta(minutes=5),
                duration_s=3.0,
                increment_mps=-0.6,
                text=hostile,
                author="Tom",
                region=CellBox(62, 62, 61, 61),
            )
        ],
        map_iri=SITE_MAP,
    )
    iv = written.interventions["k"]
    ex = RationaleExtractor(_nlp(), load_lexicon(any_store, site=RIVERSIDE))
    (result,) = ingest_pending(any_store, ex, site=RIVERSIDE, now=NOW)
    p = result.intervention
    assert (p.iri, p.region, p.place_map, p.site) == (iv, True, SITE_MAP, RIVERSIDE)
    assert (p.robot, p.robot_id, p.author, p.v_human) == (NS + "amr2", "amr2", "Tom", -0.6)
    gravel = [f for f in result.extraction.facts if f.object == INTERO.LooseGravel]
    assert [f.subject for f in gravel] == [iv + "/region"]
    assert any_store.ask(
        "PREFIX prov: <http://www.w3.org/ns/prov#> ASK { ?f prov:wasDerivedFrom $iv ; a $cls }",
        {"iv": IRI(iv), "cls": IRI(INTERO.TerrainFact)},
    )
    assert not any_store.ask("ASK { <a:b> ?p ?o }")
    assert ingest_pending(any_store, ex, site=RIVERSIDE, now=NOW) == []


# -- batched against one at a time -----------------------------------------------------------------

IV = "https://example.org/test/iv-"
TOO_LONG = "mud " * 3000  # over MAX_TEXT_CHARS: refused by the extractor


class Step(NamedTuple):
    """A pending intervention to write: key, text, zone (None: a cell region, as simulate-control
    writes it) and hours before NOW (None: no time; negative: after NOW)."""

    key: str
    text: str
    zone: str | None
    hours: float | None


def _write(store: Store, steps: list[Step]) -> None:
    for s in steps:
        started = None if s.hours is None else NOW - dt.timedelta(hours=s.hours)
        if s.zone is not None:
            _zone_intervention(store, IV + s.key, s.text, NS + s.zone, started=started)
            continue
        write_control_events(
            store,
            run_id=f"batch-{s.key}",
            started_at=started or NOW,
            interventions=[
                InterventionRecord(
                    key=s.key,
                    robot="amr2",
                    started_at=started or NOW,
                    duration_s=2.0,
                    increment_mps=-0.5,
                    text=s.text,
                    region=CellBox(62, 62, 61, 61),
                )
            ],
            map_iri=SITE_MAP,
        )


# The site without the example interventions, whose facts' intervals are blank nodes (labelled
# anew in every store): two stores of it are then compared whole, quad for quad.
SITE_FILES = [p for p in sorted(SITE_DIR.glob("*.ttl")) if p.name != "interventions.ttl"]


def _site_store(steps: list[Step], store: OxigraphStore | None = None) -> OxigraphStore:
    store = store or OxigraphStore()
    for p in SITE_FILES:
        store.load(p)
    _write(store, steps)
    return store


@cache
def _site_extractor() -> RationaleExtractor:
    site = OxigraphStore()
    for p in sorted(SITE_DIR.glob("*.ttl")):
        site.load(p)
    return extractor(site)


def _one_at_a_time(store: Store) -> list[StoredRecord]:
    """The reference: each pending intervention read and stored alone, as before batching."""
    ex = _site_extractor()
    out = []
    for p in pending_interventions(store):
        try:
            extraction = ex.extract(p.text, p.context())
        except RationaleInputError as exc:
            extraction = Extraction(text=p.text, facts=(), reason=str(exc))
        moment = p.begins(NOW)
        out.append(
            store_derived_facts(store, p.iri, extraction, source="iv", moment=moment, now=NOW)
        )
    return out


def _batched(store: Store, batch_size: int) -> list[PendingResult]:
    return ingest_pending(store, _site_extractor(), source="iv", now=NOW, batch_size=batch_size)


def _dump(store: Store) -> tuple[int, list[str]]:
    return store.count(), sorted(store.export(format="nquads").decode().splitlines())


HISTORY = [
    Step("h1", "prefer the west pathway", "westPathway", 30),
    Step("h2", "0.3 m/s on the ramp", "westPathway", 30),
]
BATCH = [
    Step("b1", "The ramp is muddy", "westPathway", 10),
    Step("b2", "   ", "westPathway", 9.5),  # only whitespace: refused
    Step("b3", "ramp is no longer muddy", "westPathway", 9),  # ends b1's mud (this batch)
    Step("b4", "ramp limit is 0.5 m/s now", "westPathway", 8),  # ends h2's limit (stored)
    Step("b5", "puddles everywhere, go slow", "westPathway", 7),
    Step("b6", TOO_LONG, None, 6.5),  # too long: refused
    Step("b7", "1 m/s on the ramp", "westPathway", 6),  # ends b4's limit (this batch)
    Step("b8", "the west pathway is dry now", "westPathway", 5),  # ends b5's puddles
    Step("b9", "Loose gravel on the ramp, take it slow.", None, 4),
    Step("b10", "avoid the west pathway", "westPathway", 3),  # ends h1's preference
    Step("b11", "The ramp is muddy", "westPathway", None),  # no time: NOW
    Step("b12", "no loose gravel on the ramp any more", None, -0.1),  # after NOW: NOW; ends b9
    Step("b13", "ok, carry on", "westPathway", 2),  # no fact
]


def _fact(key: str, i: int = 0) -> str:
    return f"{IV}{key}/fact/{i}"


@pytest.mark.parametrize("batch_size", [1, 3, 64])
def test_batched_stores_what_one_at_a_time_stores(batch_size: int) -> None:
    one, many = _site_store(HISTORY), _site_store(HISTORY)
    try:
        for store in (one, many):
            _one_at_a_time(store)  # the history, stored before either path runs
            _write(store, BATCH)
        expected = _one_at_a_time(one)
        got = _batched(many, batch_size)
        assert [r.stored for r in got] == expected
        assert _dump(many) == _dump(one)
        # and what both store is what the texts say (so the comparison is not of two empties)
        closed = {str(s.record): {str(c) for c in s.closed} for s in expected}
        assert closed[IV + "b3"] == {_fact("b1")}
        assert closed[IV + "b4"] == {_fact("h2")}
        assert closed[IV + "b7"] == {_fact("b4")}
        assert _fact("b5") in closed[IV + "b8"]
        assert closed[IV + "b10"] == {_fact("h1")}
        b9 = next(r for r in got if r.intervention.text.startswith("Loose gravel"))
        late = next(r for r in got if r.intervention.text.startswith("no loose gravel"))
        assert b9.stored is not None and late.stored is not None
        assert {str(n) for n, _ in b9.stored.facts} <= set(map(str, late.stored.closed))
        assert late.moment == NOW
        refused = {r.intervention.iri: r.extraction for r in got if not r.extraction.facts}
        assert "text is empty" in refused[IV + "b2"].reason
        (long_one,) = [e for e in refused.values() if e.text == TOO_LONG]
        assert "limit" in long_one.reason
        assert pending_interventions(many) == []  # the refused ones are marked read too
    finally:
        one.close()
        many.close()


_TEXTS = [
    "The ramp is muddy",
    "ramp is no longer muddy",
    "the ramp is dry now",
    "0.3 m/s on the ramp",
    "ramp limit is 0.5 m/s now",
    "prefer the west pathway",
    "avoid the west pathway",
    "Loose gravel here, take it slow.",
    "no loose gravel here any more",
    TOO_LONG,  # (simulate-control writes no text of only whitespace: the table test has one)
    "nothing to report",
]
_steps = st.lists(
    st.builds(
        Step,
        st.just(""),
        st.sampled_from(_TEXTS),
        st.sampled_from(["westPathway", None]),
        st.one_of(st.none(), st.integers(-1, 12).map(float)),
    ),
    min_size=1,
    max_size=7,
).map(lambda steps: [s._replace(key=f"p{i}") for i, s in enumerate(steps)])


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(steps=_steps, batch_size=st.integers(1, 4))
def test_any_batch_stores_the_same_quads(steps: list[Step], batch_size: int) -> None:
    one, many = _site_store(steps), _site_store(steps)
    try:
        assert [r.stored for r in _batched(many, batch_size)] == _one_at_a_time(one)
        assert _dump(many) == _dump(one)
    finally:
        one.close()
        many.close()


class FaultyStore(OxigraphStore):
    """The real in-memory store with one injected fault: the ``fail_at``-th insert after
    :meth:`arm` raises :class:`kg.StoreError` (and writes nothing, as a failed insert does)."""

    def __init__(self) -> None:
        super().__init__()
        self._left: int | None = None

    def arm(self, fail_at: int | None) -> None:
        self._left = fail_at

    def insert(self, quads: Iterable[Quad]) -> int:
        if self._left is not None:
            self._left -= 1
            if self._left == 0:
                raise StoreError("injected fault")
        return super().insert(quads)


def test_a_store_failure_mid_batch_leaves_the_earlier_ones_stored() -> None:
    steps = BATCH[:4]  # b1 mud, b2 refused, b3 ends b1's mud, b4 a limit
    store, reference = FaultyStore(), _site_store(steps)
    _site_store(steps, store)
    try:
        before = _dump(store)
        store.arm(3)  # b1 and b2 are written, b3 fails
        with pytest.raises(StoreError, match="injected fault"):
            _batched(store, 64)
        assert [p.iri for p in pending_interventions(store)] == [IV + "b3", IV + "b4"]
        # b3 left as it was: nothing of it, nor its closing of b1's mud, was written
        written = set(_dump(store)[1]) - set(before[1])
        assert written and all(IV + "b1" in q or IV + "b2" in q for q in written)
        assert not [q for q in written if "wasInvalidatedBy" in q or "/closes/" in q]
        # a second run stores the rest as one run at a time stores all of them
        store.arm(None)
        assert [str(r.intervention.iri) for r in _batched(store, 64)] == [IV + "b3", IV + "b4"]
        _one_at_a_time(reference)
        assert _dump(store) == _dump(reference)
    finally:
        store.close()
        reference.close()


def test_batch_size_below_one_is_refused(mem_store: OxigraphStore) -> None:
    with pytest.raises(ValueError, match="batch_size"):
        ingest_pending(mem_store, _site_extractor(), batch_size=0)
