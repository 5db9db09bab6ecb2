"""Issue 9's crossing case end to end through the CLI: two robots (radius 0.3 m, 0.8 m/s) cross
on a 20 x 20 MovingAI map (1 m cells). ``simulate-control`` must run the plan at the plan's map,
speed and timing, and a footprint overlap must be reported, never silent."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from service.cli import main

SPEED = 0.8
RADIUS = 0.3
H = {"id": "h", "start": [10, 0], "goal": [10, 19], "speed": SPEED, "radius_m": RADIUS}
V = {"id": "v", "start": [0, 10], "goal": [19, 10], "speed": SPEED, "radius_m": RADIUS}


def _map(tmp_path: Path) -> Path:
    f = tmp_path / "open20.map"
    f.write_text("type octile\nheight 20\nwidth 20\nmap\n" + ("." * 20 + "\n") * 20, "utf-8")
    return f


def _plan(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], robots: list[dict[str, Any]], name: str
) -> dict[str, Any]:
    spec = tmp_path / f"{name}.robots.json"
    spec.write_text(json.dumps({"robots": robots}), encoding="utf-8")
    argv = ["--store", str(tmp_path / "store"), "plan", "--map", str(tmp_path / "open20.map")]
    assert main([*argv, "--robots", str(spec), "--no-knowledge"]) == 0
    doc: dict[str, Any] = json.loads(capsys.readouterr().out)
    return doc


def _simulate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], plan: dict[str, Any], name: str
) -> dict[str, Any]:
    path = tmp_path / f"{name}.plan.json"
    path.write_text(json.dumps(plan), encoding="utf-8")
    out = tmp_path / name
    argv = ["--store", str(tmp_path / "store"), "simulate-control", "--plan", str(path)]
    assert main([*argv, "--out", str(out), "--no-store", "--no-plots"]) == 0
    capsys.readouterr()
    summary: dict[str, Any] = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    return summary


def test_crossing_runs_at_the_plans_map_speed_and_timing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _map(tmp_path)
    plan = _plan(tmp_path, capsys, [H, V], "both")
    assert plan["frame"]["resolution"] == 1.0  # the planner reads a MovingAI map at 1 m cells
    by_id = {r["id"]: r for r in plan["robots"]}
    assert {r["params"]["max_speed"] for r in plan["robots"]} == {SPEED}
    assert {r["params"]["footprint_radius"] for r in plan["robots"]} == {RADIUS}
    summary = _simulate(tmp_path, capsys, plan, "run")
    assert summary["resolution_m"] == 1.0 and summary["grid"] == [20, 20]
    for r in summary["robots"]:
        p = by_id[r["id"]]
        # 19 m straight (not 9.5 m on 0.5 m cells); SIPP may sidestep diagonally (19.83 m)
        # where that is faster than waiting for the other robot
        assert r["planned_length_m"] in (
            pytest.approx(19.0),
            pytest.approx(19.0 + 2 * (2**0.5 - 1), abs=1e-3),
        )
        assert r["length_m"] == pytest.approx(r["planned_length_m"])
        assert 0.0 < r["max_speed_mps"] <= SPEED + 1e-9  # the plan's speed, not 1.0 m/s
        assert r["footprint_radius_m"] == RADIUS
        # every stop costs at most one full deceleration and acceleration more than planned
        v_over_a = SPEED / p["params"]["max_acceleration"]
        stops = len(p["waits"])
        assert abs(r["arrival_s"] - r["planned_arrival_s"]) <= (stops + 1) * v_over_a
    assert summary["planned_makespan_s"] == pytest.approx(plan["makespan"])
    robot_collisions = [c for c in summary["collisions"] if c["kind"] == "robots"]
    assert summary["min_clearance_m"] >= 0 or robot_collisions
    if summary["min_clearance_m"] < 0:
        assert max(c["overlap_m"] for c in robot_collisions) == pytest.approx(
            -summary["min_clearance_m"], abs=1e-3
        )
    assert not [c for c in summary["collisions"] if c["kind"] == "cell"]  # an open map


def test_robots_planned_apart_meet_at_the_centre_and_it_is_reported(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _map(tmp_path)
    # each robot planned on its own: neither knows of the other, and nobody waits
    alone = [_plan(tmp_path, capsys, [r], str(r["id"]))["robots"][0] for r in (H, V)]
    both = _plan(tmp_path, capsys, [H], "frame")
    both["robots"] = [r | {"waits": []} for r in alone]
    both["makespan"] = max(r["arrival"] for r in alone)
    both["sum_of_costs"] = sum(r["arrival"] for r in alone)
    summary = _simulate(tmp_path, capsys, both, "clash")
    # the same profile on both: they reach (10, 10) together
    assert [r["length_m"] for r in summary["robots"]] == [pytest.approx(19.0)] * 2
    (hit,) = [c for c in summary["collisions"] if c["kind"] == "robots"]
    assert hit["robots"] == ["h", "v"]
    assert hit["overlap_m"] > 0
    assert hit["overlap_m"] == pytest.approx(2 * RADIUS - hit["min_distance_m"], abs=1e-3)
    assert hit["min_distance_m"] < 0.1  # centre to centre, at the crossing
    assert summary["min_clearance_m"] == pytest.approx(-hit["overlap_m"], abs=1e-3)
    assert hit["t"] < hit["end"]
