"""Weight-balanced placement of several items on a robot's tray or a pallet.

The paper: "Proper planning must account for balanced weight distribution during transport to
mitigate the risk of tipping caused by uneven loads affecting inertia and centrifugal forces,
particularly for wheeled robots", with items that differ in size and weight and some that may be
flipped. :func:`plan_balanced` places every item (one layer, axis-aligned) so that the combined
centre of mass is as close as possible above the tray's centre, then as low as possible:

1. heaviest first, each item goes where (over every free position on a ``step`` grid and every
   allowed orientation: turned by 90 degrees, laid on its side where ``flippable``) the centre of
   mass of the items placed so far ends closest to the centre (ties: the lower, then the more
   central placement) -- which alternates the heavy items around the centre;
2. then, repeatedly, each item is taken off and put back at its best place given the others,
   until no move improves the objective.

Free positions are found for all offsets at once from a summed-area table of the occupancy grid.
Two naive references: :func:`plan_first_fit` (items in the given order, upright, at the first free
position from one corner, one layer) and :func:`plan_side_stacked` (what a loader working from one
side of the robot does: items as delivered, each at the right-most, then front-most spot, on the
tray or stacked on an item already there -- the heavy items end up high on one side).

Friction follows pybullet's rule, the product of the two surfaces' coefficients: an item's
``friction`` is its coefficient against a deck of ``friction`` 1.0 (a rubber mat), so a cardboard
box (0.6) on a rubber-matted tray grips with 0.6, on another cardboard box with 0.36, and a
polypropylene tub (0.45) on a cardboard box with 0.27 -- within the published ranges of those
pairs.
"""

from __future__ import annotations

__all__ = [
    "Item",
    "LoadPlan",
    "Placement",
    "Tray",
    "plan_balanced",
    "plan_first_fit",
    "plan_side_stacked",
]

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ontology.errors import InputError

FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class Item:
    """A box-shaped item: name, mass (kg), size (m) as lying upright, whether it may be laid
    on its side (``flippable``; a glass panel may have to be, a bucket of adhesive may not), and
    its surface's friction coefficient (against a rubber mat; see the module's note)."""

    name: str
    mass: float
    size: tuple[float, float, float]
    flippable: bool = False
    friction: float = 0.6

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mass) and self.mass > 0):
            raise InputError(f"mass must be positive, got {self.mass!r}", source=self.name)
        if not (math.isfinite(self.friction) and 0 < self.friction <= 2):
            raise InputError(f"friction must be in (0, 2], got {self.friction!r}", source=self.name)
        if len(self.size) != 3 or not all(math.isfinite(s) and s > 0 for s in self.size):
            raise InputError(
                f"size must be three positive lengths, got {self.size!r}", source=self.name
            )

    def orientations(self) -> list[tuple[tuple[float, float, float], bool]]:
        """``((dx, dy, dz), flipped)`` for every allowed way to set it down: upright as given,
        turned by 90 degrees, and, where ``flippable``, laid down on a larger face (never stood
        on a smaller one: that would only make it tippier)."""
        lx, ly, lz = self.size
        shapes = [((lx, ly, lz), False), ((ly, lx, lz), False)]
        if self.flippable:
            for dims in ((lx, lz, ly), (lz, lx, ly), (ly, lz, lx), (lz, ly, lx)):
                if dims[2] < lz:
                    shapes.append((dims, True))
        seen: set[tuple[float, float, float]] = set()
        out = []
        for dims, flipped in shapes:
            if dims not in seen:
                seen.add(dims)
                out.append((dims, flipped))
        return out


@dataclass(frozen=True, slots=True)
class Tray:
    """The loading surface: length (x, forwards) and width (y) in metres, its surface's friction
    coefficient (1.0: a rubber mat; bare painted steel about 0.6); the origin is its centre, which
    sits above the robot's axle centre on a robot."""

    length: float
    width: float
    friction: float = 1.0

    def __post_init__(self) -> None:
        if not (self.length > 0 and self.width > 0):
            raise InputError("a tray needs a positive length and width", source="tray")
        if not (math.isfinite(self.friction) and 0 < self.friction <= 2):
            raise InputError(f"friction must be in (0, 2], got {self.friction!r}", source="tray")


@dataclass(frozen=True, slots=True)
class Placement:
    """Where an item goes: its centre (x, y) on the tray, its size as placed, flipped or not, and
    the height of its bottom above the tray (``base``: 0 on the tray, else stacked)."""

    item: Item
    x: float
    y: float
    size: tuple[float, float, float]
    flipped: bool
    base: float = 0.0

    @property
    def z(self) -> float:
        """Height of its centre above the tray."""
        return self.base + self.size[2] / 2

    @property
    def top(self) -> float:
        return self.base + self.size[2]


@dataclass(frozen=True, slots=True)
class LoadPlan:
    """A placement of every item, with the combined centre of mass (x, y, z above the tray)."""

    tray: Tray
    placements: tuple[Placement, ...]

    @property
    def mass(self) -> float:
        return sum(p.item.mass for p in self.placements)

    @property
    def com(self) -> tuple[float, float, float]:
        m = self.mass
        return (
            sum(p.item.mass * p.x for p in self.placements) / m,
            sum(p.item.mass * p.y for p in self.placements) / m,
            sum(p.item.mass * p.z for p in self.placements) / m,
        )

    @property
    def offset(self) -> float:
        """Horizontal distance (m) of the combined centre of mass from the tray's centre."""
        x, y, _ = self.com
        return math.hypot(x, y)

    @property
    def height(self) -> float:
        """Height of the load's top above the tray."""
        return max((p.top for p in self.placements), default=0.0)

    def to_dict(self) -> dict[str, object]:
        return {
            "tray": {
                "length": self.tray.length,
                "width": self.tray.width,
                "friction": self.tray.friction,
            },
            "height_m": round(self.height, 4),
            "mass_kg": round(self.mass, 3),
            "com_m": [round(c, 4) for c in self.com],
            "offset_m": round(self.offset, 4),
            "placements": [
                {
                    "item": p.item.name,
                    "mass_kg": p.item.mass,
                    "x": round(p.x, 4),
                    "y": round(p.y, 4),
                    "base": round(p.base, 4),
                    "size": [round(s, 4) for s in p.size],
                    "flipped": p.flipped,
                    "friction": p.item.friction,
                }
                for p in self.placements
            ],
        }


class _Grid:
    """The tray as a ``step`` grid of occupied cells."""

    def __init__(self, tray: Tray, step: float) -> None:
        self.tray = tray
        self.step = step
        self.nx = max(math.floor(tray.length / step + 1e-9), 1)
        self.ny = max(math.floor(tray.width / step + 1e-9), 1)
        self.occ = np.zeros((self.nx, self.ny), dtype=np.bool_)

    def cells(self, length: float) -> int:
        return math.ceil(length / self.step - 1e-9)

    def free_offsets(self, kx: int, ky: int) -> npt.NDArray[np.bool_]:
        """``[i, j]``: a ``kx x ky`` footprint with its corner at cell (i, j) is free."""
        if kx > self.nx or ky > self.ny:
            return np.zeros((0, 0), dtype=np.bool_)
        sat = np.zeros((self.nx + 1, self.ny + 1), dtype=np.int64)
        sat[1:, 1:] = np.cumsum(np.cumsum(self.occ, axis=0), axis=1)
        used = sat[kx:, ky:] - sat[:-kx, ky:] - sat[kx:, :-ky] + sat[:-kx, :-ky]
        return np.asarray(used == 0)

    def centre(self, i: int, kx: int, j: int, ky: int) -> tuple[float, float]:
        """The tray-frame centre of the footprint with corner cell (i, j)."""
        x = -self.tray.length / 2 + (i + kx / 2) * self.step
        y = -self.tray.width / 2 + (j + ky / 2) * self.step
        return (x, y)

    def mark(self, p: Placement, value: bool) -> None:
        kx, ky = self.cells(p.size[0]), self.cells(p.size[1])
        i = round((p.x + self.tray.length / 2) / self.step - kx / 2)
        j = round((p.y + self.tray.width / 2) / self.step - ky / 2)
        self.occ[i : i + kx, j : j + ky] = value


def _candidates(
    grid: _Grid, item: Item, others: Sequence[Placement]
) -> list[tuple[tuple[float, float, float], Placement]]:
    """Every free placement of ``item``, best first by (COM offset, COM height, item offset)."""
    m0 = sum(p.item.mass for p in others)
    mx = sum(p.item.mass * p.x for p in others)
    my = sum(p.item.mass * p.y for p in others)
    mz = sum(p.item.mass * p.z for p in others)
    m = m0 + item.mass
    keys: list[FloatArray] = []
    where: list[tuple[FloatArray, FloatArray, tuple[float, float, float], bool]] = []
    for dims, flipped in item.orientations():
        kx, ky = grid.cells(dims[0]), grid.cells(dims[1])
        ok = grid.free_offsets(kx, ky)
        if ok.size == 0 or not ok.any():
            continue
        ii, jj = np.nonzero(ok)
        cx = np.asarray(-grid.tray.length / 2 + (ii + kx / 2) * grid.step, dtype=np.float64)
        cy = np.asarray(-grid.tray.width / 2 + (jj + ky / 2) * grid.step, dtype=np.float64)
        # 1 mm: within it the lower, then the more central placement wins
        off = np.round(np.hypot((mx + item.mass * cx) / m, (my + item.mass * cy) / m), 3)
        height = np.full(len(off), round((mz + item.mass * dims[2] / 2) / m, 4))
        keys.append(np.stack([off, height, np.hypot(cx, cy)], axis=1))
        where.append((cx, cy, dims, flipped))
    if not keys:
        return []
    allk = np.concatenate(keys)
    which = np.concatenate([np.full(len(k), n) for n, k in enumerate(keys)])
    local = np.concatenate([np.arange(len(k)) for k in keys])
    order = np.lexsort((allk[:, 2], allk[:, 1], allk[:, 0]))
    out = []
    for k in order:
        cx, cy, dims, flipped = where[int(which[k])]
        i = int(local[k])
        key = (float(allk[k, 0]), float(allk[k, 1]), float(allk[k, 2]))
        out.append((key, Placement(item, float(cx[i]), float(cy[i]), dims, flipped)))
    return out


def _first_free(grid: _Grid, item: Item) -> Placement | None:
    """The corner-most free placement of ``item`` in any allowed orientation."""
    for dims, flipped in item.orientations():
        kx, ky = grid.cells(dims[0]), grid.cells(dims[1])
        ok = grid.free_offsets(kx, ky)
        if ok.size and ok.any():
            ii, jj = np.nonzero(ok)
            x, y = grid.centre(int(ii[0]), kx, int(jj[0]), ky)
            return Placement(item, x, y, dims, flipped)
    return None


def _rest_fits(grid: _Grid, rest: Sequence[Item]) -> bool:
    """Whether the remaining items still fit (first fit, largest footprint first)."""
    saved = grid.occ.copy()
    try:
        for item in sorted(rest, key=lambda it: -it.size[0] * it.size[1]):
            p = _first_free(grid, item)
            if p is None:
                return False
            grid.mark(p, True)
        return True
    finally:
        grid.occ = saved


def plan_balanced(
    items: Sequence[Item],
    tray: Tray,
    *,
    step: float = 0.01,
    max_rounds: int = 10,
    max_tries: int = 5000,
) -> LoadPlan:
    """Place ``items`` on ``tray`` with their combined centre of mass over its centre.

    A placement is only taken when the items still to be placed fit beside it (checked by first
    fit), so one central heavy item does not leave too little room for the others.

    Raises
    ------
    InputError
        When the items do not fit on the tray together.

    Examples
    --------
    >>> plan = plan_balanced([Item("a", 10, (0.2, 0.2, 0.1)), Item("b", 10, (0.2, 0.2, 0.1))],
    ...                      Tray(0.6, 0.4))
    >>> round(plan.offset, 6)
    0.0
    """
    grid = _Grid(tray, step)
    placed: list[Placement] = []
    order = sorted(items, key=lambda it: (-it.mass, it.name))
    for n, item in enumerate(order):
        chosen = None
        for _, cand in _candidates(grid, item, placed)[:max_tries]:
            grid.mark(cand, True)
            if _rest_fits(grid, order[n + 1 :]):
                chosen = cand
                break
            grid.mark(cand, False)
        if chosen is None:
            raise InputError(
                f"does not fit on the {tray.length} x {tray.width} m tray with the others",
                source=item.name,
            )
        placed.append(chosen)

    def score(plan: LoadPlan) -> tuple[float, float]:
        return (round(plan.offset, 3), round(plan.com[2], 4))

    for _ in range(max_rounds):
        improved = False
        for k in range(len(placed)):
            before = score(LoadPlan(tray, tuple(placed)))
            grid.mark(placed[k], False)
            others = placed[:k] + placed[k + 1 :]
            best = _candidates(grid, placed[k].item, others)[0][1]  # its own place is free
            if score(LoadPlan(tray, (*others, best))) < before:
                placed[k] = best
                improved = True
            grid.mark(placed[k], True)
        if not improved:
            break
    return LoadPlan(tray, tuple(placed))


def plan_first_fit(items: Sequence[Item], tray: Tray, *, step: float = 0.01) -> LoadPlan:
    """The naive reference: items in order, upright (turned by 90 degrees when that is the only
    way it fits), at the first free position from the tray's +x, -y corner (front right),
    filling the right-hand side first.

    Raises
    ------
    InputError
        When an item does not fit.
    """
    grid = _Grid(tray, step)
    placed: list[Placement] = []
    for item in items:
        lx, ly, lz = item.size
        for dims in ((lx, ly, lz), (ly, lx, lz)):
            kx, ky = grid.cells(dims[0]), grid.cells(dims[1])
            ok = grid.free_offsets(kx, ky)
            if ok.size and ok.any():
                break
        if ok.size == 0 or not ok.any():
            raise InputError(
                f"does not fit on the {tray.length} x {tray.width} m tray", source=item.name
            )
        # right (smallest y) first, then front (largest x)
        ii, jj = np.nonzero(ok)
        k = int(np.lexsort((-ii, jj))[0])
        x, y = grid.centre(int(ii[k]), kx, int(jj[k]), ky)
        p = Placement(item, x, y, dims, False)
        placed.append(p)
        grid.mark(p, True)
    return LoadPlan(tray, tuple(placed))


def _overlaps(
    a: Placement, x: float, y: float, size: tuple[float, float, float], base: float
) -> bool:
    """Whether a box of ``size`` at (x, y) from height ``base`` intersects placement ``a``."""
    eps = 1e-9
    return (
        abs(a.x - x) < (a.size[0] + size[0]) / 2 - eps
        and abs(a.y - y) < (a.size[1] + size[1]) / 2 - eps
        and a.base < base + size[2] - eps
        and base < a.top - eps
    )


def plan_side_stacked(
    items: Sequence[Item], tray: Tray, *, max_height: float = 0.6, step: float = 0.01
) -> LoadPlan:
    """The naive loader who works from the robot's right-hand side and stacks rather than walks
    round: items in the order given, as delivered (upright; turned by 90 degrees only when that is
    the only way it fits), each at the right-most, then front-most, then lowest spot where it
    stands wholly on the tray or wholly on the top of one item already placed, its top at most
    ``max_height`` above the tray. Heavy items delivered first end up at the bottom of a stack on
    the right.

    Raises
    ------
    InputError
        When an item finds no spot.
    """
    placed: list[Placement] = []
    hx, hy = tray.length / 2, tray.width / 2
    for item in items:
        lx, ly, lz = item.size
        best: tuple[tuple[float, float, float], Placement] | None = None
        for dims in ((lx, ly, lz), (ly, lx, lz)):
            # supports: the tray, and the top of every item placed so far
            supports: list[tuple[float, float, float, float, float]] = [(-hx, hx, -hy, hy, 0.0)]
            supports += [
                (
                    s.x - s.size[0] / 2,
                    s.x + s.size[0] / 2,
                    s.y - s.size[1] / 2,
                    s.y + s.size[1] / 2,
                    s.top,
                )
                for s in placed
            ]
            for x0, x1, y0, y1, base in supports:
                if base + dims[2] > max_height + 1e-9:
                    continue
                xs = np.arange(x1 - dims[0] / 2, x0 + dims[0] / 2 - 1e-9, -step)
                ys = np.arange(y0 + dims[1] / 2, y1 - dims[1] / 2 + 1e-9, step)
                for y in ys:
                    for x in xs:
                        cx, cy = float(x), float(y)
                        if abs(cx) + dims[0] / 2 > hx + 1e-9 or abs(cy) + dims[1] / 2 > hy + 1e-9:
                            continue
                        if any(_overlaps(q, cx, cy, dims, base) for q in placed):
                            continue
                        key = (round(cy, 4), -round(cx, 4), base)
                        if best is None or key < best[0]:
                            best = (key, Placement(item, cx, cy, dims, False, base))
                        break  # the front-most free spot at this y
                    if best is not None and best[0][0] <= round(float(y), 4):
                        break
            if best is not None:
                break
        if best is None:
            raise InputError(
                f"finds no spot on the {tray.length} x {tray.width} m tray up to {max_height} m",
                source=item.name,
            )
        placed.append(best[1])
    return LoadPlan(tray, tuple(placed))
