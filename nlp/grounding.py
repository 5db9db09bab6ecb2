"""Where a record happened and who it is about, as IRIs: zone, map cell region, robot, map.

A cell (or a pose) refers to a map: the record's map file (``--map FILE``, registered in the store
under an IRI derived from its content or ``--map-iri``), a map IRI alone (``--map-iri``), or the
grid map of the record's site (``--site IRI``: ``?site intero:hasGridMap ?map`` in the store).
"""

from __future__ import annotations

__all__ = ["Grounding", "check_site", "ground_record"]

import logging
import re
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

from kg import IRI, Quad, Store
from kg.errors import MapFormatError, StoreError, StoreUnavailableError
from kg.grid import GridFrame
from kg.gridmap import GridMap, MapHeader, load_map, map_header
from kg.regions import MapRegions, load_regions
from nlp.errors import RationaleInputError
from nlp.extract import robot_iri
from nlp.lexicon import Lexicon
from nlp.places import zone_at
from nlp.records import RationaleRecord
from nlp.storage import region_quads

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Grounding:
    """The record's place (a zone or a cell region), robot and map, and quads that describe them."""

    location: str | None = None
    zone: str | None = None
    robot: str | None = None
    map_iri: str | None = None
    cell: tuple[int, int] | None = None
    quads: tuple[Quad, ...] = field(default_factory=tuple)
    grid_map: GridMap | None = None
    """A map file the cell is on: the caller registers it when it stores the record."""


@dataclass(frozen=True, slots=True)
class _Frame:
    """What grounding needs of a map: its IRI, size and metric frame (REP-103)."""

    iri: str
    rows: int
    cols: int
    resolution: float
    origin: tuple[float, float]
    what: str  # how error messages name the map

    def in_bounds(self, row: int, col: int) -> bool:
        return 0 <= row < self.rows and 0 <= col < self.cols

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        frame = GridFrame(
            rows=self.rows, cols=self.cols, resolution=self.resolution, origin=self.origin
        )
        return tuple(frame.cell_of(x, y))  # type: ignore[return-value]


_IRI = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:[^\s<>\"{}|\\^`]+$")


@cache
def _site_query() -> str:
    return (Path(__file__).parent / "queries" / "site_known.rq").read_text(encoding="utf-8")


def check_site(site: str, store: Store | None) -> None:
    """Refuse a site that is not an IRI, or that the store knows nothing about.

    Raises
    ------
    RationaleInputError
        Naming the site (``source="site"``).
    """
    if not _IRI.match(site):
        raise RationaleInputError(f"site {site!r} is not an IRI", source="site")
    if store is not None and not store.ask(_site_query(), {"site": IRI(site)}):
        raise RationaleInputError(
            f"the store knows no site {site} (load the site's data first)", source="site"
        )


def _file_map(record: RationaleRecord, cache: dict[str, GridMap | MapHeader]) -> GridMap | None:
    if not record.map or "://" in record.map:
        return None
    key = f"file|{record.map}|{record.map_iri}"
    if key not in cache:
        try:
            cache[key] = load_map(Path(record.map), iri=record.map_iri)
        except MapFormatError:
            raise
        except OSError as exc:
            raise RationaleInputError(f"cannot read map {record.map}: {exc}", source="map") from exc
    found = cache[key]
    assert isinstance(found, GridMap)
    return found


def _site_map(store: Store | None, site: str, cache: dict[str, GridMap | MapHeader]) -> MapHeader:
    key = f"site|{site}"
    if key not in cache:
        if store is None:
            raise RationaleInputError(
                f"a cell on site {site} needs the store that holds the site's grid map",
                source="site",
            )
        try:
            cache[key] = map_header(store, site)
        except StoreUnavailableError:
            raise
        except StoreError as exc:
            # map_header names the site and what is missing (no map, several maps, malformed)
            raise RationaleInputError(
                f"a cell needs a grid map of the site (intero:hasGridMap): {exc}",
                source="site",
            ) from exc
    found = cache[key]
    assert isinstance(found, MapHeader)
    return found


def _known_map(
    store: Store | None, iri: str, cache: dict[str, GridMap | MapHeader]
) -> MapHeader | None:
    if store is None:
        return None
    key = f"map|{iri}"
    if key not in cache:
        try:
            header = map_header(store, iri)
        except StoreUnavailableError:
            raise
        except StoreError:
            return None
        if header.iri != iri:
            return None  # a site's IRI given as a map: not the map itself
        cache[key] = header
    found = cache[key]
    assert isinstance(found, MapHeader)
    return found


def _frame(
    record: RationaleRecord,
    store: Store | None,
    cache: dict[str, GridMap | MapHeader],
) -> tuple[_Frame | None, GridMap | None]:
    """The map the record's cell or pose refers to (and the file map to register, if any)."""
    gm = _file_map(record, cache)
    if gm is not None:
        what = f"map {record.map}"
        return _Frame(gm.iri, gm.rows, gm.cols, gm.resolution, gm.origin, what), gm
    if record.cell is None and record.pose is None:
        return None, None
    explicit = record.map_iri or record.map  # a map IRI given as such, or as --map IRI
    if explicit:
        # A map the store describes is checked; one it does not (yet) know is taken on trust.
        header = _known_map(store, explicit, cache)
        if header is None:
            return None, None
        what = f"the grid map {header.iri}"
        return _Frame(
            header.iri, header.rows, header.cols, header.resolution, header.origin, what
        ), None
    if record.site:
        h = _site_map(store, record.site, cache)
        what = f"the grid map {h.iri} of site {record.site}"
        return _Frame(h.iri, h.rows, h.cols, h.resolution, h.origin, what), None
    return None, None


def _zone_at(
    store: Store,
    frame: _Frame,
    lexicon: Lexicon,
    cell: tuple[int, int],
    cache: dict[str, Any],
) -> str | None:
    key = f"regions|{frame.iri}"
    if key not in cache:
        cache[key] = load_regions(
            store, frame.iri, shape=(frame.rows, frame.cols), res=frame.resolution
        )
    regions = cache[key]
    assert isinstance(regions, MapRegions)
    return zone_at(regions, lexicon, cell)


def ground_record(
    record: RationaleRecord,
    lexicon: Lexicon,
    *,
    store: Store | None = None,
    maps: dict[str, Any] | None = None,
) -> Grounding:
    """Resolve the record's zone, cell (or pose) and robot against the lexicon and its map.

    The map of a cell or pose is the record's map file, else its map IRI, else the grid map of
    its site in ``store`` (``?site intero:hasGridMap ?map``). Nothing is written: a map file the
    cell is on comes back as ``grid_map``, for :func:`kg.gridmap.register_map` when the record is
    stored, so that later plans on the same file see the facts. A record with a cell and no zone is
    located in the zone whose cells hold the cell (the smallest such zone), else the cell's region
    (with a radius: its disc).

    Parameters
    ----------
    maps
        A cache of loaded map files and site map headers, shared between records.

    Raises
    ------
    RationaleInputError
        For an unknown zone name, a cell or pose without a map, a site without a usable grid
        map (or a site cell without ``store``), or a cell or pose outside the map.
    kg.MapFormatError
        When the map file is malformed.
    kg.StoreError
        When the store cannot be queried for the site's map.
    """
    maps = {} if maps is None else maps
    if record.site is not None:
        check_site(record.site, store)
    zone = None
    if record.zone:
        entry = lexicon.resolve_zone(record.zone)
        if entry is not None:
            zone = entry.iri
        elif "://" in record.zone:
            zone = record.zone
        else:
            known = sorted({e.label for e in lexicon.of_kind("zone")})
            raise RationaleInputError(
                f"unknown zone {record.zone!r} (known: {', '.join(known) or 'none in the store'})",
                source="zone",
            )
    frame, gm = _frame(record, store, maps)
    map_iri = frame.iri if frame is not None else (record.map_iri or record.map or None)
    cell = record.cell
    if cell is None and record.pose is not None:
        if frame is None:
            raise RationaleInputError(
                "a pose needs a map file or a site with a grid map to find its cell", source="pose"
            )
        cell = frame.cell_of(*record.pose)
        if not frame.in_bounds(*cell):
            raise RationaleInputError(
                f"pose {list(record.pose)} (cell {list(cell)}) is outside {frame.what} "
                f"({frame.rows} x {frame.cols} cells)",
                source="pose",
            )
    quads: list[Quad] = []
    location = zone
    if cell is not None:
        if map_iri is None:
            raise RationaleInputError(
                "a cell needs a map (--map FILE, --map-iri IRI or --site IRI)", source="map"
            )
        if frame is not None and not frame.in_bounds(*cell):
            raise RationaleInputError(
                f"cell {list(cell)} is outside {frame.what} ({frame.rows} x {frame.cols} cells)",
                source="cell",
            )
        region, rq = region_quads(map_iri, cell, record.radius_m)
        quads.extend(rq)
        if zone is None and not record.radius_m and frame is not None and store is not None:
            # no zone given: the zone whose cells hold the record's cell, else the cell's region
            # (a radius draws the record's own area: that disc it is)
            zone_here = _zone_at(store, frame, lexicon, cell, maps)
            location = zone_here or region
        else:
            location = region if zone is None else zone
    robot = robot_iri(record.robot, lexicon) if record.robot else None
    grid_map = gm if cell is not None else None
    return Grounding(location, zone, robot, map_iri, cell, tuple(quads), grid_map)
