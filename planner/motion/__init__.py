"""Motion: velocity profiles, shared control, tracking and alerts, cognitive dissonance, plots.

The paper's velocity planning and shared control, kinematically: :func:`simulate_control` runs a
timed multi-robot plan with the supervisor's inputs blended in and returns a :class:`ControlRun`
(trajectories, distances, proximity alerts, dissonance and its events, :meth:`ControlRun.summary`).
Plots live in :mod:`planner.motion.plots` (imported on demand: it pulls in matplotlib).
"""

from __future__ import annotations

from planner.motion.dissonance import (
    DissonanceEvent,
    DissonanceParams,
    DissonanceStats,
    dissonance,
    dissonance_field,
)
from planner.motion.plan import Cell, TimedPath, Wait, parse_plan, read_plan
from planner.motion.profiles import (
    DEFAULT_RESOLUTION_M,
    CellFrame,
    ProfileParams,
    RobotParams,
    SpeedSource,
    Trajectory,
    time_parametrise,
)
from planner.motion.run import ControlParams, ControlRun, simulate_control, simulate_on_site
from planner.motion.shared_control import (
    HumanInput,
    SharedController,
    SharedControlParams,
    blend,
    input_intensity,
    parse_human_inputs,
    read_human_inputs,
)
from planner.motion.tracking import ProximityAlert, Tracks

__all__ = [
    "DEFAULT_RESOLUTION_M",
    "Cell",
    "CellFrame",
    "ControlParams",
    "ControlRun",
    "DissonanceEvent",
    "DissonanceParams",
    "DissonanceStats",
    "HumanInput",
    "ProfileParams",
    "ProximityAlert",
    "RobotParams",
    "SharedControlParams",
    "SharedController",
    "SpeedSource",
    "TimedPath",
    "Tracks",
    "Trajectory",
    "Wait",
    "blend",
    "dissonance",
    "dissonance_field",
    "input_intensity",
    "parse_human_inputs",
    "parse_plan",
    "read_human_inputs",
    "read_plan",
    "simulate_control",
    "simulate_on_site",
    "time_parametrise",
]
