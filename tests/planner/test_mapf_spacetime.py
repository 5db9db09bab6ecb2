"""Space-time A* with reservations and gates: hand-computed arrival times and waits."""

from __future__ import annotations

import numpy as np
import pytest

from planner.spacetime import (
    FOREVER,
    ReservationTable,
    SpaceTimeGrid,
    TickPath,
    move_ticks,
    search_leg,
)
from planner.validate_plan import plan_conflicts


def corridor(n: int = 6) -> SpaceTimeGrid:
    free = np.ones((1, n), dtype=bool)
    return SpaceTimeGrid(free, move_ticks(free, unit_diagonal=True))


def test_move_ticks_follow_speed_limits_and_diagonals() -> None:
    free = np.ones((3, 3), dtype=bool)
    limit = np.full((3, 3), np.inf)
    limit[1, 2] = 0.25
    # 0.5 m cells, 1 m/s, 0.25 s ticks: 2 ticks straight, ceil(2.83) = 3 diagonally
    ticks = move_ticks(free, speed=1.0, resolution=0.5, tick=0.25, speed_limit=limit)
    centre = 1 * 3 + 1
    assert ticks[centre, 0] == 2 and ticks[centre, 4] == 3
    assert ticks[centre, 3] == 8  # into the 0.25 m/s cell: 0.5 / 0.25 / 0.25
    assert ticks[0, 0] == 0  # off the map
    blocked = free.copy()
    blocked[0, 1] = False
    assert move_ticks(blocked)[centre, 4] == 0  # no corner cutting
    assert move_ticks(blocked, corner_cutting=True)[centre, 4] > 0


def test_a_gate_makes_the_robot_wait_until_it_opens() -> None:
    grid = corridor()
    table = ReservationTable(6, 40)
    group = np.full(6, -1, dtype=np.int32)
    group[3:] = 0
    opened = np.zeros((1, 40), dtype=np.uint8)
    opened[0, 10:] = 1
    path = search_leg(
        grid, table, agent=0, start=(0, 0), goal=(0, 5), gate_group=group, gate_open=opened
    )
    assert path is not None
    # at cell 2 by tick 2 at the latest, into cell 3 at tick 10, at the goal at tick 12
    assert int(path.times[-1]) == 12
    cells = path.positions(40).tolist()
    assert cells[10] == 3 and cells[9] == 2


def test_reservations_force_a_wait_and_parking_blocks_the_goal() -> None:
    free = np.ones((3, 3), dtype=bool)
    grid = SpaceTimeGrid(free, move_ticks(free, connectivity=4))
    table = ReservationTable(9, 30)
    # agent 0 crosses the middle row left to right and parks at (1, 2)
    first = search_leg(grid, table, agent=0, start=(1, 0), goal=(1, 2))
    assert first is not None and int(first.times[-1]) == 2
    table.reserve(0, first)
    second = search_leg(grid, table, agent=1, start=(0, 1), goal=(2, 1))
    assert second is not None
    p0 = first.positions(30, until=10).tolist()
    p1 = second.positions(30, until=10).tolist()
    paths = [[divmod(c, 3) for c in p0], [divmod(c, 3) for c in p1]]
    assert plan_conflicts(free, paths, connectivity=4) == []
    # (1, 1) is taken at tick 1: wait one tick at (0, 1), follow agent 0 into (1, 1) at tick 2
    # (it leaves as agent 1 enters: allowed), then (2, 1) at tick 3
    assert p1[:4] == [1, 1, 4, 7]
    # nobody can end on agent 0's parking cell
    assert search_leg(grid, table, agent=1, start=(0, 2), goal=(1, 2)) is None


def test_dwell_needs_the_goal_free_for_the_whole_stay() -> None:
    grid = corridor(4)
    table = ReservationTable(4, 30)
    other = TickPath(np.array([3, 2, 3], dtype=np.int32), np.array([0, 6, 7], dtype=np.int32))
    table.reserve(5, other, park=True)  # visits cell 2 at tick 6 only
    quick = search_leg(grid, table, agent=0, start=(0, 0), goal=(0, 2), dwell=0)
    assert quick is not None and int(quick.times[-1]) == 2
    stay = search_leg(grid, table, agent=0, start=(0, 0), goal=(0, 2), dwell=5)
    assert stay is not None
    assert int(stay.times[-1]) + 5 < 6 or int(stay.times[-1]) > 6


@pytest.mark.parametrize("radius", [0.0, 0.7])
def test_footprints_keep_robots_apart(radius: float) -> None:
    free = np.ones((3, 6), dtype=bool)
    grid = SpaceTimeGrid(free, move_ticks(free))
    table = ReservationTable(18, 60)
    a = search_leg(grid, table, agent=0, start=(0, 0), goal=(2, 5), radius=radius)
    assert a is not None
    table.reserve(0, a, radius=radius)
    b = search_leg(grid, table, agent=1, start=(2, 0), goal=(0, 5), radius=radius, dwell=FOREVER)
    assert b is not None
    pa = [divmod(c, 6) for c in a.positions(60, until=40).tolist()]
    pb = [divmod(c, 6) for c in b.positions(60, until=40).tolist()]
    assert plan_conflicts(free, [pa, pb], radii=[radius, radius]) == []
    if radius > 0:
        # the same plan checked as point robots passes too, but with a wider footprint it fails
        assert plan_conflicts(free, [pa, pb], radii=[1.5, 1.5]) != []
