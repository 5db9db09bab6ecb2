"""Where a record happened and who it is about, as IRIs: zone, map cell region, robot, map."""

from __future__ import annotations

__all__ = ["Grounding", "ground_record"]

import logging
from dataclasses import dataclass, field
from pathlib import Path

from kg import Quad, Store
from kg.errors import MapFormatError
from kg.gridmap import GridMap, load_map, register_map
from nlp.errors import RationaleInputError
from nlp.extract import robot_iri
from nlp.lexicon import Lexicon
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


def _map(record: RationaleRecord, cache: dict[str, GridMap]) -> GridMap | None:
    if not record.map or "://" in record.map:
        return None
    key = f"{record.map}|{record.map_iri}"
    if key not in cache:
        try:
            cache[key] = load_map(Path(record.map), iri=record.map_iri)
        except MapFormatError:
            raise
        except OSError as exc:
            raise RationaleInputError(f"cannot read map {record.map}: {exc}", source="map") from exc
    return cache[key]


def ground_record(
    record: RationaleRecord,
    lexicon: Lexicon,
    *,
    store: Store | None = None,
    maps: dict[str, GridMap] | None = None,
) -> Grounding:
    """Resolve the record's zone, cell (or pose) and robot against the lexicon and its map.

    A map file is registered in ``store`` (idempotently) so that later plans on the same file see
    the facts; with ``store=None`` (a dry run) nothing is written.

    Raises
    ------
    RationaleInputError
        For an unknown zone name, a cell or pose without a map, or a cell outside the map.
    kg.MapFormatError
        When the map file is malformed.
    """
    maps = {} if maps is None else maps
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
    gm = _map(record, maps)
    map_iri = gm.iri if gm is not None else (record.map_iri or (record.map if record.map else None))
    cell = record.cell
    if cell is None and record.pose is not None:
        if gm is None:
            raise RationaleInputError("a pose needs a map file to find its cell", source="pose")
        cell = gm.cell_of(*record.pose)
        if not gm.in_bounds(*cell):
            raise RationaleInputError(
                f"pose {record.pose} is outside the map ({gm.rows} x {gm.cols} cells)",
                source="pose",
            )
    quads: list[Quad] = []
    location = zone
    if cell is not None:
        if map_iri is None:
            raise RationaleInputError(
                "a cell needs a map (--map FILE or --map-iri IRI)", source="map"
            )
        if gm is not None and not gm.in_bounds(*cell):
            raise RationaleInputError(
                f"cell {list(cell)} is outside the map ({gm.rows} x {gm.cols} cells)", source="cell"
            )
        if gm is not None and store is not None:
            register_map(store, gm)
        region, rq = region_quads(map_iri, cell, record.radius_m)
        quads.extend(rq)
        location = region if zone is None else zone
    robot = robot_iri(record.robot, lexicon) if record.robot else None
    return Grounding(location, zone, robot, map_iri, cell, tuple(quads))
