"""The independent validator finds each kind of conflict (so tests built on it can fail)."""

from __future__ import annotations

import numpy as np
import pytest

from planner.validate_plan import plan_conflicts, timed_to_ticks

FREE = np.ones((5, 5), dtype=bool)


def kinds(paths, **kw):  # type: ignore[no-untyped-def]
    return {
        c.kind for c in plan_conflicts(FREE if "grid" not in kw else kw.pop("grid"), paths, **kw)
    }


def test_a_valid_plan_has_no_conflicts() -> None:
    # following in a line and parallel diagonal moves are allowed
    assert kinds([[(0, 0), (0, 1), (0, 2)], [(0, 1), (0, 2), (0, 3)]]) == set()
    assert kinds([[(0, 0), (1, 1)], [(0, 1), (1, 2)]]) == set()


@pytest.mark.parametrize(
    ("paths", "kind"),
    [
        ([[(0, 0), (0, 1)], [(0, 2), (0, 1)]], "vertex"),
        ([[(0, 0), (0, 1)], [(0, 1), (0, 0)]], "swap"),
        ([[(0, 0), (1, 1)], [(0, 1), (1, 0)]], "crossing"),
        ([[(0, 0), (1, 1)], [(1, 0), (0, 1)]], "crossing"),
        ([[(0, 0), (0, 2)]], "jump"),
        ([[(4, 4)], [(1, 1), (2, 2), (3, 3), (4, 4)]], "vertex"),  # the first stays at its goal
    ],
)
def test_each_conflict_kind_is_found(paths: list[list[tuple[int, int]]], kind: str) -> None:
    assert kind in kinds(paths)


def test_blocked_cells_and_cut_corners() -> None:
    grid = FREE.copy()
    grid[0, 1] = False
    assert "blocked" in kinds([[(0, 0), (0, 1)]], grid=grid)
    assert "corner" in kinds([[(0, 0), (1, 1)]], grid=grid)
    assert kinds([[(0, 0), (1, 1)]], grid=grid, corner_cutting=True) == set()
    assert "jump" in kinds([[(0, 0), (1, 1)]], connectivity=4)


def test_radius_at_ticks_and_half_ticks() -> None:
    # side by side, 1 cell apart: fine for point robots, too close for 0.6 + 0.6 cells
    side = [[(0, 0), (0, 0)], [(1, 0), (1, 0)]]
    assert kinds(side) == set()
    assert kinds(side, radii=[0.6, 0.6]) == {"radius"}
    assert kinds(side, radii=[0.5, 0.5]) == set()
    # a diagonal move into a cell the other leaves sideways: the midpoints are 0.5 apart
    cut = [[(0, 0), (1, 1)], [(1, 1), (0, 1)]]
    assert kinds(cut) == set()
    assert {c.tick for c in plan_conflicts(FREE, cut, radii=[0.3, 0.3])} == {0.5}


def test_timed_paths_expand_to_ticks() -> None:
    assert timed_to_ticks([(0, 0), (0, 1), (0, 2)], [0, 2, 3]) == [(0, 0), (0, 0), (0, 1), (0, 2)]
