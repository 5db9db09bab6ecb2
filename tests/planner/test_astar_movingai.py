"""The MovingAI convention on the real benchmark maps and scenarios in ../shared/data/movingai."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from kg.gridmap import load_map
from planner.astar import SQRT2, GridSearch
from planner.scenario import read_scenario

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "movingai"
needs_data = pytest.mark.skipif(
    not DATA.is_dir(), reason="needs the MovingAI maps in ../shared/data/movingai"
)


@needs_data
@pytest.mark.parametrize(
    ("map_name", "scen_name"),
    [("arena.map", "arena.map.scen"), ("random-32-32-20.map", "random-32-32-20-random-1.scen")],
)
def test_every_scenario_line_is_exact(map_name: str, scen_name: str) -> None:
    gm = load_map(DATA / map_name)
    entries = read_scenario(DATA / scen_name)
    assert entries
    gs = GridSearch(gm.blocked)
    for e in entries:
        r = gs.astar(e.start, e.goal)
        assert abs(r.cost - e.optimal) < 1e-6, (e.line, r.cost, e.optimal)


def _csgraph(blocked: np.ndarray) -> coo_matrix:
    """The octile, no-corner-cutting grid graph built with numpy (an independent reference)."""
    rows, cols = blocked.shape
    free = ~blocked
    idx = np.arange(rows * cols).reshape(rows, cols)
    src, dst, w = [], [], []
    for dr, dc in [(0, 1), (1, 0), (1, 1), (1, -1)]:
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = free[r0:r1, c0:c1]
        b = free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        ok = a & b
        if dr and dc:
            ok &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
        s = idx[r0:r1, c0:c1][ok]
        t = idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc][ok]
        step = SQRT2 if dr and dc else 1.0
        src += [s, t]
        dst += [t, s]
        w += [np.full(len(s), step)] * 2
    n = rows * cols
    return coo_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))), (n, n))


@needs_data
@pytest.mark.parametrize("map_name", ["den520d.map", "brc202d.map", "ost003d.map"])
def test_large_maps_match_an_independent_dijkstra(map_name: str) -> None:
    gm = load_map(DATA / map_name)
    graph = _csgraph(gm.blocked).tocsr()
    rng = np.random.default_rng(5)
    free = np.argwhere(~gm.blocked)
    starts = free[rng.choice(len(free), 3, replace=False)]
    dist = dijkstra(graph, indices=[int(r * gm.cols + c) for r, c in starts])
    gs = GridSearch(gm.blocked)
    for k, (r, c) in enumerate(starts):
        goals = free[rng.choice(len(free), 8, replace=False)]
        for gr, gc in goals:
            expected = dist[k, gr * gm.cols + gc]
            if not np.isfinite(expected):
                continue
            got = gs.astar((int(r), int(c)), (int(gr), int(gc))).cost
            assert abs(got - expected) < 1e-6
