"""The two-robot delivery and hand-over on the example site (examples/handover), end to end:
store -> hypergraph -> gate tables -> space-time plans -> independent validator."""

from __future__ import annotations

import argparse
import io
import json
from pathlib import Path

import numpy as np
import pytest

from kg import IRI, OxigraphStore, Quad
from ontology.namespaces import INTERO, RDF
from planner.errors import UnsatisfiedPreconditionError
from planner.tasks import RobotPlanSet, load_site_problem, plan_site_robots
from planner.validate_plan import plan_conflicts
from service.commands.plan_multi import read_robots, run
from service.context import CliContext
from service.errors import EXIT_NO_PLAN, exit_code
from service.settings import Settings

REPO = Path(__file__).resolve().parents[2]
SITE_DIR = REPO / "examples" / "site"
ROBOTS = REPO / "examples" / "handover" / "robots.json"
S = "https://example.org/site/riverside#"
SITE = S + "riverside"


def _store() -> OxigraphStore:
    store = OxigraphStore()
    for f in sorted(SITE_DIR.glob("*.ttl")):
        store.load(f)
    extra = REPO / "examples" / "handover" / "preconditions.ttl"
    if extra.exists():
        store.load(extra)
    return store


def _plan(store: OxigraphStore) -> RobotPlanSet:
    problem = load_site_problem(store, SITE)
    return plan_site_robots(
        problem.passable,
        read_robots(ROBOTS),
        resolution=problem.resolution,
        task_space=problem.task_space,
        speed_limit=problem.speed_limit,
    )


@pytest.fixture(scope="module")
def store() -> OxigraphStore:
    return _store()


@pytest.fixture(scope="module")
def plan(store: OxigraphStore) -> RobotPlanSet:
    return _plan(store)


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
    assert wait.start_s < max(first) * plan.tick_s
    # amr2 sets off in time to enter the pathway the tick after amr1 has left it
    assert wait.end_s <= max(first) * plan.tick_s
    assert min(second) == max(first) + 1


def test_no_two_robots_come_closer_than_their_radii(
    store: OxigraphStore, plan: RobotPlanSet
) -> None:
    problem = load_site_problem(store, SITE)
    paths = [p.ticks for p in plan.robots] + [[cell] for _, cell, _ in plan.static]
    radii = [p.radius_cells for p in plan.robots] + [r for _, _, r in plan.static]
    assert plan.static, "the Panda arm stands in the workspace as a static robot"
    assert plan_conflicts(problem.passable, paths, radii=radii) == []
    # radius 0.35 m at 0.5 m cells: the robots need 1.4 cells between centres
    assert radii[0] == pytest.approx(0.7)


def test_waits_carry_reasons_and_the_chain_is_ordered(plan: RobotPlanSet) -> None:
    for r in plan.robots:
        for w in r.waits:
            assert w.reason and w.end_s > w.start_s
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


def test_removing_the_precondition_changes_the_schedule(plan: RobotPlanSet) -> None:
    store = _store()
    pc = IRI(S + "eastPathwayClearedByAmr1")
    store.update("DELETE WHERE { $pc ?p ?o } ;\nDELETE WHERE { ?s ?p $pc }", {"pc": pc})
    relaxed = _plan(store)
    pathway = load_site_problem(store, SITE).task_space.zone_mask(S + "eastPathway")
    before = min(_ticks_in(plan, "amr2", pathway))
    after = min(_ticks_in(relaxed, "amr2", pathway))
    assert after < before
    assert not any(w.precondition == str(pc) for w in relaxed.plan("amr2").waits)
    # still collision-free: the robots now share the pathway at the same time
    overlap = set(_ticks_in(relaxed, "amr1", pathway)) & set(_ticks_in(relaxed, "amr2", pathway))
    assert overlap
    paths = [p.ticks for p in relaxed.robots] + [[c] for _, c, _ in relaxed.static]
    radii = [p.radius_cells for p in relaxed.robots] + [r for _, _, r in relaxed.static]
    assert plan_conflicts(load_site_problem(store, SITE).passable, paths, radii=radii) == []


def test_an_impossible_precondition_gives_the_clear_error() -> None:
    store = _store()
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
        _plan(store)
    assert info.value.precondition == str(pc)
    assert "amr2" in info.value.robots
    assert str(pc) in str(info.value) and "rebar bundle" in str(info.value)
    assert exit_code(info.value) == EXIT_NO_PLAN


def test_a_pathway_never_cleared_is_named() -> None:
    store = _store()
    # amr1's last task ends inside the east pathway: it never clears it
    to_zone = "<https://w3id.org/intero/ns#toZone>"
    store.update(
        f"DELETE {{ $t {to_zone} ?z }} INSERT {{ $t {to_zone} $p }} WHERE {{ $t {to_zone} ?z }}",
        {"t": IRI(S + "clearEastPathway"), "p": IRI(S + "eastPathway")},
    )
    with pytest.raises(UnsatisfiedPreconditionError) as info:
        _plan(store)
    assert info.value.precondition == S + "eastPathwayClearedByAmr1"
    assert set(info.value.robots) == {"amr1", "amr2"}


def test_cli_prints_the_issue_json_shape(store: OxigraphStore) -> None:
    out = io.StringIO()
    ctx = CliContext(Settings(), out=out, _store=store)
    args = argparse.Namespace(
        site=SITE,
        robots=str(ROBOTS),
        map=None,
        scen=None,
        agents=None,
        time_limit=None,
        connectivity=None,
        format="json",
    )
    assert run(args, ctx) == 0
    data = json.loads(out.getvalue())
    assert set(data) == {"robots", "makespan", "sum_of_costs"}
    for r in data["robots"]:
        assert set(r) == {"id", "path", "times", "waits", "arrival"}
        assert len(r["path"]) == len(r["times"])
        assert r["times"] == sorted(r["times"]) and r["times"][0] == 0.0
        assert r["arrival"] == r["times"][-1]
        for w in r["waits"]:
            assert set(w) == {"at", "from", "to", "reason"}
    assert data["makespan"] == max(r["arrival"] for r in data["robots"])
    assert data["sum_of_costs"] == pytest.approx(sum(r["arrival"] for r in data["robots"]))
    amr2 = next(r for r in data["robots"] if r["id"] == "amr2")
    assert any(S + "eastPathwayClearedByAmr1" in w["reason"] for w in amr2["waits"])
