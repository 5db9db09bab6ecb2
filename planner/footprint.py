"""A robot's footprint in the grid: the cells its centre may not be on (configuration space).

A robot is a disc of radius ``r``; a blocked cell is its square. The robot's centre may stand on a
cell only when the disc there overlaps no blocked square: the distance from the cell's centre to
the nearest blocked square must be at least ``r`` (the same geometry the collision monitor of
:mod:`sim.monitor.collisions` checks the executed motion against).
"""

from __future__ import annotations

__all__ = ["footprint_kernel", "footprint_space", "inflate"]

import dataclasses
import math

import numpy as np
from scipy.ndimage import binary_dilation

from kg.arrays import BoolGrid
from kg.compile import CompiledLayers
from kg.gridmap import GridMap
from planner.errors import PlanInputError

_TOL = 1e-6


def footprint_kernel(radius_m: float, resolution: float) -> BoolGrid:
    """Offsets ``(dr, dc)`` (centred array) of the blocked cells a robot at ``(0, 0)`` touches.

    >>> footprint_kernel(0.35, 0.5).astype(int)
    array([[0, 1, 0],
           [1, 1, 1],
           [0, 1, 0]])
    """
    k = max(math.ceil(radius_m / resolution - 0.5), 0)
    d = np.arange(-k, k + 1)
    gap = np.maximum(np.abs(d) - 0.5, 0.0) * resolution
    dist = np.hypot(gap[:, None], gap[None, :])
    return np.asarray(dist < radius_m - _TOL)


def inflate(blocked: BoolGrid, radius_m: float, resolution: float) -> BoolGrid:
    """``blocked`` grown by a robot's footprint: where its centre may not be."""
    if radius_m <= _TOL:
        return np.asarray(blocked, dtype=bool).copy()
    kernel = footprint_kernel(radius_m, resolution)
    return np.asarray(binary_dilation(blocked, structure=kernel), dtype=bool)


def footprint_space(
    gm: GridMap,
    layers: CompiledLayers | None,
    radius_m: float,
    start: tuple[int, int],
    goal: tuple[int, int],
) -> tuple[GridMap, CompiledLayers | None]:
    """The map and layers with blocked cells grown by the robot's footprint, for a single-robot
    search (the site planner does the same per robot); ``start`` stays usable.

    Raises
    ------
    PlanInputError
        When the goal is free but too close to a blocked cell for the footprint.
    """

    def grow(blocked: BoolGrid) -> BoolGrid:
        out = inflate(blocked, radius_m, gm.resolution)
        out[start] = blocked[start]
        return out

    base = gm.blocked if layers is None else layers.blocked
    grown = grow(base)
    if grown[goal] and not base[goal]:
        raise PlanInputError(
            f"goal {list(goal)} is too close to a blocked cell for the robot's footprint "
            f"({radius_m:g} m)",
            source="goal",
        )
    gm = dataclasses.replace(gm, blocked=grow(gm.blocked))
    if layers is not None:
        layers = dataclasses.replace(layers, blocked=grown, base_blocked=grow(layers.base_blocked))
    return gm, layers
