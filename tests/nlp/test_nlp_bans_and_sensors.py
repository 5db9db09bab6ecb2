"""Robots banned from under a load, a negation that does not reach an adverbial clause, a
sensor said to be bad, the wind's speed, a letter O for a zero, initials typed lower case and a
place called what its description calls it (sentences written for these tests; none is from a
gold, blind or paraphrase set), with near misses."""

from __future__ import annotations

import pytest

from nlp.language import load_language
from nlp.lexicon import LexEntry
from nlp.places import described_as
from nlp.typos import TypoCorrector
from ontology.namespaces import INTERO
from tests.nlp.sites import fact_claims, local_name, site_facts


def _claims(text: str, site: str = "harbour") -> set[tuple[str, str, bool]]:
    return fact_claims(text, site)


# --- "no robot under the boxes": a ban, the load is there ---------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "No robot under the boxes on quay 3.",
        "no robots beneath the hook at berth 5 this morning",
        "nothing passes under the spreader on quay 3",
        "no one under the load at berth 5",
    ],
)
def test_a_ban_on_going_under_a_load_is_the_load_overhead(text: str) -> None:
    assert ("hazard", "OverheadLoad", True) in _claims(text), site_facts(text, "harbour")
    assert ("hazard", "OverheadLoad", False) not in _claims(text)


@pytest.mark.parametrize(
    "text",
    ["nothing hanging over quay 3 now", "nothing swinging over berth 5 now"],
)
def test_nothing_overhead_is_still_no_load(text: str) -> None:
    assert ("hazard", "OverheadLoad", False) in _claims(text), site_facts(text, "harbour")


def test_no_vehicles_is_still_no_traffic() -> None:
    claims = _claims("gate 1 quiet, no vehicles about", "riverside")
    assert ("hazard", "VehicleTraffic", False) in claims
    assert ("hazard", "VehicleTraffic", True) not in claims


# --- a negation and the clause it governs ----------------------------------------------------


def test_a_negated_sight_does_not_negate_the_dark_of_its_adverbial_clause() -> None:
    claims = _claims("can't see a thing round the cold store once it's dark")
    assert ("hazard", "LimitedVisibility", True) in claims
    assert not any(not pol for _, _, pol in claims), claims


# --- a sensor said to be bad ------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "GPS is junk next to the tower crane, amr2 jumped on the map",
        "the lidar is rubbish by the crane today",
    ],
)
def test_a_sensor_said_to_be_rubbish_is_positioning_not_debris(text: str) -> None:
    claims = _claims(text, "riverside")
    assert ("localization", "LocalisationLoss", True) in claims, site_facts(text, "riverside")
    assert not any(obj == "Debris" for _, obj, _ in claims)


def test_rubbish_on_the_ground_is_still_debris() -> None:
    assert ("terrain", "Debris", True) in _claims("rubbish all over the east lane", "riverside")


# --- numbers, words and initials -----------------------------------------------------------


def test_the_wind_forecast_to_exceed_a_speed_is_no_limit() -> None:
    facts = site_facts("Wind speeds are forecast to exceed 20 m/s this afternoon.", "riverside")
    assert not [f for f in facts if f.category == "speed_limit"]
    (limit,) = [
        f
        for f in site_facts("robots to exceed 0.5 m/s nowhere on the ramp", "riverside")
        if f.category == "speed_limit"
    ]
    assert limit.value == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("text", "value"), [("keeping it at o.2 on the ramp", 0.2), ("O.35 max on the ramp", 0.35)]
)
def test_a_letter_o_for_a_zero_is_the_zero(text: str, value: float) -> None:
    (limit,) = [f for f in site_facts(text, "riverside") if f.category == "speed_limit"]
    assert limit.value == pytest.approx(value)
    assert local_name(limit.subject) == "ramp"


def test_initials_typed_lower_case_name_the_place() -> None:
    facts = site_facts("amr2 stopped nr tc, crane slewing with a load", "riverside")
    crane = [f for f in facts if f.object == INTERO.CraneOperation]
    assert crane
    assert {local_name(f.subject) for f in crane} == {"towerCraneBase"}
    # a word of grammar is no initials: "so" is not the site office
    assert all(
        local_name(f.subject) != "siteOffice"
        for f in site_facts("mud by the gate so slow down", "riverside")
    )


# --- a place called what its description calls it ----------------------------------------------


def _zone(name: str, phrases: tuple[str, ...], comment: str) -> LexEntry:
    return LexEntry(f"urn:x:{name}", "zone", phrases[0], phrases, comment=comment)


def test_the_noun_a_description_calls_a_place_names_it() -> None:
    entries = [
        _zone("pad", ("work pad",), "Paved slab at the foot of the block where the arm works."),
        _zone("gate", ("north gate",), "Delivery trucks come in here and unload."),
        _zone("low", ("wet corner",), "Low ground beside the dig where run-off collects."),
        _zone("yard", ("laydown yard",), "Gravel yard by the south gate."),
        _zone("apron", ("drop zone",), "Gravel apron inside the gate; an apron of hardcore."),
        _zone("apron2", ("car park",), "Tarmac apron by the office."),
    ]
    found = described_as(load_language(), entries)
    # a clause says nothing the place is; "ground" is too general; "yard" is a name already;
    # two places described as an apron make "apron" neither
    assert found == {"urn:x:pad": "slab"}


def test_a_site_place_named_by_its_description_takes_the_fact() -> None:
    facts = site_facts("oil spill on the slab by the panda, slippy", "riverside")
    assert {(f.category, local_name(f.subject)) for f in facts} == {("terrain", "workspace")}
    assert not any(f.place_unresolved for f in facts)


# --- words typed short ----------------------------------------------------------------------


def test_a_vehicle_before_a_verb_the_parser_takes_for_a_noun_is_traffic() -> None:
    # "truck backing in" parses as a compound noun ("the truck backing")
    assert ("hazard", "VehicleTraffic", True) in _claims("truck backing in at gate 1", "riverside")
    # a vehicle naming a thing is still no traffic
    assert not _claims("the truck driver is at gate 1", "riverside")


def test_the_g_left_off_a_verb_in_ing_is_read() -> None:
    corrector = TypoCorrector(["slow"], known=["back", "spin", "nothing", "cabin", "lift"])
    fixed = corrector.correct("backin in, spinnin, nothin, liftin; the cabin stays")
    assert fixed.text == "backing in, spinning, nothing, lifting; the cabin stays"


@pytest.mark.parametrize(
    ("text", "place"),
    [("mud by blk A", "blockA"), ("puddles all down the haul rd", "westPathway")],
)
def test_shorthand_of_place_words_is_read(text: str, place: str) -> None:
    facts = site_facts(text, "riverside")
    assert facts
    assert {local_name(f.subject) for f in facts} == {place}, facts


def test_people_walking_out_blind_tell_a_blind_corner() -> None:
    claims = _claims("careful at the corner of the brick stack, lads step out blind", "riverside")
    assert ("hazard", "BlindCorner", True) in claims


def test_an_arrival_awaited_with_is_shortened_to_s() -> None:
    # "the rebar's on": the parser reads a possessive; it is the rebar arriving
    (wait,) = [
        f
        for f in site_facts("dont go before the rebar's on the drop zone", "riverside")
        if f.category == "task_sequence"
    ]
    assert wait.precondition is not None
    assert wait.precondition.kind == "ObjectAvailableAt"


def test_a_way_gone_instead_without_a_preposition_is_preferred() -> None:
    facts = site_facts("amr2 avoid the haul road, go east lane instead", "riverside")
    prefs = {(local_name(f.subject), f.value) for f in facts if f.category == "path_preference"}
    assert prefs == {("westPathway", False), ("eastPathway", True)}
    assert not [
        f for f in site_facts("go slow instead", "riverside") if f.category == "path_preference"
    ]


# --- "the far end of it", "the route" -------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "the laydown yard is fine, but mud along the far end of it",
        "the storage yard by the back gate is dry, puddles along the south edge of it though",
    ],
)
def test_a_part_of_it_is_of_the_place_named_before(text: str) -> None:
    facts = [f for f in site_facts(text, "riverside") if f.category == "terrain"]
    wet = [f for f in facts if f.object in (INTERO.Mud, INTERO.Puddle)]
    assert wet
    assert {local_name(f.subject) for f in wet} == {"laydownYard"}
    assert not any(f.place_unresolved for f in facts)


def test_a_route_said_muddy_is_no_route_preferred() -> None:
    facts = site_facts("the route past the site office is muddy", "riverside")
    assert not [f for f in facts if f.category == "path_preference"]
    assert any(f.object == INTERO.Mud for f in facts)
    # the verb still routes
    (pref,) = [
        f
        for f in site_facts("route it via the east lane", "riverside")
        if f.category == "path_preference"
    ]
    assert pref.value is True


# --- people stop work, things wash up ---------------------------------------------------------


@pytest.mark.parametrize(
    "text", ["the crew have knocked off in the laydown yard", "lads have clocked off on the ramp"]
)
def test_people_knocking_off_end_their_presence_and_drop_nothing(text: str) -> None:
    claims = _claims(text, "riverside")
    assert ("hazard", "WorkersPresent", False) in claims
    assert not any(obj == "FallingDebris" or pol for _, obj, pol in claims), claims


def test_things_knocked_off_a_height_still_fall() -> None:
    claims = _claims("bricks knocked off the scaffold onto the east lane", "riverside")
    assert ("hazard", "FallingDebris", True) in claims
    assert ("hazard", "WorkersPresent", True) in _claims(
        "the lads knocked a cone over on the ramp", "riverside"
    )


def test_what_washed_up_is_there() -> None:
    claims = _claims("seaweed washed up on the pier, slippery")
    assert ("terrain", "Slippery", True) in claims
    assert ("terrain", "Slippery", False) not in claims
    assert ("terrain", "Slippery", False) in _claims("the pier's been washed off, not slippery now")


# --- concrete that has set ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "text", ["the concrete has set on berth 5 now", "concrete's set on berth 5, all good"]
)
def test_concrete_said_set_is_wet_concrete_ended(text: str) -> None:
    assert ("terrain", "WetConcrete", False) in _claims(text), site_facts(text, "harbour")


@pytest.mark.parametrize(
    "text",
    [
        "the concrete pump is set up on berth 5, keep 4 m from it",
        "the concrete on berth 5 hasn't set yet",
        "wait till the concrete has set on berth 5",
    ],
)
def test_concrete_not_said_set_ends_nothing(text: str) -> None:
    assert ("terrain", "WetConcrete", False) not in _claims(text), site_facts(text, "harbour")


# --- distances said other ways ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "value", "place"),
    [
        ("no closer than 2 m to the crane base", 2.0, "towerCraneBase"),
        ("3 m exclusion zone around the skip", 3.0, "wasteSkip"),
        ("stand off 1.5m from the dig barrier", 1.5, "excavationBarrier"),
        ("allow 2 m either side of the skip", 2.0, "wasteSkip"),
    ],
)
def test_a_distance_kept_said_other_ways_is_a_margin(text: str, value: float, place: str) -> None:
    (margin,) = [f for f in site_facts(text, "riverside") if f.category == "safety_margin"]
    assert margin.value == pytest.approx(value)
    assert local_name(margin.subject) == place


def test_a_size_is_no_margin() -> None:
    facts = site_facts("the skip is 3 m wide", "riverside")
    assert not [f for f in facts if f.category == "safety_margin"]


# --- plans, and days ---------------------------------------------------------------------------


def test_a_work_that_will_be_done_is_a_note_not_its_result() -> None:
    facts = site_facts("the laydown yard will be resurfaced over the weekend", "riverside")
    assert [f.category for f in facts] == ["other"]
    assert local_name(facts[0].subject) == "laydownYard"
    # done, it is the result
    assert ("terrain", "PavedGround", True) in _claims("the ramp's been resurfaced", "riverside")


def test_days_name_no_place() -> None:
    facts = site_facts("site closes at 5 on fridays", "riverside")
    assert facts
    assert not any(f.place_unresolved for f in facts)


def test_recalibrating_equipment_is_a_note() -> None:
    facts = site_facts("the panda arm needs recalibrating", "riverside")
    assert [f.category for f in facts] == ["other"]


# --- ways not bothered with, the long way round -------------------------------------------------


def test_a_way_not_bothered_with_is_avoided() -> None:
    facts = site_facts("don't bother with the haul road, use the east lane", "riverside")
    prefs = {(local_name(f.subject), f.value) for f in facts if f.category == "path_preference"}
    assert prefs == {("westPathway", False), ("eastPathway", True)}


def test_the_long_way_round_by_a_way_prefers_that_way() -> None:
    facts = site_facts("take the long way round via the haul road", "riverside")
    prefs = {(local_name(f.subject), f.value) for f in facts if f.category == "path_preference"}
    assert prefs == {("westPathway", True)}
    # round a place, it is avoided
    facts = site_facts("go the long way round the skip", "riverside")
    prefs = {(local_name(f.subject), f.value) for f in facts if f.category == "path_preference"}
    assert prefs == {("wasteSkip", False)}
