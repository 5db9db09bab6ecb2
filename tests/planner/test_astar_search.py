"""A*, weighted A* and Dijkstra on grids: optimality, validity, conventions, errors."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from planner import astar as astar_mod
from planner.astar import SQRT2, GridSearch, astar, cost_to_go, path_cost
from planner.errors import NoPathError


def _reference_graph(
    blocked: np.ndarray, costs: np.ndarray, connectivity: int, edge: str = "mean"
) -> nx.DiGraph:
    """The same grid as an explicit networkx graph (an independent implementation)."""
    rows, cols = blocked.shape
    g = nx.DiGraph()
    moves = [(-1, 0), (1, 0), (0, -1), (0, 1)]
    if connectivity == 8:
        moves += [(-1, -1), (-1, 1), (1, -1), (1, 1)]
    for r in range(rows):
        for c in range(cols):
            if blocked[r, c]:
                continue
            g.add_node((r, c))
            for dr, dc in moves:
                rr, cc = r + dr, c + dc
                if not (0 <= rr < rows and 0 <= cc < cols) or blocked[rr, cc]:
                    continue
                if dr and dc and (blocked[r + dr, c] or blocked[r, c + dc]):
                    continue  # no corner cutting
                step = SQRT2 if dr and dc else 1.0
                w = (
                    step * (costs[r, c] + costs[rr, cc]) / 2
                    if edge == "mean"
                    else step * costs[rr, cc]
                )
                g.add_edge((r, c), (rr, cc), weight=w)
    return g


grids = st.integers(2, 9).flatmap(
    lambda n: st.tuples(
        arrays(np.bool_, (n, n + 1), elements=st.booleans()),
        arrays(np.float64, (n, n + 1), elements=st.floats(1.0, 9.0)),
    )
)


def _free_pair(blocked: np.ndarray, data: st.DataObject) -> tuple[tuple[int, int], tuple[int, int]]:
    free = [tuple(int(v) for v in x) for x in np.argwhere(~blocked)]
    s = data.draw(st.sampled_from(free))
    t = data.draw(st.sampled_from(free))
    return s, t  # type: ignore[return-value]


@settings(max_examples=150, deadline=None)
@given(grids, st.sampled_from([8, 4]), st.data())
def test_cost_equals_dijkstra_and_path_is_valid(
    grid: tuple[np.ndarray, np.ndarray], conn: int, data: st.DataObject
) -> None:
    blocked, costs = grid
    blocked[0, 0] = False
    s, t = _free_pair(blocked, data)
    gs = GridSearch(blocked, costs, connectivity=conn)
    ref = _reference_graph(blocked, costs, conn)
    try:
        expected = nx.dijkstra_path_length(ref, s, t)
    except nx.NetworkXNoPath:
        with pytest.raises(NoPathError) as info:
            gs.astar(s, t)
        assert info.value.reason == "disconnected"
        return
    r = gs.astar(s, t)
    assert abs(r.cost - expected) < 1e-9 * max(1.0, expected)
    # the path is a valid move sequence (path_cost raises on blocked cells and cut corners)
    assert abs(gs.path_cost(r.path) - r.cost) < 1e-9 * max(1.0, expected)
    assert tuple(r.path[0]) == s and tuple(r.path[-1]) == t
    assert not blocked[r.path[:, 0], r.path[:, 1]].any()
    if len(r.path) > 1:
        d = np.abs(np.diff(r.path, axis=0))
        assert (d.max(axis=1) == 1).all()
        if conn == 4:
            assert (d.sum(axis=1) == 1).all()
        diag = d.sum(axis=1) == 2
        a, dd = r.path[:-1][diag], np.diff(r.path, axis=0)[diag]
        assert not blocked[a[:, 0] + dd[:, 0], a[:, 1]].any()
        assert not blocked[a[:, 0], a[:, 1] + dd[:, 1]].any()
    # the Dijkstra field agrees with A* at the goal
    field = gs.dijkstra(s)
    assert abs(field[t] - r.cost) < 1e-9 * max(1.0, expected)


@settings(max_examples=80, deadline=None)
@given(grids, st.floats(1.0, 5.0), st.data())
def test_weighted_astar_stays_within_its_bound(
    grid: tuple[np.ndarray, np.ndarray], w: float, data: st.DataObject
) -> None:
    blocked, costs = grid
    s, t = _free_pair(blocked, data) if (~blocked).any() else ((0, 0), (0, 0))
    if blocked[s] or blocked[t]:
        return
    gs = GridSearch(blocked, costs)
    try:
        opt = gs.astar(s, t).cost
    except NoPathError:
        return
    r = gs.astar(s, t, weight=w)
    assert opt - 1e-9 <= r.cost <= w * opt + 1e-9
    assert abs(gs.path_cost(r.path) - r.cost) < 1e-9 * max(1.0, r.cost)


@settings(max_examples=60, deadline=None)
@given(grids)
def test_cost_to_go_under_the_asymmetric_target_convention(
    grid: tuple[np.ndarray, np.ndarray],
) -> None:
    blocked, costs = grid
    free = np.argwhere(~blocked)
    if len(free) == 0:
        return
    goal = tuple(int(v) for v in free[-1])
    gs = GridSearch(blocked, costs, edge_cost="target")
    field = gs.cost_to_go(goal)  # type: ignore[arg-type]
    ref = _reference_graph(blocked, costs, 8, edge="target")
    lengths = nx.single_source_dijkstra_path_length(ref.reverse(), goal)
    for (r, c), expected in lengths.items():
        assert abs(field[r, c] - expected) < 1e-9 * max(1.0, expected)
    unreachable = np.ones_like(blocked)
    for r, c in lengths:
        unreachable[r, c] = False
    assert np.isinf(field[unreachable]).all()


def test_hand_computed_costs() -> None:
    grid = np.zeros((3, 3), dtype=bool)
    costs = np.ones((3, 3))
    costs[0, 1] = 3.0
    # straight (0,0) -> (0,1): 1 x (1 + 3) / 2 = 2
    gs = GridSearch(grid, costs)
    assert gs.path_cost([[0, 0], [0, 1]]) == 2.0
    # a diagonal step between unit cells costs sqrt(2)
    assert gs.path_cost([[0, 0], [1, 1]]) == pytest.approx(SQRT2, abs=1e-15)
    # (0,0) -> (0,2): through (0,1) costs 2 + 2 = 4; around via row 1: sqrt2 + sqrt2 = 2.83
    r = gs.astar((0, 0), (0, 2))
    assert r.cells() == [[0, 0], [1, 1], [0, 2]]
    assert r.cost == pytest.approx(2 * SQRT2, abs=1e-12)
    assert r.length(0.5) == pytest.approx(SQRT2, abs=1e-12)
    # target convention: entering (0,1) costs 3
    assert GridSearch(grid, costs, edge_cost="target").path_cost([[0, 0], [0, 1]]) == 3.0


def test_no_corner_cutting_and_option() -> None:
    grid = np.array([[False, True], [False, False]])
    # (0,0) -> (1,1) diagonally would pass (0,1) which is blocked
    r = astar(grid, (0, 0), (1, 1))
    assert r.cells() == [[0, 0], [1, 0], [1, 1]]
    assert r.cost == 2.0
    cut = GridSearch(grid, corner_cutting=True).astar((0, 0), (1, 1))
    assert cut.cells() == [[0, 0], [1, 1]]
    with pytest.raises(ValueError, match="cuts a corner"):
        path_cost(grid, [[0, 0], [1, 1]])
    with pytest.raises(ValueError, match="blocked"):
        path_cost(grid, [[0, 0], [0, 1]])
    with pytest.raises(ValueError, match="not one step"):
        path_cost(grid, [[0, 0], [1, 0], [1, 0]])


def test_four_connectivity_uses_manhattan_moves() -> None:
    r = astar(np.zeros((4, 4), bool), (0, 0), (3, 3), connectivity=4)
    assert r.cost == 6.0 and len(r.path) == 7


def test_errors_name_the_reason() -> None:
    grid = np.zeros((4, 4), bool)
    grid[:, 2] = True
    gs = GridSearch(grid)
    for start, goal, reason in [
        ((0, 2), (0, 0), "start_blocked"),
        ((0, 0), (0, 2), "goal_blocked"),
        ((0, 0), (9, 0), "goal_outside"),
        ((-1, 0), (0, 0), "start_outside"),
        ((0, 0), (0, 3), "disconnected"),
    ]:
        with pytest.raises(NoPathError) as info:
            gs.astar(start, goal)
        assert info.value.reason == reason
    with pytest.raises(ValueError, match="weight"):
        gs.astar((0, 0), (1, 0), weight=0.5)
    with pytest.raises(ValueError, match="connectivity"):
        GridSearch(grid, connectivity=6)
    with pytest.raises(ValueError, match="multiplier"):
        GridSearch(grid, np.zeros((4, 4)))


def test_start_equals_goal_and_reuse_across_many_queries() -> None:
    rng = np.random.default_rng(3)
    grid = rng.random((20, 20)) < 0.25
    grid[0, 0] = grid[19, 19] = False
    gs = GridSearch(grid)
    r = gs.astar((0, 0), (0, 0))
    assert r.cells() == [[0, 0]] and r.cost == 0.0
    field = cost_to_go(grid, (19, 19))
    free = np.argwhere(~grid & np.isfinite(field))
    # the stamps make stale work arrays harmless: every query agrees with the field
    for r0, c0 in free[::7]:
        assert gs.astar((int(r0), int(c0)), (19, 19)).cost == pytest.approx(field[r0, c0], abs=1e-9)


def test_jit_and_ahead_of_time_kernels_agree() -> None:
    rng = np.random.default_rng(11)
    grid = rng.random((40, 40)) < 0.3
    costs = rng.uniform(1, 4, (40, 40))
    grid[0, 0] = grid[39, 39] = False
    results = {}
    for backend in ("jit", "auto"):
        astar_mod.use_backend(backend)
        try:
            gs = GridSearch(grid, costs)
            try:
                results[astar_mod.kernels()[2]] = gs.astar((0, 0), (39, 39)).cost
            except NoPathError:
                results[astar_mod.kernels()[2]] = math.inf
        finally:
            astar_mod.use_backend("auto")
    assert len(set(results.values())) == 1
