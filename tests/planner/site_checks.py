"""The independent validator applied to the site planner's result: its plan document, with the
arms as static bodies, checked in continuous time (planner.validate_plan.document_conflicts)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from kg.grid import GridFrame
from kg.trajectory import RobotParams
from planner.plan import MapRef, Plan
from planner.site import RobotPlanSet
from planner.validate_plan import Conflict, StaticBody, document_conflicts


def site_document(plan: RobotPlanSet, passable: npt.NDArray[np.bool_], resolution: float) -> Plan:
    rows, cols = passable.shape
    frame = GridFrame(rows=rows, cols=cols, resolution=resolution)
    params = {
        r.id: RobotParams(id=r.id, footprint_radius=r.radius_cells * resolution)
        for r in plan.robots
    }
    return plan.to_plan(frame=frame, map_ref=MapRef(), params=params)


def site_conflicts(
    plan: RobotPlanSet,
    passable: npt.NDArray[np.bool_],
    resolution: float = 1.0,
    *,
    connectivity: int = 8,
) -> list[Conflict]:
    """Every conflict of ``plan``: paths over blocked cells, jumps, cut corners, and any two
    bodies (robots, arms) closer than their footprints at any instant."""
    static = [StaticBody(a, c, rad * resolution) for a, c, rad in plan.static]
    return document_conflicts(
        site_document(plan, passable, resolution),
        passable,
        static=static,
        connectivity=connectivity,
    )
