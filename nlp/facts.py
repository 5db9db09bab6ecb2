"""What extraction returns: typed facts with value, polarity, confidence and span."""

from __future__ import annotations

__all__ = [
    "CATEGORIES",
    "CATEGORY_CLASS",
    "PRECONDITION_KINDS",
    "Extraction",
    "Fact",
    "Precondition",
    "condition_claim",
    "quantity_claim",
]

from dataclasses import dataclass, field
from typing import Any

from kg.knowledge import categories
from ontology.namespaces import INTERO


def _category_classes() -> dict[str, str]:
    # From the ontology's data (intero:categoryName on each Fact class), not a table of our own.
    names = {name: cls for cls, name in categories(None).of_class.items()}
    return {n: names[n] for n in sorted(names, key=lambda n: (n == "other", n))}


CATEGORY_CLASS: dict[str, str] = _category_classes()
"""Fact category name (``terrain``, ``speed_limit``, ...) -> its ``intero:*Fact`` class."""

CATEGORIES: tuple[str, ...] = tuple(CATEGORY_CLASS)


PRECONDITION_KINDS: tuple[str, ...] = (
    "PathwayClearedBy",
    "ObjectAvailableAt",
    "TaskCompleted",
    "WorkspaceFree",
)


@dataclass(frozen=True, slots=True)
class Precondition:
    """A task-sequence precondition: what must hold before ``applies_to`` may enter ``gates``.

    ``kind`` is one of :data:`PRECONDITION_KINDS`. IRIs are given when grounded in the store;
    ``*_label`` keep the words of the text (also when they are not grounded).
    """

    kind: str
    gates: str | None = None
    applies_to: str | None = None
    cleared_by: str | None = None
    requires_object: str | None = None
    object_label: str | None = None
    at_zone: str | None = None
    requires_task: str | None = None
    task_label: str | None = None
    cue: str = ""

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "gates": self.gates,
            "applies_to": self.applies_to,
            "cleared_by": self.cleared_by,
            "requires_object": self.requires_object,
            "object_label": self.object_label,
            "at_zone": self.at_zone,
            "requires_task": self.requires_task,
            "task_label": self.task_label,
            "cue": self.cue,
        }


@dataclass(frozen=True, slots=True)
class Fact:
    """One fact taken from a rationale text.

    Parameters
    ----------
    category
        One of :data:`CATEGORIES`.
    subject
        IRI of what the fact is about (zone, region, obstacle, robot), ``None`` when the text
        and the record say nothing about where.
    predicate
        IRI of the direct-assertion property (``intero:hasTerrain``, ``intero:speedLimit``, ...).
    object
        IRI of the ontology term (terrain type, hazard type, precondition kind), or ``None``.
    value, unit
        A normalised quantity (``unit`` is ``"m/s"`` or ``"m"``; booleans for preferences).
    polarity
        ``False`` when the text negates the fact ("no longer muddy").
    confidence
        In [0, 1].
    span
        ``(start, end)`` character offsets of the evidence in the text.
    zone_label
        The words naming the subject in the text, when the text names one.
    """

    category: str
    subject: str | None
    predicate: str
    object: str | None
    value: float | bool | None = None
    unit: str | None = None
    polarity: bool = True
    confidence: float = 0.5
    span: tuple[int, int] = (0, 0)
    zone_label: str | None = None
    subject_from_text: bool = False
    precondition: Precondition | None = None
    evidence: str = ""
    until: tuple[int, int] | None = None
    """``(hour, minute)`` of the day the text says the fact ends ("until eleven"), if it says."""
    place_unresolved: bool = False
    """``subject`` is an ``intero:MentionedPlace``: words no zone of the site matched."""
    candidates: tuple[str, ...] = ()
    """Zones that fit the named place about equally well (an ambiguity, not guessed)."""
    detail: str | None = None
    """A traffic rule's direction ("north to south") or what to give way to."""

    def __post_init__(self) -> None:
        if self.category not in CATEGORY_CLASS:
            raise ValueError(f"unknown category {self.category!r}")
        if not 0.0 <= self.confidence <= 1.0:
            raise ValueError(f"confidence out of [0, 1]: {self.confidence!r}")

    @property
    def object_name(self) -> str | None:
        """The local name of ``object`` (``Mud`` for ``intero:Mud``)."""
        if self.object is None:
            return None
        return self.object.rsplit("#", 1)[-1].rsplit("/", 1)[-1]

    def to_json(self) -> dict[str, Any]:
        """The JSON form of the CLI (``category subject predicate object value unit ...``)."""
        out: dict[str, Any] = {
            "category": self.category,
            "subject": self.subject,
            "predicate": self.predicate,
            "object": self.object,
            "value": self.value,
            "unit": self.unit,
            "polarity": self.polarity,
            "confidence": round(self.confidence, 3),
            "span": [self.span[0], self.span[1]],
        }
        if self.precondition is not None:
            out["precondition"] = self.precondition.to_json()
        if self.until is not None:
            out["valid_until"] = f"{self.until[0]:02d}:{self.until[1]:02d}"
        if self.place_unresolved:
            out["place"] = {"label": self.zone_label, "resolved": False}
            if self.candidates:
                out["place"]["candidates"] = list(self.candidates)
        if self.detail:
            out["detail"] = self.detail
        return out


def condition_claim(kind: str, term: str | None) -> tuple[str, str]:
    """``(category, predicate)`` of a terrain or hazard term found in a text.

    Localisation loss is a hazard in the ontology but its own category in the reports.
    """
    if term == INTERO.LocalisationLoss:
        return "localization", INTERO.hasHazard
    if kind == "terrain":
        return "terrain", INTERO.hasTerrain
    return "hazard", INTERO.hasHazard


def quantity_claim(kind: str) -> tuple[str, str, str]:
    """``(category, predicate, unit)`` of a quantity: a speed limits speed, a length keeps clear."""
    if kind == "speed":
        return "speed_limit", INTERO.speedLimit, "m/s"
    return "safety_margin", INTERO.safetyMargin, "m"


@dataclass(frozen=True, slots=True)
class Extraction:
    """The facts of one text, and why there are none when there are none."""

    text: str
    facts: tuple[Fact, ...] = field(default_factory=tuple)
    reason: str | None = None
