"""Grid search: A*, weighted A* and Dijkstra / cost-to-go fields, compiled with numba.

Conventions (the MovingAI benchmark's, so on uniform maps costs equal the published ``.scen``
optimal lengths):

- 8-connected by default (4 as an option); orthogonal step 1, diagonal step sqrt(2).
- No corner cutting: a diagonal move needs both orthogonal neighbours it passes to be free.
- Edge cost with per-cell cost multipliers ``m``: ``step_length * (m[u] + m[v]) / 2`` (the mean of
  the two cells' multipliers: half of the move is spent in each cell). Costs are therefore in
  metres-equivalent cell units; multiply by the resolution for metres.
- Heuristic: octile distance (Manhattan when 4-connected) times the smallest multiplier on the map
  (admissible and consistent); weighted A* multiplies it by ``weight >= 1`` and returns a path of
  cost at most ``weight`` x optimal (no re-expansions).

Other conventions can be chosen for comparisons with other planners: ``edge_cost="target"`` (a move
costs ``step * m[v]``, the cell entered), any ``diagonal_cost``, and ``corner_cutting=True``.

The search runs in one numba function over flat numpy arrays of a grid padded by a blocked border
(so no bounds checks); nothing calls back into Python per edge. A :class:`GridSearch` keeps its
work arrays between queries and invalidates them with a query stamp instead of refilling them.
"""

from __future__ import annotations

__all__ = [
    "GridSearch",
    "PathResult",
    "astar",
    "cost_to_go",
    "path_cost",
    "warm_up",
]

import hashlib
import importlib
import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from planner.errors import NoPathError

logger = logging.getLogger(__name__)

BoolGrid = npt.NDArray[np.bool_]
FloatGrid = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
EdgeCost = Literal["mean", "target"]

SQRT2 = math.sqrt(2.0)
_INF = math.inf


# -- the compiled core -----------------------------------------------------------------------------

_AOT_MODULE = "planner._astar_aot"
_KERNELS_SOURCE = Path(__file__).with_name("_kernels.py")
_backend_choice = "auto"


def kernels_hash() -> str:
    """Hash of ``planner/_kernels.py``: an ahead-of-time build is used only when it matches."""
    return hashlib.sha256(_KERNELS_SOURCE.read_bytes()).hexdigest()[:16]


def aot_stamp_path() -> Path:
    """Where the ahead-of-time build records the kernels hash it was built from."""
    return Path(__file__).with_name("_astar_aot.hash")


@cache
def _load_kernels(choice: str) -> tuple[Callable[..., Any], Callable[..., Any], str]:
    if choice in ("auto", "aot"):
        try:
            stamp = aot_stamp_path().read_text(encoding="ascii").strip()
            if stamp != kernels_hash():
                raise ImportError("stale ahead-of-time build")
            mod = importlib.import_module(_AOT_MODULE)
            return mod.search, mod.trace, "aot"
        except (ImportError, OSError) as exc:
            if choice == "aot":
                raise
            logger.debug("no ahead-of-time planner kernels (%s): using numba's JIT", exc)
    from numba import njit

    from planner import _kernels

    opts: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}
    return njit(**opts)(_kernels.search), njit(**opts)(_kernels.trace), "jit"


def kernels() -> tuple[Callable[..., Any], Callable[..., Any], str]:
    """``(search, trace, backend)`` with backend ``"aot"`` or ``"jit"``."""
    return _load_kernels(_backend_choice)


def use_backend(choice: str) -> None:
    """Choose the kernels: ``"auto"`` (AOT when built and current, else JIT), ``"aot"``, ``"jit"``.

    Raises
    ------
    ValueError
        For another choice.
    """
    global _backend_choice
    if choice not in ("auto", "aot", "jit"):
        raise ValueError(f"backend must be auto, aot or jit, got {choice!r}")
    _backend_choice = choice


# -- the Python face -------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PathResult:
    """A found path.

    Attributes
    ----------
    path
        ``[n, 2]`` int64 array of ``(row, col)`` from start to goal inclusive.
    cost
        Sum of edge costs (cells x multipliers; times the resolution gives metres-equivalent).
    expanded
        Nodes expanded by the search.
    seconds
        Wall time of the search (without the Python set-up around it).
    """

    path: IntArray
    cost: float
    expanded: int
    seconds: float

    def cells(self) -> list[list[int]]:
        """The path as ``[[row, col], ...]`` (the JSON form)."""
        return [[int(r), int(c)] for r, c in self.path]

    def length(self, resolution: float = 1.0) -> float:
        """Geometric length in metres (steps of 1 and sqrt(2) cells times the resolution)."""
        if len(self.path) < 2:
            return 0.0
        d = np.abs(np.diff(self.path, axis=0)).sum(axis=1)
        return float((np.count_nonzero(d == 1) + SQRT2 * np.count_nonzero(d == 2)) * resolution)


class GridSearch:
    """Searches on one grid: blocked mask + per-cell cost multipliers, reused across queries.

    Parameters
    ----------
    blocked
        ``[rows, cols]`` boolean, True = not passable.
    costs
        ``[rows, cols]`` per-cell cost multipliers (> 0, finite where passable); None = all 1.
    connectivity
        8 (default) or 4.
    diagonal_cost
        Length of a diagonal step (sqrt(2) by default).
    edge_cost
        ``"mean"`` (default: step x mean of the two cells' multipliers) or ``"target"``
        (step x multiplier of the cell entered).
    corner_cutting
        Allow a diagonal move past a blocked orthogonal neighbour (False by default).

    Raises
    ------
    ValueError
        On arrays of different shapes, a non-positive multiplier on a passable cell, or options
        out of range.
    """

    def __init__(
        self,
        blocked: BoolGrid,
        costs: FloatGrid | None = None,
        *,
        connectivity: int = 8,
        diagonal_cost: float = SQRT2,
        edge_cost: EdgeCost = "mean",
        corner_cutting: bool = False,
    ) -> None:
        blocked = np.asarray(blocked, dtype=np.bool_)
        if blocked.ndim != 2:
            raise ValueError("blocked must be a 2-D array")
        if connectivity not in (4, 8):
            raise ValueError(f"connectivity must be 4 or 8, got {connectivity!r}")
        if edge_cost not in ("mean", "target"):
            raise ValueError(f"edge_cost must be 'mean' or 'target', got {edge_cost!r}")
        if not (math.isfinite(diagonal_cost) and diagonal_cost > 0):
            raise ValueError(f"diagonal_cost must be positive, got {diagonal_cost!r}")
        rows, cols = blocked.shape
        self.shape: tuple[int, int] = (rows, cols)
        self.connectivity = connectivity
        self.diagonal_cost = float(diagonal_cost)
        self.edge_cost: EdgeCost = edge_cost
        self.corner_cutting = corner_cutting
        self.blocked = blocked
        passable = ~blocked
        if costs is None:
            mult = np.ones((rows, cols), dtype=np.float64)
        else:
            mult = np.asarray(costs, dtype=np.float64)
            if mult.shape != blocked.shape:
                raise ValueError(f"costs shape {mult.shape} differs from blocked {blocked.shape}")
            bad = passable & ~(np.isfinite(mult) & (mult > 0))
            if bad.any():
                r, c = np.argwhere(bad)[0]
                raise ValueError(f"cost multiplier at cell ({r}, {c}) is {mult[r, c]!r}: need > 0")
        self.costs = mult
        self.min_multiplier = float(mult[passable].min()) if passable.any() else 1.0
        self._width = cols + 2
        free = np.zeros((rows + 2, cols + 2), dtype=np.uint8)
        free[1:-1, 1:-1] = passable
        padded = np.ones((rows + 2, cols + 2), dtype=np.float64)
        padded[1:-1, 1:-1] = np.where(passable, mult, 1.0)
        self._free = free.ravel()
        self._mult = padded.ravel()
        # One 16-byte work record per cell (see planner/_kernels.py), seen as float64 and int32.
        self._buffer = np.zeros(16 * padded.size, dtype=np.uint8)
        self._rec_f = self._buffer.view(np.float64)
        self._rec_i = self._buffer.view(np.int32)
        self._qid = 0
        self._lock = threading.Lock()
        self._wa, self._wb = (0.5, 0.5) if edge_cost == "mean" else (0.0, 1.0)

    # -- helpers --

    def _flat(self, cell: tuple[int, int]) -> int:
        return int((int(cell[0]) + 1) * self._width + int(cell[1]) + 1)

    def _unflat(self, idx: IntArray) -> IntArray:
        r, c = np.divmod(idx, self._width)
        return np.stack([r - 1, c - 1], axis=1).astype(np.int64)

    def _next_qid(self) -> int:
        self._qid += 1
        if self._qid >= 2**30 - 1:  # 2 * qid + 1 must fit in int32
            self._rec_i[2::4] = 0
            self._qid = 1
        return self._qid

    def _check_cell(self, cell: tuple[int, int], what: str) -> None:
        r, c = int(cell[0]), int(cell[1])
        if not (0 <= r < self.shape[0] and 0 <= c < self.shape[1]):
            raise NoPathError(
                f"{what} ({r}, {c}) is outside the {self.shape[0]}x{self.shape[1]} map",
                reason=f"{what}_outside",
            )
        if self.blocked[r, c]:
            raise NoPathError(f"{what} ({r}, {c}) is blocked", reason=f"{what}_blocked")

    def _run(self, start: int, goal: int, hscale: float, reverse: bool) -> tuple[float, int, float]:
        wa, wb = (self._wb, self._wa) if reverse else (self._wa, self._wb)
        qid = self._next_qid()
        t0 = time.perf_counter()
        search, _, _ = kernels()
        cost, expanded = search(
            self._free,
            self._mult,
            self._rec_f,
            self._rec_i,
            self._width,
            start,
            goal,
            self.connectivity == 8,
            self.diagonal_cost,
            wa,
            wb,
            self.corner_cutting,
            hscale,
            qid,
        )
        return float(cost), int(expanded), time.perf_counter() - t0

    # -- queries --

    def astar(
        self, start: tuple[int, int], goal: tuple[int, int], *, weight: float = 1.0
    ) -> PathResult:
        """A shortest path from ``start`` to ``goal`` (``weight`` > 1: within ``weight`` x optimal).

        Raises
        ------
        NoPathError
            When start or goal is outside the map or blocked (``reason`` ``start_blocked``,
            ``goal_outside``, ...), or no path connects them (``reason="disconnected"``).
        ValueError
            When ``weight < 1``.
        """
        if not (math.isfinite(weight) and weight >= 1.0):
            raise ValueError(f"weight must be >= 1, got {weight!r}")
        self._check_cell(start, "start")
        self._check_cell(goal, "goal")
        s, t = self._flat(start), self._flat(goal)
        with self._lock:
            cost, expanded, seconds = self._run(s, t, weight * self.min_multiplier, False)
            if not math.isfinite(cost):
                raise NoPathError(
                    f"goal {tuple(goal)} cannot be reached from start {tuple(start)}: "
                    "they are not connected by free cells",
                    reason="disconnected",
                )
            path = self._unflat(kernels()[1](self._rec_i, s, t))
        return PathResult(path=path, cost=cost, expanded=expanded, seconds=seconds)

    def dijkstra(self, source: tuple[int, int], *, reverse: bool = False) -> FloatGrid:
        """Cost from ``source`` to every cell (inf where unreachable or blocked).

        ``reverse=True`` gives the cost from every cell *to* ``source`` (a cost-to-go field); the
        two are equal under the symmetric ``"mean"`` convention.

        Raises
        ------
        NoPathError
            When ``source`` is outside the map or blocked.
        """
        self._check_cell(source, "goal" if reverse else "start")
        s = self._flat(source)
        with self._lock:
            self._run(s, -1, 0.0, reverse)
            field = np.where(self._rec_i[2::4] >= 2 * self._qid, self._rec_f[0::2], _INF)
        return field.reshape(self.shape[0] + 2, self._width)[1:-1, 1:-1].copy()

    def cost_to_go(self, goal: tuple[int, int]) -> FloatGrid:
        """Optimal cost from every cell to ``goal`` (inf where it cannot be reached).

        Raises
        ------
        NoPathError
            When ``goal`` is outside the map or blocked.
        """
        return self.dijkstra(goal, reverse=True)

    def path_cost(self, path: IntArray | list[list[int]]) -> float:
        """The cost of ``path`` under this search's conventions (checked in numpy, not numba).

        Raises
        ------
        ValueError
            When the path enters a blocked cell, leaves the map, cuts a corner or makes a move
            that is not a single (allowed) step.
        """
        p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
        if len(p) == 0:
            raise ValueError("empty path")
        rows, cols = self.shape
        if (p[:, 0] < 0).any() or (p[:, 0] >= rows).any() or (p[:, 1] < 0).any():
            raise ValueError("path leaves the map")
        if (p[:, 1] >= cols).any():
            raise ValueError("path leaves the map")
        if self.blocked[p[:, 0], p[:, 1]].any():
            raise ValueError("path enters a blocked cell")
        if len(p) == 1:
            return 0.0
        d = np.diff(p, axis=0)
        ad = np.abs(d)
        if (ad.max(axis=1) != 1).any():
            raise ValueError("path makes a move that is not one step")
        diagonal = ad.sum(axis=1) == 2
        if self.connectivity == 4 and diagonal.any():
            raise ValueError("path makes a diagonal move on a 4-connected grid")
        if not self.corner_cutting and diagonal.any():
            a, dd = p[:-1][diagonal], d[diagonal]
            if (
                self.blocked[a[:, 0] + dd[:, 0], a[:, 1]].any()
                or self.blocked[a[:, 0], a[:, 1] + dd[:, 1]].any()
            ):
                raise ValueError("path cuts a corner")
        m = self.costs
        mu = m[p[:-1, 0], p[:-1, 1]]
        mv = m[p[1:, 0], p[1:, 1]]
        step = np.where(diagonal, self.diagonal_cost, 1.0)
        return float(np.sum(step * (self._wa * mu + self._wb * mv)))


def astar(
    blocked: BoolGrid,
    start: tuple[int, int],
    goal: tuple[int, int],
    costs: FloatGrid | None = None,
    *,
    connectivity: int = 8,
    weight: float = 1.0,
) -> PathResult:
    """One A* query on a grid (see :class:`GridSearch` for the conventions).

    Examples
    --------
    >>> import numpy as np
    >>> grid = np.zeros((3, 3), dtype=bool)
    >>> r = astar(grid, (0, 0), (2, 2))
    >>> r.cells(), round(r.cost, 6)
    ([[0, 0], [1, 1], [2, 2]], 2.828427)

    Raises
    ------
    NoPathError
        When start/goal is blocked or outside, or they are not connected.
    ValueError
        On bad arrays or options.
    """
    return GridSearch(blocked, costs, connectivity=connectivity).astar(start, goal, weight=weight)


def cost_to_go(
    blocked: BoolGrid,
    goal: tuple[int, int],
    costs: FloatGrid | None = None,
    *,
    connectivity: int = 8,
) -> FloatGrid:
    """Optimal cost from every cell to ``goal`` (inf where unreachable).

    Raises
    ------
    NoPathError
        When ``goal`` is blocked or outside the map.
    """
    return GridSearch(blocked, costs, connectivity=connectivity).cost_to_go(goal)


def path_cost(
    blocked: BoolGrid,
    path: IntArray | list[list[int]],
    costs: FloatGrid | None = None,
    *,
    connectivity: int = 8,
) -> float:
    """The cost of ``path`` under the default conventions.

    Raises
    ------
    ValueError
        When the path is not a valid move sequence on the grid.
    """
    return GridSearch(blocked, costs, connectivity=connectivity).path_cost(path)


def warm_up() -> float:
    """Compile (or load from numba's cache) every specialisation the planner uses; seconds taken.

    Run once at install time (``python -m planner.warmup``) so the first plan of a fresh process
    only loads cached machine code.
    """
    t0 = time.perf_counter()
    grid = np.zeros((4, 4), dtype=np.bool_)
    grid[1, 1] = True
    for conn in (8, 4):
        gs = GridSearch(grid, connectivity=conn)
        gs.astar((0, 0), (3, 3))
        gs.cost_to_go((3, 3))
    return time.perf_counter() - t0
