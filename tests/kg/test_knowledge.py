"""The one rule of current knowledge (kg/knowledge.py), pinned case by case."""

from __future__ import annotations

import datetime as dt

import pytest

from kg import OxigraphStore
from kg.knowledge import all_assertions, current_assertions

NOW = dt.datetime(2026, 5, 1, 12, 0, tzinfo=dt.UTC)
PREFIXES = """
@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix time: <http://www.w3.org/2006/time#> .
@prefix intero: <https://w3id.org/intero/ns#> .
@prefix ex: <https://example.org/k#> .
"""


def _fact(
    name: str,
    obj: str,
    *,
    polarity: str | None = "true",
    begin: str | None = None,
    end: str | None = None,
    subject: str = "ex:ramp",
    predicate: str = "intero:hasTerrain",
    cls: str = "intero:TerrainFact",
) -> str:
    parts = [
        f"ex:{name} a rdf:Statement, intero:Fact, {cls} ;",
        f"  rdf:subject {subject} ; rdf:predicate {predicate} ; rdf:object {obj}",
    ]
    if polarity is not None:
        parts.append(f" ; intero:polarity {polarity}")
    if begin or end:
        iv = []
        if begin:
            iv.append(f'time:hasBeginning [ time:inXSDDateTimeStamp "{begin}"^^xsd:dateTimeStamp ]')
        if end:
            iv.append(f'time:hasEnd [ time:inXSDDateTimeStamp "{end}"^^xsd:dateTimeStamp ]')
        parts.append(" ; intero:validDuring [ " + " ; ".join(iv) + " ]")
    return "".join(parts) + " .\n"


MORNING = "2026-05-01T08:00:00Z"
NOON_PLUS = "2026-05-01T13:00:00Z"
EARLY = "2026-05-01T06:00:00Z"
NINE = "2026-05-01T09:00:00Z"

# (case, turtle, expected current (subject-local, object-local) statements)
CASES = [
    ("site data always holds", "ex:ramp intero:hasTerrain intero:Gravel .\n", {("ramp", "Gravel")}),
    ("a labelled triple is no assertion", "ex:ramp intero:rows 3 .\n", set()),
    ("polarity true, begun", _fact("f", "intero:Mud", begin=MORNING), {("ramp", "Mud")}),
    ("polarity absent means true", _fact("f", "intero:Mud", polarity=None), {("ramp", "Mud")}),
    ("polarity 1 is true", _fact("f", "intero:Mud", polarity='"1"'), {("ramp", "Mud")}),
    ("no beginning: holds", _fact("f", "intero:Mud"), {("ramp", "Mud")}),
    ("not begun yet", _fact("f", "intero:Mud", begin=NOON_PLUS), set()),
    ("ended", _fact("f", "intero:Mud", begin=EARLY, end=NINE), set()),
    ("ends later: holds", _fact("f", "intero:Mud", begin=EARLY, end=NOON_PLUS), {("ramp", "Mud")}),
    ("a negated fact asserts nothing", _fact("f", "intero:Mud", polarity="false"), set()),
    (
        "a later negation withdraws an earlier fact",
        _fact("f", "intero:Mud", begin=EARLY)
        + _fact("g", "intero:Mud", polarity="false", begin=MORNING),
        set(),
    ),
    (
        "an earlier negation does not withdraw a later fact",
        _fact("f", "intero:Mud", begin=MORNING)
        + _fact("g", "intero:Mud", polarity="false", begin=EARLY),
        {("ramp", "Mud")},
    ),
    (
        "a negation withdraws site data (site data is the earliest)",
        "ex:ramp intero:hasTerrain intero:Mud .\n"
        + _fact("g", "intero:Mud", polarity="false", begin=EARLY),
        set(),
    ),
    (
        "a negation withdraws only the statement it denies",
        "ex:ramp intero:hasTerrain intero:Gravel .\n"
        + _fact("g", "intero:Mud", polarity="false", begin=EARLY),
        {("ramp", "Gravel")},
    ),
    (
        "a contradiction closed the earlier fact's interval: only the new one holds",
        _fact("f", "intero:Mud", begin=EARLY, end=MORNING)
        + _fact("g", "intero:PavedGround", begin=MORNING),
        {("ramp", "PavedGround")},
    ),
    (
        "an ended negation withdraws nothing",
        _fact("f", "intero:Mud", begin=MORNING)
        + _fact("g", "intero:Mud", polarity="false", begin=EARLY, end=NINE),
        {("ramp", "Mud")},
    ),
]


@pytest.mark.parametrize(("case", "turtle", "expected"), CASES, ids=[c[0] for c in CASES])
def test_the_rule(case: str, turtle: str, expected: set[tuple[str, str]]) -> None:
    store = OxigraphStore()
    store.load(PREFIXES + turtle, format="turtle")
    held = current_assertions(store, NOW).assertions
    got = {(str(a.subject).rsplit("#", 1)[-1], str(a.obj).rsplit("#", 1)[-1]) for a in held}
    assert got == expected, case


def test_categories_come_from_the_ontology_data() -> None:
    store = OxigraphStore()
    store.load(
        PREFIXES
        + "ex:ramp intero:speedLimit 0.3e0 .\n"
        + _fact(
            "f",
            "intero:LocalisationLoss",
            predicate="intero:hasHazard",
            cls="intero:LocalizationFact",
        ),
        format="turtle",
    )
    cats = {a.predicate.rsplit("#", 1)[-1]: a.category for a in all_assertions(store)}
    # site data: the property's intero:factClass; a fact: its own class's intero:categoryName
    assert cats == {"speedLimit": "speed_limit", "hasHazard": "localization"}


def test_next_change_is_the_nearest_boundary() -> None:
    store = OxigraphStore()
    store.load(
        PREFIXES
        + _fact("f", "intero:Mud", begin=EARLY, end=NOON_PLUS)
        + _fact("g", "intero:Sand", begin="2026-05-01T12:30:00Z"),
        format="turtle",
    )
    known = current_assertions(store, NOW)
    assert known.next_change == dt.datetime(2026, 5, 1, 12, 30, tzinfo=dt.UTC)
