"""Rationale understanding that generalises (issue 16): one test per kind of miss, in sentences
written for these tests (none is from a gold set), plus resolving a place into planning.
"""

from __future__ import annotations

import datetime as dt
from functools import cache
from typing import Any

import pytest

from kg import Store
from kg.compile import compile_site
from kg.regions import load_regions
from nlp.extract import Context, RationaleExtractor
from nlp.facts import Fact
from nlp.grounding import ground_record
from nlp.language import load_language
from nlp.places import PlaceResolver, resolve_place, unresolved_places, zone_at
from nlp.records import RationaleRecord
from nlp.storage import PLACE_BASE, store_extraction
from nlp.typos import TypoCorrector
from ontology.namespaces import INTERO
from tests.nlp.sites import site_lexicon, site_store

SITE = "https://example.org/site/riverside#"
HB = "https://example.org/site/harbour#"
T0 = dt.datetime(2026, 5, 4, 7, 0, tzinfo=dt.UTC)


@cache
def _extractor(site: str = "riverside", model: bool = True) -> RationaleExtractor:
    return RationaleExtractor(
        load_language(), site_lexicon(site), semantic="default" if model else None
    )


def _facts(text: str, site: str = "riverside", subject: str = "urn:rec") -> list[Fact]:
    return list(_extractor(site).extract(text, Context(subject=subject)).facts)


def _one(text: str, category: str, site: str = "riverside") -> Fact:
    found = [f for f in _facts(text, site) if f.category == category]
    assert len(found) == 1, (text, found)
    return found[0]


# --- grounding by meaning ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "zone"),
    [
        ("puddles right across the laydown", "laydownYard"),  # a shortened name
        ("big ruts all down the haul rd", "westPathway"),  # an abbreviation
        ("mud in front of blok A", "blockA"),  # a typo in the name
        ("potholes along the EP", "eastPathway"),  # initials
        ("fish mkt lane is flooded", None),  # harbour: an abbreviated word
        ("puddles along the eastern footpath", "eastPathway"),  # direction adjective, synonym
        ("loose gravel by entrance no. 1", "northGate"),  # "entrance no. 1" is gate 1
        ("mud round the crane pad", "towerCraneBase"),  # a synonym of the head noun
        ("ruts past the block pile", "brickStack"),
        ("debris at the edge of the hole", "excavationZone"),  # a part of a place: the place
        ("ice at the far end of the laydown", "laydownYard"),
    ],
)
def test_a_place_named_the_way_people_name_it_is_linked(text: str, zone: str | None) -> None:
    site = "harbour" if zone is None else "riverside"
    want = HB + "fishMarketLane" if zone is None else SITE + zone
    facts = [f for f in _facts(text, site) if f.category == "terrain"]
    assert facts and all(f.subject == want and not f.place_unresolved for f in facts), facts


def test_a_lone_generic_place_word_here_is_the_record_place() -> None:
    # "the track here": the track the robot is on, not the pathway that a synonym would give
    (f,) = _facts("cables across the track here")
    assert f.object == INTERO.ElectricalHazard and f.subject == "urn:rec"


def test_two_places_that_fit_equally_are_reported_not_guessed() -> None:
    resolver = PlaceResolver(site_lexicon("harbour"))
    match = resolver.resolve("the lane")  # pier road? fish market lane? customs lane?
    assert match.iri is None
    berth = resolver.resolve("berth 6")  # a number decides: not berth 5
    assert berth.iri is None


def test_a_fact_with_no_place_attaches_to_the_zone_holding_the_record_cell() -> None:
    store = site_store()
    rec = RationaleRecord(text="slippery here", id="z1", cell=(66, 68), site=SITE + "riverside")
    grounding = ground_record(rec, site_lexicon("riverside"), store=store)
    assert grounding.location == SITE + "ramp"  # the ramp holds cell (66, 68)
    outside = RationaleRecord(text="slippery", id="z2", cell=(45, 50), site=SITE + "riverside")
    assert str(ground_record(outside, site_lexicon("riverside"), store=store).location).endswith(
        "cell-45-50"
    )
    regions = load_regions(store, SITE + "map", shape=(80, 120), res=0.5)
    # the muddy area lies inside the west pathway: the smaller, more specific zone wins
    assert zone_at(regions, site_lexicon("riverside"), (30, 5)) == SITE + "muddyArea"


# --- places the site does not model -------------------------------------------------------------


def test_an_unknown_place_is_kept_not_pinned_on_the_record_cell() -> None:
    f = _one("oil spill next to the welfare cabin", "terrain")
    assert f.object == INTERO.Slippery
    assert f.place_unresolved and f.subject and f.subject.startswith(PLACE_BASE)
    assert f.zone_label == "welfare cabin" and f.subject != "urn:rec"


@pytest.mark.parametrize(
    ("text", "value", "words"),
    [
        ("stick to the track along the river wall", True, "track along the river wall"),
        ("stay off the lane behind the canteen", False, "lane behind the canteen"),
    ],
)
def test_a_preference_for_an_unknown_route_is_kept(text: str, value: bool, words: str) -> None:
    f = _one(text, "path_preference")
    assert f.value is value and f.place_unresolved and f.zone_label == words


def test_the_other_one_of_two_routes_is_its_own_place() -> None:
    facts = _facts("go by the west track, the east one is shut")
    pref = [f for f in facts if f.category == "path_preference"]
    shut = [f for f in facts if f.predicate == INTERO.keepOut]
    assert pref[0].zone_label == "west track" and pref[0].value is True
    assert shut[0].zone_label == "east track" and shut[0].subject != "urn:rec"


def test_an_unresolved_place_takes_effect_in_planning_once_resolved() -> None:
    store = site_store()
    rec = RationaleRecord(
        text="keep out of the paint store", id="u1", time=T0, site=SITE + "riverside"
    )
    ex = _extractor()
    extraction = ex.extract(rec.text, Context())
    (fact,) = [f for f in extraction.facts if f.predicate == INTERO.keepOut]
    assert fact.place_unresolved
    store_extraction(store, rec, extraction, source="test")
    listed = unresolved_places(store)
    assert [str(r["label"]) for r in listed] == ["paint store"]
    now = T0 + dt.timedelta(hours=1)
    yard = (66, 30)  # a cell of the laydown yard
    before = compile_site(store, SITE + "riverside", now=now, use_cache=False)
    assert not before.blocked[yard]
    resolve_place(store, fact.subject or "", zone=SITE + "laydownYard")
    after = compile_site(store, SITE + "riverside", now=now, use_cache=False)
    assert after.blocked[yard]  # the same stored fact, no re-ingestion
    assert unresolved_places(store) == []


# --- learned layer, typos ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "obj"),
    [
        ("robot has no clue where it is", INTERO.LocalisationLoss),
    ],
)
def test_the_learned_layer_proposes_what_the_words_missed(text: str, obj: str) -> None:
    assert obj in {f.object for f in _facts(text)}
    # the rules alone find nothing in these words: the model made the difference
    rules = _extractor(model=False).extract(text, Context(subject="urn:rec")).facts
    assert obj not in {f.object for f in rules}


def test_the_learned_layer_leaves_chatter_alone() -> None:
    for text in ("cheers mate", "will ring you later", "testing the button"):
        assert _facts(text) == [], text


@pytest.mark.parametrize(
    ("text", "obj"),
    [
        ("positioning is unreliable by the steel frame", INTERO.LocalisationLoss),
        ("it's saturated here, the tyres dig in", INTERO.Mud),
    ],
)
def test_paraphrases_people_type_are_in_the_lexicon(text: str, obj: str) -> None:
    got = {f.object for f in _facts(text)}
    assert obj in got and INTERO.Excavation not in got  # "dig in" is no excavation


@pytest.mark.parametrize(
    ("text", "obj"),
    [("muddd all over, slow", INTERO.Mud), ("potholse by the skip", INTERO.Pothole)],
)
def test_typos_of_lexicon_words_are_read(text: str, obj: str) -> None:
    assert obj in {f.object for f in _facts(text)}


def test_typo_correction_keeps_spans_in_the_typed_text() -> None:
    corrector = TypoCorrector(["gravel", "closed"], known=["road"])
    fixed = corrector.correct("road cloesd, loose gravvel")
    assert fixed.text == "road closed, loose gravel"
    start = fixed.text.index("gravel")
    assert fixed.original[fixed.to_original(start) :].startswith("gravvel")
    assert corrector.correct("road closed").text == "road closed"  # nothing to do


def test_the_stem_of_a_contraction_is_not_corrected() -> None:
    # "aren" is one letter from "area": "the cables aren't live" must keep its negation
    corrector = TypoCorrector(["area", "gravel"], known=["cables", "live"])
    assert corrector.correct("the cables aren't live").text == "the cables aren't live"
    assert corrector.correct("the gravle isn't loose").text == "the gravel isn't loose"


def test_a_short_word_with_er_is_no_inflection_that_hides_a_typo() -> None:
    # "seter" is no "set" + "er": it is "steer" with two letters swapped; "wider" is "wide"'s
    corrector = TypoCorrector(["steer", "there", "widen"], known=["set", "the", "wide"])
    assert corrector.correct("seter round it, theer").text == "steer round it, there"
    assert corrector.correct("wider now").text == "wider now"


def test_only_real_inflections_hide_a_typo() -> None:
    # "closd" is no "clos" + "d", "workes" no "work" + "es", "cabls" no "cable" + "s"
    corrector = TypoCorrector(["closed", "works", "cables"], known=["close", "work", "cable"])
    assert corrector.correct("closd").text == "closed"
    assert corrector.correct("roadworkes").text == "roadworkes"  # too far from any word
    assert corrector.correct("workes and cabls").text == "works and cables"
    assert corrector.correct("closed works, cables").text == "closed works, cables"


def test_a_key_pressed_twice_in_a_known_word_gives_that_word() -> None:
    corrector = TypoCorrector(["stopping", "slow"], known=["swap", "swapping"])
    assert corrector.correct("swwapping").text == "swapping"
    assert corrector.correct("sloww").text == "slow"


def test_a_tie_goes_to_the_commonest_slip() -> None:
    # one edit each: "stak" misses a letter of "stack" and swaps one of "stay"
    corrector = TypoCorrector(["stack", "stay", "puddles", "puddle"])
    assert corrector.correct("by stak B").text == "by stack B"
    assert corrector.correct("puddels").text == "puddles"


def test_a_plural_in_ys_of_a_noun_in_y_is_its_plural() -> None:
    corrector = TypoCorrector(["lorries"], known=["lorry", "day", "key", "city"])
    assert corrector.correct("two lorrys and three citys").text == "two lorries and three cities"
    # near misses: a vowel before the "y" makes "ys" right; an unknown word stays
    assert corrector.correct("keys for two days").text == "keys for two days"
    assert corrector.correct("the glorys").text == "the glorys"


# --- typed traffic rules ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "rule", "detail"),
    [
        ("the pier road is one-way only, north to south", "OneWay", "north to south"),
        ("give way to the forklifts on customs lane", "GiveWay", "the forklifts on customs lane"),
        ("keep left along pier road", "KeepLeft", None),
        ("keep to the right on the pier", "KeepRight", None),
        ("no reversing on quay 3", "NoReversing", None),
        ("do not overtake on the customs lane", "NoOvertaking", None),
    ],
)
def test_traffic_rules_are_typed_individuals(text: str, rule: str, detail: str | None) -> None:
    f = _one(text, "traffic_rule", site="harbour")
    assert f.object == INTERO[rule] and f.predicate == INTERO.trafficRule
    assert f.detail == detail
    assert f.subject is not None and f.subject.startswith(HB)


def test_no_entry_is_keep_out_and_one_way_is_not_a_hazard() -> None:
    (f,) = _facts("no bots inside quay 3 today", site="harbour")
    assert (f.category, f.predicate, f.value) == ("traffic_rule", INTERO.keepOut, True)
    facts = _facts("customs lane one way only", site="harbour")
    assert [(f.category, f.object) for f in facts] == [("traffic_rule", INTERO.OneWay)]


def test_a_rule_that_is_lifted_is_negated() -> None:
    f = _one("pier road isn't one way any more", "traffic_rule", site="harbour")
    assert f.object == INTERO.OneWay and f.polarity is False


# --- negation -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "rubble all over since the scaffolders left",
        "sand all over the ramp since the lorry left",
    ],
)
def test_a_verb_of_leaving_with_its_own_subject_negates_nothing(text: str) -> None:
    conditions = [f for f in _facts(text) if f.category == "terrain"]
    assert conditions and all(f.polarity for f in conditions), conditions


@pytest.mark.parametrize(
    "text",
    ["the ramp is not icy anymore", "no longer any mud on the ramp", "ramp cleared of debris"],
)
def test_negation_scope_cues_negate(text: str) -> None:
    conditions = [f for f in _facts(text) if f.category == "terrain"]
    assert conditions and not any(f.polarity for f in conditions), conditions


def test_dry_ground_is_a_condition_of_its_own() -> None:
    (f,) = [f for f in _facts("the ramp has dried out") if f.category == "terrain"]
    assert (f.object, f.polarity, f.subject) == (INTERO.DryGround, True, SITE + "ramp")


def _store_with_mentions(texts: list[str]) -> Store:
    store = site_store()
    ex = _extractor()
    for i, text in enumerate(texts):
        rec = RationaleRecord(text=text, id=f"m{i}", time=T0 + dt.timedelta(minutes=i))
        store_extraction(store, rec, ex.extract(text, Context()), source="test")
    return store


def test_one_mentioned_place_serves_every_record_that_names_it() -> None:
    store = _store_with_mentions(["rubble by the paint store", "keep 2 m from the paint store"])
    rows: list[dict[str, Any]] = unresolved_places(store)
    assert len(rows) == 1 and int(str(rows[0]["facts"])) == 2
    assert str(rows[0]["place"]).startswith(PLACE_BASE)


# --- conditions stated by what happens -----------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "polarity"),
    [
        ("the laser scanner keeps failing beside the glass walls", True),
        ("odometry drifting badly on the ramp", True),
        ("it thinks it's somewhere else again", True),
        ("gnss solid again by the north gate", False),
    ],
)
def test_localisation_is_read_from_what_the_sensor_does(text: str, polarity: bool) -> None:
    f = _one(text, "localization")
    assert f.object == INTERO.LocalisationLoss and f.polarity is polarity
    # the rules alone read it: no model needed
    rules = _extractor(model=False).extract(text, Context(subject="urn:rec")).facts
    assert [x.polarity for x in rules if x.category == "localization"] == [polarity]


def test_nobody_at_a_place_is_the_absence_of_workers() -> None:
    f = _one("no one left on the ramp", "hazard")
    assert (f.object, f.polarity, f.subject) == (INTERO.WorkersPresent, False, SITE + "ramp")


def test_an_object_not_there_yet_is_a_precondition() -> None:
    f = _one("formwork panels still not at the drop zone yet", "task_sequence")
    assert f.object == INTERO.ObjectAvailableAt
    assert f.precondition is not None and f.precondition.at_zone == SITE + "dropZone"
    # a condition that is not there yet is no precondition
    assert [x.category for x in _facts("the ramp isn't dry yet")] == ["terrain"]


def test_a_precondition_at_an_unknown_place_is_kept_unresolved() -> None:
    f = _one("hold until robot 3 has left the wash bay", "task_sequence")
    assert f.place_unresolved and f.precondition is not None
    assert f.precondition.gates is not None and f.precondition.gates.startswith(PLACE_BASE)


def test_a_precondition_with_no_place_gates_the_record_place() -> None:
    f = _one("wait for robot 2 to finish unloading", "task_sequence")
    assert f.precondition is not None and f.precondition.gates == "urn:rec"


@pytest.mark.parametrize(
    ("text", "obj"),
    [
        ("snoww on the ramp", INTERO.Snow),  # a key pressed twice
        ("puddels by the skip", INTERO.Puddle),  # two keys swapped (ties with a missed key)
    ],
)
def test_the_commonest_slips_decide_a_tie_between_corrections(text: str, obj: str) -> None:
    assert obj in {f.object for f in _facts(text)}


@pytest.mark.parametrize(
    ("text", "obj", "polarity"),
    [
        ("the ice on the ramp still hasn't melted", INTERO.Ice, True),
        ("the tower crane is not working today", INTERO.CraneOperation, False),
        ("rebar offcuts have been picked up off the ramp", INTERO.Rebar, False),
    ],
)
def test_negation_inside_and_around_a_phrase(text: str, obj: str, polarity: bool) -> None:
    assert (obj, polarity) in {(f.object, f.polarity) for f in _facts(text)}


def test_the_learned_layer_does_not_propose_the_opposite_of_what_is_said() -> None:
    # "still wet" lies near "dry" in the embedding space: a condition that ends others must be
    # said in words
    assert INTERO.DryGround not in {f.object for f in _facts("fresh slab, still wet, stay off")}


@pytest.mark.parametrize(
    ("text", "rule"),
    [
        ("the laydown yard is a slow zone from today", "SlowZone"),
        ("the east pathway is the designated robot lane", "PreferredLane"),
    ],
)
def test_slow_zones_and_preferred_lanes_are_typed_rules(text: str, rule: str) -> None:
    rules = [f for f in _facts(text) if f.category == "traffic_rule"]
    assert [f.object for f in rules] == [INTERO[rule]]


@pytest.mark.parametrize(
    "text",
    [
        "waiting on the pallet of blocks to arrive at the drop zone before robot 2 goes",
        "the bricks need to be at the drop zone b4 robot 2 moves",
        "pallet of tiles isnt at the drop zone yet, hold",
    ],
)
def test_an_awaited_object_is_the_precondition_even_with_a_robot_named(text: str) -> None:
    f = _one(text, "task_sequence")
    assert f.object == INTERO.ObjectAvailableAt
    assert f.precondition is not None and f.precondition.at_zone == SITE + "dropZone"


def test_vehicles_named_as_a_cause_or_a_purpose_are_no_traffic_there() -> None:
    assert INTERO.VehicleTraffic not in {f.object for f in _facts("ruts from the dumpers here")}
    assert INTERO.VehicleTraffic in {f.object for f in _facts("watch out for trucks here")}


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("let robot 2 through first", "PathwayClearedBy"),
        ("give robot 2 a minute to clear the east pathway", "PathwayClearedBy"),
        ("the workspace needs to be empty before you go in", "WorkspaceFree"),
        ("go when the handover area is free", "WorkspaceFree"),
        ("after robot 2 unloads, go", "TaskCompleted"),
    ],
)
def test_orders_of_work_people_type(text: str, kind: str) -> None:
    assert _one(text, "task_sequence").object == INTERO[kind]


def test_a_misspelling_kept_inside_a_longer_name_is_still_corrected_alone() -> None:
    # "narow" is a word of the altLabel "narow passage" only: alone it is a typo of "narrow"
    assert INTERO.NarrowPassage in {f.object for f in _facts("narow between the skip and fence")}
