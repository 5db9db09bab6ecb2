"""The task-space hypergraph: zones, tasks and preconditions as hyperedges over the things they
relate (HyperNetX), its lossless round trip to RDF, HIF JSON, and its compilation into tables.

Hyperedges (one per resource):

- a *workspace*, *pathway* or other zone: its regions (cells), the objects located in it and the
  robots whose tasks use it (state: ``state:objects``, ``state:occupant``);
- a *task*: the task's robot, object, from/to/via zones, the tasks it depends on, its
  preconditions (state: ``state:completed``);
- a *precondition*: the states it reads (object and zone, robot that clears, task required) and
  the zone whose entry it gates (state: ``state:holds``).

Robots, site objects and cell regions are nodes. Every triple of a resource is kept: object-valued
triples of a hyperedge are its incidences (``roles`` = the predicates), literals and ``rdf:type``
are properties, and a node's own triples are node properties, so
``hypergraph_triples(build_hypergraph(ts)) == set(ts)``. Properties whose key starts with
``state:`` and incidences marked ``derived`` are computed views and are not written back to RDF.

The planner never calls HyperNetX: :func:`compile_task_space` turns the hypergraph into plain
records and numpy tables (a zone id per cell, the preconditions gating each zone) first.
"""

from __future__ import annotations

__all__ = [
    "EDGE_CLASSES",
    "HIF_NETWORK_TYPE",
    "ObjectInfo",
    "PreconditionInfo",
    "RobotInfo",
    "TaskInfo",
    "TaskSpace",
    "ZoneInfo",
    "build_hypergraph",
    "compile_task_space",
    "from_hif",
    "hypergraph_triples",
    "load_hypergraph",
    "load_task_space",
    "to_hif",
]

import datetime as dt
import logging
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from kg.errors import StoreError
from kg.knowledge import all_assertions, current_assertions
from kg.regions import MapRegions
from kg.store import Store
from kg.terms import IRI, BNode, Literal, Term, Triple
from ontology.namespaces import INTERO, RDF, RDFS

logger = logging.getLogger(__name__)

HIF_NETWORK_TYPE = "undirected"

_ZONE_CLASSES = {
    INTERO.Zone: "zone",
    INTERO.Pathway: "pathway",
    INTERO.Workspace: "workspace",
    INTERO.MaterialDropZone: "zone",
    INTERO.LaydownYard: "zone",
    INTERO.Gate: "zone",
    INTERO.KeepOutZone: "zone",
}
_TASK_CLASSES = {
    INTERO[n]: n
    for n in (
        "Task",
        "DeliverTask",
        "HandoverTask",
        "PickTask",
        "PlaceTask",
        "TransportTask",
        "ClearPathwayTask",
        "NavigateTask",
    )
}
_PRECONDITION_CLASSES = {
    INTERO[n]: n
    for n in (
        "Precondition",
        "WorkspaceFree",
        "ObjectAvailableAt",
        "PathwayClearedBy",
        "TaskCompleted",
    )
}
_ROBOT_CLASSES = {INTERO.Robot, INTERO.DifferentialDriveRobot, INTERO.ArmRobot}
_OBJECT_CLASSES = {INTERO.SiteObject, INTERO.Material}
EDGE_CLASSES: frozenset[str] = (
    frozenset(_ZONE_CLASSES) | frozenset(_TASK_CLASSES) | frozenset(_PRECONDITION_CLASSES)
)

# JSON encoding of terms: an IRI is its string, a blank node "_:id", a literal [lexical, dt, lang].
JsonTerm = str | list[str | None]

_MISC = "misc_properties"  # HyperNetX's column of per-item property dicts


def _enc(term: Term) -> JsonTerm:
    if isinstance(term, Literal):
        return [term.value, term.datatype, term.lang]
    if isinstance(term, BNode):
        return f"_:{term}"
    return str(term)


def _dec(value: Any) -> Term:
    if isinstance(value, list):
        lex, dtype, lang = [*value, None, None][:3]
        return Literal(str(lex), dtype, lang)
    text = str(value)
    if text.startswith("_:"):
        return BNode(text[2:])
    return IRI(text)


def _subject(value: str) -> IRI | BNode:
    term = _dec(value)
    assert not isinstance(term, Literal)
    return term


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


def _kind(types: Iterable[str]) -> str | None:
    """``"zone"``/``"workspace"``/``"pathway"``/``"task"``/``"precondition"`` or None (a node)."""
    found: str | None = None
    for t in types:
        if t in _ZONE_CLASSES:
            k = _ZONE_CLASSES[t]
            found = k if found in (None, "zone") else found
        elif t in _TASK_CLASSES:
            return "task"
        elif t in _PRECONDITION_CLASSES:
            return "precondition"
    return found


def load_hypergraph(
    store: Store,
    *,
    site: str | None = None,
    name: str | None = None,
    now: dt.datetime | None = None,
) -> Any:
    """The task-space hypergraph of everything in ``store`` (all graphs, as a union), or of one
    ``site`` (a site or grid map IRI): then only the zones the site contains or that have a region
    on its map, with their regions (tasks, preconditions, robots and site objects, which the
    vocabulary ties to no site, are all kept).

    Task-sequence facts extracted from rationale count like site data while they are current
    (:mod:`kg.knowledge`'s rule at ``now``, default the current UTC time): a current fact's
    statement (e.g. ``?task intero:hasPrecondition ?pre``) is added; a precondition that only
    facts name and none of them is current any more is left out, with every triple about it.

    Raises
    ------
    StoreError
        When the store cannot answer the query.
    """
    return build_hypergraph(_task_space_triples(store, site=site, now=now), name=name)


def _task_space_triples(store: Store, *, site: str | None, now: dt.datetime | None) -> set[Triple]:
    if site is None:
        triples = set(store.construct(_query("task_space.rq")))
    else:
        triples = set(store.construct(_query("task_space_site.rq"), {"site": IRI(site)}))
    added, withdrawn = _task_facts(store, now or dt.datetime.now(dt.UTC))
    triples |= added
    # only preconditions are withdrawn (a stale "dependsOn" fact must not drop the task it names)
    withdrawn = {
        str(t.subject)
        for t in triples
        if str(t.subject) in withdrawn
        and t.predicate == RDF.type
        and str(t.object) in _PRECONDITION_CLASSES
    }
    if withdrawn:
        triples = {
            t for t in triples if str(t.subject) not in withdrawn and str(t.object) not in withdrawn
        }
    logger.debug("task space: %d triples (%d from facts)", len(triples), len(added))
    return triples


def load_task_space(
    store: Store,
    *,
    site: str | None = None,
    regions: MapRegions | None = None,
    now: dt.datetime | None = None,
) -> TaskSpace:
    """``compile_task_space(load_hypergraph(store, site=site, now=now), regions)``, compiled from
    the same records without building the HyperNetX object (nor importing HyperNetX: seconds).

    Raises
    ------
    StoreError
        When the store cannot answer the query, or a number in the data is not a number.
    """
    edges, nodes, inc = _incidence_records(_task_space_triples(store, site=site, now=now))
    return _compile(edges, nodes, [(e, n, p) for (e, n), p in inc.items()], regions)


def _task_facts(store: Store, now: dt.datetime) -> tuple[set[Triple], set[str]]:
    """Statements of current task-sequence facts (by :mod:`kg.knowledge`'s rule), and the objects
    (preconditions) that facts name but no current fact does."""
    facts = [a for a in all_assertions(store, facts_only=True) if a.category == "task_sequence"]
    current = current_assertions(store, now, assertions=facts).assertions
    added: set[Triple] = set()
    current_objects: set[str] = set()
    for a in current:
        current_objects.add(str(a.obj))
        if a.subject is not None:
            added.add(Triple(IRI(a.subject), IRI(a.predicate), a.obj))
    named = {str(a.obj) for a in facts}
    return added, named - current_objects


def _incidence_records(
    triples: Iterable[Triple],
) -> tuple[
    dict[str, dict[str, Any]], dict[str, dict[str, Any]], dict[tuple[str, str], dict[str, Any]]
]:
    """The hypergraph's content as plain records: hyperedge and node properties, incidences."""
    by_subject: dict[str, list[Triple]] = {}
    for t in dict.fromkeys(triples):
        by_subject.setdefault(str(_enc(t.subject)), []).append(t)
    kinds: dict[str, str | None] = {
        s: _kind(str(t.object) for t in ts if t.predicate == RDF.type and isinstance(t.object, IRI))
        for s, ts in by_subject.items()
    }
    edges = {s for s, k in kinds.items() if k is not None}
    inc: dict[tuple[str, str], dict[str, Any]] = {}
    edge_props: dict[str, dict[str, Any]] = {}
    node_props: dict[str, dict[str, Any]] = {}

    def incidence(edge: str, node: str, role: str, *, derived: bool) -> None:
        entry = inc.setdefault((edge, node), {"roles": [], "derived_roles": []})
        key = "derived_roles" if derived else "roles"
        if role not in entry[key]:
            entry[key].append(role)

    for s, ts in by_subject.items():
        types = sorted(str(t.object) for t in ts if t.predicate == RDF.type)
        literals = sorted(
            ([str(t.predicate), *_enc(t.object)] for t in ts if isinstance(t.object, Literal)),
            key=lambda x: tuple("" if v is None else str(v) for v in x),
        )
        links = sorted(
            [str(t.predicate), _enc(t.object)]
            for t in ts
            if not isinstance(t.object, Literal) and t.predicate != RDF.type
        )
        label = next(
            (
                t.object.value
                for t in ts
                if t.predicate == RDFS.label and isinstance(t.object, Literal)
            ),
            None,
        )
        props: dict[str, Any] = {"types": types, "literals": literals, "label": label}
        if s in edges:
            props["kind"] = kinds[s]
            for p, o in links:
                incidence(s, str(o), str(p), derived=False)
            edge_props[s] = props
        else:
            props["links"] = links
            node_props[s] = props
            # a node's links to hyperedges also make it a member of them (inverse role, derived)
            for p, o in links:
                if str(o) in edges:
                    incidence(str(o), s, f"^{p}", derived=True)
    _derive_state(by_subject, kinds, edge_props, incidence)
    return edge_props, node_props, inc


def build_hypergraph(triples: Iterable[Triple], *, name: str | None = None) -> Any:
    """A ``hypernetx.Hypergraph`` holding ``triples`` (see the module docstring for the layout).

    Raises
    ------
    StoreError
        When HyperNetX rejects the data (wrapped once here).
    """
    import hypernetx as hnx
    import pandas as pd  # type: ignore[import-untyped]

    edge_props, node_props, inc = _incidence_records(triples)
    if not inc:
        # HyperNetX needs at least one incidence: resources that relate to nothing are kept aside
        empty = hnx.Hypergraph(name=name)
        empty.__dict__["_intero_isolated"] = {**edge_props, **node_props}
        return empty
    # one constructor call with every property in its misc column: setting them one at a time
    # (PropertyStore.set_property, a pandas .loc write each) took 28 s for 13k regions
    frame = pd.DataFrame(
        {
            "edges": [e for e, _ in inc],
            "nodes": [n for _, n in inc],
            _MISC: list(inc.values()),
        }
    )
    members = set(frame["edges"]), set(frame["nodes"])
    edge_frame = pd.DataFrame({"uid": list(edge_props), _MISC: list(edge_props.values())})
    node_frame = pd.DataFrame({"uid": list(node_props), _MISC: list(node_props.values())})
    try:
        hg = hnx.Hypergraph(
            frame,
            edge_col="edges",
            node_col="nodes",
            misc_cell_properties_col=_MISC,
            # HyperNetX 2.4 reads edge and node frames with this column name (not the
            # misc_edge/node_properties_col it documents)
            misc_properties_col=_MISC,
            edge_properties=edge_frame[edge_frame["uid"].isin(members[0])],
            node_properties=node_frame[node_frame["uid"].isin(members[1])],
            name=name,
        )
    except Exception as exc:  # HyperNetX raises many kinds on bad input
        raise StoreError(f"cannot build the task-space hypergraph: {exc}") from exc
    # resources that relate to nothing still have to survive the round trip
    lonely = {s: p for s, p in edge_props.items() if s not in members[0]}
    lonely.update({s: p for s, p in node_props.items() if s not in members[1]})
    hg.__dict__["_intero_isolated"] = lonely
    return hg


def _derive_state(
    by_subject: dict[str, list[Triple]],
    kinds: dict[str, str | None],
    edge_props: dict[str, dict[str, Any]],
    incidence: Any,
) -> None:
    """Initial task-space state: objects in zones, robots using zones, nothing completed yet."""
    for s, ts in by_subject.items():
        kind = kinds.get(s)
        if kind is None:
            for t in ts:
                if t.predicate == INTERO.locatedIn and str(t.object) in edge_props:
                    objs = edge_props[str(t.object)].setdefault("state:objects", [])
                    objs.append(s)
        elif kind == "task":
            robots = [str(t.object) for t in ts if t.predicate == INTERO.assignedTo]
            zones = [
                str(t.object)
                for t in ts
                if t.predicate in (INTERO.fromZone, INTERO.toZone, INTERO.viaZone)
            ]
            for z in zones:
                if z in edge_props:
                    for r in robots:
                        incidence(z, r, "state:usedBy", derived=True)
            edge_props[s]["state:completed"] = False
        elif kind == "precondition":
            edge_props[s]["state:holds"] = None
        elif kind == "pathway":
            edge_props[s]["state:occupant"] = None


def _props(view: Any, uid: Any) -> dict[str, Any]:
    try:
        raw = view.property_store.get_properties(uid)
    except (KeyError, AttributeError):
        return {}
    out = dict(raw)
    misc = out.pop("misc_properties", None)
    if isinstance(misc, dict):
        out.update(misc)
    return out


def _all_props(view: Any) -> dict[Any, dict[str, Any]]:
    """Every item's properties as :func:`_props` gives them, read in one pass over the table
    (``get_properties`` per item costs a pandas row lookup each: 3 s for 26k items)."""
    table = view.property_store.properties
    columns = [str(c) for c in table.columns]
    out: dict[Any, dict[str, Any]] = {}
    for uid, *values in table.itertuples(name=None):
        props = dict(zip(columns, values, strict=True))
        misc = props.pop(_MISC, None)
        if isinstance(misc, dict):
            props.update(misc)
        out[uid] = props
    return out


def _records(
    hg: Any,
) -> tuple[
    dict[str, dict[str, Any]], dict[str, dict[str, Any]], list[tuple[str, str, dict[str, Any]]]
]:
    edges: dict[str, dict[str, Any]] = {}
    nodes: dict[str, dict[str, Any]] = {}
    incs: list[tuple[str, str, dict[str, Any]]] = []
    if len(hg.edges) == 0:
        for uid, props in hg.__dict__.get("_intero_isolated", {}).items():
            (edges if "kind" in props else nodes)[uid] = props
        return edges, nodes, incs
    edge_table, node_table = _all_props(hg.edges), _all_props(hg.nodes)
    for e in hg.edges:
        got = edge_table.get(e)
        edges[str(e)] = got if got is not None else _props(hg.edges, e)
    for n in hg.nodes:
        got = node_table.get(n)
        nodes[str(n)] = got if got is not None else _props(hg.nodes, n)
    for (e, n), props in _all_props(hg.incidences).items():
        incs.append((str(e), str(n), props))
    for uid, props in hg.__dict__.get("_intero_isolated", {}).items():
        (edges if "kind" in props else nodes)[uid] = props
    return edges, nodes, incs


def hypergraph_triples(hg: Any) -> set[Triple]:
    """The RDF triples a hypergraph holds (derived state is left out)."""
    edges, nodes, incs = _records(hg)
    return _triples_of(edges, nodes, incs)


def _triples_of(
    edges: dict[str, dict[str, Any]],
    nodes: dict[str, dict[str, Any]],
    incs: list[tuple[str, str, dict[str, Any]]],
) -> set[Triple]:
    out: set[Triple] = set()
    for uid, props in [*edges.items(), *nodes.items()]:
        if "types" not in props:
            continue  # a node with no triples of its own (an object of someone else's triple)
        s = _subject(uid)
        for t in props.get("types") or []:
            out.add(Triple(s, IRI(RDF.type), _dec(t)))
        for p, lex, dtype, lang in props.get("literals") or []:
            out.add(Triple(s, IRI(p), Literal(lex, dtype, lang)))
        for p, o in props.get("links") or []:
            out.add(Triple(s, IRI(p), _dec(o)))
    for e, n, props in incs:
        for role in props.get("roles") or []:
            out.add(Triple(_subject(e), IRI(role), _dec(n)))
    return out


def to_hif(hg: Any, *, metadata: dict[str, Any] | None = None) -> dict[str, Any]:
    """The hypergraph in the Hypergraph Interchange Format (HIF 0.1) as a JSON-ready dict.

    HyperNetX's own ``to_hif`` downloads the schema from the network; this writes the same shape
    (``network-type``, ``metadata``, ``nodes``, ``edges``, ``incidences`` with ``attrs``) offline.
    """
    edges, nodes, incs = _records(hg)

    def clean(props: dict[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in props.items() if k not in ("weight", "_level") and v is not None}

    return {
        "network-type": HIF_NETWORK_TYPE,
        "metadata": {"name": getattr(hg, "name", None) or "task-space", **(metadata or {})},
        "nodes": [{"node": n, "attrs": clean(p)} for n, p in sorted(nodes.items())],
        "edges": [{"edge": e, "attrs": clean(p)} for e, p in sorted(edges.items())],
        "incidences": [
            {"edge": e, "node": n, "attrs": clean(p)}
            for e, n, p in sorted(incs, key=lambda x: x[:2])
        ],
    }


def from_hif(data: dict[str, Any]) -> Any:
    """A hypergraph from :func:`to_hif` output (or any HIF whose attrs follow this layout).

    Raises
    ------
    StoreError
        When ``data`` is not HIF (names the missing key).
    """
    try:
        edges = {str(e["edge"]): dict(e.get("attrs") or {}) for e in data["edges"]}
        nodes = {str(n["node"]): dict(n.get("attrs") or {}) for n in data["nodes"]}
        incs = [
            (str(i["edge"]), str(i["node"]), dict(i.get("attrs") or {})) for i in data["incidences"]
        ]
    except (KeyError, TypeError) as exc:
        raise StoreError(f"not a HIF hypergraph: missing {exc}") from exc
    name = (data.get("metadata") or {}).get("name")
    return build_hypergraph(_triples_of(edges, nodes, incs), name=name)


# -- compilation into tables -----------------------------------------------------------------------


@dataclass(frozen=True)
class ZoneInfo:
    iri: str
    kind: str  # "zone" | "workspace" | "pathway"
    label: str


@dataclass(frozen=True)
class PreconditionInfo:
    iri: str
    kind: str  # WorkspaceFree | ObjectAvailableAt | PathwayClearedBy | TaskCompleted | Precondition
    label: str
    gates: tuple[str, ...] = ()
    applies_to: tuple[str, ...] = ()
    cleared_by: tuple[str, ...] = ()
    requires_object: tuple[str, ...] = ()
    at_zone: tuple[str, ...] = ()
    requires_task: tuple[str, ...] = ()


@dataclass(frozen=True)
class TaskInfo:
    iri: str
    kind: str
    label: str
    assigned_to: tuple[str, ...] = ()
    handles: tuple[str, ...] = ()
    from_zone: str | None = None
    to_zone: str | None = None
    via_zones: tuple[str, ...] = ()
    depends_on: tuple[str, ...] = ()
    recipient: tuple[str, ...] = ()
    preconditions: tuple[str, ...] = ()
    in_reverse: bool = False


@dataclass(frozen=True)
class RobotInfo:
    iri: str
    robot_id: str
    label: str
    is_arm: bool
    max_speed: float | None = None
    radius_m: float | None = None
    start: tuple[int, int] | None = None
    home_zone: str | None = None


@dataclass(frozen=True)
class ObjectInfo:
    iri: str
    label: str
    located_in: tuple[str, ...] = ()


@dataclass
class TaskSpace:
    """The hypergraph compiled for search: records plus numpy tables.

    Attributes
    ----------
    zone_ids
        ``[rows, cols]`` int32: index+1 into ``zone_order`` of the zone a cell is in (0 = none; the
        later zone wins where zones overlap — ``zone_masks`` keeps every zone's own cells).
    zone_masks
        ``[n_zones, rows, cols]`` booleans, in ``zone_order``.
    gate_table
        ``[n_zones, n_preconditions]`` booleans: precondition ``j`` gates entry into zone ``i``.
    """

    zones: dict[str, ZoneInfo] = field(default_factory=dict)
    preconditions: dict[str, PreconditionInfo] = field(default_factory=dict)
    tasks: dict[str, TaskInfo] = field(default_factory=dict)
    robots: dict[str, RobotInfo] = field(default_factory=dict)
    objects: dict[str, ObjectInfo] = field(default_factory=dict)
    zone_order: list[str] = field(default_factory=list)
    precondition_order: list[str] = field(default_factory=list)
    zone_ids: npt.NDArray[np.int32] = field(default_factory=lambda: np.zeros((0, 0), np.int32))
    zone_masks: npt.NDArray[np.bool_] = field(default_factory=lambda: np.zeros((0, 0, 0), np.bool_))
    gate_table: npt.NDArray[np.bool_] = field(default_factory=lambda: np.zeros((0, 0), np.bool_))

    def gates_of(self, zone: str) -> list[PreconditionInfo]:
        """The preconditions gating entry into ``zone``."""
        if zone not in self.zone_order:
            return []
        row = self.gate_table[self.zone_order.index(zone)]
        return [self.preconditions[self.precondition_order[j]] for j in np.nonzero(row)[0]]

    def zone_mask(self, zone: str) -> npt.NDArray[np.bool_]:
        """The cells of ``zone`` (all False when it has none on the map)."""
        if zone not in self.zone_order:
            return np.zeros(self.zone_ids.shape, dtype=np.bool_)
        mask: npt.NDArray[np.bool_] = self.zone_masks[self.zone_order.index(zone)]
        return mask

    def label(self, iri: str) -> str:
        for table in (self.zones, self.preconditions, self.tasks, self.robots, self.objects):
            rec = table.get(iri)
            if rec is not None:
                return str(rec.label)
        return iri.rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def _values(pred: str, links: dict[str, list[str]]) -> tuple[str, ...]:
    return tuple(sorted(links.get(pred, [])))


def _literal(props: dict[str, Any], pred: str) -> Literal | None:
    for p, lex, dtype, lang in props.get("literals") or []:
        if p == pred:
            return Literal(lex, dtype, lang)
    return None


def _number(props: dict[str, Any], pred: str, uid: str) -> float | None:
    lit = _literal(props, pred)
    if lit is None:
        return None
    try:
        return float(lit.value)
    except ValueError as exc:
        raise StoreError(f"{uid}: {pred} is not a number: {lit.value!r}") from exc


def compile_task_space(hg: Any, regions: MapRegions | None = None) -> TaskSpace:
    """Records and tables for the planner, from the hypergraph (and the map's region masks).

    Raises
    ------
    StoreError
        When a number in the data is not a number.
    """
    return _compile(*_records(hg), regions)


def _compile(
    edges: dict[str, dict[str, Any]],
    nodes: dict[str, dict[str, Any]],
    incs: list[tuple[str, str, dict[str, Any]]],
    regions: MapRegions | None,
) -> TaskSpace:
    links: dict[str, dict[str, list[str]]] = {}
    for e, n, props in incs:
        for role in props.get("roles") or []:
            links.setdefault(e, {}).setdefault(role, []).append(n)
    for n, props in nodes.items():
        for p, o in props.get("links") or []:
            links.setdefault(n, {}).setdefault(p, []).append(str(o))
    ts = TaskSpace()

    def label(uid: str, props: dict[str, Any]) -> str:
        return str(props.get("label") or uid.rsplit("#", 1)[-1].rsplit("/", 1)[-1])

    for uid, props in edges.items():
        lk = links.get(uid, {})
        kind = props.get("kind")
        types = props.get("types") or []
        if kind in ("zone", "workspace", "pathway"):
            ts.zones[uid] = ZoneInfo(uid, str(kind), label(uid, props))
        elif kind == "task":
            sub = next(
                (_TASK_CLASSES[t] for t in types if t in _TASK_CLASSES and t != INTERO.Task), "Task"
            )
            rev = _literal(props, INTERO.inReverse)
            ts.tasks[uid] = TaskInfo(
                uid,
                sub,
                label(uid, props),
                assigned_to=_values(INTERO.assignedTo, lk),
                handles=_values(INTERO.handles, lk),
                from_zone=next(iter(_values(INTERO.fromZone, lk)), None),
                to_zone=next(iter(_values(INTERO.toZone, lk)), None),
                via_zones=_values(INTERO.viaZone, lk),
                depends_on=_values(INTERO.dependsOn, lk),
                recipient=_values(INTERO.recipient, lk),
                preconditions=_values(INTERO.hasPrecondition, lk),
                in_reverse=rev is not None and rev.value in ("true", "1"),
            )
        elif kind == "precondition":
            sub = next(
                (
                    _PRECONDITION_CLASSES[t]
                    for t in types
                    if t in _PRECONDITION_CLASSES and t != INTERO.Precondition
                ),
                "Precondition",
            )
            ts.preconditions[uid] = PreconditionInfo(
                uid,
                sub,
                label(uid, props),
                gates=_values(INTERO.gates, lk),
                applies_to=_values(INTERO.appliesTo, lk),
                cleared_by=_values(INTERO.clearedBy, lk),
                requires_object=_values(INTERO.requiresObject, lk),
                at_zone=_values(INTERO.atZone, lk),
                requires_task=_values(INTERO.requiresTask, lk),
            )
    for uid, props in nodes.items():
        types = set(props.get("types") or [])
        lk = links.get(uid, {})
        if types & _ROBOT_CLASSES:
            rid = _literal(props, INTERO.robotId)
            row = _number(props, INTERO.startRow, uid)
            col = _number(props, INTERO.startCol, uid)
            ts.robots[uid] = RobotInfo(
                uid,
                rid.value if rid is not None else label(uid, props),
                label(uid, props),
                is_arm=INTERO.ArmRobot in types,
                max_speed=_number(props, INTERO.maxSpeed, uid),
                radius_m=_number(props, INTERO.footprintRadius, uid),
                start=(int(row), int(col)) if row is not None and col is not None else None,
                home_zone=next(iter(_values(INTERO.homeZone, lk)), None),
            )
        if types & _OBJECT_CLASSES:
            ts.objects[uid] = ObjectInfo(
                uid, label(uid, props), located_in=_values(INTERO.locatedIn, lk)
            )
    ts.zone_order = sorted(ts.zones)
    ts.precondition_order = sorted(ts.preconditions)
    gate = np.zeros((len(ts.zone_order), len(ts.precondition_order)), dtype=np.bool_)
    for j, p in enumerate(ts.precondition_order):
        for z in ts.preconditions[p].gates:
            if z in ts.zones:
                gate[ts.zone_order.index(z), j] = True
    ts.gate_table = gate
    if regions is not None:
        ts.zone_ids, _ = regions.region_ids(ts.zone_order)
        # region_ids skips zones without cells; index by zone_order instead
        ts.zone_ids = np.zeros(regions.shape, dtype=np.int32)
        masks = np.zeros((len(ts.zone_order), *regions.shape), dtype=np.bool_)
        for k, z in enumerate(ts.zone_order):
            masks[k] = regions.mask(z)
            ts.zone_ids[masks[k]] = k + 1
        ts.zone_masks = masks
    return ts
