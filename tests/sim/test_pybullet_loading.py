"""The twin's loading scenario measures what a manoeuvre does to the load."""

from __future__ import annotations

import pytest

from sim.errors import SimulationError
from sim.loading import Item, Tray, plan_balanced, plan_first_fit
from sim.pybullet.loading import Manoeuvre, run_load

pytestmark = pytest.mark.sim

ITEMS = [
    Item("tile stack", 40, (0.15, 0.15, 0.35)),
    Item("shingle stack", 35, (0.15, 0.15, 0.35)),
    Item("adhesive", 10, (0.15, 0.15, 0.2)),
    Item("grout", 6, (0.15, 0.1, 0.1)),
    Item("glass panel", 6, (0.3, 0.03, 0.2), flippable=True),
]
TRAY = Tray(0.49, 0.40)


def test_a_standing_robot_moves_nothing() -> None:
    plan = plan_balanced(ITEMS, TRAY)
    run = run_load(
        plan, manoeuvre=Manoeuvre(speed=0.0, yaw_rate=0.0, straight_s=0.5, turn_s=0.5, stop_s=0.5)
    )
    assert run.max_shift_m < 0.005 and run.max_tilt_rad < 0.01
    assert not run.tipped and not run.slid


def test_a_brisk_turn_moves_the_naive_load() -> None:
    naive = plan_first_fit(ITEMS, TRAY)
    balanced = plan_balanced(ITEMS, TRAY)
    assert balanced.offset < 0.01 < 0.1 < naive.offset
    run = run_load(naive, manoeuvre=Manoeuvre(speed=1.2, yaw_rate=3.0))
    assert run.slid and run.max_shift_m > 0.02
    assert run.sim_s == pytest.approx(7.0, abs=0.01)


def test_a_tray_larger_than_the_deck_is_refused() -> None:
    plan = plan_balanced([Item("pallet", 20, (0.5, 0.5, 0.1))], Tray(0.8, 0.8))
    with pytest.raises(SimulationError, match="does not fit the robot"):
        run_load(plan)
