"""Rasterise the cell regions of a map held in the store: rectangles, discs (metres), unions.

A ``intero:CellRegion`` is a rectangle (``rowMin..rowMax`` x ``colMin..colMax``, inclusive), a disc
(``centerRow``, ``centerCol``, ``radius`` in metres: every cell whose centre lies within the radius
of the centre cell's centre) and/or the union of its ``intero:hasPart`` sub-regions. Things with
``intero:hasRegion`` (zones, obstacles, ...) cover the union of their regions.

Every mask is built with slices and broadcasting over the region's bounding box; no per-cell loop.
"""

from __future__ import annotations

__all__ = [
    "Extent",
    "MapRegions",
    "disc_mask",
    "load_regions",
    "rect_mask",
    "region_masks",
    "thing_regions",
]

import logging
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np
import numpy.typing as npt

from kg.errors import StoreError
from kg.store import Store
from kg.terms import IRI, Literal
from ontology.namespaces import INTERO

logger = logging.getLogger(__name__)

BoolGrid = npt.NDArray[np.bool_]
Box = tuple[int, int, int, int]  # row0, row1, col0, col1: half-open slice bounds


# Obstacle classes of the ontology, so that site data works before the ontology is loaded.
_OBSTACLE_CLASSES = tuple(
    INTERO[n]
    for n in (
        "Obstacle",
        "MaterialStack",
        "CraneBase",
        "Fence",
        "Scaffold",
        "Container",
        "Structure",
        "Wall",
        "ParkedMachinery",
    )
)


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


@dataclass(frozen=True)
class Extent:
    """One geometric piece of a region: a rectangle (cells, inclusive) or a disc (radius in m)."""

    kind: str  # "rect" | "disc"
    a: int  # rowMin | centerRow
    b: int  # rowMax | centerCol
    c: int = 0  # colMin
    d: int = 0  # colMax
    radius_m: float = 0.0


def rect_mask(
    shape: tuple[int, int], row_min: int, row_max: int, col_min: int, col_max: int
) -> BoolGrid:
    """Cells ``row_min..row_max`` x ``col_min..col_max`` (inclusive), clipped to the map."""
    mask = np.zeros(shape, dtype=np.bool_)
    r0, r1 = max(row_min, 0), min(row_max + 1, shape[0])
    c0, c1 = max(col_min, 0), min(col_max + 1, shape[1])
    if r0 < r1 and c0 < c1:
        mask[r0:r1, c0:c1] = True
    return mask


def disc_mask(
    shape: tuple[int, int], center_row: int, center_col: int, radius_m: float, resolution: float
) -> BoolGrid:
    """Cells whose centres are within ``radius_m`` metres of the centre of the centre cell."""
    mask = np.zeros(shape, dtype=np.bool_)
    rad = radius_m / resolution
    k = math.floor(rad + 1e-9)
    r0, r1 = max(center_row - k, 0), min(center_row + k + 1, shape[0])
    c0, c1 = max(center_col - k, 0), min(center_col + k + 1, shape[1])
    if r0 >= r1 or c0 >= c1:
        return mask
    dr = np.arange(r0, r1)[:, None] - center_row
    dc = np.arange(c0, c1)[None, :] - center_col
    # A small tolerance so that a radius of exactly n cells includes the cells n away.
    mask[r0:r1, c0:c1] = dr * dr + dc * dc <= rad * rad + 1e-9
    return mask


def _paint(mask: BoolGrid, ext: Extent, resolution: float) -> Box | None:
    rows, cols = mask.shape
    if ext.kind == "rect":
        r0, r1 = max(ext.a, 0), min(ext.b + 1, rows)
        c0, c1 = max(ext.c, 0), min(ext.d + 1, cols)
        if r0 >= r1 or c0 >= c1:
            return None
        mask[r0:r1, c0:c1] = True
        return (r0, r1, c0, c1)
    piece = disc_mask((rows, cols), ext.a, ext.b, ext.radius_m, resolution)
    if not piece.any():
        return None
    mask |= piece
    k = math.floor(ext.radius_m / resolution + 1e-9)
    return (
        max(ext.a - k, 0),
        min(ext.a + k + 1, rows),
        max(ext.b - k, 0),
        min(ext.b + k + 1, cols),
    )


def _merge(a: Box | None, b: Box | None) -> Box | None:
    if a is None:
        return b
    if b is None:
        return a
    return (min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3]))


@dataclass
class MapRegions:
    """The cell masks of every region on a map and of every thing (zone, obstacle) with regions.

    Attributes
    ----------
    map_iri
        The map.
    shape
        ``(rows, cols)`` of the map.
    masks
        IRI (region or thing) -> ``[rows, cols]`` boolean mask.
    boxes
        IRI -> bounding box ``(row0, row1, col0, col1)`` (half-open) of its mask.
    regions_of
        Thing IRI -> the region IRIs it has.
    labels
        Thing IRI -> ``rdfs:label`` where present.
    obstacle_iris
        Things that are ``intero:Obstacle`` (or a subclass): they block their cells.
    """

    map_iri: str
    shape: tuple[int, int]
    masks: dict[str, BoolGrid] = field(default_factory=dict)
    boxes: dict[str, Box] = field(default_factory=dict)
    regions_of: dict[str, tuple[str, ...]] = field(default_factory=dict)
    labels: dict[str, str] = field(default_factory=dict)
    obstacle_iris: frozenset[str] = frozenset()

    def mask(self, iri: str) -> BoolGrid:
        """The mask of a region or thing (all False when it is not on this map)."""
        found = self.masks.get(iri)
        return found if found is not None else np.zeros(self.shape, dtype=np.bool_)

    def obstacles(self) -> list[str]:
        """IRIs of the obstacles on this map, sorted."""
        return sorted(i for i in self.obstacle_iris if i in self.masks)

    def union(self, iris: Iterable[str]) -> BoolGrid:
        """The union of the masks of ``iris``."""
        out = np.zeros(self.shape, dtype=np.bool_)
        for iri in iris:
            m = self.masks.get(iri)
            if m is not None:
                out |= m
        return out

    def touching(self, iris: Iterable[str], *, cells: int = 1) -> frozenset[tuple[str, str]]:
        """The pairs of ``iris`` whose masks come within ``cells`` cells of each other (in
        either direction, 8-connected; overlapping masks touch), both orders of each pair."""
        names = [i for i in dict.fromkeys(iris) if i in self.masks and self.masks[i].any()]
        grown = {i: _grown(self.masks[i], cells) for i in names}
        out: set[tuple[str, str]] = set()
        for k, a in enumerate(names):
            for b in names[k + 1 :]:
                if (grown[a] & self.masks[b]).any():
                    out.update(((a, b), (b, a)))
        return frozenset(out)

    def region_ids(self, iris: Iterable[str]) -> tuple[npt.NDArray[np.int32], list[str]]:
        """A ``[rows, cols]`` int32 label grid: index+1 into the returned IRI list, 0 = none.

        Where masks overlap the later IRI in ``iris`` wins.
        """
        names = [i for i in iris if i in self.masks]
        ids = np.zeros(self.shape, dtype=np.int32)
        for k, iri in enumerate(names, 1):
            ids[self.masks[iri]] = k
        return ids, names


def _grown(mask: BoolGrid, cells: int) -> BoolGrid:
    """``mask`` grown by ``cells`` in every direction (a square: Chebyshev distance), one axis
    at a time (numpy alone: scipy.ndimage tripled the import time of this module)."""
    out = mask.copy()
    for axis in (0, 1):
        src = out.copy()
        n = src.shape[axis]
        for d in range(1, min(cells, n - 1) + 1):
            lo = [slice(None), slice(None)]
            hi = [slice(None), slice(None)]
            lo[axis], hi[axis] = slice(d, None), slice(None, n - d)
            out[tuple(lo)] |= src[tuple(hi)]
            out[tuple(hi)] |= src[tuple(lo)]
    return out


def _int(term: object, what: str, region: str) -> int:
    if not isinstance(term, Literal):
        raise StoreError(f"{region}: {what} is not a literal")
    try:
        return int(float(term.value))
    except ValueError:
        raise StoreError(f"{region}: {what} is not a number: {term.value!r}") from None


def _float(term: object, what: str, region: str) -> float:
    if not isinstance(term, Literal):
        raise StoreError(f"{region}: {what} is not a literal")
    try:
        return float(term.value)
    except ValueError:
        raise StoreError(f"{region}: {what} is not a number: {term.value!r}") from None


def load_regions(store: Store, map_iri: str, *, shape: tuple[int, int], res: float) -> MapRegions:
    """Rasterise every region on ``map_iri`` and every thing that has one of them.

    Parameters
    ----------
    store
        The store holding the site data.
    map_iri
        The ``intero:GridMap``.
    shape
        ``(rows, cols)`` of the map.
    res
        Cell size in metres (disc radii are in metres).

    Raises
    ------
    StoreError
        When an extent value is not a number.
    """
    result = store.select(_query("region_extents.rq"), {"map": IRI(map_iri)})
    extents: dict[str, list[Extent]] = {}
    for row in result.rows:
        region = str(row["region"])
        exts = extents.setdefault(region, [])
        if "rowMin" in row:
            exts.append(
                Extent(
                    "rect",
                    _int(row["rowMin"], "rowMin", region),
                    _int(row["rowMax"], "rowMax", region),
                    _int(row["colMin"], "colMin", region),
                    _int(row["colMax"], "colMax", region),
                )
            )
        if "centerRow" in row:
            exts.append(
                Extent(
                    "disc",
                    _int(row["centerRow"], "centerRow", region),
                    _int(row["centerCol"], "centerCol", region),
                    radius_m=_float(row["radius"], "radius", region),
                )
            )
    out = MapRegions(map_iri=map_iri, shape=shape)
    for region, exts in extents.items():
        mask = np.zeros(shape, dtype=np.bool_)
        box: Box | None = None
        for ext in dict.fromkeys(exts):  # the same part may come through several paths
            box = _merge(box, _paint(mask, ext, res))
        if box is None:
            logger.debug("region %s has no cells on %s", region, map_iri)
            continue
        out.masks[region] = mask
        out.boxes[region] = box
    things = store.select(_query("region_things_map.rq"), {"map": IRI(map_iri)})
    obstacle_classes = set(_OBSTACLE_CLASSES)
    obstacle_classes.update(str(r["cls"]) for r in store.select(_query("obstacle_classes.rq")).rows)
    regions_of: dict[str, list[str]] = {}
    obstacles: set[str] = set()
    for row in things.rows:
        region = str(row["region"])
        if region not in extents:
            continue
        thing = str(row["thing"])
        regions_of.setdefault(thing, [])
        if region not in regions_of[thing]:
            regions_of[thing].append(region)
        label = row.get("label")
        if isinstance(label, Literal) and thing not in out.labels:
            out.labels[thing] = label.value
        kind = row.get("type")
        if kind is not None and str(kind) in obstacle_classes:
            obstacles.add(thing)
    for thing, regs in regions_of.items():
        out.regions_of[thing] = tuple(regs)
        if thing in out.masks:  # a thing that is its own region
            continue
        present = [r for r in regs if r in out.masks]
        if not present:
            continue
        out.masks[thing] = out.union(present)
        box = None
        for r in present:
            box = _merge(box, out.boxes[r])
        assert box is not None
        out.boxes[thing] = box
    out.obstacle_iris = frozenset(obstacles)
    return out


def thing_regions(store: Store, map_iri: str, *, shape: tuple[int, int], res: float) -> MapRegions:
    """The masks of the things with regions on ``map_iri`` (zones, obstacles, places drawn
    later) alone: not the regions that only mark records' cells, which :func:`load_regions` also
    reads (hundreds on a store of rationale). ``masks`` holds things, ``regions_of`` is empty.

    Raises
    ------
    StoreError
        When an extent value is not a number.
    """
    out = MapRegions(map_iri=map_iri, shape=shape)
    for row in store.select(_query("thing_extents.rq"), {"map": IRI(map_iri)}).rows:
        thing = str(row["thing"])
        if "rowMin" in row:
            ext = Extent(
                "rect",
                _int(row["rowMin"], "rowMin", thing),
                _int(row["rowMax"], "rowMax", thing),
                _int(row["colMin"], "colMin", thing),
                _int(row["colMax"], "colMax", thing),
            )
        else:
            ext = Extent(
                "disc",
                _int(row["centerRow"], "centerRow", thing),
                _int(row["centerCol"], "centerCol", thing),
                radius_m=_float(row["radius"], "radius", thing),
            )
        mask = out.masks.setdefault(thing, np.zeros(shape, dtype=np.bool_))
        box = _merge(out.boxes.get(thing), _paint(mask, ext, res))
        if box is not None:
            out.boxes[thing] = box
    for thing in [t for t in out.masks if t not in out.boxes]:
        del out.masks[thing]  # no cell on this map
    return out


def region_masks(
    store: Store, map_iri: str, *, shape: tuple[int, int], res: float
) -> dict[str, BoolGrid]:
    """IRI (region, zone, obstacle, ...) -> cell mask, for everything with cells on ``map_iri``.

    Raises
    ------
    StoreError
        When an extent value is not a number.
    """
    return load_regions(store, map_iri, shape=shape, res=res).masks
