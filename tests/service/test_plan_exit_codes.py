"""One exit-code rule for planning (issue 10): 2 for input the user can fix, 4 only for a
well-formed problem without a solution; and a MAPF plan is a plan document simulate-control runs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from service.cli import main

DATA = Path(__file__).resolve().parents[3] / "shared" / "data" / "movingai"


def _map(tmp_path: Path, rows: list[str]) -> Path:
    f = tmp_path / "m.map"
    f.write_text(
        f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows) + "\n",
        encoding="utf-8",
    )
    return f


def _robots(tmp_path: Path, robots: list[dict[str, object]]) -> Path:
    f = tmp_path / "robots.json"
    f.write_text(json.dumps({"robots": robots}), encoding="utf-8")
    return f


def _run(tmp_path: Path, argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    code = main(["--store", str(tmp_path / "store"), *argv])
    return code, capsys.readouterr().err


OPEN = ["." * 6] * 4
WALLED = ["..@...", "..@...", "..@...", "..@..."]


@pytest.mark.parametrize(
    ("rows", "extra", "code", "message"),
    [
        (OPEN, ["--start", "9,0", "--goal", "0,0"], 2, "--start: [9, 0] is off the 4x6 map"),
        (OPEN, ["--start", "0,0", "--goal", "0,99"], 2, "--goal: [0, 99] is off the 4x6 map"),
        (WALLED, ["--start", "0,0", "--goal", "0,5"], 4, ""),
    ],
)
def test_single_robot(
    tmp_path: Path,
    rows: list[str],
    extra: list[str],
    code: int,
    message: str,
    capsys: pytest.CaptureFixture[str],
) -> None:
    got, err = _run(
        tmp_path, ["plan", "--map", str(_map(tmp_path, rows)), "--no-knowledge", *extra], capsys
    )
    assert got == code, err
    assert message in err


@pytest.mark.parametrize(
    ("robots", "message"),
    [
        (
            [
                {"id": "a", "start": [0, 0], "goal": [0, 5]},
                {"id": "a", "start": [3, 0], "goal": [3, 5]},
            ],
            "robot id 'a' appears twice",
        ),
        (
            [
                {"id": "a", "start": [0, 0], "goal": [0, 5]},
                {"id": "b", "start": [0, 0], "goal": [3, 5]},
            ],
            "robots a and b: their start cells [0, 0] and [0, 0]",
        ),
        (
            [{"id": "a", "start": [7, 0], "goal": [0, 5]}],
            "robots[0].start: [7, 0] is off the 4x6 map",
        ),
        ([{"id": "a", "start": [0, 0]}], "a robot needs a goal [row, col] or a task IRI"),
        ([{"id": "a", "start": [0, 0], "goal": [0, 1], "speed": -1}], "robots[0].speed"),
    ],
)
def test_robots_file_mistakes_exit_2(
    tmp_path: Path,
    robots: list[dict[str, object]],
    message: str,
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = [
        "plan",
        "--map",
        str(_map(tmp_path, OPEN)),
        "--no-knowledge",
        "--robots",
        str(_robots(tmp_path, robots)),
    ]
    code, err = _run(tmp_path, argv, capsys)
    assert code == 2, err
    assert message in err
    assert "Traceback" not in err


def test_a_mapf_plan_runs_in_simulate_control(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    m, scen = DATA / "random-32-32-20.map", DATA / "random-32-32-20-random-1.scen"
    code = main(
        [
            "--store",
            str(tmp_path / "s"),
            "plan",
            "--map",
            str(m),
            "--scen",
            str(scen),
            "--agents",
            "5",
        ]
    )
    out, err = capsys.readouterr()
    assert code == 0, err
    plan = tmp_path / "plan.json"
    plan.write_text(out, encoding="utf-8")
    doc = json.loads(out)
    assert doc["schema"] == "intero-plan/1" and len(doc["robots"]) == 5
    code = main(
        [
            "--store",
            str(tmp_path / "s"),
            "simulate-control",
            "--plan",
            str(plan),
            "--out",
            str(tmp_path / "run"),
            "--no-store",
            "--no-plots",
        ]
    )
    out, err = capsys.readouterr()
    assert code == 0, err
    summary = json.loads(out)
    assert [r["id"] for r in summary["robots"]] == ["0", "1", "2", "3", "4"]
    assert all(abs(r["length_m"] - r["planned_length_m"]) < 1e-6 for r in summary["robots"])
