"""LaCAM* (planner.lacam): hand-checked instances, the conflict model both ways, validity on
random instances, the gap to CBS's optimum, and the CLI."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner.errors import MapfUnsolvedError, PlanInputError
from planner.lacam import run_lacam, solve_lacam
from planner.mapf import MapfResult, solve_mapf
from planner.validate_plan import plan_conflicts
from service.cli import main
from service.errors import EXIT_INPUT, exit_code

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / ".." / "shared" / "data" / "movingai"

Cell = tuple[int, int]


def _check(
    free: np.ndarray,
    result: MapfResult,
    starts: Sequence[Cell],
    goals: Sequence[Cell],
    connectivity: int,
) -> None:
    assert plan_conflicts(free, result.paths, connectivity=connectivity) == []
    for path, s, g, arrival in zip(result.paths, starts, goals, result.arrivals, strict=True):
        assert path[0] == s and path[-1] == g
        assert arrival == len(path) - 1
    assert result.sum_of_costs == sum(result.arrivals)
    assert result.method == "lacam"


def _follows(paths: Sequence[Sequence[Cell]]) -> list[tuple[int, int, int]]:
    """``(t, i, j)`` where agent ``i`` enters at step ``t`` the cell agent ``j`` held at
    ``t - 1``."""
    length = max(len(p) for p in paths)

    def at(i: int, t: int) -> Cell:
        return paths[i][min(t, len(paths[i]) - 1)]

    out = []
    for t in range(1, length):
        held = {at(j, t - 1): j for j in range(len(paths))}
        for i in range(len(paths)):
            j = held.get(at(i, t))
            if at(i, t) != at(i, t - 1) and j is not None and j != i:
                out.append((t, i, j))
    return out


CORRIDOR = np.array([[True] * 5, [False, False, True, False, False]])


def test_swap_in_a_corridor_takes_the_side_pocket() -> None:
    # Two agents exchange the ends of a corridor; one must wait in the pocket below the middle.
    # Best by hand: the one that dodges needs 6 steps (in, out, on), the other waits once: 5.
    starts, goals = [(0, 0), (0, 4)], [(0, 4), (0, 0)]
    result = solve_lacam(CORRIDOR, starts, goals, refine_seconds=0.2)
    _check(CORRIDOR, result, starts, goals, 4)
    assert sorted(result.arrivals) == [5, 6]
    assert any((1, 2) in p for p in result.paths)


def test_the_corridor_without_following_is_slower_but_valid() -> None:
    starts, goals = [(0, 0), (0, 4)], [(0, 4), (0, 0)]
    result = solve_lacam(CORRIDOR, starts, goals, refine_seconds=0.2, allow_following=False)
    _check(CORRIDOR, result, starts, goals, 4)
    assert _follows(result.paths) == []
    assert result.sum_of_costs > 11  # the pocket cannot be entered and left in one step


def test_a_corridor_without_a_pocket_has_no_solution() -> None:
    free = np.ones((1, 4), dtype=bool)
    with pytest.raises(MapfUnsolvedError, match="exhausted"):
        solve_lacam(free, [(0, 0), (0, 3)], [(0, 3), (0, 0)], time_limit=5.0)


RING = np.ones((3, 3), dtype=bool)
RING[1, 1] = False
# the eight ring cells clockwise
RING_CELLS = [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0), (1, 0)]


def test_a_full_ring_rotates_in_one_step_when_following_is_allowed() -> None:
    starts = RING_CELLS
    goals = RING_CELLS[1:] + RING_CELLS[:1]
    result = solve_lacam(RING, starts, goals, refine_seconds=0.1)
    _check(RING, result, starts, goals, 4)
    assert result.arrivals == [1] * 8 and result.makespan == 1


def test_a_full_ring_cannot_move_without_following() -> None:
    goals = RING_CELLS[1:] + RING_CELLS[:1]
    with pytest.raises(MapfUnsolvedError, match="exhausted"):
        solve_lacam(RING, RING_CELLS, goals, allow_following=False, time_limit=5.0)


def test_bad_instances_are_refused() -> None:
    free = np.ones((2, 2), dtype=bool)
    free[1, 1] = False
    # the same check as every other method: input the user can fix (exit 2), not "no plan" (4)
    with pytest.raises(PlanInputError, match="blocked") as info:
        solve_lacam(free, [(1, 1)], [(0, 0)])
    assert exit_code(info.value) == EXIT_INPUT
    with pytest.raises(PlanInputError, match="share the goal"):
        solve_lacam(free, [(0, 0), (0, 1)], [(1, 0), (1, 0)])
    with pytest.raises(PlanInputError, match="off the 2x2 map"):
        solve_lacam(free, [(0, 0)], [(5, 0)])
    split = np.array([[True, False, True]])
    with pytest.raises(MapfUnsolvedError, match="not reachable"):
        solve_lacam(split, [(0, 0)], [(0, 2)])
    with pytest.raises(ValueError, match="connectivity"):
        solve_lacam(free, [(0, 0)], [(1, 0)], connectivity=6)


@st.composite
def _instances(draw: st.DrawFn) -> tuple[np.ndarray, list[Cell], list[Cell], int, bool]:
    # Isolated one-cell pillars on odd rows and columns keep the free cells 2-connected (and,
    # from 4 x 4 on, not a cycle), so with two free cells to spare every instance is solvable.
    rows = draw(st.integers(4, 7))
    cols = draw(st.integers(4, 7))
    free = np.ones((rows, cols), dtype=bool)
    for r in range(1, rows - 1, 2):
        for c in range(1, cols - 1, 2):
            free[r, c] = not draw(st.booleans())
    cells = [(int(r), int(c)) for r, c in np.argwhere(free)]
    n = draw(st.integers(1, min(8, len(cells) - 2)))
    starts = draw(st.permutations(cells))[:n]
    goals = draw(st.permutations(cells))[:n]
    return free, starts, goals, draw(st.sampled_from((4, 8))), draw(st.booleans())


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_instances())
def test_every_solution_passes_the_independent_validator(
    case: tuple[np.ndarray, list[Cell], list[Cell], int, bool],
) -> None:
    free, starts, goals, connectivity, following = case
    result = solve_lacam(
        free,
        starts,
        goals,
        connectivity=connectivity,
        time_limit=20.0,
        refine_seconds=0.02,
        allow_following=following,
    )
    _check(free, result, starts, goals, connectivity)
    if not following:
        assert _follows(result.paths) == []
    # no agent arrives before its shortest path allows (the sum of BFS distances bounds it)
    singles = [
        solve_mapf(free, [s], [g], connectivity=connectivity, method="cbs").arrivals[0]
        for s, g in zip(starts, goals, strict=True)
    ]
    assert all(a >= b for a, b in zip(result.arrivals, singles, strict=True))


@pytest.mark.skipif(not DATA.exists(), reason="MovingAI data folder ../shared/data/movingai absent")
def test_the_gap_to_the_cbs_optimum_is_small() -> None:
    from kg.gridmap import load_map
    from planner.scenario import read_scenario

    free = ~load_map(DATA / "random-32-32-20.map").blocked
    entries = read_scenario(DATA / "random-32-32-20-random-1.scen")
    gaps = []
    for k in range(4):
        block = entries[8 * k : 8 * (k + 1)]
        starts, goals = [e.start for e in block], [e.goal for e in block]
        opt = solve_mapf(free, starts, goals, connectivity=4, method="cbs", time_limit=10.0)
        run = run_lacam(free, starts, goals, connectivity=4, refine_seconds=0.3)
        _check(free, run.result, starts, goals, 4)
        assert run.result.sum_of_costs >= opt.sum_of_costs  # CBS is optimal
        assert run.first_cost >= run.result.sum_of_costs  # refinement never makes it worse
        gaps.append(run.result.sum_of_costs / opt.sum_of_costs)
    assert max(gaps) <= 1.03, gaps


@pytest.mark.skipif(not DATA.exists(), reason="MovingAI data folder ../shared/data/movingai absent")
def test_lacam_from_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from kg.gridmap import load_map
    from planner.scenario import read_scenario

    scen = DATA / "random-32-32-20-random-1.scen"
    args = [
        "--store", str(tmp_path / "store"), "plan",
        "--map", str(DATA / "random-32-32-20.map"), "--scen", str(scen),
        "--agents", "100", "--connectivity", "4", "--time-limit", "10",
        "--method", "lacam", "--format", "json",
    ]  # fmt: skip
    assert main(args) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["search"]["method"] == "lacam"
    paths = [[(int(r), int(c)) for r, c in robot["path"]] for robot in doc["robots"]]
    entries = read_scenario(scen)[:100]
    assert [p[0] for p in paths] == [e.start for e in entries]
    assert [p[-1] for p in paths] == [e.goal for e in entries]
    passable = ~load_map(DATA / "random-32-32-20.map").blocked
    assert plan_conflicts(passable, paths, connectivity=4) == []
    assert doc["sum_of_costs"] == sum(len(p) - 1 for p in paths)


def test_lacam_refuses_site_robots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    robots = str(REPO / "examples" / "handover" / "robots.json")
    site = "https://example.org/site/riverside#riverside"
    args = ["--store", str(tmp_path / "s"), "plan", "--site", site, "--robots", robots]
    assert main([*args, "--method", "lacam"]) == 2
    assert "point agents" in capsys.readouterr().err
