"""Mechanisms of issue 16's sixth pass, in sentences written for these tests (none is from a gold,
blind or paraphrase set), with near misses: which place a wait gates, what kind of thing is
awaited, absence that is awaited rather than reported, vehicles named only in passing, and a
condition's words that reach into a place's name.
"""

from __future__ import annotations

import pytest

from nlp.places import PlaceResolver
from ontology.namespaces import INTERO
from tests.nlp.sites import site_facts, site_lexicon


def _waits(text: str, site: str = "riverside") -> set[tuple[str, str | None]]:
    """``(kind, label of the gated place)`` of every wait the text states."""
    lexicon = site_lexicon(site)
    out = set()
    for f in site_facts(text, site):
        if f.precondition is None:
            continue
        entry = lexicon.get(f.precondition.gates or "")
        out.add((f.precondition.kind, entry.label if entry is not None else None))
    return out


def _kept_out(text: str) -> set[str]:
    """The local names of the places ``text`` keeps robots out of."""
    return {
        str(f.subject).rsplit("#", 1)[-1] for f in site_facts(text) if f.predicate == INTERO.keepOut
    }


def _zone(label: str, site: str = "riverside") -> str:
    iri = PlaceResolver(site_lexicon(site)).resolve(label).iri
    assert iri is not None
    return iri


# --- the place a wait gates ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "kind", "place"),
    [
        # where the robot waits is not what it waits to enter
        (
            "park at the workspace until amr2 is through the west pathway",
            "PathwayClearedBy",
            "west pathway",
        ),
        # what it does next is not where the awaited work is
        (
            "wait till the dumper at the laydown yard has finished tipping, then go to the ramp",
            "TaskCompleted",
            "laydown yard",
        ),
    ],
)
def test_a_wait_gates_the_place_of_what_it_awaits(text: str, kind: str, place: str) -> None:
    assert (kind, place) in _waits(text), _waits(text)


def test_where_the_robot_waits_is_the_place_when_nothing_else_is_named() -> None:
    assert _waits("hold at the north gate till the pour is finished") == {
        ("TaskCompleted", "north gate")
    }


# --- what is awaited ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("keep it back until the west pathway is clear", "WorkspaceFree"),
        ("go into the laydown yard when it has no people in it", "WorkspaceFree"),
        ("the laydown yard must be totally empty before the arm starts", "WorkspaceFree"),
        ("don't go past the skip until everybody is out of the way", "WorkspaceFree"),
        ("hold off until the concrete gang are finished", "TaskCompleted"),
        ("stay put until the hoist lift is finished", "TaskCompleted"),
        ("hang on for the timber joists to turn up at the laydown yard", "ObjectAvailableAt"),
        (
            "stop at the ramp till the crate of fixings comes down to the workspace",
            "ObjectAvailableAt",
        ),
    ],
)
def test_what_a_wait_awaits(text: str, kind: str) -> None:
    assert kind in {k for k, _ in _waits(text)}, _waits(text)


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        # the work on what came, not its coming
        ("hold at the gate till the tile lorry's been offloaded", "TaskCompleted"),
        (
            "wait for the delivery to be unloaded at the laydown yard, then carry on",
            "TaskCompleted",
        ),
        ("park up until the telehandler is done unloading by the skip", "TaskCompleted"),
        # near misses: a thing coming, its word misspelt or not
        ("wait for the timber to arive at the laydown yard", "ObjectAvailableAt"),
        ("hang on till the pallets arrvie at the skip", "ObjectAvailableAt"),
        ("wait till the unloaded pallets are here", "ObjectAvailableAt"),
        ("hold till the blocks are unloaded at the laydown yard", "ObjectAvailableAt"),
    ],
)
def test_unloading_done_is_a_task_and_arriving_an_object(text: str, kind: str) -> None:
    assert {k for k, _ in _waits(text)} == {kind}, _waits(text)


def test_a_robot_that_must_be_clear_is_not_a_free_place() -> None:
    # the robot is what must go, not the place that must be empty of anyone
    kinds = {k for k, _ in _waits("amr2 has to be clear of the west pathway before the run starts")}
    assert "PathwayClearedBy" in kinds or "WorkspaceFree" in kinds
    assert "TaskCompleted" not in kinds


def test_a_person_awaited_without_work_gives_no_wait() -> None:
    assert _waits("waiting on the surveyor") == set()


def test_which_one_unsaid_is_no_place() -> None:
    waits = _waits("wait till amr2 has cleared the west pathway before you send that one up")
    assert waits == {("PathwayClearedBy", "west pathway")}


# --- absence awaited, not reported --------------------------------------------------------------


def test_people_gone_as_the_awaited_state_is_no_hazard() -> None:
    facts = site_facts("wait at the ramp until nobody is left on the laydown yard")
    assert not any(f.object == INTERO.WorkersPresent for f in facts)
    assert any(f.object == INTERO.WorkspaceFree for f in facts)


def test_people_gone_as_a_report_is_a_hazard_ended() -> None:
    facts = site_facts("nobody working on the laydown yard any more")
    assert any(f.object == INTERO.WorkersPresent and not f.polarity for f in facts)


# --- vehicles named in passing ------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "the lorry park behind the skip is full of puddles",
        "the puddles at the ramp were pumped out by the telehandler",
        "a pallet fell off the forklift at the laydown yard",
    ],
)
def test_a_vehicle_named_in_passing_is_no_traffic(text: str) -> None:
    assert not any(f.object == INTERO.VehicleTraffic for f in site_facts(text)), text


@pytest.mark.parametrize(
    "text",
    [
        "dumpers running back and forth on the west pathway",
        "forklift traffic at the laydown yard",
        "a telehandler is working at the material drop zone",
    ],
)
def test_vehicles_moving_or_working_are_traffic(text: str) -> None:
    assert any(f.object == INTERO.VehicleTraffic for f in site_facts(text)), text


# --- a condition's words that reach into a place's name -----------------------------------------


def test_a_condition_reaching_into_a_places_name_is_none() -> None:
    facts = site_facts("the ice has been scraped off the drop zone")
    assert not any(f.object == INTERO.FallingDebris for f in facts)
    assert {f.subject for f in facts if f.object == INTERO.Ice} == {_zone("material drop zone")}


# --- nothing overhead, a robot that cannot find itself ------------------------------------------


def test_nothing_hanging_over_a_place_is_no_load_overhead() -> None:
    facts = site_facts("the lift is done, nothing swinging over the laydown yard now")
    loads = {f.polarity for f in facts if f.object == INTERO.OverheadLoad}
    assert loads == {False}
    assert {
        f.polarity
        for f in site_facts("bundle swinging over the laydown yard")
        if f.object == INTERO.OverheadLoad
    } == {True}


@pytest.mark.parametrize(
    "text",
    [
        "amr1 was confused about where it was by the brick stack",
        "bot keeps going in circles trying to find itself",
        "the position drifting badly along the hoarding",
    ],
)
def test_a_robot_that_cannot_place_itself_has_lost_localisation(text: str) -> None:
    facts = site_facts(text)
    assert any(f.category == "localization" and f.polarity for f in facts), text
    assert not any(f.zone_label == "circles" for f in facts)


# --- what is no wait ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "amr1 brushed the skip before it stopped, keep it 1 m off",
        "puddle by the ramp, I halted it before it drove through",
        "all robots on hold till 9, briefing in the site office",
        "the laydown yard gets busy at 7 and stays rammed from then",
    ],
)
def test_what_happened_or_a_time_is_no_wait(text: str) -> None:
    assert _waits(text) == set(), _waits(text)


def test_a_present_verb_after_before_is_still_a_wait() -> None:
    waits = _waits("the brick pallets must be on the workspace before you set off")
    assert {k for k, _ in waits} == {"ObjectAvailableAt"}


def test_a_wait_restated_without_names_is_one_wait() -> None:
    waits = _waits("Hold on, amr2 is still in the west pathway. Once it's out you can go.")
    assert len(waits) == 1


@pytest.mark.parametrize(
    "text",
    [
        "entry to the laydown yard is prohibited today",
        "entering the workspace is not permitted while the arm runs",
        "the ramp is banned for robots",
    ],
)
def test_entry_forbidden_is_no_entry(text: str) -> None:
    facts = site_facts(text)
    assert any(f.predicate == INTERO.keepOut and f.polarity for f in facts), text
    assert not any(f.zone_label in ("entry", "entering") for f in facts)


@pytest.mark.parametrize(
    "text",
    [
        # nothing or nobody going in, or staying out
        "nothing goes into the laydown yard this morning",
        "nobody goes in the workspace while the arm is running",
        "amr2 stays out of the laydown yard",
    ],
)
def test_nothing_going_in_is_no_entry(text: str) -> None:
    keep_out = _kept_out(text)
    assert keep_out and keep_out <= {"laydownYard", "workspace"}, keep_out


@pytest.mark.parametrize(
    "text",
    [
        # a hazard named as where not to go is the zone of those words
        "no robots in the hole, it's open",
        "keep amr1 out of the trench",
        "nothing goes into the excavation today",
    ],
)
def test_a_hazard_named_as_where_not_to_go_is_its_zone(text: str) -> None:
    keep_out = _kept_out(text)
    assert keep_out == {"excavationZone"}, keep_out


def test_no_need_to_go_in_is_no_entry() -> None:
    # near miss: "no need to go into" forbids nothing
    facts = site_facts("no need to go into the laydown yard, it's empty")
    assert not any(f.predicate == INTERO.keepOut for f in facts), facts


def test_a_hazard_named_beside_a_rule_stays_a_hazard() -> None:
    # near miss: the trench is a hazard by the gate, not where the rule keeps robots out of
    objects = {
        str(f.object).rsplit("#", 1)[-1]
        for f in site_facts("trench open by the north gate, keep out")
        if f.category == "hazard"
    }
    assert objects == {"Excavation"}, objects


# --- the supervisor's own act, a time of day, people referred back to ---------------------------


def test_stopped_on_its_own_is_the_supervisors_act() -> None:
    facts = site_facts("loose cable across the west pathway. stopped.")
    assert {f.polarity for f in facts if f.object == INTERO.ElectricalHazard} == {True}


def test_stopped_said_of_a_machine_ends_its_work() -> None:
    facts = site_facts("the tower crane has stopped lifting")
    assert not any(f.object == INTERO.CraneOperation and f.polarity for f in facts)


def test_once_it_is_dark_is_a_time_not_a_wait() -> None:
    assert _waits("hard to see round the brick stack once it's dark") == set()


def test_people_referred_back_to_must_leave_first() -> None:
    waits = _waits("scaffolders all over the laydown yard, hold till they've gone")
    assert {k for k, _ in waits} == {"WorkspaceFree"}


@pytest.mark.parametrize("trade", ["plasterers", "steel fixers", "glaziers", "joiners"])
def test_a_trade_at_work_is_workers_present(trade: str) -> None:
    facts = site_facts(f"{trade} in the workspace this morning")
    assert any(f.object == INTERO.WorkersPresent and f.polarity for f in facts), trade


def test_a_parked_vehicle_is_no_traffic() -> None:
    assert not any(
        f.object == INTERO.VehicleTraffic for f in site_facts("a dumper parked on the ramp")
    )


def test_a_condition_said_twice_is_one_fact() -> None:
    facts = site_facts("thick fog at the north gate, you can barely see 10 m")
    fog = [f for f in facts if f.object == INTERO.LimitedVisibility]
    assert len(fog) == 1


# --- ways round, other ways, rather than --------------------------------------------------------


@pytest.mark.parametrize(
    "text", ["route amr2 round the laydown yard today", "send the bot around the waste skip"]
)
def test_routing_a_robot_round_a_place_avoids_it(text: str) -> None:
    prefs = [f for f in site_facts(text) if f.category == "path_preference"]
    assert [f.value for f in prefs] == [False], text


def test_another_way_beside_a_condition_avoids_its_place() -> None:
    facts = site_facts("puddles all over the west pathway, send it another way")
    prefs = [(f.subject, f.value) for f in facts if f.category == "path_preference"]
    assert prefs == [(_zone("west pathway"), False)]


def test_another_way_with_no_condition_named_avoids_nothing() -> None:
    assert not [f for f in site_facts("take another way today") if f.category == "path_preference"]


def test_rather_one_than_another_prefers_the_first() -> None:
    facts = site_facts("I'd rather it took the west pathway than the ramp")
    prefs = {f.subject: f.value for f in facts if f.category == "path_preference"}
    assert prefs == {_zone("west pathway"): True, _zone("ramp"): False}


def test_where_a_slope_leads_is_not_its_place() -> None:
    facts = site_facts("the west pathway drops down steeply towards the canal")
    assert {f.subject for f in facts if f.object == INTERO.Slope} == {_zone("west pathway")}


def test_a_clearing_word_inside_a_name_ends_nothing() -> None:
    facts = site_facts("wet concrete on the repair strip by the ramp")
    assert {f.polarity for f in facts if f.object == INTERO.WetConcrete} == {True}


@pytest.mark.parametrize(
    ("text", "condition"),
    [
        ("sea fret coming in over the laydown yard", "LimitedVisibility"),
        ("low vis at the north gate", "LimitedVisibility"),
        ("the steel plates at the ramp are like glass", "Slippery"),
        ("water sitting in the ruts on the west pathway", "Puddle"),
    ],
)
def test_conditions_in_the_words_people_use(text: str, condition: str) -> None:
    assert any(f.object == INTERO[condition] and f.polarity for f in site_facts(text)), text


# --- a negation of a condition whose other names hold a negation --------------------------------


@pytest.mark.parametrize(
    "text", ["gravel patch isnt loose any more", "gravel patch is not loose any more"]
)
def test_a_condition_negated_is_negated_whatever_its_other_names(text: str) -> None:
    facts = site_facts(text)
    assert {f.polarity for f in facts if f.object == INTERO.LooseGravel} == {False}, text


@pytest.mark.parametrize("text", ["cant see a thing at the north gate", "can not see the skip"])
def test_a_name_with_a_negation_in_it_stays_the_condition(text: str) -> None:
    facts = site_facts(text)
    assert {f.polarity for f in facts if f.object == INTERO.LimitedVisibility} == {True}, text


def test_behind_a_thing_is_no_wait_behind_a_robot_is() -> None:
    assert _waits("a dumper backing up behind it, stopped amr2") == set()
    assert {k for k, _ in _waits("keep behind amr2 along the west pathway")} == {"PathwayClearedBy"}


def test_a_vehicle_moving_in_a_past_sentence_is_traffic() -> None:
    facts = site_facts("Tipper reversing right up to it, stopped amr2.")
    assert any(f.object == INTERO.VehicleTraffic and f.polarity for f in facts)


def test_a_state_denied_is_a_condition_negated() -> None:
    # the learned layer proposes loose gravel; the denied "be" makes it ended
    facts = site_facts("the gravel patch is not loose now")
    assert {f.polarity for f in facts if f.object == INTERO.LooseGravel} == {False}


def test_dry_beside_a_wet_condition_ended_is_that_condition_ended() -> None:
    facts = site_facts("the puddles have gone off the ramp, it's dry")
    assert {(str(f.object).rsplit("#")[-1], f.polarity) for f in facts if f.object} == {
        ("Puddle", False)
    }
    assert any(f.object == INTERO.DryGround for f in site_facts("the ramp is dry now"))


def test_a_time_of_the_week_is_no_place() -> None:
    facts = site_facts("mud on the ramp dried out over the weekend")
    assert not any(f.zone_label == "weekend" for f in facts)


def test_a_machine_passed_by_is_not_at_work() -> None:
    facts = site_facts("lorries keep turning near the tower crane base, use the west pathway")
    assert not any(
        f.object == INTERO.CraneOperation and f.evidence and "turning" in f.evidence for f in facts
    )
    assert any(f.object == INTERO.CraneOperation for f in site_facts("the tower crane is lifting"))


def test_a_condition_at_a_named_place_is_not_also_the_records() -> None:
    facts = site_facts("a load swinging over the laydown yard, never go under it")
    loads = [f for f in facts if f.object == INTERO.OverheadLoad]
    assert [f.subject for f in loads] == [_zone("laydown yard")]


def test_dust_that_blinds_is_dust() -> None:
    facts = site_facts("dust cloud by the skip, cameras cant see a thing")
    assert {str(f.object).rsplit("#")[-1] for f in facts if f.category == "hazard"} == {"Dust"}


def test_after_dark_is_a_time() -> None:
    facts = site_facts("the west pathway is a slow zone after dark")
    assert not any(f.object == INTERO.LimitedVisibility for f in facts)
    assert any(
        f.object == INTERO.LimitedVisibility for f in site_facts("very dark at the west pathway")
    )


def test_a_hole_named_as_where_the_mud_is_is_a_landmark() -> None:
    facts = site_facts("really muddy by the drainage pit")
    assert not any(f.object == INTERO.Excavation for f in facts)
    assert any(f.object == INTERO.Excavation for f in site_facts("open drainage pit by the skip"))


# --- notes beside the facts ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "hot works permit for the workspace until noon, sparks everywhere",
        "site manager says keep amr1 off the ramp",
        "the hoist broke down by block A, keep clear of it",
    ],
)
def test_a_permit_an_order_or_a_breakdown_is_a_note_beside_the_facts(text: str) -> None:
    facts = site_facts(text)
    assert any(f.category == "other" for f in facts), text
    assert any(f.category != "other" for f in facts), text


def test_a_plain_condition_has_no_note() -> None:
    assert not any(f.category == "other" for f in site_facts("sparks everywhere at the workspace"))


def test_a_ground_that_names_where_another_condition_is_is_the_place() -> None:
    facts = site_facts("oil on the plates at the top of the ramp, very slippy", "harbour")
    assert not any(f.object == INTERO.Ramp for f in facts)
    assert any(f.object == INTERO.Ramp for f in site_facts("steep ramp at berth 5", "harbour"))


# --- a hold said "held" or "paused" beside another robot's move ---------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "amr2 held, amr1 still backing out of the west pathway",
        "paused - amr1 is still reversing out of the east pathway",
        "amr2 pausing, amr1 still coming up the east pathway",
    ],
)
def test_a_hold_said_held_or_paused_waits_for_the_robot(text: str) -> None:
    facts = site_facts(text, "riverside", "amr2")
    assert any(
        f.precondition is not None
        and f.precondition.kind == "PathwayClearedBy"
        and str(f.precondition.cleared_by).endswith("amr1")
        for f in facts
    ), facts


def test_a_thing_held_is_no_hold() -> None:
    # "held" of a load, not of the robot; nothing waits for amr1
    facts = site_facts("the barrier is held open for amr1 on the east pathway", "riverside", "amr2")
    assert not any(f.precondition is not None for f in facts), facts


@pytest.mark.parametrize(
    "text",
    [
        # another robot still in the way, said by what it has not done yet or is still doing
        "hold on, amr2 hasn't got off the west pathway yet",
        "amr2 hasn't cleared the east pathway, wait",
        "amr2 still backing out of the east pathway, hold",
        # an order of going: the other robot first
        "you follow amr2 through the east pathway",
        "amr2 first along the west pathway, this robot is to follow",
    ],
)
def test_another_robot_in_the_way_is_a_pathway_to_clear(text: str) -> None:
    facts = site_facts(text, "riverside", "amr1")
    kinds = {str(f.object).rsplit("#", 1)[-1] for f in facts if f.category == "task_sequence"}
    assert kinds == {"PathwayClearedBy"}, facts
    # following is an order of going, not a way preferred
    assert not any(f.category == "path_preference" for f in facts), facts
