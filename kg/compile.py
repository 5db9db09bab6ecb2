"""Compile what the store knows about a map into numpy layers the planner searches on.

Inputs, read by the SPARQL queries in ``kg/queries/`` for the compiled map alone
(``map_assertions.rq``, the map bound; one UNION covers site data and facts):

- **direct assertions** on zones, regions and obstacles (site data): ``intero:hasTerrain``,
  ``intero:hasHazard``, ``intero:speedLimit``, ``intero:safetyMargin``, ``intero:preferred``,
  ``intero:preferenceFactor``, ``intero:keepOut``, and the type ``intero:KeepOutZone``;
- **facts** reified as ``rdf:Statement`` with the same predicates (see docs/DESIGN.md), while
  they are *current* by the one rule of :mod:`kg.knowledge` (which also withdraws a statement a
  current negated fact denies).

The numbers come from the data: a terrain or hazard type's ``intero:costMultiplier``,
``intero:speedLimit``, ``intero:avoid`` and ``intero:safetyMargin`` (from the store; from the
ontology file when the store holds no ontology).

Layers (``[rows, cols]``):

- ``blocked``: the map's own occupancy and its obstacles (the *base*), keep-out zones, things whose
  terrain or hazard has ``avoid true``, and every thing with a ``safetyMargin`` inflated by it
  (metres -> cells through a Euclidean distance transform). An avoided hazard's area is inflated by
  the hazard type's own safety margin.
- ``cost``: per-cell multiplier = base cost x max(1, terrain and hazard multipliers on the cell)
  x min(preference factors of preferred lanes on it). The worst condition on a cell sets its cost;
  a hazard's cost reaches as far as its safety margin.
- ``speed_limit`` (m/s, inf = none): the least limit of the cell's terrains, hazards and direct
  ``speedLimit`` assertions.

Every contribution is an :class:`Effect` that remembers its source (a fact IRI, or for site data the
thing asserting it) and its cells: that is the provenance explanations use.

Compiled layers are cached per store and map, keyed by ``store.state_token()`` (None: no caching)
and by the next instant at which a fact begins or ends. When the token changes, only the windows
covered by effects that appeared or disappeared are recomputed. :func:`compile_site` also
remembers, per store state, which map a site names, so that a hit reads nothing from the store.
"""

from __future__ import annotations

__all__ = [
    "DEFAULT_PREFERENCE_FACTOR",
    "CompiledLayers",
    "Condition",
    "Effect",
    "SourceDetails",
    "category_of_predicate",
    "compile_layers",
    "compile_site",
    "condition_types",
    "source_details",
]

import datetime as dt
import hashlib
import logging
import math
import threading
import weakref
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import NamedTuple, TypeVar

import numpy as np
import numpy.typing as npt

from kg.gridmap import GridMap, map_header
from kg.knowledge import categories, current_assertions, map_assertions
from kg.regions import Box, MapRegions, load_regions
from kg.store import Store
from kg.terms import IRI, Literal, Term
from ontology.namespaces import INTERO, RDF

logger = logging.getLogger(__name__)

BoolGrid = npt.NDArray[np.bool_]
FloatGrid = npt.NDArray[np.float64]

#: Cost factor of a preferred lane that carries no ``intero:preferenceFactor`` of its own.
DEFAULT_PREFERENCE_FACTOR = 0.8

_P_TERRAIN = INTERO.hasTerrain
_P_HAZARD = INTERO.hasHazard
_P_SPEED = INTERO.speedLimit
_P_MARGIN = INTERO.safetyMargin
_P_PREFERRED = INTERO.preferred
_P_FACTOR = INTERO.preferenceFactor
_P_KEEPOUT = INTERO.keepOut


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


# -- terrain and hazard types ----------------------------------------------------------------------


@dataclass(frozen=True)
class Condition:
    """A terrain or hazard type with the numbers the ontology gives it."""

    iri: str
    kind: str  # "terrain" | "hazard"
    label: str
    multiplier: float = 1.0
    speed_limit: float = math.inf
    avoid: bool = False
    safety_margin: float = 0.0


def _num(term: Term | None, default: float) -> float:
    if isinstance(term, Literal):
        try:
            return float(term.value)
        except ValueError:
            return default
    return default


def _bool(term: Term | None) -> bool:
    return isinstance(term, Literal) and term.value.strip() in ("true", "1")


def _read_conditions(store: Store) -> dict[str, Condition]:
    out: dict[str, Condition] = {}
    for row in store.select(_query("condition_types.rq")).rows:
        iri = str(row["type"])
        kind = "terrain" if str(row["kind"]) == INTERO.TerrainType else "hazard"
        label = row.get("label")
        out[iri] = Condition(
            iri=iri,
            kind=kind,
            label=label.value if isinstance(label, Literal) else iri.rsplit("#", 1)[-1],
            multiplier=_num(row.get("multiplier"), 1.0),
            speed_limit=_num(row.get("speed"), math.inf),
            avoid=_bool(row.get("avoid")),
            safety_margin=_num(row.get("margin"), 0.0),
        )
    return out


@cache
def _ontology_conditions() -> Mapping[str, Condition]:
    from kg._oxigraph import OxigraphStore
    from ontology.loader import ontology_turtle

    private = OxigraphStore()
    private.load(ontology_turtle(), format="turtle")
    return _read_conditions(private)


def condition_types(store: Store) -> dict[str, Condition]:
    """Terrain and hazard types: the store's, completed from the ontology file.

    Raises
    ------
    StoreError
        When the store fails.
    """
    found = dict(_ontology_conditions())
    found.update(_read_conditions(store))
    return found


# -- assertions and their validity -----------------------------------------------------------------


@dataclass(frozen=True)
class _Assertion:
    source: str  # fact IRI, or the thing for site data
    is_fact: bool
    thing: str
    predicate: str
    obj: str
    obj_term: Term
    begin: dt.datetime | None


_COMPILED = frozenset(
    {_P_TERRAIN, _P_HAZARD, _P_SPEED, _P_MARGIN, _P_PREFERRED, _P_FACTOR, _P_KEEPOUT}
)


def _current_assertions(
    store: Store, map_iri: str, now: dt.datetime
) -> tuple[list[_Assertion], dt.datetime | None]:
    """The assertions in force at ``now`` that shape a layer of map ``map_iri`` (the rule is
    :mod:`kg.knowledge`'s), and the next instant at which that set may change.

    Only the map's own assertions are read (:func:`kg.knowledge.map_assertions`): a negation
    withdraws the same subject's statement, so the rest of the store cannot change the answer."""
    known = current_assertions(store, now, assertions=map_assertions(store, map_iri))
    out: list[_Assertion] = []
    for a in known.assertions:
        if a.predicate not in _COMPILED or a.subject is None:
            continue
        obj = a.obj.value if isinstance(a.obj, Literal) else str(a.obj)
        out.append(_Assertion(a.source, a.is_fact, a.subject, a.predicate, obj, a.obj, a.begin))
    # The same statement can come through several graphs: keep one per source.
    unique = list({(a.source, a.thing, a.predicate, a.obj): a for a in out}.values())
    return unique, known.next_change


# -- effects ---------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Effect:
    """One contribution to a layer, with its source and cells.

    Attributes
    ----------
    source
        The fact IRI, or (site data) the thing that asserts it.
    is_fact
        True for a reified fact, False for site data.
    thing
        The zone, region or obstacle it applies to.
    predicate, obj
        The statement (``obj``: IRI or lexical form).
    layer
        ``"blocked"``, ``"cost"``, ``"discount"`` or ``"speed"``.
    value
        Multiplier (cost), factor (discount), m/s (speed); 1 for blocked.
    box
        Bounding box ``(row0, row1, col0, col1)``, half-open.
    mask
        Cells of the box it covers.
    """

    source: str
    is_fact: bool
    thing: str
    predicate: str
    obj: str
    layer: str
    value: float
    box: Box
    mask: BoolGrid
    key: str = field(default="")

    def full_mask(self, shape: tuple[int, int]) -> BoolGrid:
        """Its cells as a ``[rows, cols]`` mask."""
        out = np.zeros(shape, dtype=np.bool_)
        r0, r1, c0, c1 = self.box
        out[r0:r1, c0:c1] = self.mask
        return out

    def touches(self, cells: npt.NDArray[np.int64]) -> int:
        """How many of ``cells`` (``[n, 2]`` row, col) it covers."""
        if len(cells) == 0:
            return 0
        r0, r1, c0, c1 = self.box
        r, c = cells[:, 0], cells[:, 1]
        inside = (r >= r0) & (r < r1) & (c >= c0) & (c < c1)
        if not inside.any():
            return 0
        return int(np.count_nonzero(self.mask[r[inside] - r0, c[inside] - c0]))


def _crop(mask: BoolGrid, box: Box) -> BoolGrid:
    r0, r1, c0, c1 = box
    return mask[r0:r1, c0:c1].copy()


def _inflate(mask: BoolGrid, box: Box, margin_m: float, res: float) -> tuple[Box, BoolGrid]:
    """Cells within ``margin_m`` metres (centre to centre) of ``mask``, by a local distance map."""
    from scipy.ndimage import distance_transform_edt

    rows, cols = mask.shape
    k = math.floor(margin_m / res + 1e-9)
    r0, r1, c0, c1 = box
    big = (max(r0 - k, 0), min(r1 + k, rows), max(c0 - k, 0), min(c1 + k, cols))
    local = mask[big[0] : big[1], big[2] : big[3]]
    if k == 0:
        return big, local.copy()
    dist = distance_transform_edt(~local)
    return big, np.asarray(dist * res <= margin_m + 1e-9)


def _make_effect(
    a: _Assertion, layer: str, value: float, box: Box, mask: BoolGrid, digest: str
) -> Effect:
    key = f"{a.source}|{a.thing}|{a.predicate}|{a.obj}|{layer}|{value!r}|{box}|{digest}"
    return Effect(a.source, a.is_fact, a.thing, a.predicate, a.obj, layer, value, box, mask, key)


def _effects(
    assertions: Iterable[_Assertion],
    regions: MapRegions,
    conditions: Mapping[str, Condition],
    keep_out_things: Iterable[str],
    res: float,
) -> list[Effect]:
    shape = regions.shape
    full = np.ones(shape, dtype=np.bool_)
    full_box: Box = (0, shape[0], 0, shape[1])
    digests: dict[str, str] = {}

    def area(thing: str) -> tuple[Box, BoolGrid, str] | None:
        if thing == regions.map_iri:
            return full_box, full, "all"
        m = regions.masks.get(thing)
        if m is None:
            return None
        box = regions.boxes[thing]
        if thing not in digests:
            digests[thing] = hashlib.sha1(_crop(m, box).tobytes()).hexdigest()[:16]  # noqa: S324
        return box, m, digests[thing]

    assertions = list(assertions)
    factors: dict[str, float] = {}
    for a in assertions:
        if a.predicate == _P_FACTOR:
            v = _num(a.obj_term, math.nan)
            if math.isfinite(v) and v > 0:
                factors[a.thing] = min(factors.get(a.thing, v), v)
    out: list[Effect] = []
    for a in assertions:
        where = area(a.thing)
        if where is None:
            continue
        box, mask, digest = where
        p = a.predicate
        if p in (_P_TERRAIN, _P_HAZARD):
            cond = conditions.get(a.obj)
            if cond is None:
                logger.warning("%s: unknown %s %s (no numbers for it)", a.source, p, a.obj)
                continue
            if cond.safety_margin > 0 and cond.kind == "hazard":
                fbox, fmask = _inflate(mask, box, cond.safety_margin, res)
                fdigest = f"{digest}+{cond.safety_margin!r}"
            else:
                fbox, fmask, fdigest = box, _crop(mask, box), digest
            if cond.avoid:
                out.append(_make_effect(a, "blocked", 1.0, fbox, fmask, fdigest))
            if cond.multiplier != 1.0:
                out.append(_make_effect(a, "cost", cond.multiplier, fbox, fmask, fdigest))
            if math.isfinite(cond.speed_limit):
                out.append(_make_effect(a, "speed", cond.speed_limit, fbox, fmask, fdigest))
        elif p == _P_SPEED:
            v = _num(a.obj_term, math.nan)
            if math.isfinite(v) and v >= 0:
                out.append(_make_effect(a, "speed", v, box, _crop(mask, box), digest))
        elif p == _P_MARGIN:
            v = _num(a.obj_term, math.nan)
            if math.isfinite(v) and v >= 0:
                fbox, fmask = _inflate(mask, box, v, res)
                out.append(_make_effect(a, "blocked", 1.0, fbox, fmask, f"{digest}+{v!r}"))
        elif p == _P_KEEPOUT:
            if _bool(a.obj_term):
                out.append(_make_effect(a, "blocked", 1.0, box, _crop(mask, box), digest))
        elif p == _P_PREFERRED:
            if _bool(a.obj_term):
                f = factors.get(a.thing, DEFAULT_PREFERENCE_FACTOR)
                out.append(_make_effect(a, "discount", f, box, _crop(mask, box), digest))
        elif p == _P_FACTOR:
            v = _num(a.obj_term, math.nan)
            if math.isfinite(v) and v > 0:
                out.append(_make_effect(a, "discount", v, box, _crop(mask, box), digest))
    for thing in keep_out_things:
        where = area(thing)
        if where is None:
            continue
        box, mask, digest = where
        a = _Assertion(
            thing, False, thing, RDF.type, INTERO.KeepOutZone, IRI(INTERO.KeepOutZone), None
        )
        out.append(_make_effect(a, "blocked", 1.0, box, _crop(mask, box), digest))
    return out


# -- layers ----------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CompiledLayers:
    """The cost field of one map as the store describes it now.

    Attributes
    ----------
    map_iri, shape, resolution, origin
        The map.
    base_blocked, base_cost
        The knowledge-free map: its own occupancy plus obstacles, and its own cost multipliers.
    blocked, cost, speed_limit
        The compiled layers (see the module docs).
    effects
        Every contribution, with its source and cells.
    regions
        The map's rasterised regions they were compiled on (so that a caller needing them, e.g.
        the task space, does not read them again).
    state_token
        The store state they were compiled from (None: not cacheable).
    recompiled_cells
        Cells recomputed by this compilation (all of them for a full compile).
    """

    map_iri: str
    shape: tuple[int, int]
    resolution: float
    origin: tuple[float, float]
    base_blocked: BoolGrid
    base_cost: FloatGrid
    blocked: BoolGrid
    cost: FloatGrid
    speed_limit: FloatGrid
    effects: tuple[Effect, ...]
    regions: MapRegions
    state_token: str | None
    recompiled_cells: int
    labels: Mapping[str, str] = field(default_factory=dict)

    def base_map(self) -> GridMap:
        """The knowledge-free map."""
        return GridMap(
            blocked=self.base_blocked,
            resolution=self.resolution,
            origin=self.origin,
            iri=self.map_iri,
            costs=self.base_cost,
        )

    def sources_at(self, row: int, col: int) -> list[str]:
        """Sources (fact IRIs, things) whose effects cover cell ``(row, col)``."""
        cell = np.array([[row, col]], dtype=np.int64)
        return sorted({e.source for e in self.effects if e.touches(cell)})

    def provenance(self) -> dict[str, BoolGrid]:
        """Source -> the cells its effects touched."""
        out: dict[str, BoolGrid] = {}
        for e in self.effects:
            m = out.setdefault(e.source, np.zeros(self.shape, dtype=np.bool_))
            r0, r1, c0, c1 = e.box
            m[r0:r1, c0:c1] |= e.mask
        return out


def _apply(
    window: Box,
    effects: Iterable[Effect],
    base_blocked: BoolGrid,
    base_cost: FloatGrid,
    blocked: BoolGrid,
    cost: FloatGrid,
    speed: FloatGrid,
) -> None:
    """Recompute the layers inside ``window`` from the base and every effect reaching into it."""
    w0, w1, v0, v1 = window
    cond = np.ones((w1 - w0, v1 - v0), dtype=np.float64)
    disc = np.ones_like(cond)
    spd = np.full_like(cond, math.inf)
    blk = base_blocked[w0:w1, v0:v1].copy()
    for e in effects:
        r0, r1, c0, c1 = e.box
        a0, a1, b0, b1 = max(r0, w0), min(r1, w1), max(c0, v0), min(c1, v1)
        if a0 >= a1 or b0 >= b1:
            continue
        m = e.mask[a0 - r0 : a1 - r0, b0 - c0 : b1 - c0]
        sl = (slice(a0 - w0, a1 - w0), slice(b0 - v0, b1 - v0))
        if e.layer == "blocked":
            blk[sl] |= m
        elif e.layer == "cost":
            np.maximum(cond[sl], np.where(m, e.value, 1.0), out=cond[sl])
        elif e.layer == "discount":
            np.minimum(disc[sl], np.where(m, e.value, 1.0), out=disc[sl])
        else:
            np.minimum(spd[sl], np.where(m, e.value, math.inf), out=spd[sl])
    blocked[w0:w1, v0:v1] = blk
    cost[w0:w1, v0:v1] = base_cost[w0:w1, v0:v1] * cond * disc
    speed[w0:w1, v0:v1] = spd


@dataclass
class _CacheEntry:
    layers: CompiledLayers
    valid_until: dt.datetime | None


_CACHE: weakref.WeakKeyDictionary[Store, dict[str, _CacheEntry]] = weakref.WeakKeyDictionary()
_CACHE_LOCK = threading.Lock()


_V = TypeVar("_V")


def _per_store_get(
    table: weakref.WeakKeyDictionary[Store, dict[str, _V]], store: Store, key: str
) -> _V | None:
    with _CACHE_LOCK:
        try:
            return table.get(store, {}).get(key)
        except TypeError:  # a store that cannot be weakly referenced is never cached
            return None


def _per_store_put(
    table: weakref.WeakKeyDictionary[Store, dict[str, _V]], store: Store, key: str, value: _V
) -> None:
    with _CACHE_LOCK:
        try:
            table.setdefault(store, {})[key] = value
        except TypeError:
            return


def _fresh(
    entry: _CacheEntry | None, token: str | None, when: dt.datetime, shape: tuple[int, int]
) -> CompiledLayers | None:
    """The cached layers, if they were compiled on store state ``token`` for a map of ``shape``
    and still hold at ``when``."""
    if (
        entry is not None
        and token is not None
        and entry.layers.state_token == token
        and (entry.valid_until is None or when < entry.valid_until)
        and entry.layers.shape == shape
    ):
        return entry.layers
    return None


class _SiteMap(NamedTuple):
    """The grid map a site (or map) IRI named on one store state (its header cannot change
    without a write, which changes the state token)."""

    state_token: str
    map_iri: str
    shape: tuple[int, int]


_SITE_MAPS: weakref.WeakKeyDictionary[Store, dict[str, _SiteMap]] = weakref.WeakKeyDictionary()


def _utc(now: dt.datetime | None) -> dt.datetime:
    when = now or dt.datetime.now(dt.UTC)
    return when if when.tzinfo is not None else when.replace(tzinfo=dt.UTC)


def compile_layers(
    store: Store,
    gm: GridMap,
    *,
    now: dt.datetime | None = None,
    regions: MapRegions | None = None,
    use_cache: bool = True,
) -> CompiledLayers:
    """Compile the store's knowledge about map ``gm`` (identified by ``gm.iri``) into layers.

    Parameters
    ----------
    store
        The knowledge store.
    gm
        The map: its occupancy and own costs are the base; regions on ``gm.iri`` tie facts to cells.
    now
        The instant facts are evaluated at (default: the current UTC time).
    regions
        Already rasterised regions of the map (loaded when None).
    use_cache
        Reuse / update the cached layers of this store and map.

    Raises
    ------
    StoreError
        When the store fails or holds malformed region data.
    """
    when = _utc(now)
    token = store.state_token() if use_cache else None
    prior = _per_store_get(_CACHE, store, gm.iri) if token is not None else None
    hit = _fresh(prior, token, when, gm.shape)
    if hit is not None:
        return hit
    if regions is None:
        regions = load_regions(store, gm.iri, shape=gm.shape, res=gm.resolution)
    assertions, next_change = _current_assertions(store, gm.iri, when)
    keep_out = [str(r["thing"]) for r in store.select(_query("keep_out_things.rq")).rows]
    # Reading the terrain and hazard numbers may parse the ontology: only when something needs it.
    needs_types = any(
        a.predicate in (_P_TERRAIN, _P_HAZARD) and (a.thing in regions.masks or a.thing == gm.iri)
        for a in assertions
    )
    conditions = condition_types(store) if needs_types else {}
    effects = _effects(assertions, regions, conditions, keep_out, gm.resolution)
    base_blocked = gm.blocked | regions.union(regions.obstacles())
    base_cost = gm.multipliers()
    rows, cols = gm.shape

    if (
        prior is not None
        and prior.layers.shape == gm.shape
        and np.array_equal(prior.layers.base_blocked, base_blocked)
        and np.array_equal(prior.layers.base_cost, base_cost)
    ):
        old = {e.key: e for e in prior.layers.effects}
        new = {e.key: e for e in effects}
        changed = [old[k] for k in old.keys() - new.keys()] + [
            new[k] for k in new.keys() - old.keys()
        ]
        blocked = prior.layers.blocked.copy()
        cost = prior.layers.cost.copy()
        speed = prior.layers.speed_limit.copy()
        touched = np.zeros(gm.shape, dtype=np.bool_)
        for e in changed:
            _apply(e.box, effects, base_blocked, base_cost, blocked, cost, speed)
            r0, r1, c0, c1 = e.box
            touched[r0:r1, c0:c1] = True
        recompiled = int(np.count_nonzero(touched))
        logger.debug(
            "recompiled %d cells of %s (%d effects changed)", recompiled, gm.iri, len(changed)
        )
    else:
        blocked = np.empty(gm.shape, dtype=np.bool_)
        cost = np.empty(gm.shape, dtype=np.float64)
        speed = np.empty(gm.shape, dtype=np.float64)
        _apply((0, rows, 0, cols), effects, base_blocked, base_cost, blocked, cost, speed)
        recompiled = rows * cols
    labels = dict(regions.labels)
    labels.update({c.iri: c.label for c in conditions.values()})
    layers = CompiledLayers(
        map_iri=gm.iri,
        shape=gm.shape,
        resolution=gm.resolution,
        origin=gm.origin,
        base_blocked=base_blocked,
        base_cost=base_cost,
        blocked=blocked,
        cost=cost,
        speed_limit=speed,
        effects=tuple(effects),
        regions=regions,
        state_token=token,
        recompiled_cells=recompiled,
        labels=labels,
    )
    if token is not None:
        _per_store_put(_CACHE, store, gm.iri, _CacheEntry(layers, next_change))
    return layers


def compile_site(
    store: Store, iri: str, *, now: dt.datetime | None = None, use_cache: bool = True
) -> CompiledLayers:
    """Compile the grid map of a site (or a map) held in the store.

    With ``use_cache``, layers cached for the map ``iri`` named on the same store state are
    returned before anything is read (not even the map header or its regions).

    Raises
    ------
    StoreError
        When the store holds no usable ``intero:GridMap`` for ``iri``.
    """
    when = _utc(now)
    token = store.state_token() if use_cache else None
    known = _per_store_get(_SITE_MAPS, store, iri) if token is not None else None
    if known is not None and known.state_token == token:
        hit = _fresh(_per_store_get(_CACHE, store, known.map_iri), token, when, known.shape)
        if hit is not None:
            return hit
    header = map_header(store, iri)
    shape = (header.rows, header.cols)
    regions = load_regions(store, header.iri, shape=shape, res=header.resolution)
    gm = GridMap(
        blocked=np.zeros(shape, dtype=np.bool_),
        resolution=header.resolution,
        origin=header.origin,
        iri=header.iri,
    )
    layers = compile_layers(store, gm, now=when, regions=regions, use_cache=use_cache)
    if token is not None and layers.state_token == token:
        _per_store_put(_SITE_MAPS, store, iri, _SiteMap(token, header.iri, shape))
    return layers


# -- explanations ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class SourceDetails:
    """What an explanation says about a source: its label, category and the text behind it."""

    iri: str
    label: str | None
    category: str | None
    intervention: str | None
    source_text: str | None
    record_id: str | None


def source_details(store: Store, iris: Iterable[str]) -> dict[str, SourceDetails]:
    """Label, fact category (``terrain``, ``hazard``, ...) and rationale text of each source.

    The category is the ``intero:categoryName`` of the fact's class (from the ontology file when
    the store holds no ontology); the text is the ``intero:rationaleText`` of
    the intervention the fact ``prov:wasDerivedFrom``.

    Raises
    ------
    StoreError
        When the store fails.
    """
    out: dict[str, SourceDetails] = {}
    of_class: dict[str, str] | None = None
    for iri in dict.fromkeys(iris):
        label = category = intervention = text = record = None
        for row in store.select(_query("source_details.rq"), {"source": IRI(iri)}).rows:
            lab = row.get("label")
            if isinstance(lab, Literal) and (label is None or lab.lang in (None, "en")):
                label = lab.value
            cat = row.get("category")
            if isinstance(cat, Literal):
                category = cat.value
            elif category is None:
                if of_class is None:
                    of_class = categories(store).of_class
                category = of_class.get(str(row.get("class")))
            inv = row.get("intervention")
            if isinstance(inv, IRI):
                intervention = str(inv)
            txt = row.get("text")
            if isinstance(txt, Literal):
                text = txt.value
            rec = row.get("recordId")
            if isinstance(rec, Literal):
                record = rec.value
        out[iri] = SourceDetails(iri, label, category, intervention, text, record)
    return out


def category_of_predicate(predicate: str) -> str:
    """The fact category of a direct assertion (site data has no Fact class): the
    ``intero:categoryName`` of the property's ``intero:factClass`` in the ontology. Being a
    ``intero:KeepOutZone`` (``rdf:type``) states ``intero:keepOut true``."""
    of_property = categories(None).of_property
    if predicate == RDF.type:
        predicate = _P_KEEPOUT
    return of_property.get(predicate, "other")
