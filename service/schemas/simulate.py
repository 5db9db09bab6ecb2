"""A run request (``intero simulate-control`` and ``POST /runs``) and the run summary it gives
(``summary.json``)."""

from __future__ import annotations

__all__ = ["CollisionOut", "RunSummary", "SimulateRequest"]

import datetime as dt
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from planner.plan import Plan
from sim.shared_control import HumanInputs

_Pos = Annotated[float, Field(gt=0, allow_inf_nan=False)]
_NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class SimulateRequest(BaseModel):
    """Execute ``plan`` with the supervisor's ``human`` inputs on a backend."""

    model_config = ConfigDict(extra="forbid")

    plan: Plan
    human: HumanInputs = HumanInputs()
    site: str | None = Field(default=None, description="site IRI (default: the plan's map)")
    map: str | None = Field(default=None, description="map file (default: the plan's map)")
    backend: Literal["kinematic", "pybullet"] = "kinematic"
    rate_hz: _Pos = 10.0
    robot_weight: _Pos = 0.5
    human_weight: _Pos = 0.5
    gain: _Pos = 1.0
    threshold_m: _Pos = 1.0
    hysteresis_m: _NonNeg = 0.25
    dissonance_threshold: _Pos = 0.1
    min_event_s: _NonNeg = 0.5
    monte_carlo: Annotated[int, Field(ge=0, le=10_000)] = 0
    speed_sigma: _NonNeg = 0.1
    seed: int = 0
    store_events: bool = True
    run_id: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]{1,128}$")] | None = None
    start_time: dt.datetime | None = None
    label: str | None = None


class CollisionOut(BaseModel):
    """One collision in a run summary."""

    kind: Literal["robots", "cell", "contact"]
    robots: list[str]
    t: float
    end: float
    overlap_m: float
    cell: list[int] | None = None
    min_distance_m: float | None = None


class RunSummary(BaseModel):
    """``summary.json`` of a run (the fields every reader may rely on; more are kept)."""

    model_config = ConfigDict(extra="allow")

    backend: str
    min_distance_m: float | None
    min_clearance_m: float | None
    collisions: list[CollisionOut]
    alerts: list[dict[str, Any]]
    dissonance: dict[str, Any]
    dissonance_events: list[dict[str, Any]]
    robots: list[dict[str, Any]]
    makespan_s: float | None
    planned_makespan_s: float | None
    map: str | None
    store: dict[str, Any] | None = None
    plots: dict[str, str] | None = None
