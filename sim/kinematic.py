"""The kinematic backend: each robot moves along its planned path exactly at the commanded speed.

``s[k + 1] = s[k] + v[k] * dt`` (the rectangle rule of :mod:`planner.velocity`); the pose is the
path's at ``s`` (:class:`kg.geometry.PathGeometry`). No friction, no contacts: the reference the
physics twin is compared with.
"""

from __future__ import annotations

__all__ = ["KinematicBackend"]

from collections.abc import Mapping
from typing import TYPE_CHECKING

from kg.geometry import PathGeometry
from kg.grid import Pose
from sim.backend import ContactEvent, RobotCommand, RobotState
from sim.errors import SimulationError

if TYPE_CHECKING:
    from planner.plan import Plan
    from sim.site import SiteModel


class KinematicBackend:
    """Ideal path following (see the module docstring)."""

    name = "kinematic"
    tolerance_m = 0.0
    ideal = True

    def __init__(self, *, reversal_angle_deg: float = 135.0) -> None:
        self._reversal = reversal_angle_deg
        self._paths: dict[str, PathGeometry] = {}
        self._s: dict[str, float] = {}

    def reset(self, plan: Plan, site: SiteModel | None) -> dict[str, RobotState]:
        if site is not None and site.frame != plan.frame:
            raise SimulationError(
                f"the plan's frame {plan.frame} is not the site map's {site.frame}"
            )
        self._paths = {
            r.robot: PathGeometry.from_cells(r.cells, plan.frame, reversal_angle_deg=self._reversal)
            for r in plan.robots
        }
        self._s = dict.fromkeys(self._paths, 0.0)
        return {rid: self._state(rid, 0.0) for rid in self._paths}

    def step(self, commands: Mapping[str, RobotCommand], dt: float) -> dict[str, RobotState]:
        out: dict[str, RobotState] = {}
        for rid in self._paths:
            cmd = commands.get(rid)
            v = 0.0 if cmd is None else cmd.v
            self._s[rid] = self._s[rid] + v * dt
            out[rid] = self._state(rid, v)
        return out

    def _state(self, rid: str, v: float) -> RobotState:
        x, y, yaw, sign = self._paths[rid].pose_at(self._s[rid])
        return RobotState(Pose(x, y, yaw), self._s[rid], sign * v, 0.0)

    def task_done(self, task: str) -> bool | None:  # noqa: ARG002 (the protocol's signature)
        return None  # no task is carried out here: the executive keeps the plan's timing

    def contacts(self) -> list[ContactEvent]:
        return []

    def close(self) -> None:
        self._paths.clear()
