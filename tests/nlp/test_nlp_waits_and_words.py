"""Waits for a robot to leave a place that is no lane, a robot said to be in a place named for a
task, a wait typed without its "for", and a real word fuzzy matching never reads as a typo
(sentences written for these tests; none is from a gold, blind or paraphrase set)."""

from __future__ import annotations

import pytest

from tests.nlp.sites import local_name, site_facts


def _waits(text: str, site: str, robot: str) -> set[tuple[str, str]]:
    """(precondition kind, local name of the awaited robot) of the sequence facts."""
    return {
        (f.precondition.kind, local_name(f.precondition.cleared_by))
        for f in site_facts(text, site, robot)
        if f.category == "task_sequence" and f.precondition is not None
    }


@pytest.mark.parametrize(
    "text",
    [
        "hold until bot3 has got off the pontoon",
        "wait for bot3 to get off the weighbridge before you go",
    ],
)
def test_leaving_a_place_the_site_lacks_and_no_lane_frees_it(text: str) -> None:
    assert ("WorkspaceFree", "bot3") in _waits(text, "harbour", "bot7"), site_facts(
        text, "harbour", "bot7"
    )


@pytest.mark.parametrize(
    "text",
    ["hold until bot3 has cleared the service road", "wait till bot3 is off the back lane"],
)
def test_leaving_a_lane_the_site_lacks_clears_the_lane(text: str) -> None:
    assert ("PathwayClearedBy", "bot3") in _waits(text, "harbour", "bot7")


def test_a_robot_in_a_place_named_for_a_task_occupies_the_place() -> None:
    assert _waits("hang on, amr2 is in the handover area", "riverside", "amr1") == {
        ("WorkspaceFree", "amr2")
    }


def test_a_robot_doing_the_task_the_place_is_named_for_is_a_task() -> None:
    assert ("TaskCompleted", "amr2") in _waits(
        "amr2 is doing the handover, hold", "riverside", "amr1"
    )


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("waiting the other robot leave the laydown yard", "WorkspaceFree"),
        ("wait amr2 to come out of the east pathway", "PathwayClearedBy"),
    ],
)
def test_a_wait_typed_without_for_is_a_wait(text: str, kind: str) -> None:
    assert kind in {k for k, _ in _waits(text, "riverside", "amr1")}, site_facts(text)


def test_an_inflected_english_word_is_no_typo_of_a_lexicon_word() -> None:
    # "handing" is one letter from "banding" (packaging left lying about): no debris
    facts = site_facts("tell amr1 to wait, the panda needs to finish handing over", "riverside")
    assert not any(local_name(f.object) == "Debris" for f in facts), facts


def test_a_real_typo_is_still_read() -> None:
    facts = site_facts("bandng strewn across the laydown yard", "riverside")
    assert any(local_name(f.object) == "Debris" for f in facts), facts


# --- a crane said not running, stopped or ceased -----------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "the tower crane isn't running this afternoon, too much wind",
        "tower crane's not working today",
        "the tower crane is stop for the wind",
        "crane lifting has ceased for today",
    ],
)
def test_a_crane_not_running_is_no_crane_operation(text: str) -> None:
    facts = [f for f in site_facts(text, "riverside") if local_name(f.object) == "CraneOperation"]
    assert facts and not any(f.polarity for f in facts), site_facts(text, "riverside")


def test_a_crane_running_is_still_a_crane_operation() -> None:
    facts = site_facts("the tower crane is running, keep out from under it", "riverside")
    assert any(local_name(f.object) == "CraneOperation" and f.polarity for f in facts), facts


# --- "'s" for "is", and a way the site lacks said the quickest --------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "the back track's the quickest way to quay 3",
        "the old quay road is the best route today",
        "the service lane's the better way today",
    ],
)
def test_a_way_the_site_lacks_said_the_best_is_preferred(text: str) -> None:
    prefs = [f for f in site_facts(text, "harbour") if f.category == "path_preference"]
    assert any(f.value is True and f.place_unresolved for f in prefs), site_facts(text, "harbour")


def test_a_possessive_stays_a_possessive() -> None:
    from nlp.typos import TypoCorrector

    typos = TypoCorrector(frozenset({"crane"}), frozenset({"the", "crane", "hook", "strip"}))
    fixed = typos.correct("the crane's hook, the north strip's the quickest")
    assert fixed.text == "the crane's hook, the north strip is the quickest"
    start = fixed.text.index(" is the")
    assert fixed.original[fixed.to_original(start) : fixed.to_original(start + 3)] == "'s"


def test_the_way_said_the_quickest_to_a_place_is_the_way_not_the_place() -> None:
    prefs = [
        f
        for f in site_facts("pier road is the quickest way to quay 3", "harbour")
        if f.category == "path_preference"
    ]
    assert [local_name(f.subject) for f in prefs] == ["pierRoad"]


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("give the track past the net store a miss this week", "track past the net store"),
        ("use customs lane, not the old service road", "old service road"),
        ("quit routing them down the back lane", "back lane"),
    ],
)
def test_a_way_the_site_lacks_is_avoided(text: str, words: str) -> None:
    avoided = [
        f
        for f in site_facts(text, "harbour")
        if f.category == "path_preference" and f.value is False and f.place_unresolved
    ]
    assert any(words in (f.zone_label or "") for f in avoided), site_facts(text, "harbour")


# --- a manoeuvre not allowed is its rule, not a keep-out ---------------------------------------


@pytest.mark.parametrize(
    ("text", "rule", "site"),
    [
        ("reversing not allowed on customs lane today", "NoReversing", "harbour"),
        ("overtaking is not allowed on pier road", "NoOvertaking", "harbour"),
        ("any reversing up the access ramp is not permitted", "NoReversing", "riverside"),
    ],
)
def test_a_manoeuvre_not_allowed_is_no_keep_out(text: str, rule: str, site: str) -> None:
    facts = site_facts(text, site)
    assert any(local_name(f.object) == rule for f in facts), facts
    assert not any(f.category == "traffic_rule" and f.object is None for f in facts), facts


@pytest.mark.parametrize(
    ("text", "site"),
    [
        ("robots not allowed on customs lane", "harbour"),
        ("entry to the access ramp is prohibited", "riverside"),
    ],
)
def test_robots_or_entry_not_allowed_is_still_a_keep_out(text: str, site: str) -> None:
    facts = site_facts(text, site)
    assert any(f.category == "traffic_rule" and f.polarity for f in facts), facts
