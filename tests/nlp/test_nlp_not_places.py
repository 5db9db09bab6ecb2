"""Words that name no place though they stand where places do, and a way's state that makes its
words a place, in sentences written for these tests (none is from a gold, blind or paraphrase
set), with near misses."""

from __future__ import annotations

import pytest

from tests.nlp.sites import site_facts, subject_names


@pytest.mark.parametrize(
    ("text", "place"),
    [
        # events, times, people and ways of going
        ("delivery booked for 3pm at the north gate", "northGate"),
        ("got to get a permit off the site manager before using the west pathway", "westPathway"),
    ],
)
def test_an_event_a_time_or_people_is_no_place(text: str, place: str) -> None:
    found = subject_names(text)
    assert place in found, found
    assert not any(
        s.startswith(("delivery", "inspection", "site-manager", "normal")) for s in found
    )


def test_a_letter_alone_is_no_place() -> None:
    assert "e" not in subject_names("E-stop on amr1 keeps sticking, reported it to the vendor")


def test_a_way_said_clear_or_quicker_is_a_place() -> None:
    # "the back track is clear": a way no zone is known for, kept as a place of its own
    prefs = {
        (str(f.subject).rsplit("/", 1)[-1], f.value)
        for f in site_facts("the back track is clear, take it to get to the workspace")
        if f.category == "path_preference"
    }
    assert prefs == {("back-track", True)}, prefs


@pytest.mark.parametrize(
    "text",
    [
        # what is seen, or where the haze comes from, is not where it is
        "fog so thick you can't see the skip from here",
        "mist coming off the river, can barely see a thing",
        "glare off the glazing, can't see",
    ],
)
def test_a_thing_seen_or_a_source_is_not_where_poor_sight_is(text: str) -> None:
    seen = {
        str(f.subject).rsplit("/", 1)[-1]
        for f in site_facts(text)
        if str(f.object).rsplit("#", 1)[-1] == "LimitedVisibility"
    }
    assert seen and not seen & {"riverside#wasteSkip", "river", "glazing"}, seen


def test_one_word_said_to_be_in_a_condition_is_a_place() -> None:
    # near misses: a sensor or a machine said to be so is no place
    assert "slipway" in subject_names("slipway is slimy")
    assert "gps" not in subject_names("gps is rubbish here")
    assert "tide" not in subject_names("weed on the west pathway, slippery at high tide")
