"""Cells, poses and the one cell <-> pose conversion (REP-103), shared below planner, replay, sim.

Cells are ``(row, col)``, 0-based, row 0 at the top of the image / first line of the file. A metric
pose ``(x, y, yaw)`` is in metres and radians in the map frame (REP-103: x east, y north, yaw
counter-clockwise from east). A :class:`GridFrame` holds what the conversion needs: the grid's
shape, its cell size and the pose of the lower-left corner of cell ``(rows - 1, 0)``::

    col = floor((x - origin_x) / resolution)
    row = rows - 1 - floor((y - origin_y) / resolution)
"""

from __future__ import annotations

__all__ = ["Cell", "GridFrame", "Pose"]

import math
from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np
import numpy.typing as npt
from pydantic import Field
from pydantic.dataclasses import dataclass as pydantic_dataclass

from kg.arrays import FloatArray, IntArray


class Cell(NamedTuple):
    """A grid cell, rows then columns, 0-based."""

    row: int
    col: int


class Pose(NamedTuple):
    """A metric pose in the map frame: metres and radians (REP-103)."""

    x: float
    y: float
    yaw: float = 0.0


class _MapLike(Protocol):
    @property
    def rows(self) -> int: ...
    @property
    def cols(self) -> int: ...
    @property
    def resolution(self) -> float: ...
    @property
    def origin(self) -> tuple[float, float]: ...


@pydantic_dataclass(frozen=True)
class GridFrame:
    """The metric frame of a grid (REP-103): shape, cell size and origin.

    ``origin`` is the pose of the lower-left corner of cell ``(rows - 1, 0)``. Invalid values
    raise ``pydantic.ValidationError`` naming the field.

    Examples
    --------
    >>> f = GridFrame(rows=4, cols=6, resolution=0.5, origin=(1.0, 2.0))
    >>> f.center(Cell(3, 0))
    Pose(x=1.25, y=2.25, yaw=0.0)
    >>> f.cell_of(1.25, 2.25)
    Cell(row=3, col=0)
    """

    rows: int = Field(gt=0)
    cols: int = Field(gt=0)
    resolution: float = Field(gt=0, allow_inf_nan=False)
    origin: tuple[float, float] = (0.0, 0.0)

    @classmethod
    def of_map(cls, grid_map: _MapLike) -> GridFrame:
        """The frame of a grid map (anything with rows, cols, resolution and origin)."""
        return cls(
            rows=int(grid_map.rows),
            cols=int(grid_map.cols),
            resolution=float(grid_map.resolution),
            origin=(float(grid_map.origin[0]), float(grid_map.origin[1])),
        )

    @property
    def shape(self) -> tuple[int, int]:
        return (self.rows, self.cols)

    def contains(self, cell: Sequence[int]) -> bool:
        return 0 <= cell[0] < self.rows and 0 <= cell[1] < self.cols

    def center(self, cell: Sequence[int]) -> Pose:
        """The metric centre of ``cell`` (yaw 0)."""
        x = self.origin[0] + (cell[1] + 0.5) * self.resolution
        y = self.origin[1] + (self.rows - 1 - cell[0] + 0.5) * self.resolution
        return Pose(x, y, 0.0)

    def cell_of(self, x: float, y: float) -> Cell:
        """The cell holding the metric point ``(x, y)`` (may be out of bounds)."""
        col = math.floor((x - self.origin[0]) / self.resolution)
        row = self.rows - 1 - math.floor((y - self.origin[1]) / self.resolution)
        return Cell(int(row), int(col))

    def centers(self, cells: npt.ArrayLike) -> FloatArray:
        """``(n, 2)`` metric centres ``(x, y)`` of ``(n, 2)`` cells ``(row, col)``."""
        rc = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
        x = self.origin[0] + (rc[:, 1] + 0.5) * self.resolution
        y = self.origin[1] + (self.rows - 1 - rc[:, 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=1)

    def cells_of(self, xy: npt.ArrayLike) -> IntArray:
        """Cells ``(..., 2)`` ``(row, col)`` holding metric points ``(..., 2)`` (may be out of
        bounds)."""
        p = np.asarray(xy, dtype=np.float64)
        col = np.floor((p[..., 0] - self.origin[0]) / self.resolution)
        row = self.rows - 1 - np.floor((p[..., 1] - self.origin[1]) / self.resolution)
        return np.stack([row, col], axis=-1).astype(np.int64)
