"""The control run API: plan input, summary, save/load, plots, the handover example."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from kg import OxigraphStore, Store
from kg.grid import GridFrame
from kg.gridmap import load_site_map
from kg.trajectory import RobotParams
from ontology.errors import InputError
from planner.plan import Plan
from service.schemas import load_model
from sim.plots import PLOTS, render_run
from sim.run import ControlParams, ControlRun, simulate_control, simulate_on_site
from sim.shared_control import HumanInput, HumanInputs
from tests.sim.plandoc import handover_plan, inputs_of, plan_json, plan_of

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "motion"
PLAN_DOC = {
    "robots": [
        {"id": "a", "path": [[5, c] for c in range(11)], "times": [float(c) for c in range(11)]},
        {"id": "b", "path": [[r, 5] for r in range(11)], "times": [float(r) for r in range(11)]},
    ],
    "makespan": 10.0,
    "sum_of_costs": 20.0,
}
PLAN = plan_of(PLAN_DOC)
HUMAN = inputs_of(
    {"inputs": [{"robot": "b", "t": 1.0, "duration": 3.0, "increment": -0.6, "text": "mud"}]}
)


def test_summary_has_the_issue_fields() -> None:
    run = simulate_control(PLAN, human_inputs=HUMAN, params=ControlParams(threshold_m=1.0))
    s = run.summary()
    assert s["min_distance_m"] == pytest.approx(min(d.min() for d in run.distances.values()), 1e-3)
    assert {"robots", "start", "end", "min_distance_m"} <= set(s["alerts"][0])
    assert set(s["dissonance"]) >= {"mean", "peak", "seconds_above", "events"}
    assert s["dissonance"]["events"] == len(s["dissonance_events"]) >= 1
    assert [r["id"] for r in s["robots"]] == ["a", "b"]
    assert s["robots"][0]["length_m"] == pytest.approx(5.0)
    assert s["robots"][1]["delay_by_human_s"] > 0
    assert s["resolution_m"] == 0.5  # the plan's frame
    assert s["planned_makespan_s"] == 10.0 and s["backend"] == "kinematic"
    # the two robots cross (5, 5): a footprint overlap is listed, never silent
    assert s["min_clearance_m"] == pytest.approx(s["min_distance_m"] - 0.8, abs=1e-3)
    if s["min_clearance_m"] < 0:
        assert any(c["kind"] == "robots" and c["overlap_m"] > 0 for c in s["collisions"])
    json.dumps(s)  # JSON-ready


def test_control_params_read_back_with_their_own_defaults() -> None:
    assert ControlParams.from_dict({}) == ControlParams()
    odd = ControlParams(threshold_m=1.5, hysteresis_m=0.1, monte_carlo_samples=5, seed=7)
    assert ControlParams.from_dict(odd.to_dict()) == odd
    # a document that names one knob keeps the dataclass's value of the others
    assert ControlParams.from_dict({"speed_sigma": 0.3}) == ControlParams(speed_sigma=0.3)


def test_save_load_round_trip_and_plots(tmp_path: Path) -> None:
    run = simulate_control(
        PLAN, human_inputs=HUMAN, params=ControlParams(monte_carlo_samples=4, seed=3)
    )
    run.save(tmp_path)
    back = ControlRun.load(tmp_path)
    assert back.summary() == run.summary()
    written = render_run(back, tmp_path / "plots")
    assert set(written) == set(PLOTS)
    for path in written.values():
        data = path.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert len(data) > 10_000
        with Image.open(path) as im:
            im.verify()
        with Image.open(path) as im:
            assert im.width >= 500 and im.height >= 300
    with pytest.raises(InputError):
        ControlRun.load(tmp_path / "nothing")


def test_frame_resolution_and_robot_parameters() -> None:
    robots = {"a": RobotParams("a", max_speed=0.5), "b": RobotParams("b")}
    run = simulate_control(plan_of(PLAN_DOC, robots=robots, resolution=1.0))
    assert run.frame.resolution == 1.0
    assert run.trajectories["a"].length == pytest.approx(10.0)
    assert run.trajectories["a"].v.max() == pytest.approx(0.5)
    frame = GridFrame(rows=20, cols=20, resolution=0.25, origin=(1.0, 2.0))
    on_frame = plan_of(PLAN_DOC, frame=frame)
    run = simulate_control(on_frame, blocked=np.zeros((20, 20), dtype=bool))
    assert run.trajectories["a"].x[0] == pytest.approx(1.0 + 0.5 * 0.25)
    with pytest.raises(InputError, match="shape"):
        simulate_control(on_frame, blocked=np.zeros((3, 3), dtype=bool))


@pytest.mark.parametrize(
    ("robot", "match"),
    [
        ({"id": "a", "path": [[0, 0], [0, 2]]}, "not neighbours"),
        ({"id": "a", "path": [[0, 0], [0, 1]], "times": [0.0]}, "times"),
        ({"id": "a", "path": [[0, 0], [0, 1]], "times": [1.0, 0.0]}, "decrease"),
        (
            {
                "id": "a",
                "path": [[0, 0], [0, 1]],
                "times": [0.0, 1.0],
                "waits": [{"at": [3, 3], "from": 0, "to": 1}],
            },
            "not on",
        ),
        ({"id": "a", "path": [[0, -1]]}, ">= 0"),
        ({"id": "", "path": [[0, 0]]}, r"robots\[0\]\.id: String should have at least 1"),
    ],
)
def test_bad_plans_name_the_field(robot: dict[str, object], match: str) -> None:
    with pytest.raises(InputError, match=match) as info:
        Plan.from_json(plan_json({"robots": [robot]}), source="plan.json")
    assert "plan.json: robots[0]" in str(info.value)


def test_bad_plan_file_gives_line(tmp_path: Path) -> None:
    f = tmp_path / "plan.json"
    f.write_text('{"robots": [\n  {"id": "a",,}\n]}', encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_model(Plan, f)
    assert info.value.line == 2


def test_human_input_for_unknown_robot_is_refused() -> None:
    with pytest.raises(InputError, match="not in the plan"):
        simulate_control(PLAN, human_inputs=[HumanInput(robot="z", t=0, duration=1, increment=1)])


SITE = REPO / "examples" / "site"
RIVERSIDE = "https://example.org/site/riverside#riverside"


@pytest.fixture(scope="module")
def site_store() -> Iterator[Store]:
    assert SITE.is_dir(), "examples/site is missing"
    store = OxigraphStore(None)
    for f in sorted(SITE.glob("*.ttl")):
        store.load(f)
    yield store
    store.close()


def test_handover_example_runs(site_store: Store) -> None:
    plan = handover_plan(site_store, RIVERSIDE, EXAMPLE / "handover_plan.json")
    paths = plan.robots
    human = load_model(HumanInputs, EXAMPLE / "human_inputs.json")
    human.check_robots(plan.ids)
    run = simulate_on_site(
        site_store,
        RIVERSIDE,
        plan,
        human_inputs=human.inputs,
        params=ControlParams(threshold_m=1.5),
    )
    assert run.map_iri == load_site_map(site_store, RIVERSIDE).iri
    s = run.summary()
    assert run.robots["amr1"].max_acceleration == 1.0  # from the store
    # the regenerated example keeps amr2 at its start until amr1 has cleared the pathway: an
    # alert exactly when the robots come within the threshold, and no collision at all
    assert bool(s["alerts"]) == (s["min_distance_m"] < 1.5)
    assert s["collisions"] == [] and s["min_clearance_m"] > 0
    assert s["dissonance"]["events"] >= 1  # the supervisor slowing amr2 on the loose gravel
    (gravel,) = [e for e in run.events if e.robot == "amr2"]
    assert run.human_inputs[gravel.inputs[0]].text
    assert 52 <= gravel.peak_cell[1] <= 61  # on the loose-gravel patch
    # the kinematic run keeps to the plan's schedule within a few seconds (the regenerated
    # example: amr1 4.2 s early of 159.5 s, the planner's tick grid rounding its times up)
    for r, p in zip(s["robots"], paths, strict=True):
        assert abs(r["nominal_arrival_s"] - p.planned_arrival) < 0.03 * p.planned_arrival
    # the site's speed limits hold (east pathway 0.5 m/s and less)
    tr = run.trajectories["amr1"]
    cells = run.frame.cells_of(np.stack([tr.x, tr.y], 1))
    in_path = (cells[:, 0] >= 20) & (cells[:, 0] <= 49)
    assert tr.v[in_path].max() <= 0.5 + 1e-9


def test_the_plan_document_round_trips_through_json() -> None:
    doc = PLAN.to_json()
    assert doc["schema"] == "intero-plan/1" and doc["robots"][0]["id"] == "a"
    again = Plan.from_json(json.loads(json.dumps(doc)))
    assert again == PLAN
    run = simulate_control(again)
    assert set(run.trajectories) == {"a", "b"}
    with pytest.raises(InputError):
        Plan.from_json(42)
