"""Mechanisms of issue 16's fifth pass, each in sentences written for these tests (none is from a
gold, blind or paraphrase set), with near misses: a name's head noun before its preposition,
irregular English forms never "corrected", prepositions as typo targets, a distance right before
"off", forbidden manoeuvres, the words of a rule or a limit as no place, names typed with a hyphen
or a space, preference phrases with the robot or more words inside, and things inside a zone.
"""

from __future__ import annotations

import pytest

from nlp.places import PlaceResolver
from tests.nlp.sites import site_extractor, site_facts, site_lexicon


def _summary(text: str, site: str = "riverside") -> set[tuple[str, str, object, str | None]]:
    return {
        (f.category, str(f.object or "").rsplit("#", 1)[-1], f.value, f.subject.rsplit("#", 1)[-1])
        for f in site_facts(text, site)
    }


# --- a name's head noun -----------------------------------------------------------------------


def test_a_lone_head_noun_means_the_one_place_of_that_kind() -> None:
    # riverside's ramp is also "ramp to the yard": a ramp, not a yard
    resolver = PlaceResolver(site_lexicon("riverside"))
    assert resolver.resolve("the yard").iri == "https://example.org/site/riverside#laydownYard"
    # two gates: still an ambiguity, reported
    gate = resolver.resolve("the gate")
    assert gate.iri is None and len(gate.candidates) == 2


# --- typos ------------------------------------------------------------------------------------


@pytest.mark.parametrize("word", ["feet", "geese", "mice"])
def test_an_irregular_english_form_is_never_corrected(word: str) -> None:
    fixed = site_extractor("riverside")._typos.correct(f"keep 3 {word} away")
    assert fixed.changes == ()


@pytest.mark.parametrize(("typed", "meant"), [("thruogh", "through"), ("behnid", "behind")])
def test_a_misspelt_preposition_is_corrected(typed: str, meant: str) -> None:
    fixed = site_extractor("riverside")._typos.correct(f"go {typed} the north gate")
    assert (typed, meant) in fixed.changes


def test_a_distance_in_feet_is_a_margin_in_metres() -> None:
    margins = [f for f in site_facts("keep ten feet off the skip") if f.category == "safety_margin"]
    assert [round(f.value, 3) for f in margins] == [3.048]  # type: ignore[arg-type]


# --- margins ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "40 cm off the formwork stack, boards sticking out",
        "don't get within 2 metres of the tower crane base",
        "3 m from the skip please",
    ],
)
def test_a_distance_kept_from_a_place_is_a_margin(text: str) -> None:
    assert any(f.category == "safety_margin" for f in site_facts(text)), text


def test_a_distance_that_says_where_is_no_margin() -> None:
    facts = site_facts("the pothole is 2 m from the skip")
    assert not any(f.category == "safety_margin" for f in facts)


# --- forbidden manoeuvres ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "rule"),
    [
        ("robots must not pass each other on the ramp", "NoOvertaking"),
        ("overtaking is banned on the west pathway", "NoOvertaking"),
        ("the east pathway is too tight for overtaking", "NoOvertaking"),
        ("reversing isn't permitted in the laydown yard", "NoReversing"),
        ("only one direction allowed on the ramp", "OneWay"),
    ],
)
def test_a_forbidden_manoeuvre_is_a_typed_rule(text: str, rule: str) -> None:
    rules = {(o, s) for c, o, _, s in _summary(text) if c == "traffic_rule"}
    assert any(o == rule for o, _ in rules), rules
    # and the rule's words are no place of their own
    assert all("#" not in s and s in _ZONES for _, s in rules), rules


_ZONES = {"ramp", "westPathway", "eastPathway", "laydownYard"}


@pytest.mark.parametrize(
    "text",
    ["overtaking the dumper was fine, it pulled over", "reversing out of the bay now, wait"],
)
def test_a_manoeuvre_not_forbidden_is_no_rule(text: str) -> None:
    assert not any(c == "traffic_rule" for c, *_ in _summary(text))


def test_a_limit_written_without_a_unit_is_about_the_place_not_its_words() -> None:
    limits = {s for c, _, _, s in _summary("max 0.4 on the ramp") if c == "speed_limit"}
    assert limits == {"ramp"}


# --- names typed with a hyphen or a space -----------------------------------------------------


def test_a_name_typed_with_a_hyphen_or_a_space_is_the_same_place() -> None:
    for text in ("the drop-off area is muddy", "the drop off zone is muddy"):
        assert ("terrain", "Mud", None, "dropZone") in _summary(text), text


# --- preferences ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "site", "place", "value"),
    [
        ("stick with the west pathway today", "riverside", "westPathway", True),
        ("send amr2 down the east pathway", "riverside", "eastPathway", True),
        ("give the loose gravel patch a miss", "riverside", "looseGravelPatch", False),
        ("keep well away from the laydown yard this morning", "riverside", "laydownYard", False),
        ("the laydown yard is flooded, keep the robots off it", "riverside", "laydownYard", False),
        ("customs lane is icy, don't use it", "harbour", "customsLane", False),
        ("could you keep it on the pier road please", "harbour", "pierRoad", True),
        ("when loaded pref customs lane", "harbour", "customsLane", True),
        ("lorries queueing on pier road, avoid", "harbour", "pierRoad", False),
        ("use customs lane in preference to pier road", "harbour", "pierRoad", False),
    ],
)
def test_a_preference_said_in_more_words(text: str, site: str, place: str, value: bool) -> None:
    prefs = {(s, v) for c, _, v, s in _summary(text, site) if c == "path_preference"}
    assert (place, value) in prefs, prefs


def test_going_down_a_way_another_robot_takes_first_is_no_preference() -> None:
    facts = _summary("let amr2 go down the east pathway first", "riverside")
    assert not any(c == "path_preference" for c, *_ in facts), facts
    assert any(c == "task_sequence" for c, *_ in facts), facts


# --- things inside a zone ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "site", "zone"),
    [
        ("fuel leak from the pump on quay 3, slippery", "harbour", "quay3"),
        ("keep 1 m off the kerb along pier road", "harbour", "pierRoad"),
        ("ice on the handrail of the ramp", "riverside", "ramp"),
    ],
)
def test_a_thing_inside_a_zone_gives_the_zone(text: str, site: str, zone: str) -> None:
    subjects = {s for *_, s in _summary(text, site)}
    assert subjects == {zone}, subjects


def test_a_thing_beside_a_zone_stays_a_place_of_its_own() -> None:
    # "by" says near, not inside: the pump is not the quay's
    facts = site_facts("fuel leak from the pump by quay 3, slippery", "harbour")
    assert {f.subject.rsplit("/", 1)[-1] for f in facts} == {"pump"}, facts


# --- whom a note speaks to, the place a note is about, a proposal said to have stopped ------------


@pytest.mark.parametrize(
    "text", ["slow on the ramp, lads", "folks, the ramp is slippery", "ramp's icy, cheers all"]
)
def test_the_crew_a_note_speaks_to_is_not_there(text: str) -> None:
    assert not any(o == "WorkersPresent" for _, o, _, _ in _summary(text)), _summary(text)


@pytest.mark.parametrize("text", ["ramp: mud, workers", "lads working on the ramp"])
def test_people_listed_or_at_work_are_there(text: str) -> None:
    assert any(o == "WorkersPresent" for _, o, _, _ in _summary(text)), _summary(text)


def test_a_sentence_naming_no_place_is_about_the_place_the_note_names() -> None:
    facts = _summary("Quay 3 is wet and slippery. Maximum speed 0.4 m/s.", "harbour")
    assert ("speed_limit", "", 0.4, "quay3") in facts, facts


def test_a_sentence_about_here_stays_the_records() -> None:
    facts = site_facts("The ramp is icy. Here it's fine, 0.4 m/s.")
    limits = [f for f in facts if f.category == "speed_limit"]
    assert [f.subject for f in limits] == ["urn:rec"], limits


@pytest.mark.parametrize(
    "text", ["the gantry has stopped for the wind", "no gantry crane today, too windy"]
)
def test_a_machine_said_to_have_stopped_is_no_operation_now(text: str) -> None:
    crane = {p for _, o, p, _ in _polarities(text, "harbour") if o == "CraneOperation"}
    assert crane <= {False}, crane


def _polarities(text: str, site: str) -> set[tuple[str, str, bool, str]]:
    return {
        (f.category, str(f.object or "").rsplit("#", 1)[-1], f.polarity, f.subject)
        for f in site_facts(text, site)
    }


@pytest.mark.parametrize(
    "text", ["keep it to 2 km/h past the skip", "keep it to the left on the ramp"]
)
def test_keeping_it_to_a_speed_or_a_side_is_no_preference(text: str) -> None:
    assert not any(c == "path_preference" for c, *_ in _summary(text)), _summary(text)


def test_keeping_the_robot_out_of_a_place_is_no_entry() -> None:
    rules = {
        s
        for c, _, _, s in _summary("keep the robots out of the laydown yard")
        if c == "traffic_rule"
    }
    assert rules == {"laydownYard"}, rules


def test_take_care_names_no_place() -> None:
    facts = site_facts("the ramp is slippery, so take care")
    assert {f.subject.rsplit("#", 1)[-1] for f in facts} == {"ramp"}, facts


# --- shorthand, a zone's part, nouns of a state ----------------------------------------------


@pytest.mark.parametrize(
    ("typed", "meant"),
    [
        *(("@", "at"), ("w/", "with"), ("outta", "out of"), ("thru", "through"), ("&", "and")),
        *(("isnt", "isn't"), ("hasnt", "hasn't"), ("doesnt", "doesn't")),
    ],
)
def test_shorthand_is_written_out(typed: str, meant: str) -> None:
    fixed = site_extractor("riverside")._typos.correct(f"mud {typed} the ramp")
    assert fixed.text == f"mud {meant} the ramp"
    assert fixed.to_original(len(f"mud {meant} ")) == len(f"mud {typed} ")  # spans map back


def test_shorthand_inside_a_word_is_left_alone() -> None:
    fixed = site_extractor("riverside")._typos.correct("email amr1@site or R&D, the thruway")
    assert all(old not in ("@", "&") for old, _ in fixed.changes)
    assert "thruway" in fixed.text


def test_a_zone_and_its_part_typed_together_give_the_zone() -> None:
    facts = _summary("wet concrete @ block A entrance, stay off")
    assert {s for *_, s in facts} == {"blockA"}, facts


@pytest.mark.parametrize(
    "text",
    [
        "mooring operations in progress at berth 4, crew on the quay",
        "berth 4 is in use at the moment",
    ],
)
def test_a_state_or_a_time_is_no_place(text: str) -> None:
    places = {f.subject.rsplit("/", 1)[-1] for f in site_facts(text, "harbour")}
    assert places and not places & {"progress", "moment", "use", "the-moment"}, places


# --- where something comes from is not where it is --------------------------------------------


def test_where_a_condition_comes_from_is_not_its_place() -> None:
    facts = _summary("visibility is poor at berth 5, glare off the water, slow to 0.6", "harbour")
    assert {s for *_, s in facts} == {"berth5"}, facts


def test_a_source_alone_is_still_the_place() -> None:
    facts = site_facts("dust blowing off the grain hoppers, 0.5 max", "harbour")
    assert {f.subject.rsplit("/", 1)[-1] for f in facts} == {"grain-hoppers"}, facts


# --- above, this location, robots -------------------------------------------------------------


def test_a_crane_working_above_a_place_is_about_that_place() -> None:
    facts = _summary("the gantry crane is hoisting containers above quay 3", "harbour")
    assert {s for c, _, _, s in facts if c == "hazard"} == {"quay3"}, facts


@pytest.mark.parametrize(
    "text",
    [
        "narrow gap between the boxes at this location",
        "sliding on loose gravel at its current position",
    ],
)
def test_this_location_is_the_records_place(text: str) -> None:
    assert {f.subject for f in site_facts(text, "harbour")} == {"urn:rec"}


def test_robots_are_no_place() -> None:
    facts = site_facts("wait till berth 5 is clear of other robots", "harbour")
    gates = [f.precondition.gates for f in facts if f.precondition is not None]
    assert gates == ["https://example.org/site/harbour#berth5"], facts


# --- a standing rule until some work is done ----------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "robots stay out of customs lane till the inspection is done",
        "avoid pier road until the resurfacing is finished",
    ],
)
def test_a_rule_until_work_is_done_is_the_rule_alone(text: str) -> None:
    cats = {c for c, *_ in _summary(text, "harbour")}
    assert cats and "task_sequence" not in cats, cats


def test_not_going_in_until_work_is_done_is_a_wait() -> None:
    facts = _summary("don't enter berth 5 until the lashing is done", "harbour")
    assert ("task_sequence", "TaskCompleted") in {(c, o) for c, o, *_ in facts}, facts


@pytest.mark.parametrize(
    "text",
    [
        "taxis dropping off for the ferry on pier road",
        "the pallets get dropped off at berth 5 at noon",
        "the gps keeps dropping out on quay 3",
    ],
)
def test_dropping_off_a_delivery_or_a_signal_is_no_falling_debris(text: str) -> None:
    assert "FallingDebris" not in {o for _, o, _, _ in _summary(text, "harbour")}


def test_things_dropping_off_something_still_fall() -> None:
    assert "FallingDebris" in {
        o for _, o, _, _ in _summary("bits keep dropping off the gantry", "harbour")
    }


@pytest.mark.parametrize(
    "text", ["the cranes have stopped working berth 5", "the gantry crane is idle tonight"]
)
def test_a_machine_stopped_or_idle_is_no_operation(text: str) -> None:
    crane = {p for _, o, p, _ in _polarities(text, "harbour") if o == "CraneOperation"}
    assert crane <= {False}, crane


@pytest.mark.parametrize(
    "text",
    ["the fish market lane is empty of people now", "everybody's cleared out of quay 3, go ahead"],
)
def test_everyone_gone_is_nobody_there(text: str) -> None:
    people = {p for _, o, p, _ in _polarities(text, "harbour") if o == "WorkersPresent"}
    assert people == {False}, people


@pytest.mark.parametrize(
    ("text", "polarity"),
    [
        ("localisation on the ramp is functioning normally again", False),
        ("the gps is working really well on the ramp", False),
        ("keeps getting lost on the ramp", True),
    ],
)
def test_positioning_said_in_other_words(text: str, polarity: bool) -> None:
    loss = {p for c, _, p, _ in _polarities(text, "riverside") if c == "localization"}
    assert loss == {polarity}, loss


def test_concrete_that_has_cured_is_wet_concrete_ended() -> None:
    facts = _polarities("berth 5 concrete has cured now", "harbour")
    assert ("terrain", "WetConcrete", False, "https://example.org/site/harbour#berth5") in facts
    assert not any(o == "PavedGround" for _, o, _, _ in facts), facts


def test_cured_concrete_as_a_surface_is_paved_ground() -> None:
    assert ("terrain", "PavedGround", True, "quay3") in _summary_polar("quay 3 is cured concrete")


def _summary_polar(text: str) -> set[tuple[str, str, bool, str]]:
    return {(c, o, p, s.rsplit("#", 1)[-1]) for c, o, p, s in _polarities(text, "harbour")}


def test_in_motion_is_no_place() -> None:
    facts = site_facts("the gantry crane is in motion, keep 4 m clear", "harbour")
    assert not any(f.subject.endswith("/motion") for f in facts), facts


def test_a_phrase_whose_words_recur_is_read_in_its_tightest_window() -> None:
    # "one ... robot at ... time" has two "one"s: which one the phrase takes had depended on the
    # hash order of its lemma bag, so the evidence differed between runs (PYTHONHASHSEED 1 and 3)
    doc = site_extractor("riverside").nlp("only one robot at one time on the ramp")
    mentions = site_extractor("riverside")._matcher.mentions(doc)
    narrow = [m for m in mentions if m.kind == "hazard"]
    assert [m.text for m in narrow] == ["robot at one time"]


@pytest.mark.parametrize(
    "text",
    [
        # a ground's word naming a thing by what it holds or makes
        "the ice delivery is late, wait for it at berth 5",
        "the sand lorry is parked on quay 3",
        "gravel bags stacked along berth 5",
    ],
)
def test_a_grounds_word_naming_a_thing_is_no_ground(text: str) -> None:
    terrain = {o for c, o, _, _ in _summary_polar(text) if c == "terrain"}
    assert not terrain, terrain


@pytest.mark.parametrize(
    ("text", "terrain"),
    [
        # near misses: the ground itself, said with a noun after it
        ("ice patch on quay 3", "Ice"),
        ("sand drifts along quay 3", "Sand"),
        # what the thing held, spilled on the ground
        ("the sand delivery got tipped all over quay 3", "Sand"),
    ],
)
def test_a_grounds_word_before_a_noun_of_the_ground_is_the_ground(text: str, terrain: str) -> None:
    assert terrain in {o for c, o, _, _ in _summary_polar(text) if c == "terrain"}
