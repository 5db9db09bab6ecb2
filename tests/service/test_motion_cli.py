"""``intero simulate-control`` and ``intero plot`` end to end, in process, on the example site."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kg import OxigraphStore
from kg.events import dissonance_events, proximity_alerts
from kg.gridmap import load_map
from service.cli import build_parser, main
from service.commands.motion import control_fields
from service.schemas.simulate import SimulateRequest
from sim.run import ControlParams
from tests.sim.plandoc import handover_plan, plan_json, plan_of

REPO = Path(__file__).resolve().parents[2]
SITE = REPO / "examples" / "site"
EXAMPLE = REPO / "examples" / "motion"
RIVERSIDE = "https://example.org/site/riverside#riverside"


def _handover_plan(store: Path, out: Path) -> Path:
    """The example plan as a plan document on the site in ``store``, written to ``out``."""
    st = OxigraphStore(store)
    try:
        plan = handover_plan(st, RIVERSIDE, EXAMPLE / "handover_plan.json")
    finally:
        st.close()
    out.write_text(json.dumps(plan.to_json()), encoding="utf-8")
    return out


def test_the_flags_default_to_the_run_parameters_own_defaults() -> None:
    args = build_parser().parse_args(["simulate-control", "--plan", "plan.json"])
    flat = control_fields(args)
    plan = plan_of({"robots": [{"id": "amr1", "path": [[0, 0], [0, 1]], "times": [0.0, 1.0]}]})
    assert SimulateRequest(plan=plan, **flat).control_params() == ControlParams()


def test_simulate_control_on_the_handover_example(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert SITE.is_dir(), "examples/site is missing"
    store = tmp_path / "store"
    assert main(["--store", str(store), "load", *map(str, sorted(SITE.glob("*.ttl")))]) == 0
    capsys.readouterr()
    plan = _handover_plan(store, tmp_path / "plan.json")
    out = tmp_path / "run"
    code = main(
        [
            "--store",
            str(store),
            "simulate-control",
            "--plan",
            str(plan),
            "--human",
            str(EXAMPLE / "human_inputs.json"),
            "--site",
            RIVERSIDE,
            "--threshold-m",
            "1.5",
            "--out",
            str(out),
            "--run-id",
            "cli-test",
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert json.loads(printed) == summary
    assert summary["min_distance_m"] > 0
    assert bool(summary["alerts"]) == (summary["min_distance_m"] < 1.5)
    assert summary["dissonance"]["events"] >= 1
    assert summary["collisions"] == [] and summary["min_clearance_m"] > 0
    assert summary["backend"] == "kinematic" and summary["planned_makespan_s"] > 0
    assert summary["map"] == "https://example.org/site/riverside#map"
    for name in ("paths", "heatmap", "distances", "dissonance", "dissonance_contour"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    st = OxigraphStore(store)
    try:
        events = dissonance_events(st, run=summary["store"]["run"])
        assert len(events) == summary["dissonance"]["events"]
        assert events[0].map == summary["map"]
        assert len(proximity_alerts(st, run=summary["store"]["run"])) == len(summary["alerts"])
    finally:
        st.close()

    (out / "paths.png").unlink()
    assert main(["plot", str(out), "--only", "paths"]) == 0
    assert (out / "paths.png").stat().st_size > 10_000
    assert main(["plot", str(out), "--only", "nope"]) == 2


def _map_file(tmp_path: Path) -> Path:
    f = tmp_path / "m.map"
    f.write_text("type octile\nheight 2\nwidth 4\nmap\n....\n....\n", encoding="utf-8")
    return f


def _plan_file(tmp_path: Path, robots: list[dict[str, object]], name: str = "plan.json") -> Path:
    gm = load_map(_map_file(tmp_path))
    ref = {"iri": gm.iri, "content_hash": gm.content_hash, "source": str(tmp_path / "m.map")}
    doc = plan_json({"robots": robots}, frame=gm.frame, map_ref=ref)
    f = tmp_path / name
    f.write_text(json.dumps(doc), encoding="utf-8")
    return f


def test_simulate_control_bad_input_exit_codes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = _plan_file(tmp_path, [{"id": "a", "path": [[0, 0], [0, 3]], "times": [0, 1]}], "b.json")
    args = ["--store", str(tmp_path / "s"), "simulate-control", "--plan", str(bad)]
    assert main([*args, "--out", str(tmp_path / "o")]) == 2
    assert "robots[0].path" in capsys.readouterr().err
    good = _plan_file(tmp_path, [{"id": "a", "path": [[0, 0], [0, 1]], "times": [0, 1]}])
    human = tmp_path / "h.json"
    human.write_text('{"inputs": [{"robot": "zz", "t": 0, "duration": 1, "increment": 1}]}')
    args = ["--store", str(tmp_path / "s"), "simulate-control", "--plan", str(good)]
    assert main([*args, "--human", str(human), "--out", str(tmp_path / "o")]) == 2
    assert "inputs[0].robot" in capsys.readouterr().err
    # the plan's map file (1 m cells, as the planner read it), no store writes with --no-store
    assert main([*args, "--no-store", "--no-plots", "--out", str(tmp_path / "o")]) == 0
    summary = json.loads((tmp_path / "o" / "summary.json").read_text(encoding="utf-8"))
    assert summary["resolution_m"] == 1.0 and summary["min_distance_m"] is None
    assert summary["robots"][0]["length_m"] == pytest.approx(1.0)
    assert summary.get("store") is None  # the summary model writes "store": null


def test_simulate_control_refuses_a_plan_whose_map_changed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plan = _plan_file(tmp_path, [{"id": "a", "path": [[0, 0], [0, 1]], "times": [0, 1]}])
    args = ["--store", str(tmp_path / "s"), "simulate-control", "--plan", str(plan)]
    args += ["--no-store", "--no-plots", "--out", str(tmp_path / "o")]
    assert main(args) == 0
    capsys.readouterr()
    # a wall is built on the map after planning: same shape, other content
    (tmp_path / "m.map").write_text("type octile\nheight 2\nwidth 4\nmap\n..@.\n....\n")
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "map.content_hash" in err and "plan again" in err


def test_simulate_control_refuses_a_plan_without_schema_or_map(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plan = _plan_file(tmp_path, [{"id": "a", "path": [[0, 0], [0, 1]], "times": [0, 1]}])
    doc = json.loads(plan.read_text(encoding="utf-8"))
    args = ["--store", str(tmp_path / "s"), "simulate-control", "--no-store", "--no-plots"]
    args += ["--out", str(tmp_path / "o"), "--plan"]
    unversioned = tmp_path / "unversioned.json"
    unversioned.write_text(json.dumps({k: v for k, v in doc.items() if k != "schema"}))
    assert main([*args, str(unversioned)]) == 2
    assert "schema" in capsys.readouterr().err
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps(doc | {"schema": "intero-plan/0"}))
    assert main([*args, str(wrong)]) == 2
    assert "schema" in capsys.readouterr().err
    # the old loose JSON (robots only) is no plan document
    loose = tmp_path / "loose.json"
    loose.write_text('{"robots": [{"id": "a", "path": [[0, 0], [0, 1]], "times": [0, 1]}]}')
    assert main([*args, str(loose)]) == 2
    capsys.readouterr()
    nowhere = tmp_path / "nowhere.json"
    nowhere.write_text(json.dumps(doc | {"map": {}}))
    assert main([*args, str(nowhere)]) == 2
    assert "map.source" in capsys.readouterr().err


def test_start_time_anchors_the_stored_events(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import datetime as dt

    store = str(tmp_path / "store")
    assert main(["--store", store, "load", *map(str, sorted(SITE.glob("*.ttl")))]) == 0
    capsys.readouterr()
    plan = _handover_plan(Path(store), tmp_path / "plan.json")
    args = [
        "--store", store, "simulate-control",
        "--plan", str(plan),
        "--human", str(EXAMPLE / "human_inputs.json"),
        "--site", RIVERSIDE, "--out", str(tmp_path / "run"), "--no-plots",
        "--run-id", "anchored", "--start-time", "2026-03-03T07:00:00Z",
    ]  # fmt: skip
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    (event,) = [e for e in summary["dissonance_events"] if e["robot"] == "amr2"]
    s = OxigraphStore(tmp_path / "store")
    try:
        stored = dissonance_events(s, run="https://w3id.org/intero/run/anchored")
    finally:
        s.close()
    t0 = dt.datetime(2026, 3, 3, 7, 0, tzinfo=dt.UTC)
    assert [round((e.start - t0).total_seconds(), 3) for e in stored] == [event["start"]]
    with pytest.raises(SystemExit) as bad:  # argparse: no date, no zone
        main([*args[:-2], "--start-time", "07:00"])
    assert bad.value.code == 2
