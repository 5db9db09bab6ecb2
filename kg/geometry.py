"""A planned path as a polyline through cell centres: arc length, heading, reversals.

Planner (velocity profiles) and sim (executing, tracking) read a path the same way: the robot
drives through the centres of the path's cells; its heading turns linearly over the half-cells
around a vertex; a turn sharper than the reversal angle makes it stop and drive on backwards (the
paper's first Jetbot "must reverse to clear the pathway").
"""

from __future__ import annotations

__all__ = ["PathGeometry", "wrap_angle"]

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kg.arrays import FloatArray, IntArray
from kg.grid import Cell, GridFrame


def wrap_angle(angle: FloatArray) -> FloatArray:
    """Angles wrapped to ``[-pi, pi)``."""
    return np.asarray((angle + np.pi) % (2 * np.pi) - np.pi, dtype=np.float64)


@dataclass(frozen=True)
class PathGeometry:
    """A path as a polyline through cell centres, with arc lengths, headings and rests.

    ``vertices`` is the path with repeated cells merged; ``entry_vertex[j]`` is the vertex of the
    plan's ``j``-th path entry; ``rest`` holds the vertices where the robot comes to a standstill
    (start, end, waits, reversals).
    """

    vertices: tuple[Cell, ...]
    xy: FloatArray
    s: FloatArray
    edge_heading: FloatArray
    edge_direction: FloatArray
    entry_vertex: tuple[int, ...]
    reversals: frozenset[int]

    @classmethod
    def from_cells(
        cls, cells: Sequence[Cell], frame: GridFrame, *, reversal_angle_deg: float = 135.0
    ) -> PathGeometry:
        """The polyline through the centres of ``cells`` (a plan path; repeats are waits).

        A turn sharper than ``reversal_angle_deg`` at a vertex is a reversal: the robot stops
        there and drives on backwards.
        """
        vertices: list[Cell] = []
        entry_vertex: list[int] = []
        for cell in cells:
            if not vertices or vertices[-1] != cell:
                vertices.append(Cell(int(cell[0]), int(cell[1])))
            entry_vertex.append(len(vertices) - 1)
        xy = frame.centers(vertices)
        steps = np.diff(xy, axis=0)
        lengths = np.hypot(steps[:, 0], steps[:, 1]) if len(steps) else np.zeros(0)
        s = np.concatenate([[0.0], np.cumsum(lengths)])
        phi = np.arctan2(steps[:, 1], steps[:, 0]) if len(steps) else np.zeros(0)
        direction = np.ones(len(phi))
        reversals: set[int] = set()
        limit = math.radians(reversal_angle_deg)
        for i in range(1, len(phi)):
            turn = float(wrap_angle(np.asarray(phi[i] - phi[i - 1])))
            direction[i] = direction[i - 1]
            if abs(turn) > limit:
                direction[i] = -direction[i - 1]
                reversals.add(i)
        heading = wrap_angle(phi + np.where(direction < 0, np.pi, 0.0))
        return cls(
            vertices=tuple(vertices),
            xy=xy,
            s=s,
            edge_heading=heading,
            edge_direction=direction,
            entry_vertex=tuple(entry_vertex),
            reversals=frozenset(reversals),
        )

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def position(self, s: FloatArray) -> FloatArray:
        """``(n, 2)`` metric positions at arc lengths ``s``."""
        if len(self.vertices) == 1:
            return np.repeat(self.xy[:1], len(s), axis=0)
        return np.stack(
            [np.interp(s, self.s, self.xy[:, 0]), np.interp(s, self.s, self.xy[:, 1])], 1
        )

    def edge_of(self, s: FloatArray) -> IntArray:
        n_edges = len(self.edge_heading)
        idx = np.searchsorted(self.s, s, side="right") - 1
        return np.clip(idx, 0, max(n_edges - 1, 0)).astype(np.int64)

    def heading(self, s: FloatArray) -> FloatArray:
        """Body heading (rad, REP-103: 0 = east, counter-clockwise) at arc lengths ``s``.

        The heading turns linearly over ``[s_i - w, s_i + w]`` around vertex ``i``, with ``w`` half
        the shorter of its two edges.
        """
        if len(self.edge_heading) == 0:
            return np.zeros(len(s))
        theta = self.edge_heading[self.edge_of(s)].copy()
        edge_len = np.diff(self.s)
        for i in range(1, len(self.vertices) - 1):
            w = 0.5 * min(edge_len[i - 1], edge_len[i])
            inside = np.abs(s - self.s[i]) < w
            if not inside.any() or w <= 0:
                continue
            before, after = self.edge_heading[i - 1], self.edge_heading[i]
            turn = float(wrap_angle(np.asarray(after - before)))
            frac = (s[inside] - (self.s[i] - w)) / (2 * w)
            theta[inside] = before + turn * frac
        return wrap_angle(theta)

    def direction(self, s: FloatArray) -> FloatArray:
        """+1 where the robot drives forwards, -1 where it reverses."""
        if len(self.edge_direction) == 0:
            return np.ones(len(s))
        return self.edge_direction[self.edge_of(s)]

    def pose_at(self, s: float) -> tuple[float, float, float, float]:
        """``(x, y, heading, direction)`` at one arc length: the scalar form of
        :meth:`position`, :meth:`heading` and :meth:`direction` (same numbers), for stepping."""
        n = len(self.vertices)
        if n == 1:
            return float(self.xy[0, 0]), float(self.xy[0, 1]), 0.0, 1.0
        x = float(np.interp(s, self.s, self.xy[:, 0]))
        y = float(np.interp(s, self.s, self.xy[:, 1]))
        n_edges = len(self.edge_heading)
        i = min(max(int(np.searchsorted(self.s, s, side="right")) - 1, 0), n_edges - 1)
        theta = float(self.edge_heading[i])
        for j in (i, i + 1):
            if not 1 <= j <= n - 2:
                continue
            w = 0.5 * min(self.s[j] - self.s[j - 1], self.s[j + 1] - self.s[j])
            if w > 0 and abs(s - self.s[j]) < w:
                before, after = self.edge_heading[j - 1], self.edge_heading[j]
                turn = float(wrap_angle(np.asarray(after - before)))
                theta = float(before) + turn * (s - (self.s[j] - w)) / (2 * w)
                break
        theta = float(wrap_angle(np.asarray(theta)))
        ahead = min(s + 1e-9, self.length)
        k = min(max(int(np.searchsorted(self.s, ahead, side="right")) - 1, 0), n_edges - 1)
        return x, y, theta, float(self.edge_direction[k])

    def project(
        self, xy: tuple[float, float], *, s_min: float = 0.0, window_m: float = 2.0
    ) -> float:
        """Arc length of the path point closest to ``xy`` within ``[s_min, s_min + window_m]``.

        A measured robot is projected onto its own path near where it was last (``s_min``), so
        a path that passes the same place twice is not confused.
        """
        if len(self.vertices) == 1:
            return 0.0
        lo = s_min
        hi = min(self.length, s_min + window_m)
        i0 = max(int(np.searchsorted(self.s, lo, side="right")) - 1, 0)
        i1 = min(int(np.searchsorted(self.s, hi, side="left")), len(self.s) - 1)
        best_s, best_d = lo, math.inf
        p = np.asarray(xy, dtype=np.float64)
        for i in range(i0, max(i1, i0 + 1)):
            a, b = self.xy[i], self.xy[i + 1]
            ab = b - a
            den = float(ab @ ab)
            u = 0.0 if den == 0 else float(np.clip((p - a) @ ab / den, 0.0, 1.0))
            d = float(np.hypot(*(a + u * ab - p)))
            s = float(self.s[i] + u * (self.s[i + 1] - self.s[i]))
            if d < best_d and lo - 1e-9 <= s <= hi + 1e-9:
                best_s, best_d = s, d
        return max(best_s, s_min)
