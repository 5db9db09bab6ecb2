"""MovingAI MAPF instances (random-32-32-20 and its scenario) through the Python API and the CLI
entry point, checked by the independent validator."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kg.gridmap import load_map
from ontology.errors import InputError
from planner.errors import MapfUnsolvedError, PlanInputError
from planner.mapf import independent_paths, solve_mapf
from planner.plan import Plan
from planner.scenario import read_scenario
from planner.validate_plan import plan_conflicts
from service.cli import main
from service.errors import EXIT_INPUT, EXIT_NO_PLAN, exit_code

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "movingai"
MAP = DATA / "random-32-32-20.map"
SCEN = DATA / "random-32-32-20-random-1.scen"

needs_data = pytest.mark.skipif(
    not SCEN.exists(), reason="MovingAI data folder ../shared/data/movingai is absent"
)


@needs_data
@pytest.mark.parametrize("n", [2, 10, 20, 50])
def test_first_n_agents_are_solved_conflict_free(n: int) -> None:
    gm = load_map(MAP)
    entries = read_scenario(SCEN)[:n]
    starts = [e.start for e in entries]
    goals = [e.goal for e in entries]
    result = solve_mapf(~gm.blocked, starts, goals, time_limit=5.0)
    assert plan_conflicts(~gm.blocked, result.paths) == []
    for path, s, g, e in zip(result.paths, starts, goals, entries, strict=True):
        assert path[0] == s and path[-1] == g
        # never shorter than the single-agent optimum in steps (diagonals count 1 here)
        assert len(path) - 1 >= int(np.ceil(e.optimal / np.sqrt(2)))
    assert result.sum_of_costs == sum(len(p) - 1 for p in result.paths)
    assert result.makespan == max(len(p) - 1 for p in result.paths)


@needs_data
def test_independent_paths_do_collide_so_the_check_matters() -> None:
    gm = load_map(MAP)
    entries = read_scenario(SCEN)[:50]
    paths = independent_paths(~gm.blocked, [e.start for e in entries], [e.goal for e in entries])
    assert plan_conflicts(~gm.blocked, paths) != []


def _plan_argv(tmp_path: Path, agents: int, time_limit: float) -> list[str]:
    return [
        "--store", str(tmp_path / "store"), "plan", "--map", str(MAP), "--scen", str(SCEN),
        "--agents", str(agents), "--time-limit", str(time_limit), "--format", "json",
    ]  # fmt: skip


@needs_data
def test_cli_json_shape_and_path_semantics(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(_plan_argv(tmp_path, 5, 2.0)) == 0
    data = json.loads(capsys.readouterr().out)
    # the plan document: agent i is robot "i", one cell per 1 s tick, a point footprint
    assert data["schema"] == "intero-plan/1"
    assert {"map", "frame", "robots", "makespan", "sum_of_costs", "search"} <= set(data)
    assert data["frame"] == {"rows": 32, "cols": 32, "resolution": 1.0, "origin": [0.0, 0.0]}
    assert data["search"]["method"] == "pp" and data["search"]["seconds"] >= 0
    entries = read_scenario(SCEN)[:5]
    assert [r["id"] for r in data["robots"]] == [str(i) for i in range(5)]
    for r, e in zip(data["robots"], entries, strict=True):
        assert r["params"]["footprint_radius"] == 0.0
        assert r["path"][0] == list(e.start) and r["path"][-1] == list(e.goal)
        assert r["times"] == [float(k) for k in range(len(r["path"]))]
    assert data["makespan"] == max(len(r["path"]) - 1 for r in data["robots"])
    paths = [[tuple(c) for c in r["path"]] for r in data["robots"]]
    assert plan_conflicts(~load_map(MAP).blocked, paths) == []
    assert len(Plan.from_json(data).robots) == 5


@needs_data
def test_cli_rejects_too_many_agents(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(_plan_argv(tmp_path, 100000, 1.0)) == EXIT_INPUT
    assert "--agents" in capsys.readouterr().err


def test_unsolvable_instance_raises_with_exit_code_4() -> None:
    # a one-cell-wide corridor: two agents cannot swap ends
    free = np.ones((1, 4), dtype=bool)
    with pytest.raises(MapfUnsolvedError) as info:
        solve_mapf(free, [(0, 0), (0, 3)], [(0, 3), (0, 0)], time_limit=0.5)
    assert exit_code(info.value) == EXIT_NO_PLAN
    assert info.value.robots
    # two agents on one start cell: a malformed problem the user fixes (exit 2), not unsolvable
    with pytest.raises(PlanInputError, match="share the start") as bad:
        solve_mapf(free, [(0, 0), (0, 0)], [(0, 2), (0, 3)])
    assert exit_code(bad.value) == EXIT_INPUT


def test_a_side_pocket_lets_agents_pass() -> None:
    # the same corridor with one side cell: now solvable, and the waits are real
    free = np.zeros((2, 5), dtype=bool)
    free[0, :] = True
    free[1, 3] = True
    result = solve_mapf(free, [(0, 0), (0, 4)], [(0, 4), (0, 0)], connectivity=4)
    assert plan_conflicts(free, result.paths, connectivity=4) == []
    # agent 0 drives straight through (4 steps); agent 1 ducks into the pocket: 7 steps
    assert sorted(result.arrivals) == [4, 7]
    assert (1, 3) in result.paths[1]


def test_scenario_errors_name_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.scen"
    bad.write_text("version 1\n0\tm.map\t4\t4\t0\t0\t3\t3\t4.2\n0\tm.map\t4\t4\t0\t0\t9\t3\t4.2\n")
    with pytest.raises(InputError) as info:
        read_scenario(bad)
    assert info.value.line == 3 and "outside" in str(info.value)


def test_cbs_solves_what_prioritized_planning_cannot() -> None:
    # the pocket is in the middle: whoever goes first blocks the other (PP fails both orders)
    free = np.zeros((2, 5), dtype=bool)
    free[0, :] = True
    free[1, 2] = True
    starts, goals = [(0, 0), (0, 4)], [(0, 4), (0, 0)]
    with pytest.raises(MapfUnsolvedError):
        solve_mapf(free, starts, goals, connectivity=4, time_limit=0.5)
    result = solve_mapf(free, starts, goals, connectivity=4, method="cbs", time_limit=5.0)
    assert plan_conflicts(free, result.paths, connectivity=4) == []
    # optimal by hand: one agent ducks into (1, 2), which it reaches at step 3 at the earliest,
    # and out again: 4 + 2 = 6 steps; the other may pass (0, 2) only from step 3 on: 5 steps
    assert sorted(result.arrivals) == [5, 6]
    assert result.sum_of_costs == 11


@needs_data
def test_cbs_is_never_worse_than_prioritized_on_small_teams() -> None:
    gm = load_map(MAP)
    for block in range(4):
        entries = read_scenario(SCEN)[block * 6 : block * 6 + 6]
        starts, goals = [e.start for e in entries], [e.goal for e in entries]
        pp = solve_mapf(~gm.blocked, starts, goals, time_limit=2.0)
        cbs = solve_mapf(~gm.blocked, starts, goals, method="cbs", time_limit=10.0)
        assert plan_conflicts(~gm.blocked, cbs.paths) == []
        assert cbs.sum_of_costs <= pp.sum_of_costs
