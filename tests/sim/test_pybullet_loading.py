"""The twin's loading scenario (DIRECT): the balanced load holds in a brisk turn where a naive
loader's stack on the outer side slides and tips off.

The scenario is the example file (amr2's stored geometry and limits, a tiler's kit of realistic
masses and sizes, a rubber-matted tray). The turn: 1.0 m/s (amr2's maximum speed) on a 0.4 m
radius, 2.5 rad/s, 2.5 m/s^2 (0.25 g) at the robot's centre, ramps at amr2's 1.0 m/s^2.
Thresholds: the balanced load moves less than 1 cm and tilts less than 2 degrees; the naive
stack on the outer side moves more than 10 cm and tilts more than 30 degrees (it falls off).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from sim.errors import SimulationError
from sim.loading import Item, LoadPlan, Tray, plan_balanced, plan_side_stacked
from sim.pybullet.loading import LoadRun, Manoeuvre, run_load

pytestmark = pytest.mark.sim

SCENARIO = Path(__file__).resolve().parents[2] / "examples" / "loading" / "tile_kit.json"


@pytest.fixture(scope="module")
def scenario() -> dict[str, Any]:
    doc: dict[str, Any] = json.loads(SCENARIO.read_text(encoding="utf-8"))
    return doc


def _items(doc: dict[str, Any]) -> list[Item]:
    return [
        Item(i["name"], i["mass_kg"], tuple(i["size_m"]), i.get("flippable", False), i["friction"])
        for i in doc["items"]
    ]


def _tray(doc: dict[str, Any]) -> Tray:
    t = doc["tray"]
    return Tray(t["length"], t["width"], t["friction"])


def _run(doc: dict[str, Any], plan: LoadPlan, **manoeuvre: Any) -> LoadRun:
    robot = doc["robot"]
    fields = {
        "speed": doc["manoeuvre"]["speed"],
        "radius": doc["manoeuvre"]["radius"],
        "max_acceleration": robot["max_acceleration"],
    } | manoeuvre
    return run_load(
        plan,
        manoeuvre=Manoeuvre(**fields),
        wheel_base=robot["wheel_base"],
        wheel_radius=robot["wheel_radius"],
        footprint_radius=robot["footprint_radius"],
        robot_mass=robot["mass_kg"],
    )


def test_the_scenario_is_within_the_robots_limits(scenario: dict[str, Any]) -> None:
    man = Manoeuvre(speed=scenario["manoeuvre"]["speed"], radius=scenario["manoeuvre"]["radius"])
    assert man.speed <= scenario["robot"]["max_speed"]
    assert man.lateral_acceleration == pytest.approx(2.5)
    total = sum(i.mass for i in _items(scenario))
    for item in _items(scenario):  # packed goods, not lead: 700 to 2500 kg/m^3
        assert 700 <= item.mass / math.prod(item.size) <= 2500, item.name
    assert total < 200  # amr2's payload


def test_the_balanced_load_holds_where_the_naive_stack_falls(scenario: dict[str, Any]) -> None:
    items, tray = _items(scenario), _tray(scenario)
    balanced = plan_balanced(items, tray)
    naive = plan_side_stacked(items, tray, max_height=0.6)
    assert balanced.offset < 0.02 < 0.1 < naive.offset
    assert naive.height > 0.4 > balanced.height  # stacked high on the right (-y)
    for left in (True, False):
        run = _run(scenario, balanced, left=left)
        assert run.max_shift_m < 0.01, run.shifts
        assert math.degrees(run.max_item_tilt_rad) < 2.0
        assert not run.tipped and not run.slid
    # a left turn puts the naive stack on the outer side: its top items slide and tip off
    run = _run(scenario, naive, left=True)
    assert run.max_shift_m > 0.10, run.shifts
    assert math.degrees(run.max_item_tilt_rad) > 30.0
    assert run.tipped and run.slid
    assert run.shifts["tile box 1"] < 0.01  # the bottom box, on the mat, stays


def test_the_naive_stack_holds_in_a_gentle_turn(scenario: dict[str, Any]) -> None:
    # 0.6 m/s on the same radius: 0.9 m/s^2, below every friction limit -- the fall above is the
    # turn's doing, not the stack's construction
    naive = plan_side_stacked(_items(scenario), _tray(scenario), max_height=0.6)
    run = _run(scenario, naive, speed=0.6, left=True)
    assert run.max_shift_m < 0.01 and not run.tipped and not run.slid


def test_a_standing_robot_moves_nothing(scenario: dict[str, Any]) -> None:
    plan = plan_balanced(_items(scenario), _tray(scenario))
    run = run_load(plan, manoeuvre=Manoeuvre(speed=0.0, settle_s=0.5))
    assert run.max_shift_m < 0.002 and run.max_tilt_rad < 0.01
    assert not run.tipped and not run.slid


def test_a_tray_larger_than_the_deck_is_refused() -> None:
    plan = plan_balanced([Item("pallet", 20, (0.5, 0.5, 0.1))], Tray(0.8, 0.8))
    with pytest.raises(SimulationError, match="does not fit the robot"):
        run_load(plan)
