"""Mechanisms of issue 16's fourth pass, each in sentences written for these tests (none is from
a gold or blind set), with near misses: negation and clearing scope ("over", "left", "packed"),
a later clause calling a condition all right now, conditions that account for another
(``intero:accountsFor``), equipment out of use as a note beside other facts, keeping a robot
away from a place named before, and people or plant leaving as a free workspace.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from nlp.storage import accounted_for_by, ends
from ontology.namespaces import INTERO
from tests.nlp.sites import site_facts

REPO = Path(__file__).resolve().parents[2]


_facts = site_facts


def _conditions(text: str, site: str = "riverside") -> set[tuple[str, bool]]:
    return {
        (str(f.object).rsplit("#", 1)[-1], f.polarity)
        for f in _facts(text, site)
        if f.category in ("terrain", "hazard") and f.object
    }


# --- clearing words in their scope ------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "condition"),
    [
        ("the mobile crane is slewing over the laydown yard", "CraneOperation"),
        ("a pallet of blocks on the hook over the drop zone", "OverheadLoad"),
        ("the ramp is gravel over a steep bit", "Gravel"),
        ("the painters left paint tins and rubble by the skip", "Debris"),
        ("the access track is hard packed earth", "CompactedSoil"),
    ],
)
def test_a_word_that_can_clear_does_not_negate_outside_its_sense(text: str, condition: str) -> None:
    found = _conditions(text)
    assert (condition, True) in found, found
    assert (condition, False) not in found, found


@pytest.mark.parametrize(
    ("text", "condition", "site"),
    [
        ("the welders have left the laydown yard", "HotWork", "riverside"),
        ("the hot works on quay 3 are over", "HotWork", "harbour"),
        ("the rubble has been cleared off the east pathway", "Debris", "riverside"),
    ],
)
def test_a_clearing_still_negates(text: str, condition: str, site: str) -> None:
    assert (condition, False) in _conditions(text, site)


@pytest.mark.parametrize(
    ("text", "condition"),
    [
        ("the east pathway was icy first thing, fine now", "Ice"),
        (
            "the sparky made the temp cables on the laydown yard safe, all ok now",
            "ElectricalHazard",
        ),
    ],
)
def test_a_later_clause_calling_it_all_right_now_negates(text: str, condition: str) -> None:
    found = _conditions(text)
    assert (condition, False) in found, found
    assert (condition, True) not in found, found


def test_all_right_now_about_another_place_negates_nothing() -> None:
    found = _conditions("puddles on the west pathway, the ramp is fine now")
    assert ("Puddle", True) in found, found


# --- one condition accounting for another -----------------------------------------------------


def test_the_ontology_says_which_conditions_account_for_others() -> None:
    assert INTERO.Mud in accounted_for_by(INTERO.Slippery)
    assert INTERO.LooseGravel in accounted_for_by(INTERO.Gravel)
    assert accounted_for_by(INTERO.Mud) == frozenset()


def test_a_condition_explained_by_another_is_not_stated_twice() -> None:
    found = _conditions("thick mud on the west pathway, no grip at all")
    assert ("Mud", True) in found and ("Slippery", True) not in found, found


def test_an_explained_condition_about_another_place_stays() -> None:
    found = _conditions("mud on the west pathway and the steel plates on the ramp are slippery")
    assert ("Mud", True) in found and ("Slippery", True) in found, found


# --- equipment out of use -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "site"),
    [
        ("the wheel wash is out of action, so lorries are queuing at the north gate", "riverside"),
        ("gantry crane broken down, fitter on his way", "harbour"),
    ],
)
def test_equipment_out_of_use_is_a_note_beside_other_facts(text: str, site: str) -> None:
    facts = _facts(text, site)
    assert any(f.category == "other" for f in facts), facts


def test_a_crane_out_of_service_is_no_crane_operation() -> None:
    facts = _facts("the tower crane is out of service all day")
    assert not any(f.object == INTERO.CraneOperation and f.polarity for f in facts), facts
    others = [f for f in facts if f.category == "other"]
    assert others and others[0].zone_label != "service", others  # "out of service" is no place


@pytest.mark.parametrize(
    "text", ["the floodlights are out on quay 3, pitch dark", "crane not working today"]
)
def test_lights_out_or_a_machine_not_working_is_no_note(text: str) -> None:
    assert not any(f.category == "other" for f in _facts(text, "harbour"))


# --- keeping a robot away -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "sparks flying by the brick stack, keep amr1 well away",
        "a telehandler is working round the waste skip, keep clear",
        "the ramp is steep and greasy, best keep the robots away from it",
        "the edge of the dig is crumbling, don't let it near",
    ],
)
def test_keeping_a_robot_away_avoids_the_place_named_before(text: str) -> None:
    prefs = [f for f in _facts(text) if f.category == "path_preference"]
    assert prefs and prefs[0].value is False and prefs[0].subject_from_text, prefs


def test_keeping_clear_by_a_distance_is_a_margin_not_an_avoidance() -> None:
    facts = _facts("keep clear of the waste skip by 2 m")
    assert [f.category for f in facts] == ["safety_margin"], facts


# --- people or plant leaving ------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "go onto quay 3 only once the dockers are off it",
        "hold at the gate until the tipper has pulled out of the drop zone",
    ],
)
def test_people_or_plant_leaving_is_a_free_workspace(text: str) -> None:
    site = "harbour" if "quay" in text else "riverside"
    facts = _facts(text, site, "bot7" if site == "harbour" else "amr1")
    kinds = [str(f.object).rsplit("#", 1)[-1] for f in facts if f.category == "task_sequence"]
    assert kinds == ["WorkspaceFree"], facts
    # what is to leave is awaited, not a hazard standing there
    assert not any(f.category == "hazard" and f.polarity for f in facts), facts


def test_plant_working_there_now_is_a_hazard() -> None:
    found = _conditions("two tippers and a loading shovel working the drop zone")
    assert ("VehicleTraffic", True) in found, found


# --- words that end only some conditions (intero:endedBy) ---------------------------------------


def test_the_ontology_says_which_words_end_which_conditions() -> None:
    assert ends("settled", INTERO.Dust) and not ends("settled", INTERO.Snow)
    assert ends("cleared", INTERO.Snow)  # a word no condition lists ends any


@pytest.mark.parametrize(
    ("text", "condition", "polarity"),
    [
        ("the snow has settled on the west pathway", "Snow", True),
        ("the dust has settled by the waste skip", "Dust", False),
        ("the ice on the ramp has melted", "Ice", False),
    ],
)
def test_a_word_of_ending_ends_only_what_it_can_end(
    text: str, condition: str, polarity: bool
) -> None:
    found = _conditions(text)
    assert (condition, polarity) in found and (condition, not polarity) not in found, found


# --- hazards told by what is happening ----------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "site", "condition"),
    [
        ("steel beams being lifted above the laydown yard", "riverside", "OverheadLoad"),
        ("never walk under the pallet on the hook", "riverside", "OverheadLoad"),
        ("the gantry crane is working along quay 3 tonight", "harbour", "CraneOperation"),
        ("the reach stacker keeps reversing out across berth 5", "harbour", "VehicleTraffic"),
        ("the corner of the brick stack is totally blind", "riverside", "BlindCorner"),
    ],
)
def test_a_hazard_told_by_what_is_happening(text: str, site: str, condition: str) -> None:
    assert (condition, True) in _conditions(text, site)


@pytest.mark.parametrize(
    ("text", "site"),
    [
        ("keep 4 m from the reach stacker while it's lifting", "harbour"),  # when the margin holds
        ("the gantry is parked up, not moving", "harbour"),
        ("snow on the car park by the hoist, all white over", "riverside"),  # a hoist, no lift
    ],
)
def test_no_activity_hazard_where_nothing_is_happening(text: str, site: str) -> None:
    found = {c for c, p in _conditions(text, site) if p}
    assert not found & {"OverheadLoad", "CraneOperation", "VehicleTraffic"}, found


def test_a_crane_working_over_a_place_is_crane_operation_alone() -> None:
    found = _conditions("the crane is swinging bundles over the formwork stack")
    assert ("CraneOperation", True) in found and ("OverheadLoad", True) not in found, found


# --- what a robot waits for ---------------------------------------------------------------------


def _kinds(text: str, site: str = "harbour", robot: str = "bot7") -> list[str]:
    return [
        str(f.object).rsplit("#", 1)[-1]
        for f in _facts(text, site, robot)
        if f.category == "task_sequence"
    ]


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("hold here until the spare tyres get to quay 3", "ObjectAvailableAt"),
        ("wait for the drums to turn up at berth 5", "ObjectAvailableAt"),
        ("wait until the lorry has been unloaded on quay 3", "TaskCompleted"),  # a task
        ("hold until the crates are unloaded at berth 5", "ObjectAvailableAt"),  # material there
        ("stay off berth 5 as long as another robot is on it", "WorkspaceFree"),
        ("hold until no other robots are left on quay 3", "WorkspaceFree"),
        ("other bot's still in berth 5, wait for it", "WorkspaceFree"),
    ],
)
def test_what_is_awaited_decides_the_kind(text: str, kind: str) -> None:
    assert _kinds(text) == [kind]


def test_keeping_off_only_while_another_robot_is_there_is_no_standing_avoidance() -> None:
    facts = _facts("stay off berth 5 as long as another robot is on it", "harbour", "bot7")
    assert not any(f.category == "path_preference" for f in facts), facts


# --- notes ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "amr1 is down to 12 percent charge",
        "the skip gets swapped on wensday",  # a day, misspelt
        "toolbox talk at 7.45 in the site office",
        "the charger in the security hut doesn't work",
        "high tide at half past two",
    ],
)
def test_notes_by_time_charge_and_upkeep(text: str) -> None:
    facts = _facts(text)
    notes = [f for f in facts if f.category == "other"]
    assert notes and all(f.polarity for f in notes), facts


# --- people as the agents of another hazard -----------------------------------------------------


@pytest.mark.parametrize(
    ("text", "condition"),
    [
        (
            "the sparkies have a distribution board open by the south gate, live terminals",
            "ElectricalHazard",
        ),
        ("stevedores walk round the corner of stack B without seeing us", "BlindCorner"),
    ],
)
def test_people_doing_what_makes_another_hazard_are_not_a_hazard_of_their_own(
    text: str, condition: str
) -> None:
    site = "harbour" if "stack B" in text else "riverside"
    found = _conditions(text, site)
    assert (condition, True) in found and ("WorkersPresent", True) not in found, found


def test_people_said_to_be_about_stay_beside_another_hazard() -> None:
    found = _conditions("dust from the cutting by the brick stack and labourers everywhere")
    assert ("Dust", True) in found and ("WorkersPresent", True) in found, found


def test_a_condition_said_not_to_be_so_is_negated() -> None:
    found = _conditions("the cables on the laydown yard aren't live any more")
    assert ("ElectricalHazard", False) in found and ("ElectricalHazard", True) not in found, found
