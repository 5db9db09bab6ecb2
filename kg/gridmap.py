"""Grid maps: MovingAI ``.map``, ROS map_server ``.yaml`` + PGM/PNG, numpy ``.npy``, and the store.

Cells are ``(row, col)``, 0-based, row 0 at the top of the image / first grid line of the file.
Metric poses are REP-103 (x east, y north, metres); ``origin`` is the pose of the lower-left corner
of cell ``(rows - 1, 0)``, as in ROS map_server YAML files::

    col = floor((x - origin_x) / resolution)
    row = rows - 1 - floor((y - origin_y) / resolution)

A map file is identified in the store by :func:`map_iri`, derived from its occupancy grid, shape and
resolution, so the same grid loaded from a ``.map``, a ``.pgm`` or a ``.npy`` file is the same map.
"""

from __future__ import annotations

__all__ = [
    "GridMap",
    "content_hash",
    "load_map",
    "load_site_map",
    "map_iri",
    "register_map",
]

import hashlib
import logging
import math
from dataclasses import dataclass, field
from functools import cache, cached_property
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from kg.errors import MapFormatError, StoreError
from kg.grid import GridFrame
from kg.store import Store
from kg.terms import IRI, Quad, literal
from ontology.namespaces import GRAPH_MAPS, INTERO, MAP_BASE, RDF

logger = logging.getLogger(__name__)

BoolGrid = npt.NDArray[np.bool_]
FloatGrid = npt.NDArray[np.float64]

# MovingAI benchmark characters (Sturtevant 2012): passable and blocked terrain.
_MOVINGAI_PASSABLE = frozenset(".GS")
_MOVINGAI_BLOCKED = frozenset("@OTW")


@dataclass(frozen=True, eq=False)
class GridMap:
    """An occupancy grid with its metric frame.

    Parameters
    ----------
    blocked
        ``[rows, cols]`` boolean array, True where a robot may not be.
    resolution
        Cell size in metres.
    origin
        REP-103 pose (x, y) in metres of the lower-left corner of cell ``(rows - 1, 0)``.
    iri
        The map's IRI in the store (:func:`map_iri` for a map read from a file).
    source
        The file it was read from, if any.
    costs
        Optional ``[rows, cols]`` per-cell cost multipliers carried by the file itself (a cost
        ``.npy``); None means every free cell costs 1.
    """

    blocked: BoolGrid
    resolution: float = 1.0
    origin: tuple[float, float] = (0.0, 0.0)
    iri: str = ""
    source: str | None = None
    costs: FloatGrid | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.blocked.ndim != 2 or self.blocked.dtype != np.bool_:
            raise ValueError("blocked must be a 2-D boolean array")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution must be a positive number, got {self.resolution!r}")
        if self.costs is not None and self.costs.shape != self.blocked.shape:
            raise ValueError("costs must have the shape of blocked")
        if not self.iri:
            object.__setattr__(self, "iri", map_iri(self.blocked, self.resolution))

    @property
    def rows(self) -> int:
        return int(self.blocked.shape[0])

    @property
    def cols(self) -> int:
        return int(self.blocked.shape[1])

    @property
    def shape(self) -> tuple[int, int]:
        return (self.rows, self.cols)

    def in_bounds(self, row: int, col: int) -> bool:
        """Whether ``(row, col)`` is a cell of this map."""
        return 0 <= row < self.rows and 0 <= col < self.cols

    @cached_property
    def frame(self) -> GridFrame:
        """The map's metric frame (the one cell <-> pose conversion)."""
        return GridFrame(
            rows=self.rows,
            cols=self.cols,
            resolution=float(self.resolution),
            origin=(float(self.origin[0]), float(self.origin[1])),
        )

    @cached_property
    def content_hash(self) -> str:
        """sha256 hex of the occupancy grid (``intero:contentHash``)."""
        return content_hash(self.blocked, self.resolution)

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """The cell ``(row, col)`` holding the REP-103 pose ``(x, y)`` (may be out of bounds)."""
        return tuple(self.frame.cell_of(x, y))  # type: ignore[return-value]

    def pose_of(self, row: int, col: int) -> tuple[float, float]:
        """The REP-103 pose ``(x, y)`` of the centre of cell ``(row, col)``."""
        p = self.frame.center((row, col))
        return (p.x, p.y)

    def multipliers(self) -> FloatGrid:
        """The file's own per-cell cost multipliers (ones where it has none)."""
        if self.costs is None:
            return np.ones(self.shape, dtype=np.float64)
        return self.costs


def content_hash(blocked: BoolGrid, resolution: float) -> str:
    """sha256 hex of the occupancy grid, its shape and resolution (``intero:contentHash``)."""
    grid = np.ascontiguousarray(blocked, dtype=np.bool_)
    h = hashlib.sha256()
    h.update(f"intero-grid/1 {grid.shape[0]}x{grid.shape[1]} res={float(resolution)!r}\n".encode())
    h.update(np.packbits(grid, axis=None).tobytes())
    return h.hexdigest()


def map_iri(blocked: BoolGrid, resolution: float = 1.0) -> str:
    """``https://w3id.org/intero/map/<first 32 hex of content_hash>``."""
    return f"{MAP_BASE}{content_hash(blocked, resolution)[:32]}"


# -- file formats ----------------------------------------------------------------------------------


def load_map(
    path: str | Path, *, resolution: float | None = None, iri: str | None = None
) -> GridMap:
    """Read a grid map, choosing the format by extension.

    ``.map`` (MovingAI; 1 m cells unless ``resolution`` is given), ``.yaml``/``.yml`` (ROS
    map_server, with its PGM/PNG image), ``.npy`` (bool or 0/1 occupancy with 1 = blocked; any other
    numeric array is per-cell costs, non-finite or <= 0 meaning blocked), and ``.pgm``/``.png``
    directly (trinary with ROS's default thresholds, 1 m cells).

    Parameters
    ----------
    path
        The map file.
    resolution
        Overrides the file's own cell size (metres).
    iri
        Overrides the content-derived IRI.

    Raises
    ------
    MapFormatError
        When the file is missing, of an unknown kind, or malformed (names the file and line).
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if not p.is_file():
        raise MapFormatError("no such map file", source=str(p))
    if suffix == ".map":
        gm = _load_movingai(p)
    elif suffix in (".yaml", ".yml"):
        gm = _load_ros_yaml(p)
    elif suffix == ".npy":
        gm = _load_npy(p)
    elif suffix in (".pgm", ".png"):
        blocked, _ = _image_occupancy(p, _RosParams(), source=str(p))
        gm = GridMap(blocked=blocked, source=str(p))
    else:
        raise MapFormatError(
            f"unknown map format {suffix or '(no extension)'!r}; expected .map, .yaml, .npy, "
            ".pgm or .png",
            source=str(p),
        )
    res = gm.resolution if resolution is None else float(resolution)
    if not (math.isfinite(res) and res > 0):
        raise MapFormatError(f"resolution must be positive, got {res!r}", source=str(p))
    out = GridMap(
        blocked=gm.blocked,
        resolution=res,
        origin=gm.origin,
        iri=iri or map_iri(gm.blocked, res),
        source=str(p),
        costs=gm.costs,
    )
    logger.debug("loaded %s: %dx%d at %g m, %s", p, out.rows, out.cols, res, out.iri)
    return out


def _load_movingai(p: Path) -> GridMap:
    src = str(p)
    try:
        lines = p.read_text(encoding="ascii").splitlines()
    except UnicodeDecodeError as exc:
        raise MapFormatError(f"not an ASCII MovingAI map ({exc.reason})", source=src) from exc
    header: dict[str, str] = {}
    i = 0
    while i < len(lines):
        text = lines[i].strip()
        i += 1
        if not text:
            continue
        if text == "map":
            break
        key, _, value = text.partition(" ")
        if key not in ("type", "height", "width"):
            raise MapFormatError(f"unexpected header line {text!r}", source=src, line=i)
        header[key] = value.strip()
    else:
        raise MapFormatError("no 'map' line after the header", source=src, line=len(lines))
    dims: dict[str, int] = {}
    for key in ("height", "width"):
        if key not in header:
            raise MapFormatError(f"header lacks {key!r}", source=src, line=i)
        try:
            dims[key] = int(header[key])
        except ValueError:
            raise MapFormatError(f"{key} is not an integer: {header[key]!r}", source=src) from None
        if dims[key] <= 0:
            raise MapFormatError(f"{key} must be positive", source=src)
    rows, cols = dims["height"], dims["width"]
    grid = lines[i : i + rows]
    if len(grid) < rows:
        raise MapFormatError(
            f"expected {rows} grid lines, found {len(grid)}", source=src, line=len(lines)
        )
    for k, row_text in enumerate(grid):
        if len(row_text.rstrip("\r")) != cols:
            raise MapFormatError(
                f"grid line has {len(row_text)} characters, expected {cols}",
                source=src,
                line=i + k + 1,
            )
    chars = np.frombuffer("".join(grid).encode("ascii"), dtype=np.uint8).reshape(rows, cols)
    passable = np.isin(chars, np.frombuffer("".join(_MOVINGAI_PASSABLE).encode(), np.uint8))
    blocked = np.isin(chars, np.frombuffer("".join(_MOVINGAI_BLOCKED).encode(), np.uint8))
    bad = ~(passable | blocked)
    if bad.any():
        r, c = (int(v) for v in np.argwhere(bad)[0])
        raise MapFormatError(
            f"unknown terrain character {chr(chars[r, c])!r}",
            source=src,
            line=i + r + 1,
            column=c + 1,
        )
    return GridMap(blocked=blocked, resolution=1.0, source=src)


@dataclass(frozen=True)
class _RosParams:
    negate: bool = False
    occupied_thresh: float = 0.65
    free_thresh: float = 0.25
    mode: str = "trinary"


def _image_occupancy(p: Path, params: _RosParams, *, source: str) -> tuple[BoolGrid, FloatGrid]:
    """Blocked mask and occupancy probability of a map image, following map_server's rules.

    trinary/scale: ``p = (255 - v) / 255`` (``v / 255`` with negate); occupied when
    ``p > occupied_thresh``, free when ``p < free_thresh``, unknown otherwise (trinary) or a scaled
    cost (scale). raw: the pixel value is the occupancy 0..100, anything above 100 unknown. Unknown
    cells and transparent pixels are blocked (a planner must not route through unmapped space).
    """
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(p) as img:
            img.load()
            has_alpha = img.mode in ("LA", "RGBA", "PA") or "transparency" in img.info
            alpha = np.asarray(img.convert("RGBA"), dtype=np.uint8)[..., 3] if has_alpha else None
            if img.mode.startswith("I"):  # 16-bit grey: scale to 0..255 as map_server does
                values = np.asarray(img, dtype=np.float64) * (255.0 / 65535.0)
            elif img.mode in ("L", "LA"):
                values = np.asarray(img.convert("L"), dtype=np.float64)
            else:  # colour: the mean of the channels, as map_server does
                values = np.asarray(img.convert("RGB"), dtype=np.float64).mean(axis=2)
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        raise MapFormatError(f"cannot read the map image: {exc}", source=source) from exc
    if alpha is None:
        alpha = np.full(values.shape[:2], 255, np.uint8)
    if values.ndim != 2 or values.size == 0:
        raise MapFormatError("the map image is empty or not 2-D", source=source)
    if params.mode == "raw":
        occ = values
        unknown = (occ > 100) | (alpha < 255)
        blocked = unknown | (occ >= params.occupied_thresh * 100)
        prob = np.where(unknown, np.nan, occ / 100.0)
        return blocked, prob
    prob = values / 255.0 if params.negate else (255.0 - values) / 255.0
    occupied = prob > params.occupied_thresh
    free = prob < params.free_thresh
    # scale: in-between cells carry a graded occupancy; only transparency is unknown.
    unknown = ~(occupied | free) if params.mode == "trinary" else np.zeros_like(occupied)
    unknown |= alpha < 255
    return occupied | unknown, np.where(unknown, np.nan, prob)


def _load_ros_yaml(p: Path) -> GridMap:
    import yaml

    src = str(p)
    try:
        doc = yaml.safe_load(p.read_text(encoding="utf-8"))
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        raise MapFormatError(
            f"not valid YAML: {exc.problem}",
            source=src,
            line=mark.line + 1 if mark is not None else None,
            column=mark.column + 1 if mark is not None else None,
        ) from exc
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise MapFormatError(f"not valid YAML: {exc}", source=src) from exc
    if not isinstance(doc, dict):
        raise MapFormatError("a map_server YAML file must be a mapping", source=src, line=1)
    lines = p.read_text(encoding="utf-8").splitlines()

    def line_of(key: str) -> int | None:
        for n, text in enumerate(lines, 1):
            if text.lstrip().startswith(f"{key}:"):
                return n
        return None

    def field_error(key: str, why: str) -> MapFormatError:
        return MapFormatError(f"field {key!r}: {why}", source=src, line=line_of(key))

    def number(key: str, default: float | None) -> float:
        value: Any = doc.get(key, default)
        if value is None:
            raise field_error(key, "missing")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise field_error(key, f"not a number: {value!r}")
        return float(value)

    for key in ("image", "resolution"):
        if key not in doc:
            raise MapFormatError(f"field {key!r} is missing", source=src)
    image = doc["image"]
    if not isinstance(image, str) or not image:
        raise field_error("image", "must be a file name")
    resolution = number("resolution", None)
    if not (math.isfinite(resolution) and resolution > 0):
        raise field_error("resolution", f"must be positive, got {resolution!r}")
    origin = doc.get("origin", [0.0, 0.0, 0.0])
    if (
        not isinstance(origin, list)
        or len(origin) not in (2, 3)
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in origin)
    ):
        raise field_error("origin", f"must be [x, y, yaw], got {origin!r}")
    if len(origin) == 3 and origin[2] != 0:
        logger.warning(
            "%s: origin yaw %s ignored (grid axes are taken as map axes)", src, origin[2]
        )
    negate = doc.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise field_error("negate", f"must be 0 or 1, got {negate!r}")
    mode = doc.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise field_error("mode", f"must be trinary, scale or raw, got {mode!r}")
    occ = number("occupied_thresh", 0.65)
    free = number("free_thresh", 0.25)
    if not (0.0 <= free <= occ <= 1.0):
        raise field_error(
            "free_thresh", f"need 0 <= free_thresh ({free}) <= occupied_thresh ({occ})"
        )
    img_path = Path(image) if Path(image).is_absolute() else p.parent / image
    if not img_path.is_file():
        raise field_error("image", f"no such file: {img_path}")
    params = _RosParams(negate=bool(negate), occupied_thresh=occ, free_thresh=free, mode=mode)
    blocked, _ = _image_occupancy(img_path, params, source=str(img_path))
    return GridMap(
        blocked=blocked,
        resolution=resolution,
        origin=(float(origin[0]), float(origin[1])),
        source=src,
    )


def _load_npy(p: Path) -> GridMap:
    src = str(p)
    try:
        arr = np.load(p, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise MapFormatError(f"not a numpy .npy array: {exc}", source=src) from exc
    if arr.ndim != 2 or arr.size == 0:
        raise MapFormatError(f"expected a non-empty 2-D array, got shape {arr.shape}", source=src)
    if arr.dtype == np.bool_:
        return GridMap(blocked=arr.astype(np.bool_, copy=True), source=src)
    if not np.issubdtype(arr.dtype, np.number) or np.iscomplexobj(arr):
        raise MapFormatError(f"unsupported array dtype {arr.dtype}", source=src)
    if np.issubdtype(arr.dtype, np.integer) and np.isin(arr, (0, 1)).all():
        return GridMap(blocked=arr == 1, source=src)
    costs = arr.astype(np.float64)
    blocked = ~np.isfinite(costs) | (costs <= 0)
    costs = np.where(blocked, 1.0, costs)
    return GridMap(blocked=blocked, source=src, costs=costs)


# -- the store -------------------------------------------------------------------------------------


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


def register_map(store: Store, gm: GridMap, *, graph: str = GRAPH_MAPS) -> str:
    """Describe ``gm`` as an ``intero:GridMap`` in ``graph`` (idempotent); returns its IRI.

    Raises
    ------
    StoreError
        When the store refuses the insert.
    """
    node = IRI(gm.iri)
    g = IRI(graph)
    quads = [
        Quad(node, IRI(RDF.type), IRI(INTERO.GridMap), g),
        Quad(node, IRI(INTERO.rows), literal(gm.rows), g),
        Quad(node, IRI(INTERO.cols), literal(gm.cols), g),
        Quad(node, IRI(INTERO.resolution), literal(float(gm.resolution)), g),
        Quad(node, IRI(INTERO.originX), literal(float(gm.origin[0])), g),
        Quad(node, IRI(INTERO.originY), literal(float(gm.origin[1])), g),
        Quad(node, IRI(INTERO.contentHash), literal(content_hash(gm.blocked, gm.resolution)), g),
    ]
    added = store.insert(quads)
    logger.debug("registered map %s (%d new triples)", gm.iri, added)
    return gm.iri


@dataclass(frozen=True)
class MapHeader:
    """What the store says about a grid map: its IRI, size and metric frame."""

    iri: str
    rows: int
    cols: int
    resolution: float
    origin: tuple[float, float]


def map_header(store: Store, iri: str) -> MapHeader:
    """The ``intero:GridMap`` of ``iri`` (a site with ``intero:hasGridMap``, or a map itself).

    Raises
    ------
    StoreError
        When ``iri`` names no grid map, or it lacks rows, cols or resolution.
    """
    result = store.select(_query("map_header.rq"), {"subject": IRI(iri)})
    rows = result.python_rows()
    if not rows:
        raise StoreError(f"{iri}: no intero:GridMap with rows, cols and resolution in the store")
    maps = sorted({str(r["map"]) for r in rows})
    if len(maps) > 1:
        raise StoreError(f"{iri}: several grid maps ({', '.join(maps)}); name one of them")
    row = rows[0]
    try:
        header = MapHeader(
            iri=maps[0],
            rows=int(row["rows"]),
            cols=int(row["cols"]),
            resolution=float(row["resolution"]),
            origin=(float(row.get("ox") or 0.0), float(row.get("oy") or 0.0)),
        )
    except (TypeError, ValueError) as exc:
        raise StoreError(f"{iri}: malformed grid map description ({exc})") from exc
    if header.rows <= 0 or header.cols <= 0 or not header.resolution > 0:
        raise StoreError(f"{maps[0]}: rows, cols and resolution must be positive")
    return header


def load_site_map(store: Store, iri: str) -> GridMap:
    """The grid map of a site (or a map) held in the store, obstacles' regions blocked.

    Raises
    ------
    StoreError
        When the store holds no usable ``intero:GridMap`` for ``iri``.
    """
    from kg.regions import load_regions

    header = map_header(store, iri)
    regions = load_regions(
        store, header.iri, shape=(header.rows, header.cols), res=header.resolution
    )
    blocked = regions.union(regions.obstacles())
    return GridMap(
        blocked=blocked,
        resolution=header.resolution,
        origin=header.origin,
        iri=header.iri,
        source=None,
    )
