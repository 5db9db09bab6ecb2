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
