"""A work or a machine said to have ended its work: the activity is not going on, in sentences
written for these tests (none is from a gold, blind or paraphrase set), with near misses (the
same work said not ended, or at work)."""

from __future__ import annotations

import pytest

from tests.nlp.sites import site_facts


def _activities(text: str) -> set[tuple[str, bool]]:
    return {
        (str(f.object).rsplit("#", 1)[-1], f.polarity)
        for f in site_facts(text)
        if f.object is not None
        and str(f.object).rsplit("#", 1)[-1] in ("OverheadLoad", "CraneOperation")
    }


@pytest.mark.parametrize(
    ("text", "going_on"),
    [
        ("the crane has stopped lifting over the laydown yard", False),
        ("crane's done lifting over the drop zone", False),
        ("they completed the lifts over the laydown yard this morning", False),
        ("tower crane finished hoisting over the drop zone", False),
        # near misses: the ending negated, or no ending
        ("they haven't finished lifting over the drop zone", True),
        ("the crane hasn't stopped lifting over the laydown yard", True),
        ("crane still lifting over the laydown yard", True),
    ],
)
def test_a_work_is_going_on_unless_said_ended(text: str, going_on: bool) -> None:
    found = _activities(text)
    assert found and all(polarity is going_on for _, polarity in found), found


@pytest.mark.parametrize(
    "text",
    ["tower crane is parked up for the day", "the crane's knocked off, wrapped up for today"],
)
def test_a_machine_put_away_is_not_at_work(text: str) -> None:
    found = _activities(text)
    assert ("CraneOperation", True) not in found, found


def _hazards_at(text: str, site: str = "harbour") -> set[tuple[str, str]]:
    return {
        (str(f.object).rsplit("#", 1)[-1], str(f.subject).rsplit("#", 1)[-1])
        for f in site_facts(text, site, "bot3")
        if f.category == "hazard" and f.polarity
    }


def test_a_machine_at_work_is_a_hazard_where_it_works() -> None:
    # the verb is the evidence, not a vehicle noun named in passing; the zone, not the machine
    assert ("VehicleTraffic", "pierRoad") in _hazards_at("reach stacker working pier road today")
    assert ("OverheadLoad", "quay3") in _hazards_at("box hanging off the gantry over quay 3")


def test_a_machine_at_work_with_no_zone_named_is_at_the_machine() -> None:
    assert ("VehicleTraffic", "reachStacker") in _hazards_at(
        "the reach stacker keeps reversing to and fro"
    )


def test_a_load_off_a_machine_is_over_the_zone_named() -> None:
    assert ("OverheadLoad", "quay3") in _hazards_at("a box swinging off the gantry over quay 3")
    assert ("OverheadLoad", "berth5") in _hazards_at(
        "pallet dangling from the gantry crane above berth 5, don't go under"
    )


def test_things_strewn_all_over_are_no_load_overhead() -> None:
    assert not any(o == "OverheadLoad" for o, _ in _hazards_at("cables dangling all over quay 3"))


@pytest.mark.parametrize(
    ("text", "place"),
    [
        # a crane said to have ended its work, at the place of its lifts when one is named
        ("crane's done, no more lifts over the laydown yard", "laydownYard"),
        ("tower crane stood down for the day - no lifts over the drop zone", "dropZone"),
        ("the tower crane has finished for today", "towerCraneBase"),
    ],
)
def test_a_crane_said_ended_is_no_crane_operation(text: str, place: str) -> None:
    found = {
        (str(f.object).rsplit("#", 1)[-1], str(f.subject).rsplit("#", 1)[-1], f.polarity)
        for f in site_facts(text)
        if f.category == "hazard"
    }
    assert found == {("CraneOperation", place, False)}, found


def test_lifts_are_the_cranes_work() -> None:
    # "no lifts" is no crane operation; a load lifted over a place stays a load overhead
    assert _activities("no lifts over the drop zone this afternoon") == {("CraneOperation", False)}
    assert ("OverheadLoad", True) in _activities("pallets being lifted over the drop zone")
