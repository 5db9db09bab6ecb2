"""The robots file of ``intero plan --robots FILE.json`` (and the ``robots`` of a plan request)::

    {"robots": [{"id": "amr1", "start": [10, 90], "task": "https://...#deliverTiles",
                 "speed": 1.0, "radius_m": 0.35}, ...]}

Each robot has a ``goal`` cell or a ``task`` IRI; ``speed`` (m/s) and ``radius_m`` (footprint)
default to the store's ``intero:maxSpeed`` / ``intero:footprintRadius`` for a robot it knows, else
1.0 m/s and 0.
"""

from __future__ import annotations

__all__ = ["RobotEntry", "RobotsFile"]

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, NonNegativeInt, model_validator

CellField = tuple[NonNegativeInt, NonNegativeInt]


class RobotEntry(BaseModel):
    """One robot of a request."""

    model_config = ConfigDict(extra="forbid")

    id: Annotated[str, Field(min_length=1)]
    start: CellField
    goal: CellField | None = None
    task: Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9+.-]*:\S+$")] | None = None
    speed: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    radius_m: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = None

    @model_validator(mode="after")
    def _goal_or_task(self) -> RobotEntry:
        if self.goal is None and self.task is None:
            raise ValueError("a robot needs a goal [row, col] or a task IRI")
        return self


class RobotsFile(BaseModel):
    """The whole file."""

    model_config = ConfigDict(extra="forbid")

    robots: list[RobotEntry] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique(self) -> RobotsFile:
        seen: set[str] = set()
        for r in self.robots:
            if r.id in seen:
                raise ValueError(f"robot id {r.id!r} appears twice")
            seen.add(r.id)
        return self
