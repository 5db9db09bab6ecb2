"""The plan document: everything an executor needs, in one typed, versioned JSON document.

``intero plan`` writes it (one robot or many), ``sim`` executes it, the HTTP API returns it. It
carries the map (IRI, content hash, frame), the knowledge it was planned with (the store's state
token and the facts cited), each robot's kinematic limits, timed paths and waits with structured
causes, arrival and makespan, so that no executor falls back to a default::

    {"schema": "intero-plan/1",
     "map": {"iri": "...", "content_hash": "<sha256>", "source": "maps/site.yaml"},
     "frame": {"rows": 80, "cols": 120, "resolution": 0.5, "origin": [0.0, 0.0]},
     "knowledge": {"used": true, "store_state": "...", "facts": ["<fact IRI>", ...]},
     "objective": "distance",
     "robots": [{"id": "amr1",
                 "params": {"id": "amr1", "max_speed": 0.8, "max_acceleration": 0.5,
                            "footprint_radius": 0.3, "wheel_base": 0.5, "wheel_radius": 0.1},
                 "path": [[r, c], ...], "times": [s, ...],
                 "waits": [{"at": [r, c], "from": s, "to": s, "reason": "...",
                            "robot": "amr2", "precondition": "<IRI>", "task": "<IRI>"}],
                 "arrival": s, "length_m": m}],
     "makespan": s, "sum_of_costs": s,
     "explanation": [...], "search": {...}}

Cells are ``[row, col]`` (0-based, row 0 at the top), times are seconds from the plan's start. A
wait is either listed in ``waits`` or written as the same cell repeated in ``path``; both mean the
robot stands still at that cell. ``robot``, ``precondition`` and ``task`` of a wait say in
machine-readable form why it waits (``reason`` is the same for people).
"""

from __future__ import annotations

__all__ = ["PLAN_SCHEMA", "KnowledgeState", "MapRef", "Plan", "TimedPath", "Wait"]

from typing import Annotated, Any, Literal

from pydantic import (
    AliasChoices,
    BaseModel,
    ConfigDict,
    Field,
    NonNegativeInt,
    ValidationError,
    field_validator,
    model_validator,
)

from kg.grid import Cell, GridFrame
from kg.trajectory import RobotParams
from ontology.errors import InputError

PLAN_SCHEMA = "intero-plan/1"

_Time = Annotated[float, Field(allow_inf_nan=False)]
_Id = Annotated[str, Field(min_length=1)]


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, populate_by_name=True, extra="forbid")


class Wait(_Frozen):
    """The robot stands at ``at`` from ``start`` to ``end`` (s since the plan's start).

    The cause, where known: ``robot`` the id of the robot it waits for, ``precondition`` the IRI
    of the precondition it waits to hold, ``task`` the IRI of the task it waits for (another
    robot's) or carries out (its own dwell). Executors release such a wait when its cause holds.
    """

    at: tuple[NonNegativeInt, NonNegativeInt]
    start: _Time = Field(validation_alias=AliasChoices("from", "start"), serialization_alias="from")
    end: _Time = Field(validation_alias=AliasChoices("to", "end"), serialization_alias="to")
    reason: str = ""
    robot: _Id | None = None
    precondition: _Id | None = None
    task: _Id | None = None

    @model_validator(mode="after")
    def _ordered(self) -> Wait:
        if self.end < self.start:
            raise ValueError(f"'to' ({self.end}) is before 'from' ({self.start})")
        return self

    @property
    def cell(self) -> Cell:
        return Cell(*self.at)

    @property
    def duration(self) -> float:
        return self.end - self.start


class TimedPath(_Frozen):
    """One robot's part of a plan: its limits, its cells with their planned times, its waits."""

    robot: _Id = Field(validation_alias=AliasChoices("id", "robot"), serialization_alias="id")
    params: RobotParams
    cells: tuple[Cell, ...] = Field(
        validation_alias=AliasChoices("path", "cells"), serialization_alias="path", min_length=1
    )
    times: tuple[_Time, ...]
    waits: tuple[Wait, ...] = ()
    arrival: _Time | None = None
    length_m: float | None = None

    @field_validator("cells")
    @classmethod
    def _cells(cls, cells: tuple[Cell, ...]) -> tuple[Cell, ...]:
        for i, c in enumerate(cells):
            if c.row < 0 or c.col < 0:
                raise ValueError(f"path[{i}]: cell indices must be >= 0, got {list(c)}")
            if i and max(abs(c.row - cells[i - 1].row), abs(c.col - cells[i - 1].col)) > 1:
                raise ValueError(
                    f"path[{i}]: cells {list(cells[i - 1])} and {list(c)} are not neighbours"
                )
        return cells

    @model_validator(mode="after")
    def _consistent(self) -> TimedPath:
        if len(self.times) != len(self.cells):
            raise ValueError(f"expected {len(self.cells)} times (one per path cell)")
        for i in range(1, len(self.times)):
            if self.times[i] < self.times[i - 1]:
                raise ValueError(f"times[{i}]: times must not decrease")
        if self.params.id != self.robot:
            raise ValueError(f"params.id {self.params.id!r} is not the robot's id {self.robot!r}")
        for j, w in enumerate(self.waits):
            if w.cell not in self.cells:
                raise ValueError(f"waits[{j}].at: {list(w.at)} is not on the robot's path")
        return self

    @property
    def start_time(self) -> float:
        return self.times[0]

    @property
    def planned_arrival(self) -> float:
        return self.arrival if self.arrival is not None else self.times[-1]


class MapRef(_Frozen):
    """Which map the plan is on: its IRI, the sha256 of its occupancy grid, and where it was read
    from (a file path or the site IRI)."""

    iri: str | None = None
    content_hash: str | None = None
    source: str | None = None


class KnowledgeState(_Frozen):
    """The knowledge the plan was made with: whether it was used, the store's state token at
    planning time, and the IRIs of the facts the plan cites."""

    used: bool = False
    store_state: str | None = None
    facts: tuple[str, ...] = ()


class Plan(_Frozen):
    """A plan document (see the module docstring)."""

    schema_: Literal["intero-plan/1"] = Field(
        default="intero-plan/1", validation_alias="schema", serialization_alias="schema"
    )
    map: MapRef
    frame: GridFrame
    knowledge: KnowledgeState = KnowledgeState()
    objective: Literal["distance", "time"] = "distance"
    robots: tuple[TimedPath, ...] = Field(min_length=1)
    makespan: float
    sum_of_costs: float
    explanation: tuple[dict[str, Any], ...] = ()
    search: dict[str, Any] | None = None

    @model_validator(mode="before")
    @classmethod
    def _versioned(cls, data: Any) -> Any:
        # A document read from JSON must say its version; code building a Plan from TimedPath
        # objects gets the current one by default.
        if isinstance(data, dict) and not ({"schema", "schema_"} & data.keys()):
            robots = data.get("robots")
            if not isinstance(robots, (list, tuple)) or not all(
                isinstance(r, TimedPath) for r in robots
            ):
                raise ValueError(f"schema: missing (a plan document starts with {PLAN_SCHEMA!r})")
        return data

    @model_validator(mode="after")
    def _robots(self) -> Plan:
        seen: set[str] = set()
        for i, r in enumerate(self.robots):
            if r.robot in seen:
                raise ValueError(f"robots[{i}].id: robot id {r.robot!r} appears twice")
            seen.add(r.robot)
            for j, c in enumerate(r.cells):
                if not self.frame.contains(c):
                    raise ValueError(
                        f"robots[{i}].path[{j}]: cell {list(c)} is outside the "
                        f"{self.frame.rows}x{self.frame.cols} frame"
                    )
        return self

    @property
    def ids(self) -> list[str]:
        return [r.robot for r in self.robots]

    def robot(self, robot_id: str) -> TimedPath:
        return next(r for r in self.robots if r.robot == robot_id)

    def to_json(self) -> dict[str, Any]:
        """The document as JSON-ready data (field names as in the file)."""
        return self.model_dump(mode="json", by_alias=True, exclude_none=True)

    @classmethod
    def from_json(cls, doc: Any, *, source: str | None = None) -> Plan:
        """Validate a parsed document.

        Raises
        ------
        InputError
            Naming the first bad field's path (``robots[1].path[3]: ...``) and the file.
        """
        try:
            return cls.model_validate(doc)
        except ValidationError as exc:
            raise InputError.from_validation(exc, source) from exc
