"""Request and response bodies of the resource routes (pydantic: errors name the field path)."""

from __future__ import annotations

__all__ = [
    "AlertIn",
    "CellBoxIn",
    "DissonanceIn",
    "EventReport",
    "EventsStored",
    "InterventionIn",
    "OntologyStored",
    "RunSeries",
]

import datetime as dt
from typing import Annotated

from pydantic import (
    AfterValidator,
    AwareDatetime,
    BaseModel,
    ConfigDict,
    Field,
    NonNegativeInt,
    field_validator,
)

from kg.terms import IRI, n3
from nlp.records import MAX_TEXT_CHARS

Finite = Annotated[float, Field(allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Seconds = Annotated[float, Field(ge=0, le=366 * 86400, allow_inf_nan=False)]
Name = Annotated[str, Field(min_length=1, max_length=256)]


def _iri(value: str | None) -> str | None:
    if value is None:
        return None
    n3(IRI(value))  # raises ValueError (pydantic names the field) for a non-IRI
    return value


def _moment(value: dt.datetime) -> dt.datetime:
    # Far-off years overflow once durations are added to them.
    if not 1900 <= value.year <= 9000:
        raise ValueError("the year must be between 1900 and 9000")
    return value


Moment = Annotated[AwareDatetime, AfterValidator(_moment)]


class _In(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class OntologyStored(BaseModel):
    graph: str
    format: str
    triples: int = Field(description="triples added (already present ones are not counted)")
    validated: bool


class CellBoxIn(_In):
    row_min: NonNegativeInt
    row_max: NonNegativeInt
    col_min: NonNegativeInt
    col_max: NonNegativeInt


class InterventionIn(_In):
    key: Name = Field(description="names the intervention within the report")
    robot: Name
    started_at: Moment
    duration_s: Seconds
    increment_mps: Finite
    text: str = Field(min_length=1, max_length=MAX_TEXT_CHARS)
    robot_velocity_mps: Finite | None = None
    author: Name | None = None
    record_id: Name | None = None
    region: CellBoxIn | None = None


class DissonanceIn(_In):
    robot: Name
    start: Moment
    end: Moment
    peak: Finite
    mean: Finite
    duration_s: Seconds
    region: CellBoxIn | None = None
    intervention: Name | None = Field(None, description="key of the intervention behind it")


class AlertIn(_In):
    robots: tuple[Name, Name]
    start: Moment
    end: Moment
    min_distance_m: NonNegative
    threshold_m: NonNegative
    duration_s: Seconds
    region: CellBoxIn | None = None


class EventReport(_In):
    """What a robot reports of one control run: dissonance events, interventions, alerts."""

    run_id: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$")
    started_at: Moment
    map_iri: Name | None = None
    label: Name | None = None
    dissonance: list[DissonanceIn] = Field(default_factory=list, max_length=100_000)
    interventions: list[InterventionIn] = Field(default_factory=list, max_length=100_000)
    alerts: list[AlertIn] = Field(default_factory=list, max_length=100_000)

    @field_validator("map_iri")
    @classmethod
    def _check_iri(cls, value: str | None) -> str | None:
        return _iri(value)


class EventsStored(BaseModel):
    run: str
    interventions: dict[str, str]
    dissonance: list[str]
    alerts: list[str]
    triples: int


class RunSeries(BaseModel):
    """A run's distances over time, thinned to at most :data:`SERIES_POINTS` samples, for charts.

    ``distances_m[pair]``: centre-to-centre distance of two robots (``"a|b"``);
    ``obstacle_m[robot]``: from the robot's centre cell to the nearest blocked cell of the map
    (``None`` when the run had no map); ``alerts``: the proximity alerts (start, end in s).
    """

    t: list[float]
    distances_m: dict[str, list[float]]
    obstacle_m: dict[str, list[float]] | None
    threshold_m: float
    alerts: list[tuple[float, float]]


SERIES_POINTS = 400
