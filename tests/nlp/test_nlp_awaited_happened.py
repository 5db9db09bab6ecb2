"""A wait said over by what it waited for having happened, and the words around waits, in
sentences written for these tests (none is from a gold, blind or paraphrase set), with near
misses: a work done, an object come or a place free beside a go-ahead; the same said as a
condition, or alone; crews leaving; holds said as "stays put" or "idling"; releases that are
conditions; who to ask; the weather's speed; a limit "restricted to"; traffic as many vehicles;
water that has collected."""

from __future__ import annotations

import pytest

from tests.nlp.sites import site_facts


def _seq(text: str, site: str = "riverside", robot: str = "amr1") -> set[tuple[str, bool]]:
    return {
        (str(f.object).rsplit("#", 1)[-1], f.polarity)
        for f in site_facts(text, site, robot)
        if f.category == "task_sequence"
    }


def _gated(text: str, site: str = "riverside", robot: str = "amr1") -> set[str]:
    return {
        str(f.precondition.gates).rsplit("#", 1)[-1]
        for f in site_facts(text, site, robot)
        if f.precondition is not None and f.precondition.gates
    }


@pytest.mark.parametrize(
    ("text", "site", "kind"),
    [
        (
            "the plasterers have wrapped up in the workspace, amr1 can carry on",
            "riverside",
            "TaskCompleted",
        ),
        ("slab pour on block A finished. amr1 rolling again", "riverside", "TaskCompleted"),
        ("quay 3 is empty now, bot3 may go in", "harbour", "WorkspaceFree"),
        ("the tiles are already at the workspace, go ahead amr1", "riverside", "ObjectAvailableAt"),
    ],
)
def test_what_was_awaited_done_beside_a_go_ahead_ends_the_wait(
    text: str, site: str, kind: str
) -> None:
    robot = "amr1" if site == "riverside" else "bot3"
    assert _seq(text, site, robot) == {(kind, False)}


def test_a_wait_over_is_about_the_place_it_names() -> None:
    assert _gated("quay 3 is empty now, bot3 may go in", "harbour", "bot3") == {"quay3"}


@pytest.mark.parametrize(
    "text",
    [
        "once the plasterers have wrapped up in the workspace, amr1 can carry on",
        "the plasterers have not finished in the workspace, amr1 can carry on elsewhere",
        "when the slab pour on block A is finished amr1 can go",
    ],
)
def test_what_is_awaited_said_as_a_condition_or_undone_is_no_wait_over(text: str) -> None:
    assert ("TaskCompleted", False) not in _seq(text)


def test_work_done_without_a_go_ahead_is_news_not_a_release() -> None:
    assert _seq("the plasterers have wrapped up in the workspace") == set()


def test_a_release_on_a_condition_is_the_wait() -> None:
    facts = _seq("amr2 is in the east pathway. release amr1 when amr2 exits", robot="amr1")
    assert facts and all(polarity for _, polarity in facts)


def test_do_not_release_until_is_the_wait() -> None:
    facts = _seq("do not release amr1 until the blocks have been delivered to the workspace")
    assert facts == {("ObjectAvailableAt", True)}


def test_a_wait_called_off_in_more_words_is_over() -> None:
    facts = _seq("amr2 is out of the east pathway so amr1 doesn't need to hang about waiting")
    assert facts and not any(polarity for _, polarity in facts)


@pytest.mark.parametrize(
    "text",
    [
        "amr1 stays put till the crane has set the panels down",
        "amr1 idling until the groundworkers finish",
        "amr1 sitting tight until the screed is done",
    ],
)
def test_a_hold_said_as_staying_put_is_a_wait(text: str) -> None:
    assert ("TaskCompleted", True) in _seq(text)


@pytest.mark.parametrize(
    "text",
    [
        "bot3 to wait until the lashing gang have left quay 3",
        "hold bot3 till the fitters are clear of quay 3",
    ],
)
def test_waiting_for_people_to_leave_is_waiting_for_the_place(text: str) -> None:
    assert _seq(text, "harbour", "bot3") == {("WorkspaceFree", True)}


def test_waiting_for_people_to_finish_is_waiting_for_their_work() -> None:
    assert _seq("bot3 to wait until the lashing gang finish on quay 3", "harbour", "bot3") == {
        ("TaskCompleted", True)
    }


def test_who_to_ask_first_is_a_note_not_a_wait() -> None:
    facts = site_facts("check with Dorota in the site office before you send amr1 in")
    assert {f.category for f in facts} == {"other"}


def test_asking_someone_to_do_a_thing_first_is_a_wait() -> None:
    assert ("TaskCompleted", True) in _seq(
        "ask the crane driver to finish the lift before amr1 goes in"
    )


def test_the_winds_speed_is_no_limit() -> None:
    facts = site_facts("lifts off today, gusts up to 50 km/h, amr1 at 3 km/h on the ramp")
    assert [round(f.value, 3) for f in facts if f.category == "speed_limit"] == [0.833]


def test_restricted_to_a_speed_is_a_limit_not_a_keep_out() -> None:
    facts = site_facts("amr1 is restricted to 0.3 m/s on the ramp")
    assert {f.category for f in facts} == {"speed_limit"} or not any(
        f.category == "traffic_rule" for f in facts
    )
    restricted = site_facts("the ramp is restricted, no robots")
    assert any(f.category == "traffic_rule" and f.polarity for f in restricted)


def test_traffic_is_never_a_vehicle_in_passing() -> None:
    facts = site_facts("tippers backed up the whole length of the east pathway, heavy traffic")
    assert any(str(f.object).endswith("#VehicleTraffic") and f.polarity for f in facts)


def test_water_that_has_collected_is_standing_there() -> None:
    water = site_facts("rainwater has collected in the drop zone")
    assert [(str(f.object).rsplit("#", 1)[-1], f.polarity) for f in water] == [("Puddle", True)]
    rubble = site_facts("the rubble in the drop zone has been collected")
    assert [(str(f.object).rsplit("#", 1)[-1], f.polarity) for f in rubble] == [("Debris", False)]


def test_a_rule_said_finished_is_lifted() -> None:
    facts = site_facts("the no entry on the ramp is finished, robots can use it")
    assert not any(f.category == "traffic_rule" and f.polarity for f in facts)


def test_that_zone_is_the_place_named_before() -> None:
    facts = site_facts(
        "Plasterers are working in the workspace. Keep 2 m from them within that zone."
    )
    margins = [f for f in facts if f.category == "safety_margin"]
    assert [f.subject.rsplit("#", 1)[-1] for f in margins] == ["workspace"]


def test_robot_traffic_is_no_vehicle_traffic() -> None:
    facts = site_facts("the ramp is closed to robot traffic while the handrail goes in")
    assert not any(str(f.object).endswith("#VehicleTraffic") for f in facts)


def test_an_activity_nobody_does_is_not_going_on() -> None:
    facts = site_facts("nobody grinding in the laydown yard this afternoon")
    assert [(str(f.object).rsplit("#", 1)[-1], f.polarity) for f in facts] == [("HotWork", False)]


def test_nobody_doing_something_else_says_nothing_of_people_there() -> None:
    facts = site_facts("so nobody panics, the alarm test is at noon")
    assert not any(str(f.object).endswith("#WorkersPresent") for f in facts)
    empty = site_facts("nobody in the workspace now")
    assert [(str(f.object).rsplit("#", 1)[-1], f.polarity) for f in empty] == [
        ("WorkersPresent", False)
    ]


@pytest.mark.parametrize(("text", "rule"), [("the east pathway is keep-left", "KeepLeft")])
def test_a_side_rule_written_with_a_hyphen_is_the_rule(text: str, rule: str) -> None:
    assert [str(f.object).rsplit("#", 1)[-1] for f in site_facts(text)] == [rule]


def test_a_place_doing_the_work_awaited_is_not_the_place_gated() -> None:
    text = "amr1 not going into the laydown yard till the tower crane has finished the lift"
    assert _gated(text) == {"laydownYard"}


def test_a_wait_in_a_sentence_naming_no_place_gates_the_place_named_before() -> None:
    text = "amr2 is in the east pathway. amr1 holds until amr2 has come out"
    assert _gated(text) == {"eastPathway"}


def test_waiting_for_the_people_named_before_to_leave_is_waiting_for_the_place() -> None:
    assert _seq("plasterers back in the workspace, amr1 wait till they're gone") == {
        ("WorkspaceFree", True)
    }


def test_dry_said_in_a_sentence_of_its_own_is_kept() -> None:
    facts = site_facts("The ramp is dry now. The plates there aren't slippy any more.")
    assert ("DryGround", True) in {(str(f.object).rsplit("#", 1)[-1], f.polarity) for f in facts}
    together = site_facts("puddles gone off the ramp, it's dry")
    assert ("DryGround", True) not in {
        (str(f.object).rsplit("#", 1)[-1], f.polarity) for f in together
    }


@pytest.mark.parametrize(
    "text", ["amr1 to wait for the workspace", "hold for the workspace to be clear, then go in"]
)
def test_a_place_awaited_is_awaited_free(text: str) -> None:
    assert _seq(text) == {("WorkspaceFree", True)}
    assert _gated(text) == {"workspace"}


def test_waiting_on_a_place_is_where_to_wait_not_what_for() -> None:
    assert ("WorkspaceFree", True) not in _seq("wait on quay 3", "harbour", "bot3")


def test_a_machine_setting_its_load_down_is_a_work_done() -> None:
    text = "bot3 waits until the stacker has set the box down on quay 3"
    assert _seq(text, "harbour", "bot3") == {("TaskCompleted", True)}
    assert _seq("bot3 waits until the box has been set down on quay 3", "harbour", "bot3") == {
        ("ObjectAvailableAt", True)
    }


def test_a_radio_channel_is_how_to_reach_someone_not_a_place() -> None:
    facts = site_facts("Tomasz looks after the south gate today, channel 3 on the radio")
    assert [(f.category, f.subject.rsplit("#", 1)[-1]) for f in facts] == [("other", "southGate")]
