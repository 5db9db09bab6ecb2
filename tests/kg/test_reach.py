"""The one definition of an arm's reach (kg.reach), which the planner and the twin share."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kg.reach import reach_point, within_reach

_coord = st.floats(-5.0, 5.0, allow_nan=False)


@given(_coord, _coord, _coord, _coord, st.floats(0.0, 2.0), st.floats(0.1, 2.0))
def test_the_reach_point_is_the_deck_point_nearest_the_centre_within_reach(
    bx: float, by: float, cx: float, cy: float, footprint: float, reach: float
) -> None:
    base, centre = (bx, by), (cx, cy)
    d = math.dist(base, centre)
    point = reach_point(base, centre, footprint, reach)
    assert (point is not None) == within_reach(d, footprint, reach)
    if point is None:
        assert d - footprint > reach
        return
    assert math.dist(base, point) <= reach + 1e-9  # the arm reaches it
    assert math.dist(centre, point) <= footprint + 1e-9  # it is on the deck
    # and no deck point within reach is nearer the centre
    assert math.dist(centre, point) == pytest.approx(max(d - reach, 0.0), abs=1e-9)


def test_hand_computed_reach_points() -> None:
    # the example site: the robot's centre 1.00 m from the Panda, footprint 0.35 m, reach 0.855 m
    assert reach_point((0.0, 0.0), (0.0, -1.0), 0.35, 0.855) == pytest.approx((0.0, -0.855))
    assert reach_point((1.0, 1.0), (1.6, 1.8), 0.35, 0.855) == pytest.approx((1.513, 1.684))
    assert reach_point((0.0, 0.0), (0.5, 0.5), 0.35, 0.855) == (0.5, 0.5)  # the centre: 0.71 m
    assert reach_point((0.0, 0.0), (0.0, 1.3), 0.35, 0.855) is None  # the deck 0.95 m away
    assert reach_point((0.0, 0.0), (3.0, 4.0), math.inf, 1.0) == pytest.approx((0.6, 0.8))


def test_within_reach_works_on_arrays_as_the_planner_calls_it() -> None:
    d = np.array([1.0, 1.2, 1.21, 0.0])
    assert within_reach(d, 0.35, 0.855).tolist() == [True, True, False, True]
