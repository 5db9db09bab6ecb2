"""D* Lite replanning: after any sequence of changes the repaired path is as short as a fresh A*."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.astar import GridSearch
from planner.errors import NoPathError
from planner.replan import FieldReplanner, Replanner, RouteReplanner


def _fresh(costs: np.ndarray, start: tuple[int, int], goal: tuple[int, int], conn: int) -> float:
    blocked = ~np.isfinite(costs)
    try:
        return (
            GridSearch(blocked, np.where(blocked, 1.0, costs), connectivity=conn)
            .astar(start, goal)
            .cost
        )
    except NoPathError:
        return math.inf


def _check(
    rp: Replanner | FieldReplanner, costs: np.ndarray, start: tuple[int, int], conn: int
) -> None:
    expected = _fresh(costs, start, rp.goal, conn)
    try:
        got = rp.path(start)
    except NoPathError as exc:
        assert math.isinf(expected), f"replanner found no path, A* one of cost {expected}"
        assert exc.reason in ("disconnected", "start_blocked", "goal_blocked")
        return
    assert got.cost == pytest.approx(expected, rel=1e-9, abs=1e-9)
    blocked = ~np.isfinite(costs)
    search = GridSearch(blocked, np.where(blocked, 1.0, costs), connectivity=conn)
    # the path is a real path on the current grid and costs what the replanner says
    assert search.path_cost(got.path) == pytest.approx(got.cost, rel=1e-9, abs=1e-9)
    assert tuple(got.path[0]) == start and tuple(got.path[-1]) == rp.goal


change = st.tuples(
    st.integers(0, 19),  # row
    st.integers(0, 19),  # col
    st.integers(1, 6),  # height
    st.integers(1, 6),  # width
    st.sampled_from([math.inf, 1.0, 2.0, 5.0, 9.0, "random"]),
    st.booleans(),  # the robot moves along its path first
)


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    size=st.integers(4, 20),
    conn=st.sampled_from([8, 4]),
    density=st.floats(0.0, 0.35),
    changes=st.lists(change, min_size=1, max_size=6),
    kind=st.sampled_from([Replanner, FieldReplanner]),
)
def test_repaired_paths_cost_what_a_fresh_search_finds(
    seed: int,
    size: int,
    conn: int,
    density: float,
    changes: list[tuple[object, ...]],
    kind: type[Replanner] | type[FieldReplanner],
) -> None:
    rng = np.random.default_rng(seed)
    costs = rng.integers(1, 10, (size, size)).astype(np.float64)
    costs[rng.random((size, size)) < density] = math.inf
    free = np.argwhere(np.isfinite(costs))
    if len(free) < 2:
        return
    s, t = (tuple(int(x) for x in free[i]) for i in rng.choice(len(free), 2, replace=False))
    start, goal = (s[0], s[1]), (t[0], t[1])
    rp = kind(costs, goal, connectivity=conn)
    _check(rp, costs, start, conn)
    for r, c, h, w, value, moves in changes:
        assert isinstance(r, int) and isinstance(c, int) and isinstance(h, int)
        assert isinstance(w, int)
        if moves:
            try:
                p = rp.path(start).path
                start = (int(p[len(p) // 2][0]), int(p[len(p) // 2][1]))
            except NoPathError:
                pass
        r0, r1 = min(r, size - 1), min(r + h, size)
        c0, c1 = min(c, size - 1), min(c + w, size)
        cells = np.array([(i, j) for i in range(r0, r1) for j in range(c0, c1)])
        if value == "random":
            vals = rng.choice([1.0, 3.0, 8.0, math.inf], len(cells))
        else:
            assert isinstance(value, float)
            vals = np.full(len(cells), value)
        rp.update(cells, vals)
        costs[cells[:, 0], cells[:, 1]] = vals
        _check(rp, costs, start, conn)


def test_a_cheaper_cell_than_any_before_restarts_with_an_admissible_heuristic() -> None:
    costs = np.full((10, 10), 4.0)
    rp = Replanner(costs, (9, 9))
    assert rp.path((0, 0)).cost == pytest.approx(9 * math.sqrt(2) * 4)
    diag = np.array([[i, i] for i in range(10)])
    assert rp.update(diag, 0.5) == 10
    assert rp.path((0, 0)).cost == pytest.approx(9 * math.sqrt(2) * 0.5)


def test_update_counts_changes_and_rejects_bad_input() -> None:
    rp = Replanner(np.ones((5, 5)), (4, 4))
    rp.path((0, 0))
    assert rp.update([[2, 2], [2, 3]], [1.0, 3.0]) == 1  # (2, 2) was already 1
    with pytest.raises(ValueError, match="outside"):
        rp.update([[5, 0]], [1.0])
    with pytest.raises(ValueError, match="> 0"):
        rp.update([[1, 1]], [0.0])
    with pytest.raises(ValueError, match="> 0"):
        Replanner(np.zeros((3, 3)), (0, 0))
    with pytest.raises(NoPathError) as info:
        Replanner(np.ones((3, 3)), (3, 0))
    assert info.value.reason == "goal_outside"
    rp.update([[4, 4]], [math.inf])
    with pytest.raises(NoPathError) as info:
        rp.path((0, 0))
    assert info.value.reason == "goal_blocked"
    rp.update([[4, 4]], [1.0])
    assert rp.path((0, 0)).cost == pytest.approx(4 * math.sqrt(2))


def test_repair_after_a_wall_expands_less_than_the_first_search() -> None:
    rng = np.random.default_rng(5)
    costs = rng.integers(1, 10, (120, 120)).astype(np.float64)
    rp = Replanner(costs, (110, 110))
    first = rp.path((5, 5))
    mid = first.path[len(first.path) // 2]
    r, c = int(mid[0]), int(mid[1])
    wall = np.array([(i, j) for i in range(r - 8, r + 9) for j in range(c - 2, c + 3)])
    rp.update(wall, math.inf)
    costs[wall[:, 0], wall[:, 1]] = math.inf
    repaired = rp.path((5, 5))
    assert repaired.cost == pytest.approx(_fresh(costs, (5, 5), (110, 110), 8), rel=1e-9)
    assert repaired.cost > first.cost
    assert repaired.expanded < first.expanded


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    size=st.integers(4, 24),
    conn=st.sampled_from([8, 4]),
    changes=st.lists(change, min_size=1, max_size=5),
)
def test_the_raced_route_replanner_is_exact_too(
    seed: int, size: int, conn: int, changes: list[tuple[object, ...]]
) -> None:
    rng = np.random.default_rng(seed)
    costs = rng.integers(1, 10, (size, size)).astype(np.float64)
    costs[rng.random((size, size)) < 0.2] = math.inf
    free = np.argwhere(np.isfinite(costs))
    if len(free) < 2:
        return
    i, j = rng.choice(len(free), 2, replace=False)
    start = (int(free[i][0]), int(free[i][1]))
    goal = (int(free[j][0]), int(free[j][1]))
    route = RouteReplanner(costs, start, goal, connectivity=conn)
    # a tiny first slice makes both searches take turns many times
    route.FIRST_SLICE = 3
    for r, c, h, w, value, moves in changes:
        assert isinstance(r, int) and isinstance(c, int) and isinstance(h, int)
        assert isinstance(w, int)
        cells = np.array(
            [
                (a, b)
                for a in range(r % size, min(r % size + h, size))
                for b in range(c % size, min(c % size + w, size))
            ]
        )
        vals = np.full(len(cells), math.inf if value == "random" else value)
        route.update(cells, vals)
        costs[cells[:, 0], cells[:, 1]] = vals
        if moves and np.isfinite(costs[start]):
            route.reanchor(start)
        expected = _fresh(costs, start, goal, conn)
        try:
            got = route.path(start)
        except NoPathError:
            assert math.isinf(expected)
            continue
        assert got.cost == pytest.approx(expected, rel=1e-9, abs=1e-9)
        assert tuple(got.path[0]) == start and tuple(got.path[-1]) == goal
        blocked = ~np.isfinite(costs)
        search = GridSearch(blocked, np.where(blocked, 1.0, costs), connectivity=conn)
        assert search.path_cost(got.path) == pytest.approx(got.cost, rel=1e-9, abs=1e-9)
