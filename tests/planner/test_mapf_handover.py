"""The two-robot delivery and hand-over on the example site (examples/handover), end to end:
store -> hypergraph -> gate tables -> space-time plans -> independent validator."""

from __future__ import annotations

import argparse
import io
import json

import numpy as np
import pytest

from kg import IRI, Literal, OxigraphStore, Quad
from ontology.namespaces import INTERO, RDF
from planner.errors import UnsatisfiedPreconditionError
from planner.plan import Plan
from planner.site import RobotPlanSet, load_site_problem
from planner.validate_plan import StaticBody, document_conflicts
from service.commands.plan import run
from service.context import CliContext
from service.errors import EXIT_NO_PLAN, exit_code
from service.settings import Settings
from tests.planner.handover import ROBOTS, SITE, S, handover_store, plan_handover
from tests.planner.site_checks import site_conflicts


@pytest.fixture(scope="module")
def store() -> OxigraphStore:
    return handover_store()


@pytest.fixture(scope="module")
def plan(store: OxigraphStore) -> RobotPlanSet:
    return plan_handover(store)[0]


def _ticks_in(plan: RobotPlanSet, robot: str, mask: np.ndarray) -> list[int]:
    return [t for t, c in enumerate(plan.plan(robot).ticks) if mask[c]]


def test_second_robot_enters_the_pathway_only_after_the_first_has_left(
    store: OxigraphStore, plan: RobotPlanSet
) -> None:
    pathway = load_site_problem(store, SITE).task_space.zone_mask(S + "eastPathway")
    first = _ticks_in(plan, "amr1", pathway)
    second = _ticks_in(plan, "amr2", pathway)
    assert first and second, "both robots use the east pathway"
    assert min(second) > max(first)
    # and amr1 really was in the pathway when amr2 arrived in front of it: the wait mattered
    wait = next(w for w in plan.plan("amr2").waits if w.precondition)
    assert wait.precondition == S + "eastPathwayClearedByAmr1"
    assert wait.start < max(first) * plan.tick_s
    # the supervisor's rationale in interventions.ttl adds "approachWorkspace dependsOn
    # clearEastPathway" (site:fact8): the same wait has both reasons
    assert S + "clearEastPathway" in wait.reason and wait.task == S + "clearEastPathway"


def test_no_two_robots_come_closer_than_their_radii(
    store: OxigraphStore, plan: RobotPlanSet
) -> None:
    problem = load_site_problem(store, SITE)
    assert plan.static, "the Panda arm stands in the workspace as a static robot"
    # at every instant, not only at the waypoints (the plan is in continuous time)
    assert site_conflicts(plan, problem.passable, problem.resolution) == []
    # radius 0.35 m at 0.5 m cells: the robots need 1.4 cells between centres
    assert plan.robots[0].radius_cells == pytest.approx(0.7)


def test_waits_carry_reasons_and_the_chain_is_ordered(plan: RobotPlanSet) -> None:
    for r in plan.robots:
        for w in r.waits:
            assert w.reason and w.end > w.start
    tt = plan.task_times
    deliver, clear = tt[S + "deliverTiles"], tt[S + "clearEastPathway"]
    handover, transport = tt[S + "handoverTiles"], tt[S + "transportTiles"]
    assert deliver[1] <= clear[0]
    # the arm starts once the tiles are there and amr2 has arrived, then amr2 leaves with them
    assert handover[0] >= deliver[1]
    assert handover[1] == pytest.approx(handover[0] + 10.0)
    assert transport[0] >= handover[1]
    reasons = " ".join(w.reason for w in plan.plan("amr2").waits)
    assert S + "handoverTiles" in reasons and "panda1" in reasons


def _drop(store: OxigraphStore, *iris: str) -> None:
    for iri in iris:
        store.update("DELETE WHERE { $x ?p ?o } ;\nDELETE WHERE { ?s ?p $x }", {"x": IRI(iri)})


# the same wait, as the supervisor said it (a task-sequence fact of interventions.ttl)
FACT8 = S + "fact8"


def test_removing_the_precondition_changes_the_schedule(plan: RobotPlanSet) -> None:
    store = handover_store()
    pc = IRI(S + "eastPathwayClearedByAmr1")
    _drop(store, pc)
    # the supervisor's fact alone still keeps amr2 out until amr1's clearing task is done
    still = plan_handover(store)[0]
    mask = load_site_problem(store, SITE).task_space.zone_mask(S + "eastPathway")
    assert min(_ticks_in(still, "amr2", mask)) > max(_ticks_in(still, "amr1", mask))
    assert any(w.task == S + "clearEastPathway" for w in still.plan("amr2").waits)
    _drop(store, FACT8)
    relaxed = plan_handover(store)[0]
    pathway = load_site_problem(store, SITE).task_space.zone_mask(S + "eastPathway")
    before = min(_ticks_in(plan, "amr2", pathway))
    after = min(_ticks_in(relaxed, "amr2", pathway))
    assert after < before
    assert not any(w.precondition == str(pc) for w in relaxed.plan("amr2").waits)
    # still collision-free: the robots now share the pathway at the same time
    overlap = set(_ticks_in(relaxed, "amr1", pathway)) & set(_ticks_in(relaxed, "amr2", pathway))
    assert overlap
    problem = load_site_problem(store, SITE)
    assert site_conflicts(relaxed, problem.passable, problem.resolution) == []


def test_an_impossible_precondition_gives_the_clear_error() -> None:
    store = handover_store()
    # the rebar bundle never comes to the workspace: no task brings it there
    pc = IRI("https://example.org/test#rebarAtWorkspace")
    store.insert(
        [
            Quad(pc, IRI(RDF.type), IRI(INTERO.ObjectAvailableAt)),
            Quad(pc, IRI(INTERO.gates), IRI(S + "workspace")),
            Quad(pc, IRI(INTERO.appliesTo), IRI(S + "approachWorkspace")),
            Quad(pc, IRI(INTERO.requiresObject), IRI(S + "rebarBundle")),
            Quad(pc, IRI(INTERO.atZone), IRI(S + "workspace")),
        ]
    )
    with pytest.raises(UnsatisfiedPreconditionError) as info:
        plan_handover(store)[0]
    assert info.value.precondition == str(pc)
    assert "amr2" in info.value.robots
    assert str(pc) in str(info.value) and "rebar bundle" in str(info.value)
    assert exit_code(info.value) == EXIT_NO_PLAN


def test_a_pathway_never_cleared_is_named() -> None:
    store = handover_store()
    # amr1's last task ends inside the east pathway: it never clears it
    to_zone = "<https://w3id.org/intero/ns#toZone>"
    store.update(
        f"DELETE {{ $t {to_zone} ?z }} INSERT {{ $t {to_zone} $p }} WHERE {{ $t {to_zone} ?z }}",
        {"t": IRI(S + "clearEastPathway"), "p": IRI(S + "eastPathway")},
    )
    with pytest.raises(UnsatisfiedPreconditionError) as info:
        plan_handover(store)[0]
    assert info.value.precondition == S + "eastPathwayClearedByAmr1"
    assert set(info.value.robots) == {"amr1", "amr2"}


def test_cli_prints_the_plan_document(store: OxigraphStore) -> None:
    out = io.StringIO()
    ctx = CliContext(Settings(), out=out, _store=store)
    args = argparse.Namespace(
        site=SITE,
        robots=ROBOTS,
        map=None,
        start=None,
        goal=None,
        scen=None,
        agents=None,
        time_limit=None,
        connectivity=8,
        weight=1.0,
        resolution=None,
        knowledge=True,
        robot=None,
        speed=None,
        radius=None,
        method=None,
        format="json",
    )
    assert run(args, ctx) == 0
    data = json.loads(out.getvalue())
    assert data["schema"] == "intero-plan/1"
    assert {"map", "frame", "knowledge", "robots", "makespan", "sum_of_costs"} <= set(data)
    assert data["frame"]["resolution"] == 0.5 and data["map"]["content_hash"]
    assert data["knowledge"]["used"] is True
    assert S + "eastPathwayClearedByAmr1" in data["knowledge"]["facts"]
    for r in data["robots"]:
        assert {"id", "params", "path", "times", "waits", "arrival"} <= set(r)
        assert r["params"]["id"] == r["id"] and r["params"]["footprint_radius"] == 0.35
        assert len(r["path"]) == len(r["times"])
        assert r["times"] == sorted(r["times"]) and r["times"][0] == 0.0
        assert r["arrival"] == r["times"][-1]
        for w in r["waits"]:
            # the keys, plus the machine-readable cause simulate-control releases on
            assert {"at", "from", "to", "reason"} <= set(w)
            assert set(w) <= {"at", "from", "to", "reason", "precondition", "robot", "task"}
    assert data["makespan"] == max(r["arrival"] for r in data["robots"])
    assert data["sum_of_costs"] == pytest.approx(sum(r["arrival"] for r in data["robots"]))
    amr2 = next(r for r in data["robots"] if r["id"] == "amr2")
    assert any(S + "eastPathwayClearedByAmr1" in w["reason"] for w in amr2["waits"])
    assert any(w.get("precondition") == S + "eastPathwayClearedByAmr1" for w in amr2["waits"])
    # planned in continuous time (SIPP, with the store's accelerations): the independent
    # validator checks the document at every instant, the arm standing as a static body
    doc = Plan.from_json(data)
    problem = load_site_problem(store, SITE)
    arm = problem.task_space.robots[S + "panda1"]
    assert arm.start is not None and arm.radius_m is not None
    static = [StaticBody("panda1", arm.start, arm.radius_m)]
    assert document_conflicts(doc, problem.passable, static=static) == []
    assert any(t % 0.25 > 1e-6 for r in data["robots"] for t in r["times"])
    # the plan is the input of the twin's simulate-control
    paths = {p.robot: p for p in doc.robots}
    assert set(paths) == {"amr1", "amr2"}
    assert any(w.precondition == S + "eastPathwayClearedByAmr1" for w in paths["amr2"].waits)


def _fact_quads(end: str | None) -> tuple[IRI, list[Quad]]:
    """A task-sequence fact as the rationale pipeline stores it (DESIGN.md shape): "amr2 waits
    until amr1 has cleared the east pathway"."""
    from kg import BNode, literal
    from ontology.namespaces import GRAPH_SOURCE, PROV, TIME, XSD

    g = IRI(GRAPH_SOURCE["test"])
    fact = IRI("https://example.org/test/fact/1")
    pre = IRI(f"{fact}/precondition")
    interval, begin = BNode("i1"), BNode("b1")
    quads = [
        Quad(fact, IRI(RDF.type), IRI(RDF.Statement), g),
        Quad(fact, IRI(RDF.type), IRI(INTERO.Fact), g),
        Quad(fact, IRI(RDF.type), IRI(INTERO.TaskSequenceFact), g),
        Quad(fact, IRI(RDF.subject), IRI(S + "amr2"), g),
        Quad(fact, IRI(RDF.predicate), IRI(INTERO.hasPrecondition), g),
        Quad(fact, IRI(RDF.object), pre, g),
        Quad(fact, IRI(INTERO.polarity), literal(True), g),
        Quad(fact, IRI(PROV.wasDerivedFrom), IRI("https://example.org/test/record/1"), g),
        Quad(fact, IRI(INTERO.validDuring), interval, g),
        Quad(interval, IRI(RDF.type), IRI(TIME.Interval), g),
        Quad(interval, IRI(TIME.hasBeginning), begin, g),
        Quad(
            begin,
            IRI(TIME.inXSDDateTimeStamp),
            Literal("2026-01-01T08:00:00Z", XSD.dateTimeStamp),
            g,
        ),
        Quad(pre, IRI(RDF.type), IRI(INTERO.Precondition), g),
        Quad(pre, IRI(RDF.type), IRI(INTERO.PathwayClearedBy), g),
        Quad(pre, IRI(INTERO.gates), IRI(S + "eastPathway"), g),
        Quad(pre, IRI(INTERO.appliesTo), IRI(S + "amr2"), g),
        Quad(pre, IRI(INTERO.clearedBy), IRI(S + "amr1"), g),
    ]
    if end is not None:
        stop = BNode("e1")
        quads += [
            Quad(interval, IRI(TIME.hasEnd), stop, g),
            Quad(stop, IRI(TIME.inXSDDateTimeStamp), Literal(end, XSD.dateTimeStamp), g),
        ]
    return pre, quads


@pytest.mark.parametrize("ended", [False, True])
def test_a_precondition_from_rationale_gates_the_plan_while_current(ended: bool) -> None:
    store = handover_store()
    _drop(store, S + "eastPathwayClearedByAmr1", FACT8)
    pre, quads = _fact_quads("2026-01-01T09:00:00Z" if ended else None)
    store.insert(quads)
    plan = plan_handover(store)[0]
    pathway = load_site_problem(store, SITE).task_space.zone_mask(S + "eastPathway")
    first, second = _ticks_in(plan, "amr1", pathway), _ticks_in(plan, "amr2", pathway)
    cited = [w for w in plan.plan("amr2").waits if w.precondition == str(pre)]
    if ended:
        assert not cited and min(second) < max(first)
    else:
        assert cited and min(second) > max(first)


def test_tasks_that_wait_for_each_other_are_an_error() -> None:
    store = handover_store()
    store.insert(
        [Quad(IRI(S + "deliverTiles"), IRI(INTERO.dependsOn), IRI(S + "clearEastPathway"))]
    )
    with pytest.raises(UnsatisfiedPreconditionError, match="wait for each other"):
        plan_handover(store)[0]
