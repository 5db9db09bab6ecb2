"""Motion: velocity profiles, shared control, tracking and alerts, cognitive dissonance, plots.

The paper's velocity planning and shared control, kinematically: :func:`simulate_control` runs a
timed multi-robot plan with the supervisor's inputs blended in and returns a :class:`ControlRun`
(trajectories, distances, proximity alerts, dissonance and its events, :meth:`ControlRun.summary`).
The robots are simulated in lockstep, and a wait caused by another robot or a precondition ends
when its cause holds in the simulation (:mod:`planner.motion.release`).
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
    MotionSampler,
    ProfileParams,
    RobotParams,
    SpeedSource,
    Trajectory,
    planned_release,
    time_parametrise,
)
from planner.motion.release import (
    Condition,
    Region,
    RegionCleared,
    RegionFree,
    RobotProgress,
    TasksDone,
    WaitRelease,
    WaitRule,
    resolve_waits,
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
    "Condition",
    "ControlParams",
    "ControlRun",
    "DissonanceEvent",
    "DissonanceParams",
    "DissonanceStats",
    "HumanInput",
    "MotionSampler",
    "ProfileParams",
    "ProximityAlert",
    "Region",
    "RegionCleared",
    "RegionFree",
    "RobotParams",
    "RobotProgress",
    "SharedControlParams",
    "SharedController",
    "SpeedSource",
    "TasksDone",
    "TimedPath",
    "Tracks",
    "Trajectory",
    "Wait",
    "WaitRelease",
    "WaitRule",
    "blend",
    "dissonance",
    "dissonance_field",
    "input_intensity",
    "parse_human_inputs",
    "parse_plan",
    "planned_release",
    "read_human_inputs",
    "read_plan",
    "resolve_waits",
    "simulate_control",
    "simulate_on_site",
    "time_parametrise",
]
