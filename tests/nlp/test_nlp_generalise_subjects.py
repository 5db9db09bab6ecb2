"""What a condition is said of, in sentences written for these tests (none is from a gold,
blind or paraphrase set), with near misses: the place inside the subject of "is", a robot's own
parts, a material being worked, and shorthand people type."""

from __future__ import annotations

import pytest

from tests.nlp.sites import site_facts

R = "https://example.org/site/riverside#"


def _places(text: str, site: str = "riverside") -> set[str | None]:
    return {f.subject for f in site_facts(text, site) if f.category in ("terrain", "hazard")}


def _conditions(text: str) -> set[str]:
    return {
        (f.object or "").rsplit("#", 1)[-1]
        for f in site_facts(text)
        if f.category in ("terrain", "hazard")
    }


@pytest.mark.parametrize(
    ("text", "zone"),
    [
        ("the haul road is deep mud from the north strip down to the yard", "westPathway"),
        ("the far end of the haul road by the perimeter fence is all potholes", "westPathway"),
        # near miss: the condition is itself the subject, the place after it is where
        ("mud on the ramp by the south gate is ankle deep", "ramp"),
    ],
)
def test_the_place_a_condition_is_said_of_comes_first(text: str, zone: str) -> None:
    assert _places(text) == {R + zone}, _places(text)


@pytest.mark.parametrize(
    "text", ["glare straight into the cameras", "loose rebar lying about, one went under the tyre"]
)
def test_a_robots_own_parts_are_no_place(text: str) -> None:
    facts = [f for f in site_facts(text) if f.category in ("terrain", "hazard")]
    assert facts and {f.subject for f in facts} == {"urn:rec"}, facts


@pytest.mark.parametrize(
    ("text", "absent", "present"),
    [
        ("two lads torch-cutting rebar by the tower crane base", "Rebar", "HotWork"),
        ("the gang are unloading gravel at the drop zone", "Gravel", None),
        # near misses: material left on the ground is a ground condition
        ("someone has dropped rebar all over the east pathway", None, "Rebar"),
        ("loose rebar lying on the ramp", None, "Rebar"),
    ],
)
def test_a_material_being_worked_is_no_ground_condition(
    text: str, absent: str | None, present: str | None
) -> None:
    found = _conditions(text)
    assert absent is None or absent not in found, found
    assert present is None or present in found, found


@pytest.mark.parametrize(
    ("text", "condition"),
    [
        ("ppl everywhere round the skip", "WorkersPresent"),
        ("susp. load over the laydown yard, parked it up", "OverheadLoad"),
    ],
)
def test_shorthand_is_read_as_the_words(text: str, condition: str) -> None:
    assert condition in _conditions(text), _conditions(text)


def _avoided(text: str) -> set[str | None]:
    return {f.subject for f in site_facts(text) if f.category == "path_preference" and not f.value}


@pytest.mark.parametrize(
    ("text", "zone"),
    [
        ("fresh screed on the ramp, still soft - steer the bots clear of it", "ramp"),
        # the pronoun stands for the place of the sentence before
        ("black ice across the laydown yard. Route round it if you can.", "laydownYard"),
    ],
)
def test_an_order_to_go_round_it_avoids_the_place_named_before(text: str, zone: str) -> None:
    assert _avoided(text) == {R + zone}, _avoided(text)


def test_route_round_it_is_no_place_of_its_own() -> None:
    facts = site_facts("black ice across the laydown yard. Route round it if you can.")
    assert all(not f.place_unresolved for f in facts), facts
