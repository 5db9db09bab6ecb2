"""Hazards told by what happens rather than named, and conditions said absent by their opposite,
in sentences written for these tests (none is from a gold, blind or paraphrase set), with near
misses."""

from __future__ import annotations

import pytest

from tests.nlp.sites import site_facts


def _conditions(
    text: str, site: str = "riverside", robot: str = "amr1"
) -> set[tuple[str, str, bool]]:
    return {
        (str(f.object).rsplit("#", 1)[-1], str(f.subject).rsplit("#", 1)[-1], f.polarity)
        for f in site_facts(text, site, robot)
        if f.category in ("hazard", "terrain") and f.object is not None
    }


@pytest.mark.parametrize(
    ("text", "place"),
    [
        ("a labourer came out from behind the brick stack right in front of amr1", "brickStack"),
        ("bloke walked straight out from behind the site office, had to stop", "siteOffice"),
        ("people nip out round the formwork stack without looking", "formworkStack"),
        ("blind spot at the end of the east pathway hoarding", "eastPathwayHoarding"),
        ("no sightline at the bottom of the ramp, 0.2 there", "ramp"),
        ("the formwork stack: folk go round it blind", "formworkStack"),
    ],
)
def test_someone_coming_out_unseen_is_a_blind_corner(text: str, place: str) -> None:
    assert ("BlindCorner", place, True) in _conditions(text)


@pytest.mark.parametrize(
    "text",
    [
        # near misses: out of a place in plain view, a robot's own blind sensor
        "amr1 came out of the laydown yard onto the west pathway",
        "the lads walked out to the drop zone for their break",
        "a lad walked out on the ramp with the survey pole",
    ],
)
def test_coming_out_in_plain_view_is_no_blind_corner(text: str) -> None:
    assert not any(o == "BlindCorner" for o, _, _ in _conditions(text))


@pytest.mark.parametrize(
    ("text", "place", "hazard"),
    [
        ("reach stacker shuffling boxes along pier road all morning", "pierRoad", "VehicleTraffic"),
        (
            "the reach stacker's still trundling up and down customs lane",
            "customsLane",
            "VehicleTraffic",
        ),
        ("gantry crane creeping along berth 5", "berth5", "CraneOperation"),
    ],
)
def test_a_machine_doing_something_is_at_work(text: str, place: str, hazard: str) -> None:
    assert (hazard, place, True) in _conditions(text, "harbour", "bot3")


@pytest.mark.parametrize(
    "text",
    [
        # near misses: a machine standing still is no traffic
        "reach stacker parked up on pier road",
        "reach stacker sitting idle at the end of customs lane",
        "the reach stacker is waiting by quay 3",
    ],
)
def test_a_machine_standing_still_is_not_at_work(text: str) -> None:
    assert not any(o == "VehicleTraffic" and p for o, _, p in _conditions(text, "harbour", "bot3"))


@pytest.mark.parametrize(
    ("text", "condition", "place", "polarity"),
    [
        (
            "the west pathway is back to full width now the pallets are gone",
            "NarrowPassage",
            "westPathway",
            False,
        ),
        ("east pathway full width again", "NarrowPassage", "eastPathway", False),
        ("north gate's been swept, grip's fine now", "Slippery", "northGate", False),
        (
            "they've rolled the loose gravel patch, all packed down",
            "LooseGravel",
            "looseGravelPatch",
            False,
        ),
        ("visibility is fine on the ramp again", "LimitedVisibility", "ramp", False),
        # negated, the words of absence state the condition
        (
            "the east pathway is not wide enough for two robots",
            "NarrowPassage",
            "eastPathway",
            True,
        ),
    ],
)
def test_a_condition_said_absent_by_its_opposite(
    text: str, condition: str, place: str, polarity: bool
) -> None:
    assert (condition, place, polarity) in _conditions(text)


def _people(text: str, site: str = "riverside", robot: str = "amr1") -> set[bool]:
    return {
        f.polarity
        for f in site_facts(text, site, robot)
        if str(f.object).rsplit("#", 1)[-1] == "WorkersPresent"
    }


@pytest.mark.parametrize(
    "text",
    [
        # whose word it is
        "the banksman says keep 4 metres off the tower crane base",
        "lads reckon the west pathway is the better way today",
        # one of them who says it
        "Dave on the crane crew wanted me to ease off past the laydown yard",
        "Tom, the tower crane crew, wants amr1 kept away from the base",
        # whose thing it is
        "the plasterers' van is blocking the north gate",
        "brickies' sand spread all over the laydown yard",
        # who ended another condition: that end is what is said
        "lads have cleared the rubbish off the ramp",
        "cleaners been through the workspace, not slippy now",
        "no more welding by the formwork stack, the gang's moved off",
    ],
)
def test_people_as_source_owner_or_who_ended_it_are_no_fact_of_their_own(text: str) -> None:
    assert _people(text) == set(), text


@pytest.mark.parametrize(
    ("text", "there"),
    [
        # near misses: people who are there, or who left and nothing else is said
        ("the banksman is standing at the north gate", True),
        ("the crew's laying kerbs along the ramp", True),
        ("the mud's gone from the ramp but lads are working there now", True),
        ("workers have left the area, normal speed again", False),
        ("the crew have left the site for the day", False),
        ("the lads from the scaffold gang are working by block A", True),
    ],
)
def test_people_there_or_gone_stay_a_fact(text: str, there: bool) -> None:
    assert _people(text) == {there}, text


def _traffic(text: str) -> set[bool]:
    return {
        f.polarity for f in site_facts(text) if str(f.object).rsplit("#", 1)[-1] == "VehicleTraffic"
    }


@pytest.mark.parametrize(
    "text",
    [
        # a vehicle that made another condition and went
        "the tipper has left deep ruts all down the west pathway",
        "potholes everywhere the telehandler's been on the laydown yard",
        # vehicles as a traffic rule's words
        "west pathway is two-way again, two way traffic allowed",
        "keep left on the east pathway, the dumpers use the right",
        "stay on the left at the north gate, right side is for the lorries",
    ],
)
def test_vehicles_that_made_a_condition_or_name_a_rule_are_no_traffic(text: str) -> None:
    assert True not in _traffic(text), text


@pytest.mark.parametrize(
    "text",
    [
        # near misses: vehicles at work there
        "dumpers running up and down the west pathway, ruts everywhere",
        "heavy traffic at the north gate this morning",
        "lorries queuing on the west pathway, keep left",
    ],
)
def test_vehicles_at_work_stay_traffic(text: str) -> None:
    assert True in _traffic(text), text


@pytest.mark.parametrize(
    "text",
    [
        # the robot's own load is no load overhead
        "with a load on keep it under 0.5 down the west pathway",
        "ramp is rough, its load keeps sliding about",
        "the load's rattling on the cobbles, slow down",
    ],
)
def test_the_robots_own_load_is_no_load_overhead(text: str) -> None:
    loads = {f for f in site_facts(text) if str(f.object).rsplit("#", 1)[-1] == "OverheadLoad"}
    assert not loads, loads


def test_a_load_swung_overhead_stays_a_load_overhead() -> None:
    # near miss: a load the crane swings, said with the same word
    objects = {str(f.object).rsplit("#", 1)[-1] for f in site_facts("load swinging over the ramp")}
    assert "OverheadLoad" in objects, objects
