"""A wait called off or over: the precondition, negated, and in the store the wait it ends.

"no need to wait for amr1" had been read as a wait for amr1 (the robot would have waited); a
cancelled hold is now a negated task-sequence fact, and storing it ends the current waits of the
same robot and kind, so the planner's task space no longer has them.
"""

from __future__ import annotations

import datetime as dt

import pytest

from kg import Store
from kg.hypergraph import load_task_space
from nlp.facts import Fact
from nlp.records import RationaleRecord
from nlp.storage import store_extraction
from tests.nlp.sites import site_extractor, site_facts, site_store

SITE = "https://example.org/site/riverside#"
T0 = dt.datetime(2026, 5, 4, 8, 0, tzinfo=dt.UTC)


def _sequence(text: str, robot: str = "amr2") -> list[Fact]:
    return [f for f in site_facts(text, "riverside", robot) if f.category == "task_sequence"]


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("no need to wait for amr1 any more, off you go", "PathwayClearedBy"),
        ("dont wait for amr1, go round", "PathwayClearedBy"),
        ("stop waiting for the tiles and carry on", "ObjectAvailableAt"),
        ("cancel the hold, the pour is finished", "TaskCompleted"),
        ("scrap the hold for the lift, go ahead", "TaskCompleted"),
        ("amr1 is out of the east pathway now, amr2 can go", "PathwayClearedBy"),
    ],
)
def test_a_wait_called_off_is_the_precondition_negated(text: str, kind: str) -> None:
    facts = _sequence(text)
    assert [(f.object_name, f.polarity) for f in facts] == [(kind, False)]
    assert facts[0].subject == SITE + "amr2"


@pytest.mark.parametrize(
    "text",
    [
        "wait for amr1 to clear the east pathway",
        "hold off till the pour is done",
        "once amr1 has left the east pathway amr2 can go",
        "don't go into the workspace till amr1 is out",
    ],
)
def test_a_wait_is_not_called_off(text: str) -> None:
    facts = _sequence(text)
    assert facts and all(f.polarity for f in facts)


def test_the_words_calling_it_off_name_nothing() -> None:
    ex = site_extractor("riverside")
    for text in ("hold lifted, carry on", "release oil on the formwork, slippery"):
        rec = RationaleRecord(text=text, id="w", robot="amr2")
        facts = ex.extract(text, ex.context_for(rec)).facts
        if text.startswith("hold"):
            assert facts == ()  # no overhead load in "lifted", and nothing says what was awaited
        else:
            assert [f.object_name for f in facts] == ["Slippery"]  # no robot is released


def _ingest(store: Store, rid: str, text: str, when: dt.datetime) -> None:
    ex = site_extractor("riverside")
    rec = RationaleRecord(text=text, id=rid, time=when, robot="amr2")
    ctx = ex.context_for(rec)
    store_extraction(store, rec, ex.extract(text, ctx), source="test", location=ctx.zone)


def _waits(store: Store, now: dt.datetime) -> set[tuple[str, str, str | None]]:
    space = load_task_space(store, now=now)
    return {
        (p.iri, p.kind, p.cleared_by[0] if p.cleared_by else None)
        for p in space.preconditions.values()
    }


def _kinds(waits: set[tuple[str, str, str | None]]) -> set[tuple[str, str | None]]:
    return {(kind, by) for _, kind, by in waits}


def test_a_wait_called_off_ends_the_stored_wait_of_that_kind_only() -> None:
    store = site_store()
    before = _waits(store, T0)  # the site's own preconditions
    _ingest(store, "w1", "wait for amr1 to clear the east pathway", T0)
    _ingest(store, "w2", "hold till the tiles are at the workspace", T0 + dt.timedelta(minutes=1))
    later = T0 + dt.timedelta(minutes=10)
    waits = _kinds(_waits(store, later) - before)
    assert ("PathwayClearedBy", SITE + "amr1") in waits
    assert any(kind == "ObjectAvailableAt" for kind, _ in waits)
    _ingest(store, "w3", "no need to wait for amr1 any more", T0 + dt.timedelta(minutes=5))
    after = _kinds(_waits(store, later) - before)
    assert ("PathwayClearedBy", SITE + "amr1") not in after
    assert any(kind == "ObjectAvailableAt" for kind, _ in after)  # another kind: still waiting
    # before it was called off the wait held; the site's own preconditions are untouched
    assert ("PathwayClearedBy", SITE + "amr1") in _kinds(
        _waits(store, T0 + dt.timedelta(minutes=2)) - before
    )
    assert before <= _waits(store, later)


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("hold, the drop zone isn't empty", "WorkspaceFree"),
        ("robot must wait, the workspace is not free yet", "WorkspaceFree"),
        ("hold at the top of the ramp, amr1 coming up it", "PathwayClearedBy"),
        (
            "hold at the end of the lane, panda1 still mid handover at the workspace",
            "TaskCompleted",
        ),
    ],
)
def test_a_hold_beside_a_place_not_free_or_a_robot_busy_is_a_wait(text: str, kind: str) -> None:
    assert [(f.object_name, f.polarity) for f in _sequence(text)] == [(kind, True)]


def test_a_place_not_clear_without_a_hold_is_no_wait() -> None:
    assert _sequence("the lane is not clear, mud everywhere") == []


def _gates(text: str) -> list[tuple[str | None, str | None]]:
    return [
        (f.object_name, f.precondition.gates if f.precondition else None) for f in _sequence(text)
    ]


@pytest.mark.parametrize(
    ("text", "kind", "zone"),
    [
        ("hold for the lashing gang at the workspace", "TaskCompleted", "workspace"),
        ("hold for the tilers in the workspace", "TaskCompleted", "workspace"),
        ("once the gang are off the ramp, go", "WorkspaceFree", "ramp"),
        (
            "when the truck's gone from the drop zone send it to the workspace",
            "WorkspaceFree",
            "dropZone",
        ),
        (
            "hold until the pallet's at the workspace, and keep 1 m off the brick stack",
            "ObjectAvailableAt",
            "workspace",
        ),
    ],
)
def test_what_a_wait_awaits_and_where(text: str, kind: str, zone: str) -> None:
    assert _gates(text) == [(kind, SITE + zone)]


def test_people_to_come_are_no_work_awaited() -> None:
    assert all(k != "TaskCompleted" for k, _ in _gates("waiting on the fitters to turn up"))


def test_a_hold_til_an_object_is_down_somewhere_awaits_it() -> None:
    facts = site_facts("bot3 hold til the reefer boxes are down on berth5", "harbour", "bot3")
    assert [(f.object_name, f.precondition.gates if f.precondition else None) for f in facts] == [
        ("ObjectAvailableAt", "https://example.org/site/harbour#berth5")
    ]


@pytest.mark.parametrize(
    "text",
    [
        "mud on the east pathway until the end of the week",
        "need a permit from the site manager before driving the haul road",
    ],
)
def test_a_time_or_a_permission_is_no_wait(text: str) -> None:
    assert _sequence(text) == []


def test_a_wait_called_off_keeps_the_waiting_robot_the_text_names() -> None:
    # typed by amr3's supervisor about amr1
    facts = [
        f
        for f in site_facts("amr1 doesnt need to wait for amr2 any more", "riverside", "amr3")
        if f.category == "task_sequence"
    ]
    assert [
        (f.polarity, f.subject, f.precondition.cleared_by if f.precondition else None)
        for f in facts
    ] == [(False, SITE + "amr1", SITE + "amr2")]
