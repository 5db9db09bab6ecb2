"""Robots banned from under a load, a negation that does not reach an adverbial clause, a
sensor said to be bad, the wind's speed, a letter O for a zero and initials typed lower case
(sentences written for these tests; none is from a gold, blind or paraphrase set), with near
misses."""

from __future__ import annotations

import pytest

from ontology.namespaces import INTERO
from tests.nlp.sites import site_facts


def _local(iri: object) -> str:
    return str(iri).rsplit("/", 1)[-1].rsplit("#", 1)[-1]


def _claims(text: str, site: str = "harbour") -> set[tuple[str, str, bool]]:
    return {(f.category, _local(f.object), f.polarity) for f in site_facts(text, site)}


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
    assert _local(limit.subject) == "ramp"


def test_initials_typed_lower_case_name_the_place() -> None:
    facts = site_facts("amr2 stopped nr tc, crane slewing with a load", "riverside")
    crane = [f for f in facts if f.object == INTERO.CraneOperation]
    assert crane
    assert {_local(f.subject) for f in crane} == {"towerCraneBase"}
    # a word of grammar is no initials: "so" is not the site office
    assert all(
        _local(f.subject) != "siteOffice"
        for f in site_facts("mud by the gate so slow down", "riverside")
    )
