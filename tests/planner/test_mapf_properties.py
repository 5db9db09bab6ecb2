"""Property tests: prioritized plans on random small grids always pass the independent validator,
for point agents (MAPF) and for site robots with footprints and speeds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner.errors import MapfUnsolvedError, PlanInputError, PlanningError
from planner.footprint import inflate
from planner.mapf import solve_mapf
from planner.site import PlanOptions, RobotSpec
from planner.tasks import plan_site_robots
from planner.validate_plan import plan_conflicts
from tests.planner.crossing import RESOLUTION, crossing
from tests.planner.site_checks import site_conflicts


@st.composite
def instances(draw: st.DrawFn, max_agents: int = 6) -> tuple[np.ndarray, list, list, int]:
    rows = draw(st.integers(4, 9))
    cols = draw(st.integers(4, 9))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    free = rng.random((rows, cols)) > draw(st.sampled_from([0.0, 0.1, 0.2]))
    cells = [tuple(int(v) for v in c) for c in np.argwhere(free)]
    n = draw(st.integers(1, max_agents))
    if len(cells) < 2 * n:
        n = len(cells) // 2
    order = rng.permutation(len(cells))
    starts = [cells[i] for i in order[:n]]
    goals = [cells[i] for i in rng.permutation(order)[:n]]
    if len(set(goals)) < n:
        goals = [cells[i] for i in order[n : 2 * n]]
    conn = draw(st.sampled_from([4, 8]))
    return free, starts, goals, conn


def test_prioritized_plans_pass_the_validator() -> None:
    checked: list[int] = []

    @settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(instances())
    def prop(inst: tuple[np.ndarray, list, list, int]) -> None:
        free, starts, goals, conn = inst
        if not starts:
            return
        try:
            result = solve_mapf(free, starts, goals, connectivity=conn, time_limit=0.5)
        except MapfUnsolvedError:
            return  # unreachable goals or no order found: nothing to validate
        assert plan_conflicts(free, result.paths, connectivity=conn) == []
        for p, s, g in zip(result.paths, starts, goals, strict=True):
            assert p[0] == s and p[-1] == g
        checked.append(len(starts))

    prop()
    # most drawn instances must be solved and validated, or the property says little
    assert len(checked) >= 30, f"only {len(checked)} of 60 examples reached the validator"


def test_site_robots_with_footprints_pass_the_validator() -> None:
    checked: list[int] = []

    @settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(
        instances(max_agents=3),
        st.floats(0.0, 0.45),
        st.sampled_from([0.5, 1.0]),
        st.sampled_from([None, 1.0]),
        st.sampled_from(["sipp", "ticks"]),
    )
    def prop(
        inst: tuple[np.ndarray, list, list, int],
        radius_m: float,
        speed: float,
        accel: float | None,
        search: str,
    ) -> None:
        free, starts, goals, conn = inst
        if not starts:
            return
        robots = [
            RobotSpec(
                f"r{i}",
                s,
                goal=g,
                speed=speed if i % 2 else 1.0,
                radius_m=radius_m,
                acceleration=accel,
            )
            for i, (s, g) in enumerate(zip(starts, goals, strict=True))
        ]
        try:
            plan = plan_site_robots(
                free,
                robots,
                resolution=0.5,
                options=PlanOptions(connectivity=conn, time_limit=2.0, search=search),  # type: ignore[arg-type]
            )
        except PlanningError:
            return
        if search == "ticks":
            # the tick search keeps the separation at ticks and half ticks only (between them
            # its document can break it: tests/planner/test_sipp.py shows one)
            paths = [r.ticks for r in plan.robots]
            radii = [r.radius_cells for r in plan.robots]
            assert plan_conflicts(free, paths, radii=radii, connectivity=conn) == []
        else:
            # the plan document, at every instant
            assert site_conflicts(plan, free, 0.5, connectivity=conn) == []
        touches = inflate(~free, radius_m, 0.5)
        for r, s, g in zip(plan.robots, starts, goals, strict=True):
            assert r.cells[0] == s and r.cells[-1] == g
            assert r.times_s == sorted(r.times_s)
            # no footprint over a blocked cell, but where the robot was parked at the start
            assert all(not touches[c] or tuple(c) == s for c in r.cells)
        checked.append(len(robots))

    prop()
    assert len(checked) >= 10, f"only {len(checked)} of 30 examples reached the validator"


def test_robots_starting_too_close_for_their_footprints_are_named() -> None:
    free = np.ones((4, 4), dtype=bool)
    robots = [
        RobotSpec("a", (0, 0), goal=(3, 3), radius_m=0.3),
        RobotSpec("b", (0, 1), goal=(3, 0), radius_m=0.3),
    ]
    # 0.3 m + 0.3 m at 0.5 m cells: 1.2 cells needed, 1 cell apart
    with pytest.raises(PlanInputError, match=r"robots a and b: their start cells"):
        plan_site_robots(free, robots, resolution=0.5)
    robots[1] = RobotSpec("b", (1, 1), goal=(3, 0), radius_m=0.3)  # diagonal: 1.41 cells
    plan = plan_site_robots(free, robots, resolution=0.5)
    assert site_conflicts(plan, free, 0.5) == []


def test_a_wait_for_another_robot_names_it() -> None:
    # b must let a pass the centre cell first
    free, robots = crossing()
    plan = plan_site_robots(
        free, robots, resolution=RESOLUTION, options=PlanOptions(connectivity=4)
    )
    assert site_conflicts(plan, free, RESOLUTION, connectivity=4) == []
    waits = plan.plan("b").waits
    assert waits and all(w.robot == "a" and w.reason.startswith("robot a") for w in waits)
    assert plan.plan("a").waits == []


def test_parking_next_to_a_diagonal_move_counts_the_midpoint() -> None:
    # found by the property test: r2 parked at (2, 1) while r1 (planned before) later moves
    # (1, 1) -> (2, 2), whose midpoint is 0.71 cells from r2 with 1.0 cell needed
    free = np.ones((5, 4), dtype=bool)
    starts, goals = [(0, 1), (0, 0), (4, 1)], [(4, 1), (3, 2), (2, 1)]
    robots = [
        RobotSpec(f"r{i}", s, goal=g, speed=0.5 if i % 2 else 1.0, radius_m=0.25)
        for i, (s, g) in enumerate(zip(starts, goals, strict=True))
    ]
    plan = plan_site_robots(free, robots, resolution=0.5)
    assert site_conflicts(plan, free, 0.5) == []
