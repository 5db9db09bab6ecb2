"""A sentence telling only what is planned, beside sentences stating facts, is a note of its
own (sentences written for these tests; none is from a gold, blind or paraphrase set)."""

from __future__ import annotations

from tests.nlp.sites import site_facts


def _notes(text: str) -> list[str]:
    return [str(f.subject).rsplit("#", 1)[-1] for f in site_facts(text) if f.category == "other"]


def test_a_plan_beside_a_condition_is_a_note_of_the_place_just_named() -> None:
    text = "potholes all along the west pathway. resurfacing booked for friday"
    facts = site_facts(text)
    assert any(f.category == "terrain" for f in facts), facts
    assert _notes(text) == ["westPathway"]


def test_a_plan_naming_its_place_is_a_note_of_that_place() -> None:
    assert _notes("ice on the ramp. skip swap at the laydown yard scheduled for 2pm") == [
        "laydownYard"
    ]


def test_a_plan_after_two_places_names_none_of_them() -> None:
    # which of the two the plan is for is not said: the record's own place
    assert _notes("mud on the ramp and on the east pathway. sweeper booked for monday") == [
        "urn:rec"
    ]


def test_no_plan_no_extra_note() -> None:
    assert _notes("potholes all along the west pathway. take it slow") == []
