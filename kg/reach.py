"""Where a stationary arm reaches a robot: one definition for the planner, which picks the cell a
robot stops at for a hand-over, and the twin, which picks and places the material there.

An arm whose base stands at ``base`` reaches ``reach`` metres (``intero:reach``, horizontally from
the base). It reaches a robot standing with its centre at ``centre`` when the nearest point of the
robot's footprint (a disc of radius ``footprint``, the robot's deck) lies within reach::

    |centre - base| - footprint <= reach

The arm hands material over at the **reach point**: the point of the deck nearest its centre that
the arm reaches -- the centre itself when that is within reach, else the point ``reach`` from the
base on the line to the centre.

Examples
--------
>>> within_reach(1.0, 0.35, 0.855), within_reach(1.3, 0.35, 0.855)
(True, False)
>>> reach_point((0.0, 0.0), (1.0, 0.0), 0.35, 0.855)
(0.855, 0.0)
>>> reach_point((0.0, 0.0), (0.7, 0.0), 0.35, 0.855)
(0.7, 0.0)
>>> reach_point((0.0, 0.0), (1.3, 0.0), 0.35, 0.855) is None
True
"""

from __future__ import annotations

__all__ = ["reach_point", "within_reach"]

import math
from typing import overload

import numpy as np

from kg.arrays import BoolArray, FloatArray

_EPS = 1e-9


@overload
def within_reach(distance: float, footprint: float, reach: float) -> bool: ...
@overload
def within_reach(distance: FloatArray, footprint: float, reach: float) -> BoolArray: ...
def within_reach(distance: float | FloatArray, footprint: float, reach: float) -> bool | BoolArray:
    """Whether an arm of ``reach`` reaches a robot of ``footprint`` radius whose centre stands
    ``distance`` from the arm's base (any one length unit; element-wise on arrays)."""
    ok = np.asarray(distance, dtype=np.float64) - footprint <= reach + _EPS
    return ok if isinstance(distance, np.ndarray) else bool(ok)


def reach_point(
    base: tuple[float, float], centre: tuple[float, float], footprint: float, reach: float
) -> tuple[float, float] | None:
    """The reach point (see the module docstring) of a robot centred at ``centre``, or ``None``
    when the arm does not reach it. ``footprint=math.inf`` asks for the reachable point nearest
    ``centre`` on open ground."""
    d = math.dist(base, centre)
    if d <= reach:
        return centre
    if not within_reach(d, footprint, reach):
        return None
    f = reach / d
    return (base[0] + (centre[0] - base[0]) * f, base[1] + (centre[1] - base[1]) * f)
