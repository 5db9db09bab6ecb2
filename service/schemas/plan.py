"""A planning request (``intero plan`` and ``POST /plan``); the answer is the plan document
(:class:`planner.plan.Plan`)."""

from __future__ import annotations

__all__ = ["PlanRequest"]

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from service.schemas.robots import CellField, RobotEntry


class PlanRequest(BaseModel):
    """Plan one robot (``start`` / ``goal``) or several (``robots``) on a site held in the store
    or on a map file, with the store's knowledge unless ``use_knowledge`` is false."""

    model_config = ConfigDict(extra="forbid")

    site: Annotated[str, Field(min_length=1)] | None = None
    map: Annotated[str, Field(min_length=1)] | None = None
    resolution: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    start: CellField | None = None
    goal: CellField | None = None
    robot: Annotated[str, Field(min_length=1)] = "robot"
    speed: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    radius_m: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = None
    robots: list[RobotEntry] | None = Field(default=None, min_length=1)
    use_knowledge: bool = True
    connectivity: Literal[4, 8] = 8
    weight: Annotated[float, Field(ge=1, allow_inf_nan=False)] = 1.0
    method: Literal["pp", "cbs", "lacam"] = "pp"
    time_limit: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    # single robot: None = time when the robot's speed is known (speed given or robot named)
    objective: Literal["time", "distance"] | None = None

    @model_validator(mode="after")
    def _shape(self) -> PlanRequest:
        if (self.site is None) == (self.map is None):
            raise ValueError("give a site IRI or a map file (one of them)")
        if self.site is not None and self.resolution is not None:
            raise ValueError("a site's resolution comes from the store: drop resolution")
        if self.robots is None:
            if self.start is None or self.goal is None:
                raise ValueError("give start and goal [row, col], or robots")
        elif self.start is not None or self.goal is not None:
            raise ValueError("give either start/goal or robots, not both")
        if self.robots is not None and len({r.id for r in self.robots}) != len(self.robots):
            raise ValueError("robot ids repeat")
        return self
