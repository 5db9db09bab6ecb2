"""Event-driven waits: a wait caused by another robot ends when its cause holds in the run."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg import OxigraphStore, Store
from kg.grid import GridFrame
from kg.hypergraph import compile_task_space, load_hypergraph
from kg.regions import load_regions
from kg.trajectory import RobotParams
from ontology.errors import InputError
from planner.errors import PlanningError
from planner.plan import Plan, Wait
from sim.executive import (
    Region,
    RegionCleared,
    RegionFree,
    RobotProgress,
    TasksDone,
    resolve_waits,
)
from sim.run import ControlParams, ControlRun, simulate_control, simulate_on_site
from sim.shared_control import HumanInputs
from tests.sim.plandoc import handover_plan, inputs_of, plan_json, plan_of

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "motion"
SITE = REPO / "examples" / "site"
RIVERSIDE = "https://example.org/site/riverside#riverside"
SITE_NS = "https://example.org/site/riverside#"

# A hand-made corridor: row 0, columns 5..14 (0.5 m cells). Robot a drives east along row 0 from
# column 0 to 20; robot b waits beside the corridor's west mouth at (1, 4) and follows a in.
# Accelerations of 100 m/s^2 make every speed change happen within one 0.1 s step, so the motion
# is piecewise constant and the times can be computed by hand.
CORRIDOR = Region.box((0, 0), (5, 14), "corridor")
FRAME = GridFrame(rows=3, cols=21, resolution=0.5)
FAST = {
    "a": RobotParams("a", max_speed=1.0, max_acceleration=100.0, footprint_radius=0.2),
    "b": RobotParams("b", max_speed=1.0, max_acceleration=100.0, footprint_radius=0.2),
}
# The supervisor slows a from t = 0 for 12 s by -0.6 m/s: pooled with equal weights a drives
# 1.0 - 0.5 * 0.6 = 0.7 m/s (the human input ends before a arrives, so a never stalls).
SLOW_A = {"inputs": [{"robot": "a", "t": 0.0, "duration": 12.0, "increment": -0.6}]}


def corridor_plan(wait: dict[str, Any]) -> dict[str, Any]:
    return {
        "robots": [
            {
                "id": "a",
                "path": [[0, c] for c in range(21)],
                "times": [0.5 * c for c in range(21)],  # 1 m/s: 0.5 s a cell
            },
            {
                "id": "b",
                "path": [[1, 4]] + [[0, c] for c in range(5, 13)],
                "times": [0.0] + [8.0 + 0.5 * i for i in range(8)],
                "waits": [{"at": [1, 4], "from": 0.0} | wait],
            },
        ]
    }


def run(
    doc: dict[str, Any],
    inputs: dict[str, Any] | None = None,
    *,
    robots: dict[str, RobotParams] | None = FAST,
    frame: GridFrame | None = FRAME,
    **kwargs: Any,
) -> ControlRun:
    """The corridor document executed with ``robots`` on ``frame``."""
    plan = plan_of(doc, robots=robots, frame=frame)
    human = inputs_of(inputs) if inputs is not None else ()
    return simulate_control(plan, human_inputs=human, **kwargs)


def release_of(run: ControlRun, robot: str) -> float:
    (w,) = [w for w in run.releases if w.robot == robot]
    return w.released


def first_move(run: ControlRun, robot: str) -> float:
    tr = run.trajectories[robot]
    return float(tr.t[np.flatnonzero(tr.v > 0)[0]])


def test_corridor_release_waits_until_the_slowed_robot_has_left() -> None:
    # a's centre is x = 0.25 + s; it is out of the corridor (column >= 15) from x = 7.5 m, i.e.
    # s >= 7.25 m, and past the corridor's last cell of its path (column 14, s = 7.0 m).
    # At 1.0 m/s, s[k] = 0.1 k: first k with s >= 7.25 is 73 (t = 7.3); b sees it one step later,
    # 7.4 s, before its planned end of 7.5 s -> b leaves at 7.5 s, as planned.
    # At 0.7 m/s, s[k] = 0.07 k: k = 104 (s = 7.28, t = 10.4) -> b leaves at 10.5 s.
    plan = corridor_plan({"to": 7.5, "reason": "corridor cleared by a"})
    cond = {("b", 0): [RegionCleared(("a",), CORRIDOR, "corridor cleared by a")]}
    nominal = run(plan, wait_conditions=cond)
    slowed = run(plan, SLOW_A, wait_conditions=cond)
    assert release_of(nominal, "b") == pytest.approx(7.5)
    assert release_of(slowed, "b") == pytest.approx(10.5)
    assert first_move(slowed, "b") == pytest.approx(10.5)
    (w,) = slowed.releases[-1:]
    assert w.event_driven and w.planned_end == 7.5 and w.delay == pytest.approx(3.0)
    # the same human input with the plan's timing alone: b leaves at 7.5 s into the corridor
    # while a is still in it (a at s = 5.25 m, column 11)
    timed = run(plan, SLOW_A)
    assert release_of(timed, "b") == pytest.approx(7.5)
    a = timed.trajectories["a"]
    assert a.s[np.flatnonzero(np.isclose(a.t, 7.5))[0]] == pytest.approx(5.25)
    # b ends the summary with the delay it took from a
    (summary_b,) = [r for r in slowed.summary()["robots"] if r["id"] == "b"]
    assert summary_b["waits"][0]["released_s"] == pytest.approx(10.5)
    assert summary_b["waits"][0]["event_driven"] is True


def test_corridor_release_by_plan_progress_from_the_wait_robot_field() -> None:
    # {"robot": "a"} and no task space: b leaves when a has reached the cell its plan has it in
    # at b's planned end 7.4 s: entry 14 (planned 7.0 s), s = 7.0 m. At 1.0 m/s that is k = 70
    # (seen at 7.1 s < 7.4 s: as planned); at 0.7 m/s k = 100 (t = 10.0 s) -> 10.1 s.
    plan = corridor_plan({"to": 7.4, "reason": "giving way", "robot": "a"})
    (rule,) = resolve_waits(plan_of(plan, robots=FAST, frame=FRAME).robots)["b"].values()
    assert rule.conditions == (RobotProgress("a", 14, rule.conditions[0].label),)
    nominal = run(plan)
    slowed = run(plan, SLOW_A)
    assert release_of(nominal, "b") == pytest.approx(7.4)
    assert release_of(slowed, "b") == pytest.approx(10.1)
    # b never closes on a: it starts 0.5 m behind a's path entry and a keeps ahead of it
    d = slowed.distances[("a", "b")]
    assert d.min() > FAST["a"].footprint_radius + FAST["b"].footprint_radius


@settings(max_examples=25, deadline=None)
@given(
    increment=st.floats(-1.2, 0.0),
    duration=st.floats(0.1, 10.0),
    planned_end=st.floats(0.5, 12.0),
    speed_a=st.floats(0.3, 1.0),
)
def test_release_never_before_planned_end_nor_before_the_cause_holds(
    increment: float, duration: float, planned_end: float, speed_a: float
) -> None:
    plan = corridor_plan({"to": planned_end, "robot": "a"})
    robots = dict(FAST) | {"a": RobotParams("a", max_speed=speed_a, max_acceleration=0.8)}
    inputs = {"inputs": [{"robot": "a", "t": 0.0, "duration": duration, "increment": increment}]}
    result = run(plan, inputs, robots=robots)
    released = release_of(result, "b")
    assert released >= planned_end - 1e-9
    assert first_move(result, "b") == pytest.approx(released)
    (rule,) = resolve_waits(plan_of(plan, robots=FAST, frame=FRAME).robots)["b"].values()
    (progress,) = rule.conditions
    assert isinstance(progress, RobotProgress)
    a = result.trajectories["a"]
    target = a.geometry.s[a.geometry.entry_vertex[progress.entry]]
    k = round(released / a.dt) - 1  # what b saw: a's state one step before it left
    assert a.s[min(k, len(a.s) - 1)] >= target - 1e-9
    if released > planned_end + a.dt + 1e-9:  # held past its planned end: not a step longer
        assert a.s[min(k - 1, len(a.s) - 1)] < target - 1e-9


def test_robot_waiting_for_another_robots_task_leaves_when_that_dwell_ends() -> None:
    # a dwells 2 s at (0, 4) for task T (planned 2.0 .. 4.0 s); b waits for a's task T at (1, 4).
    # Nominal: a reaches s = 2.0 m at 2.0 s, dwells to 4.0 s; b sees T done at 4.1 s.
    # Slowed to 0.7 m/s for 2.5 s: s = 1.75 m at 2.5 s, then 1.85, 1.95 and a last 0.05 m step
    # to the stop: it stands from 2.8 s, dwells its 2 s to 4.8 s; b sees T done at 4.9 s.
    doc = corridor_plan({"to": 4.0, "reason": "task T", "task": "T", "robot": "a"})
    doc["robots"][0]["waits"] = [{"at": [0, 4], "from": 2.0, "to": 4.0, "task": "T"}]
    rules = resolve_waits(plan_of(doc, robots=FAST, frame=FRAME).robots)
    (dwell,) = rules["a"].values()
    (held,) = rules["b"].values()
    assert dwell.completes == ("T",) and not dwell.event_driven
    assert held.conditions == (TasksDone(("T",), "task T completed"),)
    slow = {"inputs": [{"robot": "a", "t": 0.0, "duration": 2.5, "increment": -0.6}]}
    nominal = run(doc)
    slowed = run(doc, slow)
    assert release_of(nominal, "a") == pytest.approx(4.0)
    assert release_of(nominal, "b") == pytest.approx(4.1)
    assert release_of(slowed, "a") == pytest.approx(4.8)
    assert release_of(slowed, "b") == pytest.approx(4.9)


def test_region_free_waits_while_another_robot_is_inside() -> None:
    # a's centre is in the corridor for 2.25 <= s < 7.25 (columns 5..14): at b's planned end,
    # 3.0 s, it is inside (s = 2.9 m at 2.9 s), so b waits until a is out at 7.3 s -> 7.4 s.
    plan = corridor_plan({"to": 3.0})
    cond = {("b", 0): [RegionFree(CORRIDOR, "corridor free")]}
    held = run(plan, wait_conditions=cond)
    assert release_of(held, "b") == pytest.approx(7.4)
    early = corridor_plan({"to": 1.0})  # a has not reached the corridor yet: b goes as planned
    free = run(early, wait_conditions=cond)
    assert release_of(free, "b") == pytest.approx(1.0)


def test_waits_that_hold_each_other_are_a_planning_error() -> None:
    # each robot waits for the other to reach the cell its plan has it in at 4 s
    doc = {
        "robots": [
            {
                "id": "a",
                "path": [[0, 0], [0, 1]],
                "times": [0.0, 3.0],
                "waits": [{"at": [0, 0], "from": 0.0, "to": 4.0, "robot": "b"}],
            },
            {
                "id": "b",
                "path": [[2, 0], [2, 1]],
                "times": [0.0, 3.0],
                "waits": [{"at": [2, 0], "from": 0.0, "to": 4.0, "robot": "a"}],
            },
        ]
    }
    with pytest.raises(PlanningError, match="hold each other"):
        run(doc, robots=None, frame=None)


def test_a_region_its_clearing_robot_ends_in_can_never_hold() -> None:
    plan = corridor_plan({"to": 7.5})
    plan["robots"][0]["path"] = [[0, c] for c in range(10)]
    plan["robots"][0]["times"] = [0.5 * c for c in range(10)]
    cond = {("b", 0): [RegionCleared(("a",), CORRIDOR, "corridor cleared by a")]}
    with pytest.raises(PlanningError, match="can never hold"):
        run(plan, robots=None, wait_conditions=cond)


def test_wait_cause_fields_are_parsed_and_checked() -> None:
    doc = corridor_plan({"to": 7.5, "robot": "a", "precondition": "urn:p"})
    (_, b) = Plan.from_json(plan_json(doc, robots=FAST, frame=FRAME)).robots
    assert (b.waits[0].robot, b.waits[0].precondition, b.waits[0].task) == ("a", "urn:p", None)
    bad = plan_json(corridor_plan({"to": 7.5, "task": 3}), robots=FAST, frame=FRAME)
    with pytest.raises(InputError, match=r"robots\[1\]\.waits\[0\]\.task"):
        Plan.from_json(bad, source="plan.json")


def test_releases_survive_save_and_load(tmp_path: Path) -> None:
    plan = corridor_plan({"to": 7.4, "robot": "a"})
    saved = run(plan, SLOW_A)
    saved.save(tmp_path)
    back = ControlRun.load(tmp_path)
    assert back.releases == saved.releases
    assert back.summary() == saved.summary()


# -- the Riverside handover -------------------------------------------------------------------


@pytest.fixture(scope="module")
def site_store() -> Iterator[Store]:
    assert SITE.is_dir(), "examples/site is missing"
    store = OxigraphStore(None)
    for f in sorted(SITE.glob("*.ttl")):
        store.load(f)
    yield store
    store.close()


def handover(store: Store, params: ControlParams, inputs: Any = None) -> ControlRun:
    plan = handover_plan(store, RIVERSIDE, EXAMPLE / "handover_plan.json")
    if inputs is None:
        inputs = json.loads((EXAMPLE / "human_inputs.json").read_text(encoding="utf-8"))
    human = HumanInputs.model_validate(inputs)
    human.check_robots(plan.ids)
    return simulate_on_site(store, RIVERSIDE, plan, human_inputs=human.inputs, params=params)


def test_handover_monte_carlo_keeps_the_robots_apart(site_store: Store) -> None:
    run = handover(
        site_store, ControlParams(threshold_m=1.5, monte_carlo_samples=20, speed_sigma=0.1)
    )
    assert run.monte_carlo is not None
    clearance = run.robots["amr1"].footprint_radius + run.robots["amr2"].footprint_radius
    assert clearance == pytest.approx(0.7)  # from the store
    # with the wait at the pathway mouth ending at its planned time, the 5th percentile was 8 mm
    assert run.monte_carlo.min_distance_m.min() > clearance
    (gate,) = [w for w in run.releases if w.robot == "amr2" and w.event_driven]
    assert f"{SITE_NS}eastPathwayClearedByAmr1" in gate.cause
    assert gate.released >= gate.planned_end


def test_handover_amr2_waits_for_a_slowed_amr1(site_store: Store) -> None:
    # the supervisor holds amr1 back by 0.4 m/s for its whole way out of the pathway
    slow = {"inputs": [{"robot": "amr1", "t": 75.0, "duration": 80.0, "increment": -0.4}]}
    run = handover(site_store, ControlParams(threshold_m=1.5), inputs=slow)
    (gate,) = [w for w in run.releases if w.robot == "amr2" and w.event_driven]
    assert gate.delay > 10.0
    amr1 = run.trajectories["amr1"]
    cells = run.frame.cells_of(np.stack([amr1.x, amr1.y], 1))
    in_pathway = (cells[:, 0] >= 19) & (cells[:, 0] <= 50) & (cells[:, 1] >= 96)
    assert amr1.t[in_pathway].max() < gate.released  # amr1 is out before amr2 moves
    clearance = run.robots["amr1"].footprint_radius + run.robots["amr2"].footprint_radius
    assert run.distances[("amr1", "amr2")].min() > clearance


def test_only_the_wait_fields_name_a_cause_never_the_reason_text(site_store: Store) -> None:
    plan = handover_plan(site_store, RIVERSIDE, EXAMPLE / "handover_plan.json")
    amr2 = plan.robot("amr2")
    from kg.compile import compile_site

    layers = compile_site(site_store, RIVERSIDE)
    regions = load_regions(site_store, layers.map_iri, shape=layers.shape, res=layers.resolution)
    space = compile_task_space(load_hypergraph(site_store), regions)
    # the precondition field, read through the task space: amr1 must clear the east pathway
    gate = next(w for w in amr2.waits if w.precondition is not None)
    assert gate.precondition == f"{SITE_NS}eastPathwayClearedByAmr1"
    rule = resolve_waits(plan.robots, task_space=space)["amr2"][gate]
    cleared = rule.conditions[0]
    assert isinstance(cleared, RegionCleared) and cleared.robots == ("amr1",)
    assert (19, 98) in cleared.region and (18, 98) not in cleared.region
    # the IRI only in the reason text is no machine-readable cause, with or without the task
    # space (the regex fallback on reasons is gone)
    text = f"precondition {SITE_NS}eastPathwayClearedByAmr1 (east pathway cleared by amr1)"
    bare = Wait(at=gate.at, start=gate.start, end=gate.end, reason=text)
    stripped = amr2.model_copy(update={"waits": (bare,)})
    paths = [plan.robot("amr1"), stripped]
    (with_space,) = resolve_waits(paths, task_space=space)["amr2"].values()
    assert not with_space.event_driven
    (plain,) = resolve_waits(paths)["amr2"].values()
    assert not plain.event_driven
