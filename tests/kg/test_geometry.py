"""PathGeometry: the scalar pose the backends step with is the vectorised one, and a path's
length is the sum of its steps."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.geometry import PathGeometry
from kg.grid import GridFrame

FRAME = GridFrame(rows=40, cols=40, resolution=0.5)
STEPS = [(0, 1), (1, 0), (1, 1), (-1, 1), (0, -1), (1, -1), (-1, 0), (-1, -1)]


@st.composite
def paths(draw: st.DrawFn) -> list[tuple[int, int]]:
    cells = [(20, 20)]
    for dr, dc in draw(st.lists(st.sampled_from(STEPS), min_size=0, max_size=40)):
        r, c = cells[-1]
        nxt = (min(max(r + dr, 0), 39), min(max(c + dc, 0), 39))
        cells.append(nxt)  # repeats are waits
    return cells


@settings(max_examples=60, deadline=None)
@given(paths(), st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20))
def test_pose_at_is_the_vectorised_pose(
    cells: list[tuple[int, int]], fractions: list[float]
) -> None:
    g = PathGeometry.from_cells(cells, FRAME)
    s = np.array(fractions) * g.length
    xy, heading = g.position(s), g.heading(s)
    direction = g.direction(np.minimum(s + 1e-9, g.length))
    for k, sk in enumerate(s):
        x, y, h, d = g.pose_at(float(sk))
        assert math.isclose(x, xy[k, 0], abs_tol=1e-9) and math.isclose(y, xy[k, 1], abs_tol=1e-9)
        assert abs(math.remainder(h - heading[k], 2 * math.pi)) < 1e-9
        assert d == direction[k]


@settings(max_examples=40, deadline=None)
@given(paths())
def test_length_is_the_sum_of_the_steps(cells: list[tuple[int, int]]) -> None:
    g = PathGeometry.from_cells(cells, FRAME)
    steps = sum(math.dist(a, b) for a, b in itertools.pairwise(cells))
    assert math.isclose(g.length, steps * FRAME.resolution, abs_tol=1e-9)
