"""Collisions are reported, never silent: robot footprints that overlap each other, a footprint
over a blocked cell, and the contacts a physics backend saw.

Robots are discs of their ``footprint_radius``; a blocked cell is its square. Two robots collide
while their centres are closer than the sum of their radii; a robot hits a blocked cell while the
distance from its centre to the cell's square is less than its radius. Each stretch of time with
an overlap is one :class:`Collision` (its start, end, and the largest overlap in metres).
"""

from __future__ import annotations

__all__ = ["Collision", "collisions_between_robots", "collisions_with_cells", "from_contacts"]

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from kg.arrays import BoolGrid, FloatArray
from kg.grid import Cell, GridFrame
from sim.backend import ContactEvent

_TOL = 1e-6  # overlaps below a micrometre are rounding, not contact


@dataclass(frozen=True, slots=True)
class Collision:
    """One stretch of overlap: ``kind`` is ``"robots"`` (``robots`` both ids), ``"cell"`` (a
    footprint over blocked ``cell``) or ``"contact"`` (a physics contact between ``robots``,
    which may name ``arm:ID`` or ``obstacle``)."""

    kind: str
    robots: tuple[str, ...]
    start: float
    end: float
    overlap_m: float
    cell: Cell | None = None
    min_distance_m: float | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "kind": self.kind,
            "robots": list(self.robots),
            "t": round(self.start, 4),
            "end": round(self.end, 4),
            "overlap_m": round(self.overlap_m, 4),
        }
        if self.cell is not None:
            out["cell"] = list(self.cell)
        if self.min_distance_m is not None:
            out["min_distance_m"] = round(self.min_distance_m, 4)
        return out


def _stretches(mask: Sequence[bool] | np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` index of every run of True in ``mask``."""
    m = np.asarray(mask, dtype=bool)
    if not m.any():
        return []
    edges = np.diff(np.concatenate([[0], m.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def collisions_between_robots(
    t: FloatArray,
    distances: Mapping[tuple[str, str], FloatArray],
    radii: Mapping[str, float],
) -> list[Collision]:
    """Overlapping footprints of every pair, from centre-to-centre distances on the grid ``t``."""
    out: list[Collision] = []
    for (a, b), d in distances.items():
        overlap = radii[a] + radii[b] - d
        for i, j in _stretches(overlap > _TOL):
            seg = slice(i, j + 1)
            out.append(
                Collision(
                    kind="robots",
                    robots=(a, b),
                    start=float(t[i]),
                    end=float(t[j]),
                    overlap_m=float(overlap[seg].max()),
                    min_distance_m=float(d[seg].min()),
                )
            )
    return sorted(out, key=lambda c: (c.start, c.robots))


def _cell_overlap(
    xy: FloatArray, radius: float, frame: GridFrame, blocked: BoolGrid
) -> tuple[FloatArray, np.ndarray]:
    """Per sample: the largest overlap of the disc with a blocked cell, and that cell."""
    n = len(xy)
    best = np.zeros(n)
    best_cell = np.full((n, 2), -1, dtype=np.int64)
    centre = frame.cells_of(xy)
    reach = math.ceil(radius / frame.resolution) + 1
    res = frame.resolution
    for dr, dc in itertools.product(range(-reach, reach + 1), repeat=2):
        rr = centre[:, 0] + dr
        cc = centre[:, 1] + dc
        inside = (rr >= 0) & (rr < frame.rows) & (cc >= 0) & (cc < frame.cols)
        hit = np.zeros(n, dtype=bool)
        hit[inside] = blocked[rr[inside], cc[inside]]
        if not hit.any():
            continue
        # distance from the centre to the cell's square
        x0 = frame.origin[0] + cc * res
        y0 = frame.origin[1] + (frame.rows - 1 - rr) * res
        dx = np.maximum(np.maximum(x0 - xy[:, 0], 0.0), xy[:, 0] - (x0 + res))
        dy = np.maximum(np.maximum(y0 - xy[:, 1], 0.0), xy[:, 1] - (y0 + res))
        overlap = np.where(hit, radius - np.hypot(dx, dy), 0.0)
        better = overlap > best
        best[better] = overlap[better]
        best_cell[better] = np.stack([rr, cc], axis=1)[better]
    return best, best_cell


def collisions_with_cells(
    robot: str,
    t: FloatArray,
    xy: FloatArray,
    radius: float,
    frame: GridFrame,
    blocked: BoolGrid,
) -> list[Collision]:
    """Stretches of time in which ``robot``'s footprint lies over a blocked cell."""
    overlap, cells = _cell_overlap(np.asarray(xy, dtype=np.float64), radius, frame, blocked)
    out = []
    for i, j in _stretches(overlap > _TOL):
        k = i + int(np.argmax(overlap[i : j + 1]))
        out.append(
            Collision(
                kind="cell",
                robots=(robot,),
                start=float(t[i]),
                end=float(t[j]),
                overlap_m=float(overlap[k]),
                cell=Cell(int(cells[k, 0]), int(cells[k, 1])),
            )
        )
    return out


def from_contacts(contacts: Iterable[ContactEvent], *, gap_s: float = 0.2) -> list[Collision]:
    """A physics backend's contacts, merged into stretches per pair (``gap_s`` apart at most)."""
    by_pair: dict[tuple[str, str], list[ContactEvent]] = {}
    for c in contacts:
        key = (c.a, c.b) if c.a <= c.b else (c.b, c.a)
        by_pair.setdefault(key, []).append(c)
    out = []
    for pair, events in by_pair.items():
        events.sort(key=lambda e: e.t)
        start = last = events[0].t
        depth = events[0].depth_m
        for e in events[1:]:
            if e.t - last > gap_s:
                out.append(Collision("contact", pair, start, last, depth))
                start, depth = e.t, e.depth_m
            else:
                depth = max(depth, e.depth_m)
            last = e.t
        out.append(Collision("contact", pair, start, last, depth))
    return sorted(out, key=lambda c: (c.start, c.robots))
