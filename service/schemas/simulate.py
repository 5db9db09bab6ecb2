"""A run request (``intero simulate-control`` and ``POST /runs``) and the run summary it gives
(``summary.json``)."""

from __future__ import annotations

__all__ = ["CollisionOut", "RunSummary", "SimulateRequest"]

import datetime as dt
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from planner.plan import Plan
from planner.velocity import ProfileParams
from sim.monitor.dissonance import DissonanceParams
from sim.run import ControlParams
from sim.shared_control import HumanInputs, SharedControlParams

_Pos = Annotated[float, Field(gt=0, allow_inf_nan=False)]
_NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]

# the run's knobs, flat for the CLI and HTTP; their defaults are the domain type's
_DEFAULT = ControlParams()


class SimulateRequest(BaseModel):
    """Execute ``plan`` with the supervisor's ``human`` inputs on a backend."""

    model_config = ConfigDict(extra="forbid")

    plan: Plan
    human: HumanInputs = HumanInputs()
    site: str | None = Field(default=None, description="site IRI (default: the plan's map)")
    map: str | None = Field(default=None, description="map file (default: the plan's map)")
    backend: Literal["kinematic", "pybullet"] = "kinematic"
    rate_hz: _Pos = _DEFAULT.profile.rate_hz
    robot_weight: _Pos = _DEFAULT.control.robot_weight
    human_weight: _Pos = _DEFAULT.control.human_weight
    gain: _Pos = _DEFAULT.control.gain
    threshold_m: _Pos = _DEFAULT.threshold_m
    hysteresis_m: _NonNeg = _DEFAULT.hysteresis_m
    dissonance_threshold: _Pos = _DEFAULT.dissonance.threshold
    min_event_s: _NonNeg = _DEFAULT.dissonance.min_duration_s
    monte_carlo: Annotated[int, Field(ge=0, le=10_000)] = _DEFAULT.monte_carlo_samples
    speed_sigma: _NonNeg = _DEFAULT.speed_sigma
    seed: int = _DEFAULT.seed
    store_events: bool = True
    run_id: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]{1,128}$")] | None = None
    start_time: dt.datetime | None = None
    label: str | None = None

    def control_params(self) -> ControlParams:
        """The run's parameters as the domain type."""
        return ControlParams(
            profile=ProfileParams(rate_hz=self.rate_hz),
            control=SharedControlParams(
                robot_weight=self.robot_weight, human_weight=self.human_weight, gain=self.gain
            ),
            dissonance=DissonanceParams(
                threshold=self.dissonance_threshold, min_duration_s=self.min_event_s
            ),
            threshold_m=self.threshold_m,
            hysteresis_m=self.hysteresis_m,
            monte_carlo_samples=self.monte_carlo,
            speed_sigma=self.speed_sigma,
            seed=self.seed,
        )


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
