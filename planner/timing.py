"""The timing of a planned path: when the robot reaches each cell, at its own limits.

A single-robot plan is a route; the plan document needs times. They come from the velocity
profile (:func:`planner.velocity.time_parametrise`): the robot's speed and acceleration limits and
the per-cell speed limits the store's knowledge compiled, so an executor following the profile
arrives when the plan says.
"""

from __future__ import annotations

__all__ = ["timed_path"]

from collections.abc import Sequence

import numpy as np

from kg.arrays import FloatArray
from kg.grid import Cell, GridFrame
from kg.trajectory import RobotParams
from planner.plan import TimedPath
from planner.velocity import ProfileParams, SpeedSource, time_parametrise


def timed_path(
    cells: Sequence[Cell],
    params: RobotParams,
    frame: GridFrame,
    *,
    speed_limits: FloatArray | None = None,
    profile: ProfileParams | None = None,
    speed_source: SpeedSource | None = None,
) -> TimedPath:
    """``cells`` with the time the robot's profile reaches each one's centre, its arrival and
    length.

    Raises
    ------
    PlanningError
        When a cell on the path has a speed limit <= 0.
    InputError
        When a cell lies outside ``frame``.
    """
    cells = tuple(Cell(int(c[0]), int(c[1])) for c in cells)
    draft = TimedPath(
        robot=params.id,
        params=params,
        cells=cells,
        times=tuple(float(i) for i in range(len(cells))),
    )
    motion = time_parametrise(
        draft, params, frame, params=profile, speed_limits=speed_limits, speed_source=speed_source
    )
    g = motion.geometry
    targets = g.s[np.asarray(g.entry_vertex, dtype=np.int64)]
    times = np.empty(len(targets))
    for j, target in enumerate(targets):
        k = int(np.searchsorted(motion.s, target - 1e-9, side="left"))
        if k == 0:
            times[j] = motion.start_time
        elif k >= len(motion.s):
            times[j] = motion.arrival_time
        else:
            s0, s1 = motion.s[k - 1], motion.s[k]
            frac = 0.0 if s1 <= s0 else (target - s0) / (s1 - s0)
            times[j] = motion.t[k - 1] + frac * (motion.t[k] - motion.t[k - 1])
    return TimedPath(
        robot=params.id,
        params=params,
        cells=cells,
        times=tuple(round(float(t), 3) for t in np.maximum.accumulate(times)),
        arrival=round(motion.arrival_time, 3),
        length_m=round(g.length, 4),
    )
