"""The weight-balanced placement planner (pure): every item placed, inside the tray, no overlap,
the centre of mass over the centre; never worse than the naive first fit."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ontology.errors import InputError
from sim.loading import Item, LoadPlan, Tray, plan_balanced, plan_first_fit, plan_side_stacked

TRAY = Tray(0.6, 0.45)


def _valid(plan: LoadPlan, items: list[Item]) -> None:
    assert sorted(p.item.name for p in plan.placements) == sorted(i.name for i in items)
    for p in plan.placements:
        assert abs(p.x) + p.size[0] / 2 <= plan.tray.length / 2 + 1e-9
        assert abs(p.y) + p.size[1] / 2 <= plan.tray.width / 2 + 1e-9
        assert sorted(p.size) == sorted(p.item.size)
        assert p.flipped or p.size[2] == p.item.size[2]
        assert p.size[2] <= p.item.size[2]  # laid down, never stood up
    for a, b in itertools.combinations(plan.placements, 2):
        apart_x = abs(a.x - b.x) >= (a.size[0] + b.size[0]) / 2 - 1e-9
        apart_y = abs(a.y - b.y) >= (a.size[1] + b.size[1]) / 2 - 1e-9
        assert apart_x or apart_y, (a.item.name, b.item.name)


def test_two_equal_items_balance_exactly() -> None:
    items = [Item("a", 10, (0.2, 0.2, 0.1)), Item("b", 10, (0.2, 0.2, 0.1))]
    plan = plan_balanced(items, Tray(0.6, 0.4))
    _valid(plan, items)
    assert plan.offset == pytest.approx(0.0, abs=1e-9)
    # equal masses: mirror images about the centre
    a, b = plan.placements
    assert (a.x, a.y) == pytest.approx((-b.x, -b.y))


def test_a_heavy_and_a_light_item_sit_at_inverse_distances() -> None:
    # 30 kg and 10 kg: the COM is at the centre when the light one is three times as far out
    items = [Item("heavy", 30, (0.1, 0.1, 0.1)), Item("light", 10, (0.1, 0.1, 0.1))]
    plan = plan_balanced(items, Tray(0.6, 0.2))
    by = {p.item.name: p for p in plan.placements}
    assert plan.offset < 0.003
    assert abs(by["light"].x) == pytest.approx(3 * abs(by["heavy"].x), abs=0.01)


def test_a_flippable_panel_is_laid_down() -> None:
    panel = Item("glass", 8, (0.3, 0.03, 0.2), flippable=True)
    plan = plan_balanced([panel], Tray(0.4, 0.4))
    (p,) = plan.placements
    assert p.flipped and p.size[2] == pytest.approx(0.03)
    upright = plan_balanced([Item("glass", 8, (0.3, 0.03, 0.2))], Tray(0.4, 0.4))
    assert upright.placements[0].size[2] == pytest.approx(0.2)


def test_too_much_for_the_tray_names_the_item() -> None:
    items = [
        Item("a", 5, (0.3, 0.3, 0.1)),
        Item("b", 5, (0.3, 0.3, 0.1)),
        Item("c", 1, (0.3, 0.3, 0.1)),
    ]
    with pytest.raises(InputError, match="does not fit"):
        plan_balanced(items, Tray(0.6, 0.3))


_item = st.builds(
    Item,
    name=st.text("abcdefgh", min_size=3, max_size=3),
    mass=st.floats(1.0, 50.0),
    size=st.tuples(st.floats(0.05, 0.2), st.floats(0.05, 0.2), st.floats(0.05, 0.3)),
    flippable=st.booleans(),
)


@settings(max_examples=40, deadline=None)
@given(st.lists(_item, min_size=1, max_size=5, unique_by=lambda i: i.name))
def test_balanced_is_valid_and_never_worse_than_first_fit(items: list[Item]) -> None:
    try:
        naive = plan_first_fit(items, TRAY, step=0.02)
    except InputError:
        return  # first fit does not find room: nothing to compare with
    plan = plan_balanced(items, TRAY, step=0.02)
    _valid(plan, items)
    _valid(naive, items)
    assert plan.offset <= naive.offset + 0.002


def _supported(plan: LoadPlan) -> None:
    """Every stacked item stands wholly on the top face of one item; no two intersect."""
    for p in plan.placements:
        assert p.top <= 0.6 + 1e-9
        if p.base == 0:
            continue
        below = [
            q
            for q in plan.placements
            if abs(q.top - p.base) < 1e-9
            and abs(q.x - p.x) + p.size[0] / 2 <= q.size[0] / 2 + 1e-9
            and abs(q.y - p.y) + p.size[1] / 2 <= q.size[1] / 2 + 1e-9
        ]
        assert below, p.item.name
    for a, b in itertools.combinations(plan.placements, 2):
        apart_x = abs(a.x - b.x) >= (a.size[0] + b.size[0]) / 2 - 1e-9
        apart_y = abs(a.y - b.y) >= (a.size[1] + b.size[1]) / 2 - 1e-9
        apart_z = a.top <= b.base + 1e-9 or b.top <= a.base + 1e-9
        assert apart_x or apart_y or apart_z, (a.item.name, b.item.name)


def test_the_side_loader_stacks_on_the_right() -> None:
    boxes = [Item(f"box {k}", 10, (0.2, 0.2, 0.15)) for k in range(3)]
    plan = plan_side_stacked(boxes, TRAY, max_height=0.6)
    _supported(plan)
    # one column at the front right corner: heaviest-first deliveries end up high on one side
    assert {(round(p.x, 3), round(p.y, 3)) for p in plan.placements} == {(0.2, -0.125)}
    assert [p.base for p in plan.placements] == pytest.approx([0.0, 0.15, 0.3])
    assert plan.offset > 0.2 and plan_balanced(boxes, TRAY).offset < plan.offset


def test_the_side_loader_moves_on_when_the_stack_is_full() -> None:
    boxes = [Item(f"box {k}", 10, (0.2, 0.2, 0.15)) for k in range(3)]
    plan = plan_side_stacked(boxes, TRAY, max_height=0.35)
    _supported(plan)
    assert [p.base for p in plan.placements] == pytest.approx([0.0, 0.15, 0.0])
    assert plan.placements[2].y == pytest.approx(-0.125)  # still the right-hand side, behind


@settings(max_examples=30, deadline=None)
@given(st.lists(_item, min_size=1, max_size=5, unique_by=lambda i: i.name))
def test_side_stacked_loads_are_supported(items: list[Item]) -> None:
    try:
        plan = plan_side_stacked(items, TRAY, max_height=0.6, step=0.02)
    except InputError:
        return
    _supported(plan)
    assert sorted(p.item.name for p in plan.placements) == sorted(i.name for i in items)
