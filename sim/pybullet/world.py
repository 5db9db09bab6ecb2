"""A pybullet world from a site's grid map: floor, obstacle boxes, terrain surfaces, zone patches.

Nothing is hard-coded per site: the obstacle cells (the map's occupancy and the stored obstacles)
become a few static boxes, merged from runs of blocked cells (:func:`merge_boxes`: an 80 x 120 map
with its fences and stacks becomes a few dozen boxes in one compound body); the terrain of each
cell (from the store, site data and current facts alike) selects a :class:`Surface` whose
coefficients come from the ontology's data (``intero:rollingResistance``,
``intero:lateralFriction``); zones are drawn as coloured patches in GUI mode only.
"""

from __future__ import annotations

__all__ = [
    "World",
    "build_world",
    "merge_boxes",
]

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pybullet as p

from sim.errors import SimulationError
from sim.site import PAVED, Surface, TwinSite

logger = logging.getLogger(__name__)

BoolGrid = npt.NDArray[np.bool_]
IntGrid = npt.NDArray[np.int64]
Rect = tuple[int, int, int, int]  # row0, row1, col0, col1: half-open


def merge_boxes(mask: BoolGrid) -> list[Rect]:
    """Cover the True cells of ``mask`` exactly with few disjoint rectangles (greedy).

    Each rectangle starts at the first uncovered cell in row-major order, extends right along its
    row and then down while the whole run below is True and uncovered.

    Examples
    --------
    >>> merge_boxes(np.array([[1, 1, 0], [1, 1, 0], [0, 0, 1]], dtype=bool))
    [(0, 2, 0, 2), (2, 3, 2, 3)]
    """
    m = np.asarray(mask, dtype=np.bool_)
    rows, cols = m.shape
    free = m.copy()
    out: list[Rect] = []
    for r in range(rows):
        row = free[r]
        if not row.any():
            continue
        c = 0
        while c < cols:
            if not row[c]:
                c += 1
                continue
            c1 = c
            while c1 < cols and row[c1]:
                c1 += 1
            r1 = r + 1
            while r1 < rows and free[r1, c:c1].all():
                r1 += 1
            free[r:r1, c:c1] = False
            out.append((r, r1, c, c1))
            c = c1
    return out


@dataclass(frozen=True, slots=True)
class _Frame:
    rows: int
    cols: int
    resolution: float
    origin: tuple[float, float]


@dataclass(eq=False)
class World:
    """The built world: body ids, the merged obstacle boxes and the terrain lookup."""

    client: int
    floor: int
    boxes: list[Rect]
    frame: _Frame
    terrain: IntGrid  # [rows, cols] index into surfaces, -1 = paved (no terrain known)
    surfaces: tuple[Surface, ...]
    obstacle_bodies: tuple[int, ...] = ()
    patches: tuple[int, ...] = ()

    def rect_bounds(self, rect: Rect) -> tuple[float, float, float, float]:
        """``(x0, x1, y0, y1)`` of a cell rectangle in metres (REP-103)."""
        r0, r1, c0, c1 = rect
        res, (ox, oy), rows = self.frame.resolution, self.frame.origin, self.frame.rows
        return (ox + c0 * res, ox + c1 * res, oy + (rows - r1) * res, oy + (rows - r0) * res)

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        f = self.frame
        col = math.floor((x - f.origin[0]) / f.resolution)
        row = f.rows - 1 - math.floor((y - f.origin[1]) / f.resolution)
        return (row, col)

    def surface_at(self, x: float, y: float) -> Surface:
        """The surface under the metric point (paved outside the map or where none is known)."""
        row, col = self.cell_of(x, y)
        if not (0 <= row < self.frame.rows and 0 <= col < self.frame.cols):
            return PAVED
        k = int(self.terrain[row, col])
        return self.surfaces[k] if k >= 0 else PAVED


_ZONE_COLOURS = (
    (0.2, 0.6, 1.0, 0.35),
    (0.3, 0.9, 0.3, 0.35),
    (1.0, 0.6, 0.1, 0.35),
    (0.8, 0.3, 0.9, 0.35),
    (0.9, 0.9, 0.2, 0.35),
)


def build_world(
    client: int, site: TwinSite, *, gui: bool = False, wall_height: float = 1.0
) -> World:
    """Build the static world of the site's map in ``client``.

    The obstacle cells (the map's occupancy and stored obstacles; keep-out zones and safety margins
    are rules, not walls, and stay out) become boxes ``wall_height`` tall; each cell's terrain
    selects its surface; zones and terrain are drawn as floor patches in GUI mode.

    Raises
    ------
    SimulationError
        When the site's grids do not have the map's shape.
    """
    rows, cols = site.shape
    obstacles = np.asarray(site.obstacles, dtype=np.bool_)
    terr = np.asarray(site.terrain, dtype=np.int64)
    for name, grid in (("obstacle", obstacles), ("terrain", terr)):
        if grid.shape != site.shape:
            raise SimulationError(f"{name} grid has shape {grid.shape}, the map {site.shape}")
    if len(site.surfaces) and int(terr.max(initial=-1)) >= len(site.surfaces):
        raise SimulationError("terrain grid refers to a surface the site does not list")
    surfaces = site.surfaces
    zones = site.zones
    resolution, origin = site.resolution, site.origin
    frame = _Frame(rows, cols, float(resolution), (float(origin[0]), float(origin[1])))
    c = client
    p.setGravity(0, 0, -9.81, physicsClientId=c)
    plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c)
    floor = p.createMultiBody(0, plane, physicsClientId=c)
    # the wheels carry the terrain's coefficient: contact friction is the product of the two
    p.changeDynamics(floor, -1, lateralFriction=1.0, rollingFriction=0.0, physicsClientId=c)

    boxes = merge_boxes(obstacles)
    world = World(c, floor, boxes, frame, terr, tuple(surfaces))
    if boxes:
        # one static body per box: the broadphase then prunes the far ones (a compound of all of
        # them overlaps every robot and costs a narrowphase test per box and step)
        bodies = []
        for rect in boxes:
            x0, x1, y0, y1 = world.rect_bounds(rect)
            half = [(x1 - x0) / 2, (y1 - y0) / 2, wall_height / 2]
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            vis = -1
            if gui:
                vis = p.createVisualShape(
                    p.GEOM_BOX,
                    halfExtents=half,
                    rgbaColor=(0.55, 0.5, 0.45, 1),
                    physicsClientId=c,
                )
            centre = [(x0 + x1) / 2, (y0 + y1) / 2, wall_height / 2]
            bodies.append(p.createMultiBody(0, col, vis, centre, physicsClientId=c))
        world.obstacle_bodies = tuple(bodies)
    if gui:
        world.patches = _patches(world, zones)
    logger.info(
        "world: %dx%d map, %d obstacle boxes, %d surfaces", rows, cols, len(boxes), len(surfaces)
    )
    return world


def _patches(world: World, zones: Sequence[tuple[str, BoolGrid]]) -> tuple[int, ...]:
    """Thin coloured visual-only boxes: zones, then terrain (GUI only, no collision)."""
    c = world.client
    out: list[int] = []
    layers: list[tuple[BoolGrid, tuple[float, float, float, float], float]] = [
        (np.asarray(mask, np.bool_), _ZONE_COLOURS[i % len(_ZONE_COLOURS)], 0.001)
        for i, (_, mask) in enumerate(zones)
    ]
    for k, s in enumerate(world.surfaces):
        brown = min(1.0, s.rolling_resistance * 2.5)
        layers.append((world.terrain == k, (0.45, 0.3 + 0.3 * (1 - brown), 0.1, 0.6), 0.002))
    for mask, rgba, z in layers:
        for rect in merge_boxes(mask):
            x0, x1, y0, y1 = world.rect_bounds(rect)
            vis = p.createVisualShape(
                p.GEOM_BOX,
                halfExtents=[(x1 - x0) / 2, (y1 - y0) / 2, 0.0005],
                rgbaColor=rgba,
                physicsClientId=c,
            )
            out.append(
                p.createMultiBody(0, -1, vis, [(x0 + x1) / 2, (y0 + y1) / 2, z], physicsClientId=c)
            )
    return tuple(out)
