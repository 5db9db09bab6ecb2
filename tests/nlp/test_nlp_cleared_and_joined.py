"""Conditions cleared by what was done to them, places named for their ground said fine or
dried out, and one condition said of two places joined by "and" (sentences written for these
tests; none is from a gold, blind or paraphrase set), with near misses."""

from __future__ import annotations

import pytest

from tests.nlp.sites import fact_claims, local_name, site_facts


def _claims(text: str, site: str = "harbour") -> set[tuple[str, str, bool]]:
    return fact_claims(text, site)


def _placed(text: str, site: str = "harbour") -> set[tuple[str, str, bool]]:
    return {
        (local_name(f.subject), local_name(f.object), f.polarity) for f in site_facts(text, site)
    }


# --- the condition is the object of what cleared it --------------------------------------------


@pytest.mark.parametrize(
    ("text", "condition"),
    [
        ("the night shift hosed the mud off quay 3", "Mud"),
        ("someone picked up the rubble on customs lane this morning", "Debris"),
        ("they scraped the ice off berth 5 at six", "Ice"),
        ("the crew have swept the gravel away from the pier road", "Gravel"),
    ],
)
def test_a_condition_cleared_as_an_object_is_gone(text: str, condition: str) -> None:
    claims = _claims(text)
    assert ("terrain", condition, False) in claims, site_facts(text, "harbour")
    assert ("terrain", condition, True) not in claims


@pytest.mark.parametrize(
    "text",
    [
        "keep off quay 3 until they've hosed the mud off it",
        "stay away from berth 5 till someone has picked up the rubble",
        "nobody has scraped the ice off quay 3 yet",
        "don't wash the mud off customs lane, the drains are blocked",
    ],
)
def test_a_clearing_awaited_or_denied_leaves_the_condition(text: str) -> None:
    assert not any(
        f.polarity is False for f in site_facts(text, "harbour") if f.category == "terrain"
    ), site_facts(text, "harbour")


@pytest.mark.parametrize(
    ("text", "condition"),
    [
        ("the rubble's all gone from customs lane", "Debris"),
        ("quay 3 ice has cleared", "Ice"),
        ("the mud's been cleared off berth 5", "Mud"),
    ],
)
def test_a_contracted_is_and_a_place_before_its_condition_still_end_it(
    text: str, condition: str
) -> None:
    facts = [f for f in site_facts(text, "harbour") if local_name(f.object) == condition]
    assert facts and all(not f.polarity for f in facts), site_facts(text, "harbour")


def test_someone_elses_leaving_does_not_clear_the_ground() -> None:
    claims = _claims("the crew's gone home, rubble all over berth 5")
    assert ("terrain", "Debris", True) in claims
    assert ("terrain", "Debris", False) not in claims


# --- a place named for its ground, said fine, firm or dried out --------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "the west mud patch is fine now",
        "muddy corner's ok again",
        "the muddy area is firm again after the sun",
        "the muddy area has dried right out",
    ],
)
def test_a_zone_named_for_mud_said_fine_or_dry_has_no_mud(text: str) -> None:
    placed = _placed(text, "riverside")
    assert ("muddyArea", "Mud", False) in placed, site_facts(text, "riverside")
    assert ("muddyArea", "Mud", True) not in placed
    assert ("muddyArea", "DryGround", True) not in placed  # said of the mud, not beside it


def test_the_gravel_patch_firm_again_has_no_loose_gravel() -> None:
    placed = _placed("the loose gravel patch is nice and firm again", "riverside")
    assert ("looseGravelPatch", "LooseGravel", False) in placed


@pytest.mark.parametrize(
    "text",
    [
        "the muddy area is fine to cross if you go slowly",
        "the muddy corner isn't fine at all, still soft",
        "the ramp is fine now",
    ],
)
def test_fine_for_something_or_not_fine_or_no_named_ground_ends_nothing(text: str) -> None:
    assert ("muddyArea", "Mud", False) not in _placed(text, "riverside"), site_facts(
        text, "riverside"
    )


def test_a_condition_named_in_the_subject_said_back_to_normal_is_gone() -> None:
    claims = _claims("the icy bit outside berth 5 is back to normal")
    assert ("terrain", "Ice", False) in claims
    assert ("terrain", "Ice", True) not in claims


def test_lasting_ground_said_fine_stays() -> None:
    claims = _claims("the gravel on quay 3 is fine")
    assert ("terrain", "Gravel", False) not in claims


# --- one condition, two places -----------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "ice on customs lane and berth 5",
        "berth 5 is iced over and customs lane too",
        "customs lane's iced over, and so is berth 5",
        "customs lane and berth 5 are both iced up",
    ],
)
def test_a_condition_said_of_two_joined_places_is_a_fact_of_each(text: str) -> None:
    placed = _placed(text)
    assert ("customsLane", "Ice", True) in placed, site_facts(text, "harbour")
    assert ("berth5", "Ice", True) in placed, site_facts(text, "harbour")


def test_a_loss_said_again_at_a_second_place_is_a_fact_of_each() -> None:
    placed = _placed("lidar lost itself at berth 5 and again on customs lane")
    assert ("berth5", "LocalisationLoss", True) in placed
    assert ("customsLane", "LocalisationLoss", True) in placed


@pytest.mark.parametrize(
    "text",
    [
        "ice on customs lane and berth 5 is the better way",
        "ice between customs lane and berth 5",
        "ice on customs lane and berth 5 is closed",
    ],
)
def test_a_second_place_with_something_of_its_own_is_no_copy(text: str) -> None:
    assert ("berth5", "Ice", True) not in _placed(text), site_facts(text, "harbour")


def test_two_names_of_one_place_overlapping_are_one_mention() -> None:
    # "the pier" and "pier road" both name the road: the words after it are about it
    facts = site_facts("slow to 0.3 on the pier road", "harbour")
    assert [f.zone_label for f in facts if f.category == "speed_limit"] == ["the pier road"]
