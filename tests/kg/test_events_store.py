"""Dissonance events, alerts and interventions written to the store and queried back."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import pytest

from kg import IRI, Literal, OxigraphStore, n3
from kg.events import (
    AlertRecord,
    CellBox,
    CollisionRecord,
    DissonanceRecord,
    InterventionRecord,
    control_event_quads,
    dissonance_events,
    interventions,
    proximity_alerts,
    write_control_events,
)
from kg.validate import validate_files
from ontology.errors import InputError
from ontology.namespaces import GRAPH_EVENTS, XSD, sparql_prefixes
from sim.run import simulate_control
from sim.shared_control import HumanInput
from tests.sim.plandoc import plan_of

PREFIXES = sparql_prefixes()
T0 = dt.datetime(2026, 3, 3, 7, 40, tzinfo=dt.UTC)
ROBOTS_TTL = """
@prefix intero: <https://w3id.org/intero/ns#> .
<https://example.org/site/riverside#amr2> a intero:DifferentialDriveRobot ; intero:robotId "amr2" .
"""
TEXT = 'Loose gravel "here" -- take it slow; } DROP ALL'


def _gravel_event(at: dt.datetime) -> DissonanceRecord:
    """amr2's 6 s of dissonance on the gravel, caused by intervention "0"."""
    return DissonanceRecord(
        "amr2", at, at + dt.timedelta(seconds=6), 0.33, 0.3, 6.0, CellBox(62, 62, 52, 61), "0"
    )


def _write(store: OxigraphStore, run_id: str = "run-1") -> dict[str, object]:
    at = T0 + dt.timedelta(seconds=10)
    w = write_control_events(
        store,
        run_id=run_id,
        started_at=T0,
        interventions=[
            InterventionRecord(
                "0",
                "amr2",
                at,
                6.0,
                -0.6,
                TEXT,
                0.5,
                author="Tom",
                region=CellBox(62, 62, 55, 55),
            ),
            InterventionRecord("1", "amr1", at, 2.0, -0.3, "nudge", 0.8),
        ],
        dissonance=[_gravel_event(at)],
        alerts=[
            AlertRecord(
                ("amr1", "amr2"),
                T0,
                T0 + dt.timedelta(seconds=3),
                1.41,
                1.5,
                3.0,
                CellBox(15, 18, 96, 99),
            )
        ],
        map_iri="https://example.org/site/riverside#map",
    )
    return {"written": w}


def test_events_are_stored_with_prov_links_and_queryable() -> None:
    store = OxigraphStore()
    store.load(ROBOTS_TTL)
    w = _write(store)["written"]
    assert store.graphs() == [GRAPH_EVENTS]  # the robots went to the default graph
    (ev,) = dissonance_events(store)
    assert ev.robot == "https://example.org/site/riverside#amr2"  # the store's robot, by id
    assert ev.robot_id == "amr2"
    assert ev.peak == pytest.approx(0.33) and ev.mean == pytest.approx(0.3)
    assert ev.duration_s == pytest.approx(6.0)
    assert ev.start == T0 + dt.timedelta(seconds=10)
    assert ev.box == CellBox(62, 62, 52, 61)
    assert ev.map == "https://example.org/site/riverside#map"
    assert ev.run == w.run  # type: ignore[attr-defined]
    (iv_iri,) = ev.interventions
    # the intervention carries the rationale text verbatim, as a literal
    text = store.select(
        "SELECT ?t WHERE { $i <https://w3id.org/intero/ns#rationaleText> ?t }", {"i": IRI(iv_iri)}
    )
    assert text.rows[0]["t"] == Literal(TEXT, XSD.string)
    assert store.ask(
        f"{PREFIXES} ASK {{ $i a intero:Intervention ; prov:wasAssociatedWith/rdfs:label 'Tom' }}",
        {"i": IRI(iv_iri)},
    )
    (al,) = proximity_alerts(store)
    assert al.robots == ("amr1", "amr2")
    assert al.min_distance_m == pytest.approx(1.41) and al.threshold_m == pytest.approx(1.5)
    assert al.box == CellBox(15, 18, 96, 99)
    # a robot the store did not know was added with its id
    assert store.ask(f"{PREFIXES} ASK {{ ?r a intero:Robot ; intero:robotId 'amr1' }}")
    ivs = interventions(store, robot="amr1")
    assert len(ivs) == 1 and ivs[0].text == "nudge" and ivs[0].increment_mps == pytest.approx(-0.3)


def test_filters_by_robot_and_run() -> None:
    store = OxigraphStore()
    w1 = _write(store, "run-1")["written"]
    _write(store, "run-2")
    assert len(dissonance_events(store)) == 2
    assert len(dissonance_events(store, run=w1.run)) == 1  # type: ignore[attr-defined]
    assert dissonance_events(store, robot="amr1") == []
    assert len(dissonance_events(store, robot="amr2")) == 2
    assert len(proximity_alerts(store, robot="amr1", run=w1.run)) == 1  # type: ignore[attr-defined]
    # writing the same run again adds nothing
    before = store.count()
    _write(store, "run-1")
    assert store.count() == before


def test_bad_records_leave_the_store_unchanged() -> None:
    store = OxigraphStore()
    naive = dt.datetime(2026, 3, 3, 7, 40)
    with pytest.raises(InputError, match="time zone"):
        write_control_events(
            store,
            run_id="x",
            started_at=T0,
            dissonance=[DissonanceRecord("amr2", naive, naive, 0.1, 0.1, 1.0)],
        )
    with pytest.raises(InputError, match="unknown intervention"):
        write_control_events(
            store,
            run_id="x",
            started_at=T0,
            dissonance=[DissonanceRecord("amr2", T0, T0, 0.1, 0.1, 1.0, intervention="7")],
        )
    with pytest.raises(InputError, match="no rationale text"):
        write_control_events(
            store,
            run_id="x",
            started_at=T0,
            interventions=[InterventionRecord("0", "amr2", T0, 1.0, -0.2, "  ")],
        )
    with pytest.raises(InputError, match="run id"):
        write_control_events(store, run_id="a b>", started_at=T0)
    assert store.count() == 0


def test_control_run_events_reach_the_store() -> None:
    plan = plan_of(
        {
            "robots": [
                {"id": "a", "path": [[5, c] for c in range(11)], "times": list(range(11))},
                {"id": "b", "path": [[r, 5] for r in range(11)], "times": list(range(11))},
            ]
        }
    )
    run = simulate_control(
        plan,
        human_inputs=[
            HumanInput(robot="b", t=1.0, duration=3.0, increment=-0.6, text="mud on the crossing"),
            # no text: no intero:Intervention
            HumanInput(robot="a", t=1.0, duration=1.0, increment=-0.1),
        ],
    )
    store = OxigraphStore()
    w = run.write_events(store, run_id="crossing", started_at=T0)
    assert list(w.interventions) == ["0"]
    stored = dissonance_events(store, run=w.run)
    assert len(stored) == len(run.events) >= 1
    assert len(proximity_alerts(store, run=w.run)) == len(run.alerts) == 1
    assert all(e.interventions == (w.interventions["0"],) for e in stored)
    assert stored[0].start == T0 + dt.timedelta(seconds=run.events[0].start)
    assert store.ask(
        "ASK { $r <http://www.w3.org/ns/prov#wasInformedBy> $i }",
        {"r": IRI(w.run), "i": IRI(w.interventions["0"])},
    )
    assert store.ask(
        f"{PREFIXES} ASK {{ ?e a intero:DissonanceEvent ; prov:wasGeneratedBy $r }}",
        {"r": IRI(w.run)},
    )
    # every collision of the run is a stored event too (0.4 m footprints crossing at (5, 5))
    assert len(w.collisions) == len(run.collisions) >= 1
    for c in w.collisions:
        assert store.ask(
            f"{PREFIXES} ASK {{ $c a intero:Collision ; prov:wasGeneratedBy $r }}",
            {"c": IRI(c), "r": IRI(w.run)},
        )


def test_event_quads_conform_to_the_shapes(tmp_path: Path) -> None:
    site = sorted((Path(__file__).resolve().parents[2] / "examples" / "site").glob("*.ttl"))
    assert site, "examples/site is missing"
    s = "https://example.org/site/riverside#"
    at = T0 + dt.timedelta(seconds=10)
    quads, written = control_event_quads(
        run_id="shapes",
        started_at=T0,
        robots={"amr1": s + "amr1", "amr2": s + "amr2"},
        interventions=[
            InterventionRecord(
                "0", "amr2", at, 6.0, -0.6, TEXT, 0.5, "Tom", "rr-1", CellBox(62, 62, 55, 55)
            )
        ],
        dissonance=[_gravel_event(at)],
        alerts=[AlertRecord(("amr1", "amr2"), T0, at, 1.41, 1.5, 10.0, CellBox(15, 18, 96, 99))],
        collisions=[
            CollisionRecord(("amr1", "amr2"), "robots", T0, at, 0.12, CellBox(15, 16, 97, 98)),
            CollisionRecord(("amr2",), "cell", at, at, 0.05, CellBox(20, 20, 99, 99)),
        ],
        map_iri=s + "map",
        label="shapes test",
    )
    assert written.run.endswith("/run/shapes") and len(quads) > 40
    events = tmp_path / "events.nq"
    events.write_text(
        "".join(
            f"{n3(q.subject)} {n3(q.predicate)} {n3(q.object)} {n3(q.graph)} .\n" for q in quads
        ),
        encoding="utf-8",
    )
    violations = validate_files([events, *site])
    assert violations == [], [(v.focus_node, v.path, v.message) for v in violations]
