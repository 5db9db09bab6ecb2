"""A place named only by a part ("the west side", "the office door", "its legs") is that part of
a place the note names, and a place said to have a condition ("the tool store has mud") is a
place, in sentences written for these tests (none is from a gold, blind or paraphrase set), with
near misses."""

from __future__ import annotations

import pytest

from tests.nlp.sites import site_facts, subject_names


def _subjects(text: str, site: str = "riverside") -> set[str]:
    return subject_names(text, site, notes=False)


@pytest.mark.parametrize(
    ("text", "site", "place"),
    [
        # the part of the place the sentence names first
        ("laydown yard: puddles on the far side", "riverside", "laydownYard"),
        ("block A, loose cables across the doorway", "riverside", "blockA"),
        (
            "the west pathway is a state, puddle halfway down by the cabin door",
            "riverside",
            "westPathway",
        ),
        # or after it
        ("icy near the top end, west pathway", "riverside", "westPathway"),
        (
            "fresh concrete at the entrance to the drop zone, don't drive on it",
            "riverside",
            "dropZone",
        ),
        # or in the note's one place
        ("Laydown yard is busy today. Mud on the north side, go slow.", "riverside", "laydownYard"),
        # a part people name alone
        ("customs lane: keep 40 cm off the kerb", "harbour", "customsLane"),
        ("berth 5, ice on the steps, go slow", "harbour", "berth5"),
        # a machine's part is the machine's
        ("gantry crane over quay 3, stay 3 m off the legs", "harbour", "gantry"),
    ],
)
def test_a_part_is_of_the_place_named(text: str, site: str, place: str) -> None:
    found = _subjects(text, site)
    assert found == {place}, found


def test_a_machines_part_is_the_machines_when_named_at_work() -> None:
    # the crane works over berth 5; the margin is from its legs
    facts = site_facts("the gantry's working berth 5, keep 2 m from its legs", "harbour", "bot3")
    margins = {str(f.subject).rsplit("#", 1)[-1] for f in facts if f.category == "safety_margin"}
    assert margins == {"gantry"}, margins


@pytest.mark.parametrize(
    ("text", "site", "part"),
    [
        # no place named: the part stays a place of its own words, not the robot's cell
        ("puddles on the far side, slow down", "riverside", "far-side"),
        # the whole after "of" is not known: not some other place of the sentence
        ("quay 3: stay 1 m off the legs of the lighting tower", "harbour", "legs"),
    ],
)
def test_a_part_of_no_named_place_stays_its_own(text: str, site: str, part: str) -> None:
    found = _subjects(text, site)
    assert found == {part}, found


@pytest.mark.parametrize(
    ("text", "place"),
    [
        ("the tool store has mud at the back, go slow", "tool-store"),
        ("the workshop has puddles out front", "workshop"),
        ("the yard has potholes", "laydownYard"),
    ],
)
def test_a_place_said_to_have_a_condition_is_a_place(text: str, place: str) -> None:
    assert _subjects(text) == {place}


def test_people_or_robots_having_a_condition_are_no_place() -> None:
    # "amr1 has mud on its wheels": the robot, not a place called "amr1"
    found = _subjects("amr1 has mud on its wheels")
    assert not any(s.startswith("amr1") for s in found), found
