"""A place named again by its kind ("the quay"), a distance kept clear of a hazard, rules said
no longer needed, numbered names with a sign, waits said before their reason, and notes with
nothing to say (sentences written for these tests; none is from a gold, blind or paraphrase set),
with near misses."""

from __future__ import annotations

import pytest

from ontology.namespaces import INTERO
from tests.nlp.sites import local_name, site_facts


def _placed(text: str, site: str = "riverside") -> set[tuple[str, str]]:
    """(category, local name of the place) of each fact; a wait's place is the zone it gates."""
    out = set()
    for f in site_facts(text, site):
        pre = f.precondition
        place = (pre.gates or pre.at_zone) if pre is not None else f.subject
        out.add((f.category, local_name(place)))
    return out


# --- "the quay", "the lane": the place of that kind named before --------------------------------


@pytest.mark.parametrize(
    ("text", "site", "place"),
    [
        (
            "quay 3 is heaving with straddle carriers, give way to them on the quay",
            "harbour",
            "quay3",
        ),
        ("Forklifts all over berth 5. 0.5 max on the berth please.", "harbour", "berth5"),
        (
            "the office lane is busy today; robots must not reverse in the lane",
            "riverside",
            "eastPathway",
        ),
        ("stack B is being restacked, keep bot3 off the far end of the stack", "harbour", "stackB"),
    ],
)
def test_a_place_named_again_by_its_kind_is_the_place_named_before(
    text: str, site: str, place: str
) -> None:
    facts = site_facts(text, site)
    assert facts
    assert {local_name(f.subject) for f in facts} == {place}, facts
    assert not any(f.place_unresolved for f in facts)


def test_a_kind_two_places_named_before_share_is_no_place_of_them() -> None:
    # both lanes were named: "the lane" says which of them no more than "a lane" would
    text = "use fish market lane, customs lane is shut; 0.4 max in the lane"
    (limit,) = [f for f in site_facts(text, "harbour") if f.category == "speed_limit"]
    assert local_name(limit.subject) not in ("fishMarketLane", "customsLane")


def test_a_name_s_words_after_a_preposition_are_no_kind_of_it() -> None:
    # "ramp to the yard" is an altLabel of the ramp: "the yard" is not the ramp named again
    text = "hold amr1 at the ramp until the timber is down in the yard"
    assert ("task_sequence", "ramp") not in _placed(text)


# --- a distance kept clear of a hazard ---------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "hazard"),
    [
        ("grinding on the ramp rail, keep amr1 three metres clear of the sparks", INTERO.HotWork),
        (
            "mobile crane set up at the drop zone, stay well clear of the outriggers",
            INTERO.CraneOperation,
        ),
    ],
)
def test_a_distance_kept_clear_of_a_hazard_leaves_the_hazard_there(text: str, hazard: str) -> None:
    facts = [f for f in site_facts(text) if f.object == hazard]
    assert facts and all(f.polarity for f in facts), facts


def test_a_place_said_clear_of_a_condition_is_still_without_it() -> None:
    (ice,) = [f for f in site_facts("the ramp is clear of ice now") if f.object == INTERO.Ice]
    assert not ice.polarity


# --- rules said not needed, no-entry zones, numbered names with a sign ---------------------------


@pytest.mark.parametrize(
    "text",
    [
        "no need to give way at the drop zone any longer",
        "robots no longer need to give way at the drop zone",
        "the bots don't have to give way at the drop zone today",
    ],
)
def test_a_rule_said_not_needed_is_lifted(text: str) -> None:
    (rule,) = [f for f in site_facts(text) if f.object == INTERO.GiveWay]
    assert not rule.polarity


def test_a_rule_still_needed_holds() -> None:
    (rule,) = [
        f
        for f in site_facts("robots need to give way at the drop zone")
        if f.object == INTERO.GiveWay
    ]
    assert rule.polarity


@pytest.mark.parametrize(
    "text", ["the ramp is a no-entry zone tonight", "the ramp is now a strict no-entry area"]
)
def test_a_no_entry_zone_written_with_a_hyphen_keeps_robots_out(text: str) -> None:
    rules = [f for f in site_facts(text) if f.predicate == INTERO.keepOut]
    assert [(local_name(f.subject), f.polarity) for f in rules] == [("ramp", True)]


@pytest.mark.parametrize("text", ["Berth #5 is shut to robots", "Berth no. 5 is shut to robots"])
def test_a_name_with_a_sign_before_its_number_is_that_place(text: str) -> None:
    assert "berth5" in {local_name(f.subject) for f in site_facts(text, "harbour")}


# --- waits: at a place the site does not model, and said before their reason -------------------


def test_a_wait_at_an_unmodelled_place_carries_that_place_s_words() -> None:
    text = "mixer truck at the batching plant. amr1 wait till the truck is done"
    (wait,) = [f for f in site_facts(text) if f.category == "task_sequence"]
    assert wait.place_unresolved
    assert wait.zone_label is not None and "batching plant" in wait.zone_label


def test_a_wait_said_before_its_reason_gates_the_place_the_reason_names() -> None:
    text = "bot3 holding. reach stacker working on quay 3. wait till it's done"
    assert ("task_sequence", "quay3") in _placed(text, "harbour")


def test_a_wait_whose_own_sentence_names_the_place_keeps_it() -> None:
    text = "bot3 holding at berth 5. reach stacker working on quay 3."
    places = {p for c, p in _placed(text, "harbour") if c == "task_sequence"}
    assert "quay3" not in places


# --- notes with nothing to say -----------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "amr2 stopped for its weekly check, done without findings",
        "It was a drill. No further action is required.",
        "bot3 parked up by berth 5, all secure for the night",
        "everything normal on the east pathway this morning",
    ],
)
def test_a_note_with_nothing_to_say_is_not_kept(text: str) -> None:
    site = "harbour" if "bot3" in text else "riverside"
    assert not [f for f in site_facts(text, site) if f.category == "other"]


def test_nothing_to_say_but_something_after_is_a_note() -> None:
    text = (
        "all quiet on site tonight, but the scaffold delivery is booked for 6 am at the drop zone"
    )
    assert ("other", "dropZone") in _placed(text)


@pytest.mark.parametrize(
    "text",
    [
        "bot7 can carry on once the dockers have all left quay 3",
        "hold bot7 till the stevedores are off the quay 3 apron",
    ],
)
def test_a_wait_for_people_the_lexicon_names_to_leave_is_for_the_place_free(text: str) -> None:
    kinds = {f.precondition.kind for f in site_facts(text, "harbour") if f.precondition}
    assert kinds == {"WorkspaceFree"}


# --- "avoid it": the place it is; ground located by a landmark ----------------------------------


@pytest.mark.parametrize(
    ("text", "site", "place"),
    [
        ("customs lane is covered in broken pallets, bot7 avoiding it", "harbour", "customsLane"),
        ("the ramp is rutted to bits, until it's graded plan round it", "riverside", "ramp"),
        ("east pathway blocked halfway by a pallet jack. don't use it", "riverside", "eastPathway"),
    ],
)
def test_a_way_avoided_as_it_is_the_place_the_note_is_about(
    text: str, site: str, place: str
) -> None:
    prefs = [f for f in site_facts(text, site) if f.category == "path_preference"]
    assert [(local_name(f.subject), f.value) for f in prefs] == [(place, False)]


def test_it_after_a_thing_and_no_zone_is_that_thing() -> None:
    # no zone is the clause's topic: "it" is the unmodelled thing named last
    text = "pallets stacked outside the tool store, avoid it"
    prefs = [f for f in site_facts(text) if f.category == "path_preference"]
    assert prefs and all(f.place_unresolved for f in prefs)


@pytest.mark.parametrize(
    ("text", "terrain", "zone"),
    [
        (
            "the loose gravel next to the ramp is like a beach today",
            INTERO.LooseGravel,
            "looseGravelPatch",
        ),
        ("that mud patch by the dig has got worse overnight", INTERO.Mud, "muddyArea"),
    ],
)
def test_ground_located_by_a_landmark_is_the_zone_its_words_name(
    text: str, terrain: str, zone: str
) -> None:
    assert (terrain, zone) in {(f.object, local_name(f.subject)) for f in site_facts(text)}


@pytest.mark.parametrize(
    ("text", "zone"),
    [
        ("the dig next to the west pathway keeps getting wider", "westPathway"),
        ("mud by the brick stack", "brickStack"),
    ],
)
def test_a_hazard_or_a_condition_naming_no_zone_stays_with_its_landmark(
    text: str, zone: str
) -> None:
    facts = [f for f in site_facts(text) if f.category in ("terrain", "hazard")]
    assert facts and {local_name(f.subject) for f in facts} == {zone}


def test_loose_gravel_rolled_is_gone() -> None:
    text = "the loose gravel patch got rolled this morning"
    (gravel,) = [f for f in site_facts(text) if f.object == INTERO.LooseGravel]
    assert not gravel.polarity


def test_mud_rolled_over_is_still_mud() -> None:
    # "rolled" ends loose gravel only (intero:endedBy in the ontology)
    (mud,) = [
        f
        for f in site_facts("the mud on the ramp got rolled over by a dumper")
        if f.object == INTERO.Mud
    ]
    assert mud.polarity


def test_a_phone_number_is_no_place() -> None:
    text = "I'm off tomorrow, Jo is covering, call her on the site number if the robots play up"
    assert not any(f.place_unresolved for f in site_facts(text))


# --- entry forbidden in other words; a hole "open"; a place swept -------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "Robots shall not enter the ramp before the inspection.",
        "the bots are not to enter the ramp today",
        "amr1 mustn't enter the ramp",
        "keep out the ramp, it's a mess",
    ],
)
def test_entry_forbidden_keeps_robots_out(text: str) -> None:
    rules = [f for f in site_facts(text) if f.predicate == INTERO.keepOut]
    assert [(local_name(f.subject), f.polarity) for f in rules] == [("ramp", True)]


def test_a_hole_said_open_reopens_no_way() -> None:
    text = "there's a trench across the east pathway. The trench is open and unfenced."
    assert not [f for f in site_facts(text) if f.predicate == INTERO.keepOut]


def test_a_way_said_open_again_is_reopened() -> None:
    (rule,) = [f for f in site_facts("the ramp is open again") if f.predicate == INTERO.keepOut]
    assert not rule.polarity


def test_a_place_the_site_does_not_model_said_swept_is_that_place() -> None:
    text = "The back lane is swept clean, no more debris."
    (debris,) = [f for f in site_facts(text) if f.object == INTERO.Debris]
    assert not debris.polarity and debris.place_unresolved


# --- typos of the rules' own words ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "rule", "polarity"),
    [
        ("east pathway no longr one way", INTERO.OneWay, False),
        ("ramp no lnoger one way", INTERO.OneWay, False),
    ],
)
def test_a_typo_of_a_rule_s_word_is_read(text: str, rule: str, polarity: bool) -> None:
    (f,) = [f for f in site_facts(text) if f.object == rule]
    assert f.polarity is polarity


def test_a_typo_of_a_wait_s_word_is_read() -> None:
    kinds = {
        f.precondition.kind
        for f in site_facts("only go into the workspace once it's emmpty")
        if f.precondition is not None
    }
    assert kinds == {"WorkspaceFree"}


def test_a_missed_letter_beats_another_letter_for_a_tie() -> None:
    # "stak" is one edit from "stack" (a letter missed) and from "stay" (one for another)
    facts = site_facts("bot3 lost itself twice by stak B", "harbour")
    assert "stackB" in {local_name(f.subject) for f in facts}


def test_function_words_and_bare_contractions_are_no_typos() -> None:
    # "than" is no "thank", "theyre" no "there": the preferences and the wait stay as said
    text = "rather it used the west pathway than the laydown yard, until theyre done"
    prefs = {
        (local_name(f.subject), f.value)
        for f in site_facts(text)
        if f.category == "path_preference"
    }
    assert ("westPathway", True) in prefs
