"""The continuous-time separation check of plan documents (planner.validate_plan): exact between
waypoints, so two robots crossing mid-segment are caught although every waypoint is apart."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.grid import Cell, GridFrame
from kg.trajectory import RobotParams
from planner.plan import MapRef, Plan, TimedPath, Wait
from planner.validate_plan import StaticBody, robot_waypoints, separation_conflicts

FRAME = GridFrame(rows=40, cols=40, resolution=0.5)


def _path(
    rid: str, cells: list[tuple[int, int]], times: list[float], radius: float, **kw: object
) -> TimedPath:
    return TimedPath(
        robot=rid,
        params=RobotParams(id=rid, footprint_radius=radius),
        cells=tuple(Cell(*c) for c in cells),
        times=tuple(times),
        **kw,  # type: ignore[arg-type]
    )


def _plan(*paths: TimedPath) -> Plan:
    return Plan(
        map=MapRef(),
        frame=FRAME,
        robots=paths,
        makespan=max(p.times[-1] for p in paths),
        sum_of_costs=sum(p.times[-1] for p in paths),
    )


def _dense_min(plan: Plan, i: int, j: int, samples: int = 20001) -> float:
    ti, pi = robot_waypoints(plan.robots[i])
    tj, pj = robot_waypoints(plan.robots[j])
    t = np.linspace(0.0, max(ti[-1], tj[-1]) + 1.0, samples)
    a = np.stack([np.interp(t, ti, pi[:, 0]), np.interp(t, ti, pi[:, 1])], axis=1)
    b = np.stack([np.interp(t, tj, pj[:, 0]), np.interp(t, tj, pj[:, 1])], axis=1)
    return float(np.min(np.hypot(*(a - b).T))) * FRAME.resolution


def test_a_swap_between_two_waypoints_is_caught() -> None:
    # at both waypoint times the robots are one cell (0.5 m) apart, their radii need 0.4 m; in
    # the middle of the move they pass through each other
    a = _path("a", [(5, 5), (5, 6)], [0.0, 1.0], 0.2)
    b = _path("b", [(5, 6), (5, 5)], [0.0, 1.0], 0.2)
    found = separation_conflicts(_plan(a, b))
    assert len(found) == 1
    assert found[0].kind == "separation" and found[0].robots == (0, 1)
    assert found[0].tick == 0.5


def test_a_wait_keeps_the_robot_at_its_cell() -> None:
    # b stands at (5, 6) until 4 s (a listed wait), then moves; a passes (5, 6)'s neighbour at 2 s
    a = _path("a", [(4, 5), (4, 6), (4, 7)], [0.0, 2.0, 4.0], 0.2)
    b_wait = _path(
        "b",
        [(5, 6), (5, 7)],
        [0.0, 5.0],
        0.2,
        waits=(Wait(at=(5, 6), start=0.0, end=4.0),),
    )
    # 1 cell = 0.5 m apart at 2 s: fine; but with a 0.3 m margin they are too close
    assert separation_conflicts(_plan(a, b_wait)) == []
    assert separation_conflicts(_plan(a, b_wait), margin_m=0.2)[0].tick == 2.0
    # without the wait b would be on its way at 2 s (0.4 of a cell further): still apart
    assert robot_waypoints(b_wait)[0].tolist() == [0.0, 4.0, 5.0]


def test_a_static_body_counts() -> None:
    a = _path("a", [(5, 5), (5, 6), (5, 7)], [0.0, 1.0, 2.0], 0.2)
    assert separation_conflicts(_plan(a), static=[StaticBody("arm", (6, 6), 0.2)]) == []
    hit = separation_conflicts(_plan(a), static=[StaticBody("arm", (6, 6), 0.35)])
    assert hit and hit[0].robots == (0, 1) and hit[0].tick == 1.0


@settings(max_examples=150, deadline=None)
@given(
    da=st.floats(0.3, 3.0),
    db=st.floats(0.3, 3.0),
    offset=st.floats(-4.0, 4.0),
    ra=st.floats(0.05, 0.4),
    rb=st.floats(0.05, 0.4),
    col=st.integers(2, 8),
)
def test_crossing_robots_agree_with_dense_sampling(
    da: float, db: float, offset: float, ra: float, rb: float, col: int
) -> None:
    # a drives along row 5 (one cell every da s), b along column ``col`` (every db s, starting
    # ``offset`` s later): they cross at (5, col), at an instant that is rarely a waypoint
    a = _path("a", [(5, c) for c in range(11)], [k * da for k in range(11)], ra)
    t0 = max(offset, 0.0)
    b = _path("b", [(r, col) for r in range(11)], [t0 + k * db for k in range(11)], rb)
    plan = _plan(a, b)
    found = separation_conflicts(plan)
    closest = _dense_min(plan, 0, 1)
    sep = ra + rb
    if closest < sep - 1e-3:
        assert found, f"closest approach {closest:.3f} m < {sep:.3f} m not reported"
    if not found:
        assert closest >= sep - 1e-3
    # and the waypoint times alone are not enough: distance at the waypoints of either robot
    stamps = sorted(set(a.times) | set(b.times))
    ta, pa = robot_waypoints(a)
    tb, pb = robot_waypoints(b)
    at_stamps = min(
        math.dist(
            (np.interp(t, ta, pa[:, 0]), np.interp(t, ta, pa[:, 1])),
            (np.interp(t, tb, pb[:, 0]), np.interp(t, tb, pb[:, 1])),
        )
        for t in stamps
    )
    if found and at_stamps * FRAME.resolution >= sep:
        # a violation strictly between samples: what a check at the waypoints misses
        assert stamps[0] < found[0].tick < stamps[-1]
