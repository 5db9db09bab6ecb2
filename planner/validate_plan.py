"""An independent check of multi-robot plans, written without the planner's code.

A plan is one position per tick per robot (``paths[i][t]``; a robot stays at its last cell after
its path ends). :func:`plan_conflicts` lists every way the plan is wrong:

- ``blocked``: a robot on a blocked cell or off the map;
- ``jump``: two consecutive positions that are not the same cell or 8- (4-) neighbours;
- ``corner``: a diagonal move past a blocked orthogonal neighbour;
- ``vertex``: two robots in one cell at one tick;
- ``swap``: two robots exchanging cells between two ticks;
- ``crossing``: two diagonal moves across the same 2x2 block in the same tick;
- ``radius``: two robots whose centres come closer than the sum of their radii (cells) at a
  tick or half tick (the midpoints of their moves).
"""

from __future__ import annotations

__all__ = ["Conflict", "plan_conflicts", "timed_to_ticks"]

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

Cell = tuple[int, int]


class Conflict(NamedTuple):
    kind: str
    robots: tuple[int, ...]
    tick: float
    cells: tuple[Cell, ...]


def timed_to_ticks(cells: Sequence[Cell], ticks: Sequence[int]) -> list[Cell]:
    """Per-tick positions of a path given as cells reached at (integer) ticks, from tick 0.

    Before its first tick a robot is at its first cell; during a move it is at the source cell
    until the tick it arrives.
    """
    out: list[Cell] = []
    for i, cell in enumerate(cells):
        end = ticks[i + 1] if i + 1 < len(cells) else ticks[i] + 1
        begin = 0 if i == 0 else ticks[i]
        out.extend([tuple(cell)] * max(0, end - begin))  # type: ignore[list-item]
    return out


def plan_conflicts(
    passable: npt.NDArray[np.bool_],
    paths: Sequence[Sequence[Cell]],
    *,
    radii: Sequence[float] | None = None,
    connectivity: int = 8,
    corner_cutting: bool = False,
) -> list[Conflict]:
    """Every conflict in ``paths`` (empty for a valid plan); ``radii`` in cells (default 0)."""
    rows, cols = passable.shape
    out: list[Conflict] = []
    n = len(paths)
    rad = list(radii) if radii is not None else [0.0] * n
    length = max((len(p) for p in paths), default=0)

    def at(i: int, t: int) -> Cell:
        p = paths[i]
        c = p[t] if t < len(p) else p[-1]
        return (int(c[0]), int(c[1]))

    def free(c: Cell) -> bool:
        return 0 <= c[0] < rows and 0 <= c[1] < cols and bool(passable[c[0], c[1]])

    for i, p in enumerate(paths):
        for t, c in enumerate(p):
            cell = (int(c[0]), int(c[1]))
            if not free(cell):
                out.append(Conflict("blocked", (i,), t, (cell,)))
            if t == 0:
                continue
            prev = (int(p[t - 1][0]), int(p[t - 1][1]))
            dr, dc = cell[0] - prev[0], cell[1] - prev[1]
            step = abs(dr) + abs(dc) if connectivity == 4 else max(abs(dr), abs(dc))
            if step > 1:
                out.append(Conflict("jump", (i,), t, (prev, cell)))
            elif (
                dr
                and dc
                and not corner_cutting
                and not (free((prev[0] + dr, prev[1])) and free((prev[0], prev[1] + dc)))
            ):
                out.append(Conflict("corner", (i,), t, (prev, cell)))
    for i in range(n):
        for j in range(i + 1, n):
            sep = rad[i] + rad[j]
            for t in range(length):
                a, b = at(i, t), at(j, t)
                if a == b:
                    out.append(Conflict("vertex", (i, j), t, (a,)))
                elif sep > 0 and math.dist(a, b) < sep - 1e-9:
                    out.append(Conflict("radius", (i, j), t, (a, b)))
                if t == 0:
                    continue
                a0, b0 = at(i, t - 1), at(j, t - 1)
                if a0 == b and b0 == a and a != b:
                    out.append(Conflict("swap", (i, j), t - 0.5, (a0, a)))
                elif (
                    a0 != a
                    and b0 != b
                    and a0[0] != a[0]
                    and a0[1] != a[1]
                    and {a0, a} != {b0, b}
                    and {a0[0], a[0]} == {b0[0], b[0]}
                    and {a0[1], a[1]} == {b0[1], b[1]}
                    and (a0[0] - a[0]) * (a0[1] - a[1]) == -(b0[0] - b[0]) * (b0[1] - b[1])
                ):
                    out.append(Conflict("crossing", (i, j), t - 0.5, (a0, a, b0, b)))
                if sep > 0:
                    ma = ((a0[0] + a[0]) / 2, (a0[1] + a[1]) / 2)
                    mb = ((b0[0] + b[0]) / 2, (b0[1] + b[1]) / 2)
                    if math.dist(ma, mb) < sep - 1e-9 and not (a0 == a and b0 == b):
                        out.append(Conflict("radius", (i, j), t - 0.5, (a0, a, b0, b)))
    return out
