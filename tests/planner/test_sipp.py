"""Safe-interval path planning (planner.sipp) and the site planner on it: exact safe intervals and
move conflicts, waits no longer than needed, the hand-over in continuous time (validated at every
instant), planned times close to the acceleration profile, and the hand-over cell in the arm's
reach."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg import IRI, OxigraphStore, literal
from ontology.namespaces import INTERO
from planner.errors import MapfUnsolvedError, PlanInputError
from planner.knowledge import cell_speeds, profile_arrival
from planner.sipp import Reservations, SippSearch, _edge_conflict, motion_model
from planner.site import (
    PlanOptions,
    RobotPlan,
    RobotPlanSet,
    RobotSpec,
    SiteProblem,
    load_site_problem,
)
from planner.tasks import plan_site_robots
from planner.validate_plan import plan_conflicts, separation_conflicts
from service.cli import main
from service.errors import EXIT_INPUT, EXIT_NO_PLAN, exit_code
from tests.planner.crossing import RESOLUTION, crossing
from tests.planner.handover import ROBOTS, SITE, handover_store, plan_handover
from tests.planner.site_checks import site_conflicts, site_document

S = "https://example.org/site/riverside#"


# -- the geometry -------------------------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(
    u=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    k=st.sampled_from([(0, 1), (1, 0), (1, 1), (-1, 1)]),
    d=st.floats(0.3, 3.0),
    q0=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    w=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    s0=st.floats(-2, 4),
    span=st.floats(0.1, 4),
    r=st.floats(0.2, 1.5),
)
def test_move_conflicts_are_exact(
    u: tuple[float, float],
    k: tuple[int, int],
    d: float,
    q0: tuple[float, float],
    w: tuple[float, float],
    s0: float,
    span: float,
    r: float,
) -> None:
    pu, a = np.array(u), np.array(k, dtype=float) / d
    pq, vw = np.array(q0), np.array(w)
    s1 = s0 + span
    bad = _edge_conflict(pu, a, d, s0, s1, pq, vw, r * r)

    def closest(tau: float) -> float:
        lo, hi = max(tau, s0), min(tau + d, s1)
        if lo > hi:
            return math.inf
        t = np.linspace(lo, hi, 4001)
        p = pu + a * (t - tau)[:, None]
        q = pq + vw * (t - s0)[:, None]
        return float(np.min(np.hypot(*(p - q).T)))

    for tau in np.linspace(s0 - d - 1, s1 + 1, 61):
        inside = bad is not None and bad[0] + 1e-6 < tau < bad[1] - 1e-6
        outside = bad is None or tau < bad[0] - 1e-6 or tau > bad[1] + 1e-6
        if inside:
            assert closest(tau) < r + 1e-3
        elif outside:
            assert closest(tau) >= r - 1e-3


def test_safe_intervals_of_a_crossed_cell() -> None:
    # a robot drives along row 0 at one cell a second, from column 0 at 0 s to 4 at 4 s; with
    # 0.5 + 0.5 cells of separation it is too close to (0, 2) while |column - 2| < 1: 1 s to 3 s
    res = Reservations()
    res.add("a", np.array([0.0, 4.0]), np.array([[0.0, 0.0], [0.0, 4.0]]), 0.5)
    free = np.ones((3, 5), dtype=bool)
    search = SippSearch(motion_model(free), res, 0.5)
    ivs = search.intervals(2)
    assert [(s.start, s.end) for s in ivs] == [
        (0.0, pytest.approx(1.0)),
        (pytest.approx(3.0), math.inf),
    ]
    # (0, 4) is where it parks: safe only until it comes within one cell, at 3 s
    assert [(s.start, s.end) for s in search.intervals(4)] == [(0.0, pytest.approx(3.0))]


def test_a_gate_is_an_interval_the_move_into_it_starts_in() -> None:
    # a corridor of five 1 m cells at 1 m/s; cell (0, 3) is gated, open from 5 s on: the robot
    # waits at (0, 2) and starts the move into the gated cell at 5 s, not before
    free = np.ones((1, 5), dtype=bool)
    group = np.full(5, -1, dtype=np.int32)
    group[3] = 0
    search = SippSearch(
        motion_model(free), Reservations(), 0.3, gate_group=group, gate_open=[[(5.0, math.inf)]]
    )
    path = search.search((0, 0), (0, 4), t_start=0.0, dwell=math.inf)
    assert path is not None
    assert path.cells == [0, 1, 2, 3, 4]
    assert path.arrive[2] == pytest.approx(2.0) and path.depart[2] == pytest.approx(5.0)
    assert path.arrive[-1] == pytest.approx(7.0)
    # a gate that closes again at 5.5 s leaves too little time to cross: no way
    closing = SippSearch(
        motion_model(free), Reservations(), 0.3, gate_group=group, gate_open=[[(5.0, 5.5)]]
    )
    assert closing.search((0, 0), (0, 4), t_start=0.0, dwell=math.inf) is None


def test_a_robot_is_in_a_gated_cell_only_while_the_gate_is_open() -> None:
    crossed: list[int] = []

    @settings(max_examples=80, deadline=None)
    @given(
        gated=st.sets(st.tuples(st.integers(0, 3), st.integers(1, 4)), min_size=1, max_size=8),
        opens=st.lists(
            st.tuples(st.floats(0.0, 12.0), st.floats(0.3, 6.0)), min_size=1, max_size=3
        ),
        accel=st.sampled_from([None, 1.0]),
        wall=st.booleans(),
    )
    def prop(
        gated: set[tuple[int, int]],
        opens: list[tuple[float, float]],
        accel: float | None,
        wall: bool,
    ) -> None:
        free = np.ones((4, 6), dtype=bool)
        if wall:
            # column 3 gated in full: the robot has to cross the gate
            gated = gated | {(r, 3) for r in range(4)}
        cols = free.shape[1]
        group = np.full(free.size, -1, dtype=np.int32)
        for r, c in gated:
            group[r * cols + c] = 0
        merged: list[tuple[float, float]] = []
        for a, b in sorted((a, a + w) for a, w in opens):
            if merged and a <= merged[-1][1]:
                merged[-1] = (merged[-1][0], max(merged[-1][1], b))
            else:
                merged.append((a, b))
        model = motion_model(free, resolution=0.5, acceleration=accel)
        search = SippSearch(model, Reservations(), 0.3, gate_group=group, gate_open=[merged])
        path = search.search((1, 0), (2, 5), t_start=0.0, dwell=math.inf)
        if path is None:
            return
        inside = 0
        for i, cell in enumerate(path.cells):
            if group[cell] < 0:
                continue
            inside += 1
            # in the cell from the start of the move into it to the end of the move out of it
            enter = path.depart[i - 1] if i else path.arrive[0]
            leave = path.arrive[i + 1] if i + 1 < len(path.cells) else math.inf
            assert any(a - 1e-9 <= enter and leave <= b + 1e-9 for a, b in merged), (
                cell,
                enter,
                leave,
                merged,
            )
        crossed.append(inside)

    prop()
    assert sum(1 for k in crossed if k) >= 15, f"only {crossed} crossed a gate"


# -- waits in continuous time -------------------------------------------------------------------


def test_a_wait_lasts_as_long_as_the_other_robot_needs() -> None:
    free, robots = crossing()
    exact = PlanOptions(connectivity=4, robot_margin_m=0.0)  # the footprints alone
    plan = plan_site_robots(free, robots, resolution=RESOLUTION, options=exact)
    assert site_conflicts(plan, free, RESOLUTION, connectivity=4) == []
    (wait,) = plan.plan("b").waits
    assert wait.robot == "a"
    # b leaves as soon as its whole move keeps 0.7 m from a at every instant: not on a tick
    assert min(abs(wait.end / plan.tick_s - k) for k in range(40)) > 1e-3
    doc = site_document(plan, free, RESOLUTION)
    # tight: a millimetre more separation and the same plan conflicts
    assert separation_conflicts(doc) == []
    assert separation_conflicts(doc, margin_m=0.001) != []


def test_the_robot_margin_keeps_robots_further_apart() -> None:
    free, robots = crossing()
    plan = plan_site_robots(
        free, robots, resolution=RESOLUTION, options=PlanOptions(connectivity=4)
    )
    doc = site_document(plan, free, RESOLUTION)
    margin = PlanOptions().robot_margin_m
    assert separation_conflicts(doc, margin_m=margin - 1e-6) == []


def test_the_tick_search_waits_longer() -> None:
    free, robots = crossing()
    exact = PlanOptions(connectivity=4, robot_margin_m=0.0)  # as the tick search: footprints
    sipp = plan_site_robots(free, robots, resolution=RESOLUTION, options=exact)
    ticks = plan_site_robots(
        free, robots, resolution=RESOLUTION, options=PlanOptions(connectivity=4, search="ticks")
    )
    assert sipp.plan("b").arrival_s < ticks.plan("b").arrival_s
    assert sipp.makespan < ticks.makespan


# -- the hand-over ------------------------------------------------------------------------------


def _handover(search: str) -> tuple[RobotPlanSet, SiteProblem]:
    return plan_handover(
        handover_store(),
        acceleration=1.0,
        options=PlanOptions(search=search),  # type: ignore[arg-type]
    )


def _arrival(r: RobotPlan, speeds: np.ndarray, resolution: float) -> float:
    return profile_arrival(r.cells, r.times_s, r.waits, speeds, resolution, acceleration=1.0)


@pytest.fixture(scope="module")
def handover_plans() -> tuple[RobotPlanSet, RobotPlanSet, SiteProblem]:
    sipp, problem = _handover("sipp")
    ticks, _ = _handover("ticks")
    return sipp, ticks, problem


def test_the_handover_on_sipp_passes_the_validator_at_every_instant(
    handover_plans: tuple[RobotPlanSet, RobotPlanSet, SiteProblem],
) -> None:
    sipp, ticks, problem = handover_plans
    assert site_conflicts(sipp, problem.passable, problem.resolution) == []
    # the waits keep their causes
    amr2 = sipp.plan("amr2")
    assert any(w.precondition == S + "eastPathwayClearedByAmr1" for w in amr2.waits)
    assert any(w.task == S + "handoverTiles" and "panda1" in w.reason for w in amr2.waits)
    # continuous time: arrivals are not tick multiples, and no later than the tick plan's
    assert sipp.makespan < ticks.makespan
    assert sipp.makespan / sipp.tick_s % 1 > 1e-6


def test_planned_arrivals_match_the_acceleration_profile(
    handover_plans: tuple[RobotPlanSet, RobotPlanSet, SiteProblem],
) -> None:
    sipp, ticks, problem = handover_plans
    speeds = cell_speeds(problem.speed_limit, problem.passable.shape, 1.0)
    res = problem.resolution
    for rid in ("amr1", "amr2"):
        s, t = sipp.plan(rid), ticks.plan(rid)
        err_sipp = abs(s.arrival_s - _arrival(s, speeds, res))
        err_ticks = abs(t.arrival_s - _arrival(t, speeds, res))
        assert err_sipp < 0.6, (rid, err_sipp)
        assert err_sipp < err_ticks / 2, (rid, err_sipp, err_ticks)


# -- the hand-over cell -------------------------------------------------------------------------


def _set_reach(store: OxigraphStore, metres: float) -> None:
    store.update(
        "DELETE { $arm $p ?old } INSERT { $arm $p $new } WHERE { $arm $p ?old }",
        {"arm": IRI(S + "panda1"), "p": IRI(INTERO.reach), "new": literal(metres)},
    )


def test_the_handover_cell_is_within_the_arms_reach() -> None:
    store = handover_store()
    problem = load_site_problem(store, SITE)
    assert problem.arm_reach == {S + "panda1": 0.855}
    plan = plan_handover(store)[0]
    arm = next(c for a, c, _ in plan.static if a == "panda1")
    for rid, task in (("amr1", S + "deliverTiles"), ("amr2", S + "handoverTiles")):
        r = plan.plan(rid)
        cell = next(w.at for w in r.waits if w.task == task)
        # the arm reaches the robot's deck: its centre less its footprint within 0.855 m
        gap = math.dist(cell, arm) * problem.resolution - 0.35
        assert gap <= 0.855, (rid, cell, gap)
        # and the footprints keep apart (0.35 m + the arm's 0.4 m)
        assert math.dist(cell, arm) * problem.resolution >= 0.75


def test_an_arm_that_reaches_no_free_cell_is_named() -> None:
    store = handover_store()
    _set_reach(store, 0.3)  # 0.75 m between centres at the least, less 0.35 m: 0.4 m needed
    with pytest.raises(PlanInputError) as info:
        plan_handover(store)[0]
    assert "panda1" in str(info.value) and "workspace" in str(info.value)
    assert "0.3 m" in str(info.value)
    assert exit_code(info.value) == EXIT_INPUT


def test_the_continuous_validator_catches_what_the_tick_check_misses() -> None:
    # two robots of 0.25 m at 0.5 m cells (1 cell apart at the least), one at 1 m/s, one at
    # 0.5 m/s: the tick search keeps them apart at every tick and half tick, but in its plan
    # document (straight lines between timed cells, as executors drive it) they meet between
    free = np.ones((5, 6), dtype=bool)
    robots = [
        RobotSpec("r0", (1, 0), goal=(0, 3), speed=1.0, radius_m=0.25),
        RobotSpec("r1", (0, 1), goal=(4, 3), speed=0.5, radius_m=0.25),
    ]
    ticks = plan_site_robots(free, robots, resolution=0.5, options=PlanOptions(search="ticks"))
    radii = [r.radius_cells for r in ticks.robots]
    assert plan_conflicts(free, [r.ticks for r in ticks.robots], radii=radii) == []
    caught = site_conflicts(ticks, free, 0.5)
    assert caught and caught[0].kind == "separation"
    assert min(abs(caught[0].tick / ticks.tick_s - k) for k in range(0, 40)) > 0.1  # between ticks
    sipp = plan_site_robots(free, robots, resolution=0.5)
    assert site_conflicts(sipp, free, 0.5) == []


def test_sim_handover_plans_on_sipp_and_arrives_when_planned(tmp_path: Path) -> None:
    # `intero sim handover --robots` plans here (SIPP, the store's accelerations) and executes
    # the plan with the kinematic twin: no collision, waits released on their causes, and the
    # executed arrivals within 1 s of the planned ones (the tick plan: 2.6 s and 4.2 s early)
    out = tmp_path / "run"
    argv = ["--store", str(tmp_path / "store"), "sim", "handover", "--robots", str(ROBOTS)]
    assert (
        main([*argv, "--backend", "kinematic", "--out", str(out), "--no-store", "--no-plots"]) == 0
    )
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["collisions"] == []
    for r in summary["robots"]:
        assert abs(r["arrival_s"] - r["planned_arrival_s"]) < 1.0, r
        assert r["planned_arrival_s"] / 0.25 % 1 > 1e-6  # seconds, not ticks
    amr2 = next(r for r in summary["robots"] if r["id"] == "amr2")
    assert any(
        w["event_driven"] and "eastPathwayClearedByAmr1" in w["cause"] for w in amr2["waits"]
    )


def test_no_way_past_a_parked_robot_names_it() -> None:
    # a one-cell corridor: b parks in the middle for good, a cannot get by in any order
    free = np.ones((1, 5), dtype=bool)
    robots = [
        RobotSpec("a", (0, 0), goal=(0, 4), radius_m=0.2),
        RobotSpec("b", (0, 2), goal=(0, 2), radius_m=0.2),
    ]
    with pytest.raises(MapfUnsolvedError, match="finds no conflict-free way") as info:
        plan_site_robots(free, robots, resolution=0.5)
    assert info.value.blocking == ["b"]
    assert exit_code(info.value) == EXIT_NO_PLAN
