"""``intero sim handover`` and ``intero sim load`` end to end, in process, DIRECT."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kg import OxigraphStore
from replay.log import read_log
from service.cli import main

pytestmark = pytest.mark.sim

DATA = Path(__file__).resolve().parents[1] / "data"
HY = "https://example.org/site/harbour-yard#"
YARD = "https://example.org/site/harbour-yard#yard"
REPLAY_FIELDS = {"trial", "t", "v", "w", "v_robot", "v_human", "x", "y", "yaw", "context"}


def test_sim_handover_on_the_harbour_yard(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    store = tmp_path / "store"
    assert main(["--store", str(store), "load", str(DATA / "harbour_yard.ttl")]) == 0
    capsys.readouterr()
    out = tmp_path / "run"
    args = ["--store", str(store), "sim", "handover", "--site", YARD]
    args += ["--plan", str(DATA / "harbour_yard_plan.json"), "--out", str(out), "--no-plots"]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert json.loads(capsys.readouterr().out) == summary
    for key in (
        "success",
        "collisions",
        "min_distance_m",
        "alerts",
        "dissonance",
        "sim_seconds",
        "wall_seconds",
        "robots",
    ):
        assert key in summary, key
    assert {"mean", "peak", "events"} <= set(summary["dissonance"])
    assert summary["success"] is True
    assert summary["twin"]["outcome"][0]["carrier"] == "tug2"
    assert summary["sim_seconds"] > 20 and summary["twin"]["real_time_factor_cpu"] > 1
    lines = [json.loads(x) for x in (out / "log.jsonl").read_text().splitlines()]
    assert {ln["robot"] for ln in lines} == {"tug1", "tug2"}
    assert all(isinstance(ln["context"], str) for ln in lines)
    # replay reads the twin's log as it is: one trial per robot, contexts the surfaces driven on
    trials = read_log(out / "log.jsonl")
    assert sorted(t.id for t in trials) == sorted(f"{out.name}/{r}" for r in ("tug1", "tug2"))
    assert all(set(ln) >= REPLAY_FIELDS for ln in lines)
    assert any("wheels" in ln and "arms" in ln for ln in lines)
    events = [json.loads(x)["event"] for x in (out / "twin_events.jsonl").read_text().splitlines()]
    assert events[:2] == ["grasped", "picked"] and "placed" in events
    # the run's events are in the store
    st = OxigraphStore(store)
    try:
        query = "PREFIX intero: <https://w3id.org/intero/ns#> SELECT ?r { ?r a intero:ControlRun }"
        rows = st.select(query).rows
    finally:
        st.close()
    assert rows


def test_the_unsynchronised_collision_is_reported_and_stored(tmp_path: Path) -> None:
    store = tmp_path / "store"
    assert main(["--store", str(store), "load", str(DATA / "harbour_yard.ttl")]) == 0
    out = tmp_path / "run"
    args = ["--store", str(store), "sim", "handover", "--site", YARD, "--unsynchronised"]
    args += ["--plan", str(DATA / "harbour_yard_plan.json"), "--out", str(out), "--no-plots"]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is False
    assert not summary["twin"]["outcome"][0]["delivered"]
    hits = [c for c in summary["collisions"] if "arm:sorter" in c["robots"]]
    assert hits and "tug2" in hits[0]["robots"]
    st = OxigraphStore(store)
    try:
        rows = st.select(
            """PREFIX intero: <https://w3id.org/intero/ns#>
            PREFIX prov: <http://www.w3.org/ns/prov#>
            SELECT ?c ?robot WHERE {
              ?c a intero:Collision ; intero:collidedWith "arm:sorter" ; intero:robot ?robot ;
                 prov:wasGeneratedBy ?run . ?run a intero:ControlRun }"""
        ).python_rows()
    finally:
        st.close()
    assert rows and {str(r["robot"]) for r in rows} == {HY + "tug2"}


def test_sim_handover_needs_a_plan_for_another_site(tmp_path: Path) -> None:
    store = tmp_path / "store"
    assert main(["--store", str(store), "load", str(DATA / "harbour_yard.ttl")]) == 0
    code = main(
        ["--store", str(store), "sim", "handover", "--site", YARD, "--out", str(tmp_path / "o")]
    )
    assert code == 2


def test_sim_load_compares_balanced_and_naive(tmp_path: Path) -> None:
    out = tmp_path / "load"
    assert main(["sim", "load", "--out", str(out)]) == 0
    doc = json.loads((out / "summary.json").read_text())
    assert doc["manoeuvre"]["lateral_acceleration_m_s2"] == pytest.approx(2.5)
    assert doc["balanced"]["plan"]["offset_m"] < doc["side_stacked"]["plan"]["offset_m"]
    for name in ("balanced", "side_stacked", "first_fit"):
        assert set(doc[name]["runs"]) == {"left", "right"}
        for run in doc[name]["runs"].values():
            assert {"max_displacement_m", "max_load_tilt_deg", "tipped", "slid"} <= set(run)
    assert doc["balanced_holds_where_naive_fails"] is True
    assert (out / "layouts.png").stat().st_size > 1000


def test_sim_load_refuses_a_speed_above_the_robots(tmp_path: Path) -> None:
    assert main(["sim", "load", "--speed", "1.5", "--out", str(tmp_path / "o")]) == 2
