"""``intero plan`` end to end through the real CLI: the handover example and a MAPF instance."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from service.cli import main
from service.errors import EXIT_NO_PLAN

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / ".." / "shared" / "data" / "movingai"
SITE = "https://example.org/site/riverside#riverside"


def test_handover_example_from_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    store = str(tmp_path / "store")
    files = [str(f) for f in sorted((REPO / "examples" / "site").glob("*.ttl"))]
    assert main(["--store", store, "load", *files]) == 0
    capsys.readouterr()
    robots = str(REPO / "examples" / "handover" / "robots.json")
    code = main(["--store", store, "plan", "--site", SITE, "--robots", robots, "--format", "json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    amr2 = next(r for r in data["robots"] if r["id"] == "amr2")
    assert amr2["waits"] and all(w["reason"] for w in amr2["waits"])
    assert data["makespan"] == max(r["arrival"] for r in data["robots"])


@pytest.mark.skipif(not DATA.exists(), reason="MovingAI data folder ../shared/data/movingai absent")
def test_mapf_instance_from_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = [
        "--store", str(tmp_path / "store"), "plan",
        "--map", str(DATA / "random-32-32-20.map"),
        "--scen", str(DATA / "random-32-32-20-random-1.scen"),
        "--agents", "20", "--time-limit", "1", "--format", "json",
    ]  # fmt: skip
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["robots"]) == 20 and data["search"]["seconds"] < 1.0


def test_unsolvable_mapf_exits_4(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "c.map").write_text("type octile\nheight 1\nwidth 4\nmap\n....\n")
    (tmp_path / "c.scen").write_text(
        "version 1\n0\tc.map\t4\t1\t0\t0\t3\t0\t3\n0\tc.map\t4\t1\t3\t0\t0\t0\t3\n"
    )
    args = [
        "--store", str(tmp_path / "store"), "plan", "--map", str(tmp_path / "c.map"),
        "--scen", str(tmp_path / "c.scen"), "--agents", "2", "--time-limit", "0.5",
    ]  # fmt: skip
    assert main(args) == EXIT_NO_PLAN
    assert "no conflict-free plan" in capsys.readouterr().err


@pytest.mark.skipif(not DATA.exists(), reason="MovingAI data folder ../shared/data/movingai absent")
def test_cbs_from_the_cli_is_conflict_free_and_no_worse(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from kg.gridmap import load_map
    from planner.validate_plan import plan_conflicts

    base = [
        "--store", str(tmp_path / "store"), "plan",
        "--map", str(DATA / "random-32-32-20.map"),
        "--scen", str(DATA / "random-32-32-20-random-1.scen"),
        "--agents", "6", "--format", "json",
    ]  # fmt: skip
    soc = {}
    for method in ("pp", "cbs"):
        assert main([*base, "--method", method]) == 0
        data = json.loads(capsys.readouterr().out)
        paths = [[tuple(c) for c in r["path"]] for r in data["robots"]]
        passable = ~load_map(DATA / "random-32-32-20.map").blocked
        assert plan_conflicts(passable, paths, radii=None, connectivity=8) == []
        soc[method] = data["sum_of_costs"]
    assert soc["cbs"] <= soc["pp"]  # CBS is optimal in the sum of costs


def test_cbs_refuses_site_robots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    robots = str(REPO / "examples" / "handover" / "robots.json")
    args = ["--store", str(tmp_path / "s"), "plan", "--site", SITE, "--robots", robots]
    assert main([*args, "--method", "cbs"]) == 2
    assert "--method" in capsys.readouterr().err
