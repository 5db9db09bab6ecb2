"""Collisions: overlapping footprints, footprints over blocked cells and merged physics contacts,
against hand-computed overlaps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kg.grid import Cell, GridFrame
from sim.backend import ContactEvent
from sim.monitor.collisions import (
    Collision,
    collisions_between_robots,
    collisions_with_cells,
    from_contacts,
)

FRAME = GridFrame(rows=3, cols=3, resolution=1.0)


def test_two_discs_overlap_by_the_radii_sum_minus_their_distance() -> None:
    # radii 0.3 + 0.4 = 0.7 m: overlaps of 0.1 and 0.2 m at t = 1, 2; touching (0.7 m) is none;
    # a second stretch at t = 4 with 0.7 - 0.3 = 0.4 m
    t = np.arange(6, dtype=np.float64)
    d = np.array([2.0, 0.6, 0.5, 0.7, 0.3, 2.0])
    first, second = collisions_between_robots(t, {("a", "b"): d}, {"a": 0.3, "b": 0.4})
    assert (first.kind, first.robots) == ("robots", ("a", "b"))
    assert (first.start, first.end) == (1.0, 2.0)
    assert first.overlap_m == pytest.approx(0.2)
    assert first.min_distance_m == pytest.approx(0.5)
    assert (second.start, second.end) == (4.0, 4.0)
    assert second.overlap_m == pytest.approx(0.4)
    assert first.to_dict() == {
        "kind": "robots",
        "robots": ["a", "b"],
        "t": 1.0,
        "end": 2.0,
        "overlap_m": 0.2,
        "min_distance_m": 0.5,
    }
    # apart the whole time: nothing
    assert collisions_between_robots(t, {("a", "b"): d + 1.0}, {"a": 0.3, "b": 0.4}) == []


def test_a_disc_over_a_blocked_cell() -> None:
    # cell (1, 1) is the square x in [1, 2], y in [1, 2] (3 rows, 1 m cells, origin 0, 0)
    blocked = np.zeros(FRAME.shape, dtype=bool)
    blocked[1, 1] = True
    t = np.arange(5, dtype=np.float64)
    xy = np.array(
        [
            [0.5, 1.5],  # 0.5 m from the square: clear of it with r = 0.3
            [0.8, 1.5],  # 0.2 m from its west side: 0.1 m overlap
            [1.5, 1.5],  # over its centre: the whole radius
            [0.5, 1.5],
            [0.8, 0.8],  # 0.2 * sqrt(2) m from its lower-left corner
        ]
    )
    side, corner = collisions_with_cells("a", t, xy, 0.3, FRAME, blocked)
    assert (side.kind, side.robots, side.cell) == ("cell", ("a",), Cell(1, 1))
    assert (side.start, side.end) == (1.0, 2.0)
    assert side.overlap_m == pytest.approx(0.3)
    assert corner.start == corner.end == 4.0
    assert corner.overlap_m == pytest.approx(0.3 - 0.2 * math.sqrt(2))
    assert side.to_dict()["cell"] == [1, 1]
    # a point robot only touches a cell it is in
    assert collisions_with_cells("a", t[:2], xy[:2], 0.0, FRAME, blocked) == []


def test_contacts_merge_into_stretches_per_pair() -> None:
    contacts = [
        ContactEvent(0.0, "a", "b", 0.01),
        ContactEvent(0.1, "b", "a", 0.03),  # the same pair, named the other way round
        ContactEvent(0.2, "a", "b", 0.02),
        ContactEvent(0.5, "a", "obstacle", 0.1),
        ContactEvent(1.0, "a", "b", 0.05),  # 0.8 s after the last: a new stretch
    ]
    merged = from_contacts(contacts, gap_s=0.2)
    assert merged == [
        Collision("contact", ("a", "b"), 0.0, 0.2, 0.03),
        Collision("contact", ("a", "obstacle"), 0.5, 0.5, 0.1),
        Collision("contact", ("a", "b"), 1.0, 1.0, 0.05),
    ]
    assert from_contacts([]) == []
    # with a wider gap the two (a, b) stretches are one
    wide = from_contacts(contacts, gap_s=1.0)
    assert [(c.robots, c.start, c.end, c.overlap_m) for c in wide] == [
        (("a", "b"), 0.0, 1.0, 0.05),
        (("a", "obstacle"), 0.5, 0.5, 0.1),
    ]
