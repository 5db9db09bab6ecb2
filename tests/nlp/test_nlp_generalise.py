"""Mechanisms for task sequences, path preferences and notes that generalise beyond the blind
sets (issue 16, third pass): each in sentences written for these tests (none is from a gold or
blind set), with near misses that must give nothing of the kind.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from nlp.facts import Fact
from ontology.namespaces import INTERO
from tests.nlp.sites import site_facts

REPO = Path(__file__).resolve().parents[2]
SITE = "https://example.org/site/riverside#"
HB = "https://example.org/site/harbour#"


_facts = site_facts


def _sequence(text: str, site: str = "riverside", robot: str = "amr1") -> Fact | None:
    found = [f for f in _facts(text, site, robot) if f.category == "task_sequence"]
    assert len(found) <= 1, found
    return found[0] if found else None


def _robot_id(iri: str | None) -> str | None:
    if iri is None:
        return None
    return iri.rsplit("#", 1)[-1].rsplit("/", 1)[-1].lower()


# --- task sequences -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "site", "robot", "kind", "other"),
    [
        # another robot's state beside an order to hold back
        (
            "amr2 is parked in the workspace, hang back",
            "riverside",
            "amr1",
            "WorkspaceFree",
            "amr2",
        ),
        (
            "sit tight, amr1 is driving down the east lane",
            "riverside",
            "amr2",
            "PathwayClearedBy",
            "amr1",
        ),
        ("the panda is mid pick, don't move yet", "riverside", "amr1", "TaskCompleted", "panda1"),
        ("bot7 is loading at quay 3, you go after", "harbour", "bot3", "TaskCompleted", "bot7"),
        # "let <robot> <verb>"
        ("let amr2 out of the haul road first", "riverside", "amr1", "PathwayClearedBy", "amr2"),
        ("let the panda complete the handover", "riverside", "amr1", "TaskCompleted", "panda1"),
        # another robot's right to go first, no order to wait needed
        ("bot3 first down pier road", "harbour", "bot7", "PathwayClearedBy", "bot3"),
        ("amr1 has priority in the east corridor", "riverside", "amr2", "PathwayClearedBy", "amr1"),
        ("amr2 then you through the haul road", "riverside", "amr1", "PathwayClearedBy", "amr2"),
        # moving through (or off) a place that is no pathway: still a way to clear
        (
            "stand by till amr2 has crossed the ramp",
            "riverside",
            "amr1",
            "PathwayClearedBy",
            "amr2",
        ),
        # someone else in a place
        (
            "nobody else in the laydown yard before you enter",
            "riverside",
            "amr1",
            "WorkspaceFree",
            None,
        ),
        (
            "keep out of berth 5 while another robot is there",
            "harbour",
            "bot3",
            "WorkspaceFree",
            None,
        ),
        # a place or object that must reach a state first
        (
            "the handover area has to be empty before you go in",
            "riverside",
            "amr1",
            "WorkspaceFree",
            None,
        ),
    ],
)
def test_sequences_from_what_others_do(
    text: str, site: str, robot: str, kind: str, other: str | None
) -> None:
    fact = _sequence(text, site, robot)
    assert fact is not None, text
    assert fact.object == INTERO[kind], (text, fact)
    assert fact.precondition is not None
    if other is not None:
        assert _robot_id(fact.precondition.cleared_by) == other, (text, fact.precondition)


@pytest.mark.parametrize(
    ("text", "site"),
    [
        # any noun whose arrival the parse shows, not only listed materials
        ("hold off until the spare wheels turn up at the drop zone", "riverside"),
        ("don't head out before the scaffold clips have arrived at the workspace", "riverside"),
        ("only go once the sand bags are on the laydown yard", "riverside"),
        ("fenders need to be at berth 5 before you leave", "harbour"),
        ("wait for amr2 to bring the grout to the workspace", "riverside"),
        # a place's name that gets delivered is a material
        ("stay put until the gravel is delivered to the drop zone", "riverside"),
    ],
)
def test_an_awaited_arrival_is_an_object_precondition(text: str, site: str) -> None:
    fact = _sequence(text, site)
    assert fact is not None and fact.object == INTERO.ObjectAvailableAt, (text, fact)


@pytest.mark.parametrize(
    "text",
    [
        "workers in the laydown yard after the break",  # a time, not a task
        "slow on the ramp before lunch",
        "the pump's broken down, waiting on an electrician",  # a person to come
        "wait, there's mud on the ramp",  # a pause with no one else's state
    ],
)
def test_no_sequence_without_someone_elses_state_or_task(text: str) -> None:
    assert _sequence(text) is None, text


def test_a_conditional_no_entry_is_no_standing_rule() -> None:
    facts = _facts("don't go into the workspace while the panda is welding there")
    assert not [f for f in facts if f.predicate == INTERO.keepOut], facts
    seq = [f for f in facts if f.category == "task_sequence"]
    assert seq and seq[0].object == INTERO.WorkspaceFree


def test_right_of_way_between_robots_orders_them_rather_than_a_rule() -> None:
    facts = _facts("amr2 has right of way on the haul road, wait here", robot="amr1")
    assert not [f for f in facts if f.object == INTERO.GiveWay], facts
    seq = [f for f in facts if f.category == "task_sequence"]
    assert seq and _robot_id(seq[0].precondition.cleared_by) == "amr2"  # type: ignore[union-attr]


def test_nobody_else_speaks_of_robots_not_workers() -> None:
    facts = _facts("nobody else on the ramp before you start")
    assert not [f for f in facts if f.object == INTERO.WorkersPresent], facts


# --- path preferences -------------------------------------------------------------------------


def _preferences(text: str, site: str = "riverside") -> dict[str, bool]:
    return {
        str(f.subject).rsplit("#", 1)[-1]: bool(f.value)
        for f in _facts(text, site)
        if f.category == "path_preference"
    }


@pytest.mark.parametrize(
    ("text", "site", "expected"),
    [
        # the other term of a comparison
        (
            "prefer the east lane over the haul road",
            "riverside",
            {"eastPathway": True, "westPathway": False},
        ),
        (
            "the east corridor is faster than the haul road",
            "riverside",
            {"eastPathway": True, "westPathway": False},
        ),
        ("go by the haul road, not the ramp", "riverside", {"westPathway": True, "ramp": False}),
        (
            "instead of the east lane, use the haul road",
            "riverside",
            {"westPathway": True, "eastPathway": False},
        ),
        # a route said to be in the way beside an order to go another way
        (
            "take pier road, the market lane is congested",
            "harbour",
            {"pierRoad": True, "fishMarketLane": False},
        ),
        ("customs lane totally blocked, find another route", "harbour", {"customsLane": False}),
        # a pronoun, or nothing, for the place the sentence named
        (
            "forklifts all over the laydown yard, keep away from it",
            "riverside",
            {"laydownYard": False},
        ),
        ("the east corridor is clear again, take it", "riverside", {"eastPathway": True}),
        ("fresh tarmac on the ramp, stay off", "riverside", {"ramp": False}),
        # a motion forbidden along a route
        ("never drive across the gravel patch", "riverside", {"looseGravelPatch": False}),
        ("stop sending robots through the workspace", "riverside", {"workspace": False}),
        # preference words beyond "use" and "take"
        ("favour customs lane today", "harbour", {"customsLane": True}),
        ("the haul road is the quickest", "riverside", {"westPathway": True}),
    ],
)
def test_preferences_by_contrast_and_reference(
    text: str, site: str, expected: dict[str, bool]
) -> None:
    assert _preferences(text, site) == expected, text


@pytest.mark.parametrize(
    "text",
    [
        "keep clear of the crane base by 4 m",  # a margin, not a way to avoid
        "no passing on the haul road",  # a rule
        "the haul road is the preferred lane for robots going to the yard",  # a typed rule
        "wait for the tiles at the drop zone, then take them to the workspace",  # carrying
        "workers on the east lane, take it slow",  # a manner, not a route
        "skip is full at the laydown yard",  # the skip is a thing, not "skip it"
    ],
)
def test_no_preference_where_the_words_mean_something_else(text: str) -> None:
    assert not _preferences(text), text


# --- notes --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "amr2 rear lidar recalibrated this am",  # equipment upkeep
        "panda1 gripper pad cracked, told maintenance",
        "north gate locked up over the weekend",  # schedules by day or time of day
        "the yard closes at dusk on fridays",
        "dig permit runs out on weds",  # permits
        "formwork strike booked for thurs in the laydown yard",  # what is planned
    ],
)
def test_notes_worth_recording_are_kept_as_other(text: str) -> None:
    facts = _facts(text)
    assert [f.category for f in facts] == ["other"], (text, facts)


@pytest.mark.parametrize(
    "text", ["cheers, all good", "same as before", "was just testing", "back in five"]
)
def test_chatter_is_no_note(text: str) -> None:
    assert not _facts(text), text


def test_a_condition_planned_for_later_is_a_note_not_a_condition() -> None:
    facts = _facts("concrete pour scheduled for the ramp next week")
    assert [f.category for f in facts] == ["other"], facts
    assert facts[0].subject == SITE + "ramp"


# --- conditions: scope of clearings and negations -------------------------------------------


def _conditions(text: str, site: str = "riverside") -> set[tuple[str, bool]]:
    return {
        (str(f.object).rsplit("#", 1)[-1], f.polarity)
        for f in _facts(text, site)
        if f.category in ("terrain", "hazard", "localization")
    }


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # a clearing still to come leaves the condition there
        ("stay off the ramp until the debris has been swept", {("Debris", True)}),
        ("keep off the haul road till the mud is hosed off", {("Mud", True)}),
        # a clearing that happened
        ("the mud on the ramp was hosed off this morning", {("Mud", False)}),
        # a negation of the condition word itself
        ("the yard isn't flooded now", {("Puddle", False)}),
        # localisation back
        ("lidar fine on the haul road now, no more dropouts", {("LocalisationLoss", False)}),
        # covered, so not open
        ("boards laid over the pothole by the north gate", set()),
        # "since" tells when: the crew leaving is no state of the place
        ("loose gravel all over since the roofers left", {("LooseGravel", True)}),
    ],
)
def test_conditions_within_the_scope_that_states_them(
    text: str, expected: set[tuple[str, bool]]
) -> None:
    assert _conditions(text) == expected, text


def test_nobody_doing_something_is_a_prohibition_not_an_absence() -> None:
    assert ("WorkersPresent", False) not in _conditions("crane lifting, nobody walks under it")
    assert ("WorkersPresent", False) in _conditions("nobody in the laydown yard now")


def test_the_vehicle_doing_the_awaited_task_is_no_traffic_hazard() -> None:
    facts = _facts("forklift stacking in the laydown yard, wait until it has finished")
    assert [f.category for f in facts] == ["task_sequence"], facts
    assert facts[0].object == INTERO.TaskCompleted


def test_a_route_after_then_in_a_sequence_is_a_preference() -> None:
    facts = _facts("wait till amr2 has finished the delivery, then use the east lane")
    assert {f.category for f in facts} == {"task_sequence", "path_preference"}, facts
    (pref,) = [f for f in facts if f.category == "path_preference"]
    assert pref.subject == SITE + "eastPathway" and pref.value is True


@pytest.mark.parametrize(
    ("text", "rule"),
    [
        ("let the lorries go by at the north gate", "GiveWay"),  # letting traffic pass
        ("drive on the right through the laydown yard", "KeepRight"),
    ],
)
def test_rules_in_other_words(text: str, rule: str) -> None:
    rules = [f.object for f in _facts(text) if f.category == "traffic_rule"]
    assert rules == [INTERO[rule]], (text, rules)


def test_a_number_in_a_place_name_is_no_speed() -> None:
    speeds = [
        f.value
        for f in _facts("berth 5 limit is now 0.8", "harbour")
        if f.category == "speed_limit"
    ]
    assert speeds == [0.8], speeds


def test_a_route_obstructed_only_sometimes_is_no_avoidance() -> None:
    assert _preferences("use the haul road if the east lane is busy") == {"westPathway": True}


@pytest.mark.parametrize(
    ("text", "site"),
    [
        ("keeps losing its fix next to the site office", "riverside"),
        ("can't get a gps fix on the haul road", "riverside"),
        ("amcl confused by the laydown yard", "riverside"),
        ("no signal round the back of stack B", "harbour"),
    ],
)
def test_localisation_lost_in_other_words(text: str, site: str) -> None:
    assert ("LocalisationLoss", True) in _conditions(text, site), text


def test_a_fix_of_the_ground_is_no_position_fix() -> None:
    assert not [f for f in _facts("fix the pothole on the ramp") if f.category == "localization"]
