"""Quantities in text, normalised to m/s and metres (hand-computed expected values)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from nlp.quantities import find_quantities, to_si


@pytest.mark.parametrize(
    ("text", "value", "kind"),
    [
        ("max 0.3 m/s", 0.3, "speed"),
        ("slow to 0.3m/s", 0.3, "speed"),
        ("2 km/h", 2 / 3.6, "speed"),
        ("5kmh pls", 5 / 3.6, "speed"),
        ("4 kph", 4 / 3.6, "speed"),
        ("3 mph", 3 * 1609.344 / 3600, "speed"),
        ("50 cm/s", 0.5, "speed"),
        ("1,5 m/s", 1.5, "speed"),
        (".5 m/s", 0.5, "speed"),
        ("1.5 metres", 1.5, "length"),
        ("30 cm", 0.3, "length"),
        ("keep 2m", 2.0, "length"),
        ("6 ft", 6 * 0.3048, "length"),
        ("half a metre", 0.5, "length"),
        ("two metres", 2.0, "length"),
        ("250 mm", 0.25, "length"),
        ("10 cm a second", 0.1, "speed"),
        ("15cm per sec", 0.15, "speed"),
        ("0.3 metres a sec", 0.3, "speed"),
        ("5 cm deep", 0.05, "length"),
        # halves, before the unit and after it
        ("two and a half metres", 2.5, "length"),
        ("keep a metre and a half off it", 1.5, "length"),
        ("1 and a half m", 1.5, "length"),
        ("3 m and a half-hour slot", 3.0, "length"),  # a half-hour is no half metre
        # quarters, a couple, the numbers past ten
        ("keep a couple of metres off it", 2.0, "length"),
        ("a couple metres back", 2.0, "length"),
        ("a quarter metre per second", 0.25, "speed"),
        ("three quarters of a metre", 0.75, "length"),
        ("twelve feet", 12 * 0.3048, "length"),
        ("twenty five metres", 25.0, "length"),
    ],
)
def test_units_are_normalised(text: str, value: float, kind: str) -> None:
    (q,) = find_quantities(text)
    assert q.kind == kind
    assert math.isclose(q.si_value, value, rel_tol=1e-9)
    assert q.si_unit == ("m/s" if kind == "speed" else "m")
    assert text[q.start : q.end].strip()


def test_range_takes_the_first_number_and_spans_are_exact() -> None:
    text = "go 2-3 km/h then keep 1 m"
    a, b = find_quantities(text)
    assert math.isclose(a.si_value, 2 / 3.6) and text[a.start : a.end] == "2-3 km/h"
    assert b.si_value == 1.0 and text[b.start : b.end] == "1 m"


@pytest.mark.parametrize(
    "text",
    [
        "2 in the corridor",
        "in a minute",
        "wait 5 min",
        "robot 2",
        "",
        "a couple of bots",
        "a few m",
    ],
)
def test_no_false_quantities(text: str) -> None:
    assert find_quantities(text) == []


@given(st.floats(min_value=0.01, max_value=100, allow_nan=False))
def test_kmh_is_a_thirty_sixth_of_ten(v: float) -> None:
    si, kind = to_si(v, "km/h")
    assert kind == "speed"
    assert math.isclose(si * 3.6, v, rel_tol=1e-9)


@given(st.integers(min_value=1, max_value=999), st.sampled_from(["cm", "m", "mm"]))
def test_integer_lengths_round_trip(n: int, unit: str) -> None:
    (q,) = find_quantities(f"keep {n} {unit} away")
    factor = {"cm": 0.01, "m": 1.0, "mm": 0.001}[unit]
    assert math.isclose(q.si_value, n * factor, rel_tol=1e-9)
