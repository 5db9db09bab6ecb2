"""Words written short: a compass point as its letter ("W lane"), shorthand ("mkt", "conc"),
a clearance without a unit ("keep 2 off"), lengths in yards."""

from __future__ import annotations

import pytest

from nlp.quantities import find_quantities
from tests.nlp.sites import site_facts

SITE = "https://example.org/site/riverside#"


def _facts(text: str) -> list[tuple[str, str | None, object, str | None]]:
    return [(f.category, f.object_name, f.value, f.subject) for f in site_facts(text)]


@pytest.mark.parametrize(
    ("text", "zone"),
    [
        ("W lane all mud after the rain", "westPathway"),
        ("mud at the s end of the e lane", "eastPathway"),
        ("snow cleared off E. lane", "eastPathway"),
    ],
)
def test_a_compass_letter_before_a_way_is_the_compass_point(text: str, zone: str) -> None:
    assert [f[3] for f in _facts(text) if f[0] == "terrain"] == [SITE + zone]


def test_a_letter_after_an_apostrophe_is_no_compass_point() -> None:
    # "amr2's lane": the s is the possessive, not "south"
    assert all("south" not in (f[3] or "") for f in _facts("amr2's lane is muddy"))


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("keep 2 off the brick stack", 2.0),
        ("stay 3 away from the skip", 3.0),
        ("keep 5 yards off the skip", 4.572),
    ],
)
def test_a_clearance_without_a_unit_is_in_metres(text: str, value: float) -> None:
    margins = [f[2] for f in _facts(text) if f[0] == "safety_margin"]
    assert margins == [pytest.approx(value)]


def test_a_number_past_ten_is_no_unitless_clearance() -> None:
    assert not [f for f in _facts("keep 20 off the skip") if f[0] == "safety_margin"]


def test_yards_are_a_length_and_a_yard_is_a_place() -> None:
    assert [(q.si_value, q.kind) for q in find_quantities("can't see past 20 yards")] == [
        (pytest.approx(18.288), "length")
    ]
    assert find_quantities("mud in a yard by the gate") == []
    # a distance is no place the fog is at
    assert [f[3] for f in _facts("fog, can't see past ten yards")] == ["urn:rec"]


def test_shorthand_for_concrete_is_written_out() -> None:
    assert ("terrain", "WetConcrete", None, SITE + "workspace") in _facts(
        "fresh conc in the workspace"
    )
