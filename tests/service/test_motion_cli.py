"""``intero simulate-control`` and ``intero plot`` end to end, in process, on the example site."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kg import OxigraphStore
from kg.events import dissonance_events, proximity_alerts
from service.cli import main

REPO = Path(__file__).resolve().parents[2]
SITE = REPO / "examples" / "site"
EXAMPLE = REPO / "examples" / "motion"
RIVERSIDE = "https://example.org/site/riverside#riverside"


def test_simulate_control_on_the_handover_example(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    if not SITE.is_dir():
        pytest.skip("examples/site is missing")
    store = tmp_path / "store"
    assert main(["--store", str(store), "load", *map(str, sorted(SITE.glob("*.ttl")))]) == 0
    capsys.readouterr()
    out = tmp_path / "run"
    code = main(
        [
            "--store",
            str(store),
            "simulate-control",
            "--plan",
            str(EXAMPLE / "handover_plan.json"),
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
    assert summary["alerts"] and summary["dissonance"]["events"] >= 1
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


def test_simulate_control_bad_input_exit_codes(tmp_path: Path) -> None:
    bad = tmp_path / "plan.json"
    bad.write_text('{"robots": [{"id": "a", "path": [[0, 0], [0, 3]]}]}', encoding="utf-8")
    args = ["--store", str(tmp_path / "s"), "simulate-control", "--plan", str(bad)]
    assert main([*args, "--out", str(tmp_path / "o")]) == 2
    good = tmp_path / "good.json"
    good.write_text('{"robots": [{"id": "a", "path": [[0, 0], [0, 1]]}]}', encoding="utf-8")
    human = tmp_path / "h.json"
    human.write_text('{"inputs": [{"robot": "zz", "t": 0, "duration": 1, "increment": 1}]}')
    args = ["--store", str(tmp_path / "s"), "simulate-control", "--plan", str(good)]
    assert main([*args, "--human", str(human), "--out", str(tmp_path / "o")]) == 2
    # default resolution 0.5 m without a map, no store writes with --no-store
    assert main([*args, "--no-store", "--no-plots", "--out", str(tmp_path / "o")]) == 0
    summary = json.loads((tmp_path / "o" / "summary.json").read_text(encoding="utf-8"))
    assert summary["resolution_m"] == 0.5 and summary["min_distance_m"] is None
    assert "store" not in summary


def test_start_time_anchors_the_stored_events(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import datetime as dt

    store = str(tmp_path / "store")
    assert main(["--store", store, "load", *map(str, sorted(SITE.glob("*.ttl")))]) == 0
    capsys.readouterr()
    args = [
        "--store", store, "simulate-control",
        "--plan", str(EXAMPLE / "handover_plan.json"),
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
