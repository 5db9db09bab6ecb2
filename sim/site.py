"""What an executor needs to know about a site: its map, speed limits, task space and, for the
physics twin, the rest (:class:`TwinSite`), loaded once from the store.

The twin's part: the physical obstacles, the terrain of every cell with the ground physics of each
terrain type (``intero:rollingResistance``, ``intero:lateralFriction``), the arms (cell, reach,
payload), the materials (mass, zone), the hand-overs (which arm moves which material from which
robot onto which) and the zones (for drawing). Its SPARQL is in ``sim/queries/``.
"""

from __future__ import annotations

__all__ = [
    "PAVED",
    "ArmSpec",
    "HandoverSpec",
    "MaterialSpec",
    "SiteModel",
    "Surface",
    "TwinSite",
    "load_site_model",
    "load_twin_site",
    "surfaces_of",
    "twin_site",
]

import datetime as dt
import logging
import math
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np
import numpy.typing as npt

from kg.arrays import BoolGrid, FloatArray
from kg.compile import CompiledLayers
from kg.grid import GridFrame
from kg.hypergraph import TaskSpace
from kg.regions import MapRegions
from kg.store import Store
from kg.terms import Literal, Term
from ontology.namespaces import INTERO

logger = logging.getLogger(__name__)

IntGrid = npt.NDArray[np.int64]

_QUERIES = Path(__file__).parent / "queries"


@cache
def _query(name: str) -> str:
    return (_QUERIES / name).read_text(encoding="utf-8")


@dataclass(frozen=True, slots=True)
class Surface:
    """The ground of a terrain type as the twin drives on it (coefficients from the ontology)."""

    iri: str
    label: str
    rolling_resistance: float  # C_rr: resisting force / normal force
    lateral_friction: float  # tyre-ground Coulomb friction coefficient


PAVED = Surface(INTERO.PavedGround, "paved ground", 0.015, 0.9)
"""The ground where the store names no terrain (the ontology's reference surface)."""


@dataclass(frozen=True, slots=True)
class ArmSpec:
    """A stationary arm: id, IRI, the cell it stands on, its reach (m) and payload (kg)."""

    id: str
    iri: str
    cell: tuple[int, int] | None
    reach: float = 0.855
    payload: float = 3.0


@dataclass(frozen=True, slots=True)
class MaterialSpec:
    """A material with its mass (kg) and where it is (a zone IRI)."""

    iri: str
    label: str
    mass: float
    zone: str | None = None


@dataclass(frozen=True, slots=True)
class HandoverSpec:
    """An arm's hand-over of ``material`` from ``deliverer`` (by task ``deliver``) onto
    ``recipient``, who carries it on by ``transport``. Robots are ids, tasks and material IRIs."""

    task: str
    arm: str
    recipient: str
    material: str
    deliver: str | None = None
    deliverer: str | None = None
    transport: str | None = None


@dataclass(frozen=True, eq=False)
class TwinSite:
    """The twin's view of a site (see the module docstring). Grids are ``[rows, cols]``."""

    map_iri: str
    shape: tuple[int, int]
    resolution: float
    origin: tuple[float, float]
    obstacles: BoolGrid
    terrain: IntGrid  # index into ``surfaces``, -1: no terrain known (paved)
    surfaces: tuple[Surface, ...]
    arms: tuple[ArmSpec, ...] = ()
    materials: tuple[MaterialSpec, ...] = ()
    handovers: tuple[HandoverSpec, ...] = ()
    payloads: dict[str, float] = field(default_factory=dict)
    zones: tuple[tuple[str, BoolGrid], ...] = ()

    def surface_at_cell(self, row: int, col: int) -> Surface:
        if not (0 <= row < self.shape[0] and 0 <= col < self.shape[1]):
            return PAVED
        k = int(self.terrain[row, col])
        return self.surfaces[k] if k >= 0 else PAVED

    def arm(self, arm_id: str) -> ArmSpec | None:
        return next((a for a in self.arms if a.id == arm_id), None)

    def material(self, iri: str) -> MaterialSpec | None:
        return next((m for m in self.materials if m.iri == iri), None)


def _num(term: Term | None) -> float | None:
    if isinstance(term, Literal):
        try:
            value = float(term.value)
        except ValueError:
            return None
        return value if math.isfinite(value) else None
    return None


def _text(term: Term | None) -> str | None:
    return None if term is None else (term.value if isinstance(term, Literal) else str(term))


def _read_surfaces(store: Store) -> dict[str, Surface]:
    out: dict[str, Surface] = {}
    for row in store.select(_query("twin_surfaces.rq")).rows:
        iri = str(row["type"])
        rolling, lateral = _num(row.get("rolling")), _num(row.get("lateral"))
        if rolling is None and lateral is None:
            continue
        out[iri] = Surface(
            iri,
            _text(row.get("label")) or iri.rsplit("#", 1)[-1],
            PAVED.rolling_resistance if rolling is None else max(rolling, 0.0),
            PAVED.lateral_friction if lateral is None else max(lateral, 1e-3),
        )
    return out


@cache
def _ontology_surfaces() -> dict[str, Surface]:
    from kg import OxigraphStore
    from ontology.loader import ontology_turtle

    private = OxigraphStore()
    private.load(ontology_turtle(), format="turtle")
    try:
        return _read_surfaces(private)
    finally:
        private.close()


def surfaces_of(store: Store) -> dict[str, Surface]:
    """Terrain IRI -> surface: the store's ground physics, completed from the ontology file."""
    found = dict(_ontology_surfaces())
    found.update(_read_surfaces(store))
    return found


def _terrain_grid(
    layers: CompiledLayers, surfaces: dict[str, Surface]
) -> tuple[IntGrid, tuple[Surface, ...]]:
    """Per-cell surface index from the current terrain effects; the worst ground wins a cell."""
    effects = [e for e in layers.effects if e.predicate == INTERO.hasTerrain]
    used = sorted({e.obj for e in effects if e.obj in surfaces})
    missing = sorted({e.obj for e in effects} - set(used))
    if missing:
        logger.warning("terrain without ground physics (driven as paved): %s", missing)
    table = tuple(surfaces[i] for i in used)
    index = {s.iri: k for k, s in enumerate(table)}
    grid = np.full(layers.shape, -1, dtype=np.int64)
    worst = np.full(layers.shape, -1.0)
    for e in effects:
        k = index.get(e.obj)
        if k is None:
            continue
        r0, r1, c0, c1 = e.box
        sub_w, sub_g = worst[r0:r1, c0:c1], grid[r0:r1, c0:c1]
        better = e.mask & (table[k].rolling_resistance > sub_w)
        sub_w[better] = table[k].rolling_resistance
        sub_g[better] = k
    return grid, table


def _arms(store: Store) -> tuple[ArmSpec, ...]:
    out = []
    for row in store.select(_query("twin_arms.rq")).rows:
        r, c = _num(row.get("row")), _num(row.get("col"))
        reach, payload = _num(row.get("reach")), _num(row.get("payload"))
        out.append(
            ArmSpec(
                id=_text(row["id"]) or "",
                iri=str(row["arm"]),
                cell=(int(r), int(c)) if r is not None and c is not None else None,
                reach=0.855 if reach is None else reach,
                payload=3.0 if payload is None else payload,
            )
        )
    return tuple(out)


def _materials(store: Store) -> tuple[MaterialSpec, ...]:
    out = []
    for row in store.select(_query("twin_materials.rq")).rows:
        mass = _num(row.get("mass"))
        if mass is None or mass <= 0:
            continue
        iri = str(row["material"])
        zone = row.get("zone")
        out.append(
            MaterialSpec(
                iri, _text(row.get("label")) or iri, mass, None if zone is None else str(zone)
            )
        )
    return tuple(out)


def _handovers(store: Store) -> tuple[HandoverSpec, ...]:
    seen: dict[str, HandoverSpec] = {}
    for row in store.select(_query("twin_handovers.rq")).rows:
        task = str(row["task"])
        if task in seen:  # the first delivery / transport (ORDER BY) wins
            continue
        seen[task] = HandoverSpec(
            task=task,
            arm=_text(row["arm"]) or "",
            recipient=_text(row["recipient"]) or "",
            material=str(row["material"]),
            deliver=_text(row.get("deliver")),
            deliverer=_text(row.get("deliverer")),
            transport=_text(row.get("transport")),
        )
    return tuple(seen.values())


def _zones(regions: MapRegions) -> tuple[tuple[str, BoolGrid], ...]:
    obstacles = set(regions.obstacle_iris)
    return tuple(
        (regions.labels.get(thing, thing), regions.mask(thing))
        for thing in sorted(regions.regions_of)
        if thing not in obstacles
    )


def twin_site(store: Store, layers: CompiledLayers, regions: MapRegions) -> TwinSite:
    """The twin's view of a map already compiled into ``layers`` with its ``regions``.

    Raises
    ------
    StoreError
        When the store fails.
    """
    terrain, table = _terrain_grid(layers, surfaces_of(store))
    payloads = {}
    for row in store.select(_query("twin_payloads.rq")).rows:
        value = _num(row.get("payload"))
        if value is not None:
            payloads[_text(row["id"]) or ""] = value
    return TwinSite(
        map_iri=layers.map_iri,
        shape=layers.shape,
        resolution=layers.resolution,
        origin=layers.origin,
        obstacles=np.asarray(layers.base_blocked, dtype=np.bool_),
        terrain=terrain,
        surfaces=table,
        arms=_arms(store),
        materials=_materials(store),
        handovers=_handovers(store),
        payloads=payloads,
        zones=_zones(regions),
    )


def load_twin_site(store: Store, site: str, *, now: dt.datetime | None = None) -> TwinSite:
    """The twin's view of the site (or map) ``site`` with the knowledge current at ``now``.

    Raises
    ------
    StoreError
        When the store holds no usable grid map for ``site`` or fails.
    """
    from kg.compile import compile_site
    from kg.regions import load_regions

    layers = compile_site(store, site, now=now)
    regions = load_regions(store, layers.map_iri, shape=layers.shape, res=layers.resolution)
    return twin_site(store, layers, regions)


@dataclass(frozen=True)
class SiteModel:
    """A site as the executors see it.

    ``blocked`` and ``speed_limit`` (m/s, ``inf`` where none) are ``frame.shape`` grids compiled
    from the store's current knowledge; ``task_space`` says what the plan's preconditions and
    tasks are and which regions they gate; ``twin`` is what the physics twin needs besides.
    """

    map_iri: str
    content_hash: str | None
    frame: GridFrame
    blocked: BoolGrid
    speed_limit: FloatArray
    task_space: TaskSpace | None = None
    site_iri: str | None = None
    twin: TwinSite | None = None

    def __post_init__(self) -> None:
        for name in ("blocked", "speed_limit"):
            shape = getattr(self, name).shape
            if shape != self.frame.shape:
                raise ValueError(f"{name} has shape {shape}, the frame {self.frame.shape}")


def load_site_model(store: Store, site: str, *, now: dt.datetime | None = None) -> SiteModel:
    """The site (or grid map) ``site`` with the knowledge current at ``now`` (default: now).

    Raises
    ------
    StoreError
        When the store holds no usable grid map for ``site``, or malformed task data.
    """
    from kg.compile import compile_site
    from kg.gridmap import load_site_map
    from kg.hypergraph import compile_task_space, load_hypergraph
    from kg.regions import load_regions

    gm = load_site_map(store, site)
    layers = compile_site(store, site, now=now)
    regions = load_regions(store, layers.map_iri, shape=layers.shape, res=layers.resolution)
    space = compile_task_space(load_hypergraph(store, now=now), regions)
    return SiteModel(
        map_iri=gm.iri,
        content_hash=gm.content_hash,
        frame=GridFrame.of_map(gm),
        blocked=np.asarray(gm.blocked, dtype=bool),
        speed_limit=np.asarray(layers.speed_limit, dtype=np.float64),
        task_space=space,
        site_iri=site,
        twin=twin_site(store, layers, regions),
    )
