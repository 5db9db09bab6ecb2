"""Rules lifted, plans beside what is, manners that name no place, equipment offline."""

from __future__ import annotations

import pytest

from nlp.facts import Fact
from tests.nlp.sites import site_facts

RIVERSIDE = "https://example.org/site/riverside#"
HARBOUR = "https://example.org/site/harbour#"


def _keep_out(facts: list[Fact]) -> list[tuple[bool, str | None]]:
    return [(f.polarity, f.subject) for f in facts if f.predicate.endswith("#keepOut")]


@pytest.mark.parametrize(
    ("text", "held"),
    [
        ("Keep-out on berth 5 is lifted, robots may enter again.", False),
        ("the no entry on quay 3 has been removed", False),
        ("keep out of quay 3 till the ban is lifted", True),
    ],
)
def test_a_keep_out_lifted_ends_it_and_one_until_then_holds(text: str, held: bool) -> None:
    facts = _keep_out(site_facts(text, "harbour", "bot3"))
    assert [p for p, _ in facts] == [held]


def test_a_plan_in_one_sentence_leaves_what_another_states() -> None:
    # the plan is a note of its own, about the place the sentence before named
    facts = site_facts("haul road rutted to bits by the dumpers. grader booked thursday")
    assert [(f.category, f.object_name, f.subject) for f in facts] == [
        ("terrain", "UnevenGround", RIVERSIDE + "westPathway"),
        ("other", None, RIVERSIDE + "westPathway"),
    ]


def test_a_plan_alone_is_a_note() -> None:
    facts = site_facts("concrete pour booked for the workspace tomorrow")
    assert [(f.category, f.subject) for f in facts] == [("other", RIVERSIDE + "workspace")]


def test_how_to_drive_a_place_is_no_choice_of_it() -> None:
    facts = site_facts("take the ramp at 0.35, surface is slick after the shower")
    assert "path_preference" not in {f.category for f in facts}
    assert ("speed_limit", RIVERSIDE + "ramp") in {(f.category, f.subject) for f in facts}


@pytest.mark.parametrize(
    "text",
    [
        "Lots of blokes in the laydown yard unloading by hand, keep 2m off them",
        "blind corner at the brick stack, knocked amr2 back to a crawl past there",
    ],
)
def test_a_manner_or_a_speed_is_no_place(text: str) -> None:
    assert all(not f.place_unresolved for f in site_facts(text))


def test_equipment_offline_is_a_note_beside_the_facts() -> None:
    facts = site_facts(
        "Weighbridge offline, trucks queueing back along pier road.", "harbour", "bot3"
    )
    assert {f.category for f in facts} == {"hazard", "other"}


def test_a_sentence_naming_no_place_goes_on_about_the_one_before() -> None:
    facts = site_facts(
        "The gantry crane is moving boxes above berth 5. Robots shall not pass under the load.",
        "harbour",
        "bot3",
    )
    assert {(f.object_name, f.subject) for f in facts} >= {
        ("CraneOperation", HARBOUR + "berth5"),
        ("OverheadLoad", HARBOUR + "berth5"),
    }


def test_a_sentence_after_one_naming_two_places_stays_on_the_record() -> None:
    facts = site_facts("Mud on the ramp and on the east pathway. Rubble everywhere too.")
    assert ("Debris", "urn:rec") in {(f.object_name, f.subject) for f in facts}


def test_a_bare_speed_at_the_end_of_a_sentence_is_a_limit() -> None:
    facts = site_facts("Fog on quay 3. Slowed bot3 to 0.3.", "harbour", "bot3")
    assert [(f.value, f.subject) for f in facts if f.category == "speed_limit"] == [
        (0.3, HARBOUR + "quay3")
    ]
    assert not [f for f in site_facts("firmware 0.3.1 installed") if f.category == "speed_limit"]


@pytest.mark.parametrize(
    "text",
    [
        "15 cm a second on the ramp till I say otherwise",
        "0.2 on the east pathway until further notice",
        "slow to 0.3 until told otherwise",
    ],
)
def test_a_limit_held_till_said_otherwise_is_no_wait(text: str) -> None:
    facts = site_facts(text)
    assert any(f.category == "speed_limit" for f in facts), facts
    assert not any(f.category == "task_sequence" for f in facts), facts


def test_a_hold_till_a_robot_is_off_is_still_a_wait() -> None:
    facts = site_facts("hold at the ramp till amr2 is off it")
    assert any(f.category == "task_sequence" for f in facts), facts


@pytest.mark.parametrize(
    ("text", "waits"),
    [
        ("hold amr1 at the top of the ramp till it's gritted", True),  # a work on it, awaited
        ("amr1 waits by the skip until its swept", True),
        ("ice on the ramp, 0.2 till its gritted", False),  # how long the limit holds
        ("0.2 on the ramp till it's gritted", False),
    ],
)
def test_a_work_on_the_place_awaited_only_under_a_hold(text: str, waits: bool) -> None:
    facts = site_facts(text)
    assert any(f.category == "task_sequence" for f in facts) is waits, facts
