"""Plans called off or set for tomorrow, notes about the zone a hazard's words name, and waits
for a work a machine or people will have done (sentences written for these tests; none is from a
gold, blind or paraphrase set), with near misses."""

from __future__ import annotations

import pytest

from nlp.extract import Context, RationaleExtractor
from nlp.language import load_language
from nlp.lexicon import load_lexicon
from ontology.namespaces import INTERO
from tests.nlp.sites import local_name, site_facts, site_store


def _notes(text: str, site: str = "riverside") -> list[str]:
    return [local_name(f.subject) for f in site_facts(text, site) if f.category == "other"]


def _objects(text: str, site: str = "riverside") -> set[str]:
    return {local_name(f.object) for f in site_facts(text, site) if f.object is not None}


# --- what was planned and is off, moved or for tomorrow ------------------------------------------


@pytest.mark.parametrize(
    ("text", "place"),
    [
        ("the concrete pour on the ramp has been called off", "ramp"),
        ("block delivery to the laydown yard cancelled", "laydownYard"),
        ("sweeper visit for the west pathway postponed", "westPathway"),
        ("new barrier for the brick stack is on order", "brickStack"),
    ],
)
def test_a_plan_called_off_is_a_note_of_its_place(text: str, place: str) -> None:
    assert _notes(text) == [place]


def test_what_a_plan_called_off_would_have_brought_is_not_there() -> None:
    facts = site_facts("the concrete pour on the ramp has been called off")
    assert [(f.object, f.polarity) for f in facts if f.category == "terrain"] == [
        (INTERO.WetConcrete, False)
    ]


def test_a_visit_set_for_tomorrow_states_no_hazard_now() -> None:
    # the crane is inspected tomorrow: nothing is lifted now, a note at the crane's base
    text = "crane inspection tomorrow at 8, no lifts till it's passed"
    assert not {"CraneOperation", "OverheadLoad"} & _objects(text)
    assert _notes(text) == ["towerCraneBase"]


def test_a_condition_lasting_till_tomorrow_is_there_now() -> None:
    text = "trench dug right across the west pathway, open till tomorrow"
    assert "Excavation" in _objects(text)


# --- a note about a hazard's zone ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "site", "place"),
    [
        ("permit for the excavation runs out on friday", "riverside", "excavationZone"),
        ("gantry inspection on thursday", "harbour", "gantry"),
    ],
)
def test_a_note_naming_a_zone_by_its_hazard_or_machine_is_about_that_zone(
    text: str, site: str, place: str
) -> None:
    assert _notes(text, site) == [place]


def test_a_note_naming_no_zone_stays_on_the_record() -> None:
    assert _notes("generator service booked for wednesday") == ["urn:rec"]


# --- a work a machine or people will have done ---------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "wait by the formwork stack till the crane's lifted the panels off",
        "hold till the scaffolders have moved the tower",
        "amr1 stays back from the workspace until the sparkies have isolated the supply",
    ],
)
def test_a_wait_for_a_work_done_by_a_machine_or_people(text: str) -> None:
    facts = site_facts(text)
    assert any(
        f.precondition is not None and f.precondition.kind == "TaskCompleted" for f in facts
    ), facts


def test_the_work_awaited_is_no_hazard_under_way() -> None:
    text = "wait by the formwork stack till the crane's lifted the panels off"
    assert INTERO.CraneOperation not in {f.object for f in site_facts(text)}


def test_a_thing_having_changed_is_how_long_a_condition_lasts() -> None:
    # the ramp drying is no work anybody does: no wait
    facts = site_facts("ramp is slippery, go slow on it until the sun has dried it")
    assert not any(f.category == "task_sequence" for f in facts), facts


# --- "no go" -------------------------------------------------------------------------------------


def test_no_go_until_a_work_is_done_is_a_wait_not_a_standing_rule() -> None:
    facts = site_facts("no go on the ramp till the crane is finished")
    assert any(f.category == "task_sequence" for f in facts), facts
    assert not any(f.predicate == INTERO.keepOut for f in facts), facts


def test_a_no_go_names_no_place_of_its_own() -> None:
    # "no go" is a rule's words, not the excavation's "no-go zone"
    facts = site_facts("it's a no go on the east pathway today")
    assert {local_name(f.subject) for f in facts if f.predicate == INTERO.keepOut} == {
        "eastPathway"
    }


# --- "A not B" -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "preferred", "avoided"),
    [
        ("take the west pathway not the ramp", "westPathway", "ramp"),
        ("send it round by the laydown yard never the ramp", "laydownYard", "ramp"),
    ],
)
def test_a_not_between_two_places_contrasts_them(text: str, preferred: str, avoided: str) -> None:
    values = {
        local_name(f.subject): f.value for f in site_facts(text) if f.category == "path_preference"
    }
    assert values == {preferred: True, avoided: False}


def test_a_not_before_the_verb_still_avoids_its_place() -> None:
    values = {
        local_name(f.subject): f.value
        for f in site_facts("don't use the west pathway")
        if f.category == "path_preference"
    }
    assert values == {"westPathway": False}


# --- a condition named as the way not to go ------------------------------------------------------


def test_a_condition_named_as_the_way_not_to_go_is_its_zone_avoided() -> None:
    facts = site_facts("stay off the loose gravel")
    assert [(f.category, local_name(f.subject), f.value) for f in facts] == [
        ("path_preference", "looseGravelPatch", False)
    ]


def test_a_condition_no_zone_is_named_by_stays_a_condition() -> None:
    # the site has no zone of wet concrete: the concrete is what the sentence speaks of
    facts = site_facts("don't drive on the wet concrete")
    assert INTERO.WetConcrete in {f.object for f in facts}


# --- places a clause does not name again, and names with their number ----------------------------


@pytest.mark.parametrize(
    ("text", "site", "place"),
    [
        ("fog down on quay 3, and the gps keeps drifting as well", "harbour", "quay3"),
        ("mud all over the ramp, and the lidar keeps jumping", "riverside", "ramp"),
    ],
)
def test_a_sensor_trouble_in_a_clause_naming_no_place_is_at_the_sentence_s_place(
    text: str, site: str, place: str
) -> None:
    (loss,) = [f for f in site_facts(text, site) if f.category == "localization"]
    assert local_name(loss.subject) == place


def test_a_sensor_trouble_said_here_is_at_the_record() -> None:
    text = "fog down on quay 3, and the gps is rubbish here"
    (loss,) = [f for f in site_facts(text, "harbour") if f.category == "localization"]
    assert local_name(loss.subject) == "urn:rec"


@pytest.mark.parametrize("text", ["gate one is shut", "deep mud just inside gate one"])
def test_a_name_with_its_number_written_out_is_that_place(text: str) -> None:
    assert "northGate" in {local_name(f.subject) for f in site_facts(text)}


def test_which_one_is_still_no_numbered_name() -> None:
    # "the north one", with no place named before it, says which one of nothing
    assert not any(f.place_unresolved for f in site_facts("the north one is shut"))


# --- other forms of a condition's adjective, and a ramp's slope ----------------------------------


@pytest.mark.parametrize(
    ("text", "condition"),
    [
        ("the east pathway narrows right down by the hoarding", INTERO.NarrowPassage),
        ("west pathway is getting muddier by the hour", INTERO.Mud),
    ],
)
def test_another_form_of_a_condition_s_adjective_names_it(text: str, condition: str) -> None:
    assert condition in {f.object for f in site_facts(text)}


def test_a_noun_s_other_form_names_no_condition() -> None:
    # "sanding" is work on a surface, not sand on the ground
    assert INTERO.Sand not in {f.object for f in site_facts("lads sanding the doors in block A")}


@pytest.mark.parametrize(
    ("text", "terrain"),
    [
        ("the ramp is steeper than it looks, take it slow", INTERO.Ramp),
        ("ramp's steep, crawl down it", INTERO.Ramp),
        ("the west pathway is steeper than it looks, take it slow", INTERO.Slope),
    ],
)
def test_a_slope_said_of_a_ramp_is_the_ramp(text: str, terrain: str) -> None:
    assert [f.object for f in site_facts(text) if f.category == "terrain"] == [terrain]


def test_a_ramp_is_the_zone_declared_one_whatever_its_name() -> None:
    # a site whose west pathway is declared a ramp: its slope is the ramp's, by the data
    store = site_store()
    store.load(
        "@prefix intero: <https://w3id.org/intero/ns#> .\n"
        "<https://example.org/site/riverside#westPathway> intero:hasTerrain intero:Ramp .",
        format="turtle",
    )
    ex = RationaleExtractor(load_language(), load_lexicon(store))
    ctx = Context(subject="urn:rec", robot_id="amr1")
    facts = ex.extract("the west pathway is steeper than it looks", ctx).facts
    assert [f.object for f in facts if f.category == "terrain"] == [INTERO.Ramp]


# --- loads carried over, passing under allowed, "clear across", a hazard zone's part -------------


def test_a_lifting_machine_taking_a_load_over_a_place_is_a_load_overhead() -> None:
    facts = site_facts("the crane is bringing steel over the laydown yard")
    assert (INTERO.OverheadLoad, "laydownYard") in {
        (f.object, local_name(f.subject)) for f in facts
    }


def test_a_vehicle_carrying_across_a_place_is_no_load_overhead() -> None:
    facts = site_facts("the dumper is taking spoil across the laydown yard")
    assert INTERO.OverheadLoad not in {f.object for f in facts}


def test_passing_under_allowed_warns_of_no_load() -> None:
    text = "bot3 waits till the gantry has set the box down on quay 3, then it can drive under."
    assert INTERO.OverheadLoad not in {f.object for f in site_facts(text, "harbour")}


def test_clear_across_is_no_clearing() -> None:
    facts = site_facts("crew dug a trench clear across the west pathway for the drain")
    assert [(f.object, f.polarity) for f in facts if f.category == "hazard"] == [
        (INTERO.Excavation, True)
    ]


def test_the_side_of_a_hazard_named_zone_is_that_zone() -> None:
    facts = site_facts("the dig's been backfilled on the west side")
    assert [(f.object, f.polarity, local_name(f.subject)) for f in facts] == [
        (INTERO.Excavation, False, "excavationZone")
    ]


# --- a thing of a zone's kind, and a place poured ------------------------------------------------


def test_a_zone_s_name_said_with_a_is_a_thing_of_that_kind() -> None:
    facts = site_facts("they've knocked up a ply ramp over the kerb into the workspace")
    assert [(f.object, local_name(f.subject)) for f in facts] == [(INTERO.Ramp, "workspace")]


def test_the_zone_named_with_the_is_the_zone() -> None:
    facts = site_facts("the ramp is icy")
    assert [(f.object, local_name(f.subject)) for f in facts] == [(INTERO.Ice, "ramp")]


@pytest.mark.parametrize(
    ("text", "place"),
    [
        ("they poured the bottom of the ramp this morning", "ramp"),
        ("the west end of the workspace was poured an hour ago", "workspace"),
    ],
)
def test_a_place_poured_is_wet_concrete(text: str, place: str) -> None:
    facts = site_facts(text)
    assert (INTERO.WetConcrete, place) in {(f.object, local_name(f.subject)) for f in facts}


def test_rain_pouring_down_is_no_concrete() -> None:
    assert INTERO.WetConcrete not in {f.object for f in site_facts("it's pouring down on the ramp")}


# --- a note with nothing to say -----------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "amr1 back on the charger, nothing to report",
        "end of shift handover, nothing wrong with either robot",
        "the scaffold inspection on monday went fine",
        "yesterday's delivery at the drop zone was unloaded without any problems",
    ],
)
def test_a_note_saying_it_has_nothing_to_say_is_not_kept(text: str) -> None:
    assert site_facts(text) == []


def test_a_note_with_something_to_say_is_kept() -> None:
    assert _notes("amr1 back on the charger, battery swap booked for monday") != []


# --- debris of a kind, endings, "all over the shop" ---------------------------------------------


def test_offcuts_of_rebar_are_rebar_not_debris_as_well() -> None:
    facts = site_facts("rebar offcuts lying round the workspace, watch the tyres")
    assert [(f.object, local_name(f.subject)) for f in facts if f.category == "terrain"] == [
        (INTERO.Rebar, "workspace")
    ]


def test_offcuts_of_no_condition_are_debris() -> None:
    facts = site_facts("timber offcuts all over the ramp")
    assert [f.object for f in facts if f.category == "terrain"] == [INTERO.Debris]


def test_all_over_the_shop_names_no_place() -> None:
    facts = site_facts("timber offcuts all over the shop by the ramp")
    assert {local_name(f.subject) for f in facts} == {"ramp"}


@pytest.mark.parametrize(
    ("text", "condition"),
    [("frost's burnt off the ramp now", INTERO.Ice), ("the fog burned off by ten", None)],
)
def test_burnt_off_ends_frost_and_fog(text: str, condition: str | None) -> None:
    facts = [f for f in site_facts(text) if f.category in ("terrain", "hazard")]
    assert facts and not any(f.polarity for f in facts), facts
    if condition is not None:
        assert {f.object for f in facts} == {condition}


def test_a_condition_gone_parsed_as_a_noun_is_still_gone() -> None:
    # the parser reads "gone" as a noun after "gate 2": still the puddle's end
    facts = site_facts("puddle at gate 2 gone, drained overnight")
    assert [(f.object, f.polarity) for f in facts] == [(INTERO.Puddle, False)]


# --- the people a note speaks to, and the whole site ---------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "quay 3 clear now, cheers lads",
        "all sorted on quay 3. Nice one guys!",
        "night lads, quay 3 is icy",
        "quay 3 is icy. morning guys - watch it",
    ],
)
def test_the_people_a_note_thanks_or_greets_are_no_workers_there(text: str) -> None:
    assert INTERO.WorkersPresent not in {f.object for f in site_facts(text, "harbour")}


@pytest.mark.parametrize(
    "text",
    [
        "lads working on quay 3, slow down",
        "quay 3 is busy with the night lads",
        "thanks, lads on quay 3",
    ],
)
def test_people_at_work_are_still_workers(text: str) -> None:
    assert INTERO.WorkersPresent in {f.object for f in site_facts(text, "harbour")}


def test_the_whole_site_names_no_place_of_it() -> None:
    (limit,) = [
        f for f in site_facts("1 m/s max on the whole terminal", "harbour") if f.value is not None
    ]
    assert local_name(limit.subject) == "urn:rec"
    assert not limit.place_unresolved
