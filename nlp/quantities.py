"""Quantities in rationale text, normalised to SI: speeds to m/s, lengths to metres.

Handles decimal points and commas ("0.3", "1,5"), leading-dot decimals (".5"), number words
("two metres", "half a metre"), halves ("two and a half metres", "a metre and a half"), glued
units ("5kmh", "2m"), ranges ("2-3 km/h": the first number) and the usual spellings of each unit
("m/s", "mps", "km/h", "kph", "mph", "metres", "cm", "ft", "yards").
"""

from __future__ import annotations

__all__ = ["Quantity", "find_quantities", "to_si"]

import re
from dataclasses import dataclass

# Factor to SI and the kind of each unit spelling (lower case, spaces collapsed).
_UNITS: dict[str, tuple[float, str]] = {}


def _add(kind: str, factor: float, *names: str) -> None:
    for n in names:
        _UNITS[n] = (factor, kind)


# metres per second written short (the spellings "<length> per second" are made below)
_add("speed", 1.0, "m / s", "mps", "m s-1", "ms-1", "m per s")
_add(
    "speed",
    1000.0 / 3600.0,
    "km/h",
    "km/hr",
    "km / h",
    "kmh",
    "kph",
    "kmph",
    "km per hour",
    "km an hour",
    "kilometers per hour",
    "kilometres per hour",
    "kilometers an hour",
    "kilometres an hour",
    "k",
    "kmh.",
)
_add("speed", 1609.344 / 3600.0, "mph", "miles per hour", "miles an hour", "mi/h")
# the spellings of metres, centimetres and millimetres, as lengths and "per second" as speeds
_LENGTHS = (
    (1.0, ("m", "metre", "metres", "meter", "meters")),
    (0.01, ("cm", "cms", "centimetre", "centimetres", "centimeter", "centimeters")),
    (0.001, ("mm", "millimetre", "millimetres", "millimeter", "millimeters")),
)
# every spelling of a length "per second" people type ("10 cm a second", "0.3 metres a sec")
_PER_SECOND = ("/s", "/sec", "/second", " per second", " per sec", " a second", " a sec")


def _add_lengths() -> None:
    for factor, names in _LENGTHS:
        _add("length", factor, *names)
        _add("speed", factor, *(f"{n}{p}" for n in names for p in _PER_SECOND))


_add_lengths()
_add("length", 1.0, "mtr", "mtrs", "mt", "mts", "metres'")
_add("length", 1000.0, "km", "kilometer", "kilometers", "kilometre", "kilometres")
_add("length", 0.3048, "ft", "feet", "foot")
# not "yard" alone: "a yard", "the 2 yard" name places far more often than a length
_add("length", 0.9144, "yd", "yds", "yards")
_add("length", 0.0254, "inch", "inches", "in")

# "k" as km/h only right after a number ("5k"), never "in" as inch unless preceded by a number
# and followed by a non-letter; both are handled by requiring a number before the unit.
_WORD_NUMBERS = {
    "half a": 0.5,
    "half": 0.5,
    "a quarter of a": 0.25,
    "quarter of a": 0.25,
    "a quarter": 0.25,
    "three quarters of a": 0.75,
    "a couple of": 2.0,
    "a couple": 2.0,
    "couple of": 2.0,
    "a": 1.0,
    "one": 1.0,
    "two": 2.0,
    "three": 3.0,
    "four": 4.0,
    "five": 5.0,
    "six": 6.0,
    "seven": 7.0,
    "eight": 8.0,
    "nine": 9.0,
    "ten": 10.0,
    "eleven": 11.0,
    "twelve": 12.0,
    "fifteen": 15.0,
    "twenty": 20.0,
    "twenty five": 25.0,
    "twenty-five": 25.0,
    "thirty": 30.0,
    "forty": 40.0,
    "fifty": 50.0,
    "a hundred": 100.0,
}

_unit_alt = "|".join(
    re.escape(u).replace(r"\ ", r"\s+") for u in sorted(_UNITS, key=len, reverse=True)
)
_num = r"(?:\d+(?:[.,]\d+)?|[.,]\d+)"
_word = "|".join(
    sorted((re.escape(w).replace(r"\ ", r"\s+") for w in _WORD_NUMBERS), key=len, reverse=True)
)
# "two and a half metres", "a metre and a half": half a unit more
_HALF = r"\s+(?:and|&)\s+a\s+half(?![\w-])"
_QUANTITY = re.compile(
    rf"(?<![\w.])(?P<num>{_num})(?:\s*(?:-|–|to)\s*(?P<num2>{_num}))?(?P<half>{_HALF})?"
    rf"\s*(?P<unit>{_unit_alt})(?![\w/])(?P<half_after>{_HALF})?"
    rf"|(?<![\w])(?P<word>{_word})(?P<whalf>{_HALF})?\s+(?P<wunit>{_unit_alt})(?![\w/])"
    rf"(?P<whalf_after>{_HALF})?",
    re.IGNORECASE,
)
# Units that are too ambiguous to follow a number word ("a m", "one in").
_WORD_UNIT_STOP = frozenset({"m", "k", "in", "mt", "ft", "cm", "mm", "km", "mps", "kmh", "kph"})


@dataclass(frozen=True, slots=True)
class Quantity:
    """A number with a unit found in text, normalised to SI.

    ``kind`` is ``"speed"`` (``si_value`` in m/s) or ``"length"`` (metres).
    """

    si_value: float
    kind: str
    value: float
    unit_text: str
    start: int
    end: int

    @property
    def si_unit(self) -> str:
        return "m/s" if self.kind == "speed" else "m"


def _number(text: str) -> float:
    return float(text.replace(",", "."))


def to_si(value: float, unit: str) -> tuple[float, str]:
    """``(value in SI, kind)`` for a unit spelling.

    Raises
    ------
    KeyError
        For an unknown unit.

    Examples
    --------
    >>> to_si(2.0, "km/h")[0]
    0.555555555556
    >>> to_si(30, "cm")
    (0.3, 'length')
    """
    factor, kind = _UNITS[re.sub(r"\s+", " ", unit.lower())]
    return (round(value * factor, 12), kind)


def find_quantities(text: str) -> list[Quantity]:
    """Every quantity with a known unit in ``text``, in order of appearance.

    Examples
    --------
    >>> [(q.si_value, q.kind) for q in find_quantities("max 5 km/h, keep 1.5 metres")]
    [(1.388888888889, 'speed'), (1.5, 'length')]
    """
    found: list[Quantity] = []
    for m in _QUANTITY.finditer(text):
        if m.group("num") is not None:
            value = _number(m.group("num"))
            unit = m.group("unit")
            if unit.lower() in ("in", "k") and not re.match(r"\d", m.group(0)):
                continue
            if unit.lower() == "in" and re.match(r"\s+in\s+\w", text[m.end("num") :]):
                continue  # "2 in the corridor" is not two inches
        else:
            unit = m.group("wunit")
            if unit.lower() in _WORD_UNIT_STOP:
                continue
            value = _WORD_NUMBERS[re.sub(r"\s+", " ", m.group("word").lower())]
        if any(m.group(g) for g in ("half", "half_after", "whalf", "whalf_after")):
            value += 0.5
        si, kind = to_si(value, unit)
        found.append(Quantity(round(si, 12), kind, value, unit, m.start(), m.end()))
    return found
