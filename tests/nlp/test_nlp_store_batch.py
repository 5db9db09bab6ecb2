"""Many records in one call (:func:`nlp.storage.store_extractions`, what ``intero ingest`` uses)
store exactly what storing them one by one (:func:`nlp.storage.store_extraction`, one query per
fact against the store as each record left it) stores: every quad, and the same facts closed.

The batched path reads the facts about every subject and predicate of the call in one query and
keeps them itself as each record is written, so these tests feed it what makes that hard:
contradictions between records of the same call, a record ingested late (closed by later facts
already stored), records re-ingested (from an earlier call and within the same call), a record
without a time, ends at a stated time, a contradiction inside one record.
"""

from __future__ import annotations

import datetime as dt
from functools import cache
from typing import NamedTuple

import hypothesis.strategies as st
import pytest
from hypothesis import HealthCheck, given, settings

from kg import IRI, OxigraphStore, Store
from nlp.extract import RationaleExtractor
from nlp.facts import Extraction
from nlp.language import load_language
from nlp.lexicon import load_lexicon
from nlp.records import RationaleRecord
from nlp.storage import (
    RecordToStore,
    StoredRecord,
    current_facts,
    record_iri,
    store_extraction,
    store_extractions,
)
from ontology.namespaces import INTERO
from tests.conftest import REPO

SITE = "https://example.org/site/riverside#"
T0 = dt.datetime(2026, 3, 3, 7, 0, tzinfo=dt.UTC)
NOW = dt.datetime(2026, 3, 4, 0, 0, tzinfo=dt.UTC)
TEXTS = (
    "The ramp is muddy",
    "ramp is no longer muddy",
    "mud and loose gravel on the ramp",
    "puddles on the ramp",
    "the ramp is dry now",
    "0.3 m/s on the ramp",
    "ramp limit is 0.5 m/s now",
    "1 m/s on the ramp",
    "ramp: keep it to 1 m/s",
    "Crane is lifting until eleven: stay 2 m clear of the crane base.",
    "the ramp was muddy but it is dry now",
    "no reversing on the east pathway",
    "keep left on the east pathway",
    "mud near the tool store",
    "stay 1 m away from the brick stack",
    "stay 2 m away from the brick stack",
    "prefer the west pathway",
    "avoid the west pathway",
    "wait for amr1 before entering the laydown yard",
    "nothing to report",
)


class Step(NamedTuple):
    rid: str
    text: str
    time: dt.datetime | None


@cache
def _extractor() -> RationaleExtractor:
    store = OxigraphStore()
    for f in sorted((REPO / "examples" / "site").glob("*.ttl")):
        store.load(f)
    return RationaleExtractor(load_language(), load_lexicon(store))


@cache
def _read(text: str) -> tuple[Extraction, str | None]:
    ex = _extractor()
    ctx = ex.context_for(RationaleRecord(text=text))
    return ex.extract(text, ctx), ctx.zone


def _item(step: Step) -> RecordToStore:
    extraction, zone = _read(step.text)
    record = RationaleRecord(text=step.text, id=step.rid, time=step.time)
    return RecordToStore(record, extraction, location=zone)


def _one_by_one(store: Store, steps: list[Step]) -> list[StoredRecord]:
    out = []
    for step in steps:
        item = _item(step)
        out.append(
            store_extraction(
                store,
                item.record,
                item.extraction,
                source="test",
                location=item.location,
                now=NOW,
            )
        )
    return out


def _batched(store: Store, steps: list[Step]) -> list[StoredRecord]:
    return store_extractions(store, [_item(s) for s in steps], source="test", now=NOW)


def _dump(store: Store) -> tuple[int, list[str]]:
    return store.count(), sorted(store.export(format="nquads").decode().splitlines())


def _at(hours: float) -> dt.datetime:
    return T0 + dt.timedelta(hours=hours)


HISTORY = [
    Step("h1", "The ramp is muddy", _at(0)),
    Step("h2", "0.3 m/s on the ramp", _at(0)),
    Step("h3", "stay 1 m away from the brick stack", _at(0)),
    Step("h4", "mud near the tool store", _at(0)),
    Step("h5", "prefer the west pathway", _at(0)),
    Step("h6", "Crane is lifting until eleven: stay 2 m clear of the crane base.", _at(3)),
]
CALL = [
    Step("b1", "puddles on the ramp", _at(1)),
    Step("b2", "ramp limit is 0.5 m/s now", _at(2)),  # ends h2's limit
    Step("b3", "the ramp is dry now", _at(3)),  # ends h1's mud and b1's puddles (this call)
    Step("b4", "1 m/s on the ramp", _at(4)),  # ends b2's limit (this call)
    Step("b5", "ramp: keep it to 1 m/s", _at(5)),  # the same limit: both hold
    Step("b6", "The ramp is muddy", _at(-1)),  # late: b3's dry ground (stored) ends it
    Step("b7", "ramp is no longer muddy", None),  # no time: NOW
    Step("b1", "mud and loose gravel on the ramp", _at(1)),  # b1 again, in the same call
    Step("h3", "stay 2 m away from the brick stack", _at(0.5)),  # a record of an earlier call
    Step("b8", "the ramp was muddy but it is dry now", _at(6)),  # one record ends its own fact
    Step("b9", "nothing to report", _at(6)),
    Step("b10", "avoid the west pathway", _at(7)),  # ends h5's preference
    Step("b11", "mud near the tool store", _at(8)),  # the unresolved place of h4 again
]


def _fact(rid: str, i: int = 0) -> IRI:
    return IRI(f"{record_iri(rid)}/fact/{i}")


def test_a_call_stores_what_one_record_at_a_time_stores(any_store: Store) -> None:
    # The reference on the same backend (each writes literals in its own canonical form):
    # one record at a time, then the same from an empty store in one call.
    _one_by_one(any_store, HISTORY)
    expected = _one_by_one(any_store, CALL)
    reference = _dump(any_store)
    any_store.clear()
    _one_by_one(any_store, HISTORY)
    got = _batched(any_store, CALL)
    assert got == expected
    assert _dump(any_store) == reference
    # and what both store is what the records say (so the comparison is not of two empties)
    closed = {s.record: set(s.closed) for s in got}
    assert closed[record_iri("b2")] == {_fact("h2")}
    assert {_fact("h1"), _fact("b1")} <= closed[record_iri("b3")]
    assert closed[record_iri("b4")] == {_fact("b2")}
    assert closed[record_iri("b5")] == set()
    assert closed[record_iri("b10")] == {_fact("h5")}
    limits = [
        (str(r["recordId"]), float(r["value"]))
        for r in current_facts(any_store, now=_at(5.5)).python_rows()
        if r["category"] == "speed_limit"
    ]
    assert sorted(limits) == [("b4", 1.0), ("b5", 1.0)]
    # mud on the ramp: b6 (stored late) and b1 (stored again) hold until b3 says it is dry
    assert _muds(any_store, _at(-0.5)) == ["b6"]
    assert _muds(any_store, _at(1.5)) == ["b1", "b6", "h1"]
    assert _muds(any_store, _at(3.5)) == []


def _muds(store: Store, at: dt.datetime) -> list[str]:
    rows = current_facts(store, now=at).python_rows()
    return sorted(
        str(r["recordId"])
        for r in rows
        if (r["subject"], r["object"]) == (SITE + "ramp", INTERO.Mud)
    )


def test_a_restated_limit_of_a_whole_number_corroborates(oxigraph_store: Store) -> None:
    # The store gives "1.0"^^xsd:double back as "1": the values are compared, not the spellings.
    _one_by_one(oxigraph_store, [Step("c1", "1 m/s on the ramp", _at(0))])
    (again,) = _one_by_one(oxigraph_store, [Step("c2", "ramp: keep it to 1 m/s", _at(1))])
    assert again.closed == ()
    rows = current_facts(oxigraph_store, now=_at(2)).python_rows()
    assert sorted(str(r["recordId"]) for r in rows) == ["c1", "c2"]


_steps = st.lists(
    st.builds(
        Step,
        st.sampled_from(["r1", "r2", "r3", "r4", "r5", "r6", "r7", "r8"]),
        st.sampled_from(TEXTS),
        st.one_of(st.none(), st.integers(-4, 10).map(_at)),
    ),
    min_size=1,
    max_size=12,
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(before=_steps, call=_steps)
def test_any_sequence_stores_the_same_quads(before: list[Step], call: list[Step]) -> None:
    one, many = OxigraphStore(), OxigraphStore()
    try:
        for store in (one, many):
            _one_by_one(store, before)
        assert _batched(many, call) == _one_by_one(one, call)
        assert _dump(many) == _dump(one)
    finally:
        one.close()
        many.close()


@pytest.mark.parametrize("text", ["The ramp is muddy", "nothing to report"])
def test_an_empty_call_and_a_single_record(oxigraph_store: Store, text: str) -> None:
    assert store_extractions(oxigraph_store, [], source="test") == []
    (stored,) = _batched(oxigraph_store, [Step("e1", text, _at(0))])
    assert stored.record == record_iri("e1")
    facts = current_facts(oxigraph_store, now=_at(1)).python_rows()
    assert [r["object"] for r in facts] == ([INTERO.Mud] if stored.facts else [])
