"""Dissonance events, proximity alerts and interventions of a control run, in the store.

Everything goes to the named graph ``GRAPH_EVENTS`` through :meth:`kg.Store.insert` (no SPARQL
text is built). The shape, with ``<run>`` = ``https://w3id.org/intero/run/<run_id>``::

    <run> a intero:ControlRun, prov:Activity ; prov:startedAtTime "..."^^xsd:dateTime ;
          prov:wasInformedBy <run/intervention/0> .
    <run/intervention/0> a intero:Intervention, prov:Activity ; intero:robot <robot> ;
          prov:startedAtTime ... ; prov:endedAtTime ... ; intero:humanIncrement -0.4 ;
          intero:robotVelocity 0.8 ; intero:rationaleText "..." ; intero:recordId "..." ;
          prov:wasAssociatedWith <run/author/0> ; prov:atLocation <run/intervention/0/region> .
    <run/dissonance/0> a intero:DissonanceEvent ; intero:robot <robot> ;
          prov:wasGeneratedBy <run> ; prov:wasInfluencedBy <run/intervention/0> ;
          prov:atLocation <run/dissonance/0/region> ;
          time:hasBeginning [a time:Instant ; time:inXSDDateTimeStamp "..."^^xsd:dateTimeStamp] ;
          time:hasEnd [...] ; intero:peakDissonance 0.4 ; intero:meanDissonance 0.3 ;
          intero:duration 5.0 .
    <run/alert/0> a intero:ProximityAlert ; intero:robot <a>, <b> ; intero:minDistance 0.7 ;
          intero:distanceThreshold 1.0 ; intero:duration 2.1 ; time:hasBeginning ... .
    <.../region> a intero:CellRegion ; intero:onMap <map> ;
          intero:rowMin 3 ; intero:rowMax 4 ; intero:colMin 7 ; intero:colMax 9 .

An ``intero:Intervention`` is written for every human input that carried text (its
``intero:rationaleText``, which ``ontology/shapes.ttl`` requires of every intervention), so that the
rationale step can extract facts from it; a dissonance event is informed by at most one of them.
Robots are found by ``intero:robotId``; a robot the store does not know is added to the events
graph as ``https://w3id.org/intero/robot/<id>`` with its id.
"""

from __future__ import annotations

__all__ = [
    "EVENT_BASE",
    "AlertRecord",
    "CellBox",
    "CollisionRecord",
    "DissonanceRecord",
    "InterventionRecord",
    "StoredAlert",
    "StoredDissonanceEvent",
    "StoredIntervention",
    "WrittenEvents",
    "control_event_quads",
    "dissonance_events",
    "interventions",
    "proximity_alerts",
    "robot_iris",
    "write_control_events",
]

import datetime as dt
import logging
import re
import urllib.parse
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

from kg.store import Store
from kg.terms import IRI, Literal, Quad, Term, literal
from ontology.errors import InputError
from ontology.namespaces import GRAPH_EVENTS, INTERO, PROV, RDF, RDFS, TIME, XSD, Namespace

logger = logging.getLogger(__name__)

EVENT_BASE = Namespace("https://w3id.org/intero/run/")
ROBOT_BASE = Namespace("https://w3id.org/intero/robot/")
_RUN_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$")


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


@dataclass(frozen=True, slots=True)
class CellBox:
    """An inclusive rectangle of cells (``intero:rowMin .. intero:colMax``)."""

    row_min: int
    row_max: int
    col_min: int
    col_max: int

    @classmethod
    def around(cls, cells: Iterable[tuple[int, int]]) -> CellBox | None:
        """The smallest box holding ``cells`` (``None`` for no cells)."""
        cl = list(cells)
        if not cl:
            return None
        rows = [r for r, _ in cl]
        cols = [c for _, c in cl]
        return cls(min(rows), max(rows), min(cols), max(cols))


@dataclass(frozen=True, slots=True)
class InterventionRecord:
    """A human input with its rationale ``text`` (non-empty), to write as an intervention.

    ``key`` identifies it within the run (dissonance records refer to it).
    """

    key: str
    robot: str
    started_at: dt.datetime
    duration_s: float
    increment_mps: float
    text: str
    robot_velocity_mps: float | None = None
    author: str | None = None
    record_id: str | None = None
    region: CellBox | None = None


@dataclass(frozen=True, slots=True)
class DissonanceRecord:
    """A dissonance event to write; ``intervention``: key of the intervention behind it."""

    robot: str
    start: dt.datetime
    end: dt.datetime
    peak: float
    mean: float
    duration_s: float
    region: CellBox | None = None
    intervention: str | None = None


@dataclass(frozen=True, slots=True)
class AlertRecord:
    """A proximity alert to write."""

    robots: tuple[str, str]
    start: dt.datetime
    end: dt.datetime
    min_distance_m: float
    threshold_m: float
    duration_s: float
    region: CellBox | None = None


@dataclass(frozen=True)
class CollisionRecord:
    """A collision to write: ``robots`` (one robot on a blocked cell, two robots overlapping,
    or a robot and ``arm:ID`` / ``obstacle`` in contact), the stretch of time, the overlap."""

    robots: tuple[str, ...]
    kind: str
    start: dt.datetime
    end: dt.datetime
    overlap_m: float
    region: CellBox | None = None


@dataclass(frozen=True)
class WrittenEvents:
    """IRIs written by :func:`write_control_events`."""

    run: str
    interventions: dict[str, str] = field(default_factory=dict)
    dissonance: list[str] = field(default_factory=list)
    alerts: list[str] = field(default_factory=list)
    collisions: list[str] = field(default_factory=list)
    triples: int = 0


def robot_iris(store: Store, ids: Iterable[str]) -> dict[str, str]:
    """IRIs of the robots with these ``intero:robotId`` values (missing ids are left out).

    Raises
    ------
    StoreError
        When the store cannot be queried.
    """
    wanted = set(ids)
    out: dict[str, str] = {}
    for row in store.select(_query("robot_iris.rq")).rows:
        rid, robot = row.get("id"), row.get("robot")
        if isinstance(rid, Literal) and rid.value in wanted and rid.value not in out:
            out[rid.value] = str(robot)
    return out


def _stamp(value: dt.datetime, what: str) -> Literal:
    if value.tzinfo is None:
        raise InputError(f"{what} has no time zone: {value.isoformat()}", source=what)
    return Literal(value.isoformat(), XSD.dateTimeStamp)


def _when(value: dt.datetime, what: str) -> Literal:
    """An ``xsd:dateTime`` (PROV's range for ``prov:startedAtTime`` / ``prov:endedAtTime``)."""
    if value.tzinfo is None:
        raise InputError(f"{what} has no time zone: {value.isoformat()}", source=what)
    return literal(value)


def _number(value: float, what: str) -> Literal:
    try:
        return literal(float(value))
    except ValueError as exc:
        raise InputError(f"{what} is not a finite number: {value!r}", source=what) from exc


class _Writer:
    def __init__(self, graph: str, map_iri: str | None) -> None:
        self.graph = IRI(graph)
        self.map_iri = map_iri
        self.quads: list[Quad] = []

    def add(self, s: str, p: str, o: Term) -> None:
        self.quads.append(Quad(IRI(s), IRI(p), o, self.graph))

    def interval(self, subject: str, start: dt.datetime, end: dt.datetime) -> None:
        begin, finish = f"{subject}/start", f"{subject}/end"
        self.add(subject, TIME.hasBeginning, IRI(begin))
        self.add(subject, TIME.hasEnd, IRI(finish))
        for node, when in ((begin, start), (finish, end)):
            self.add(node, RDF.type, IRI(TIME.Instant))
            self.add(node, TIME.inXSDDateTimeStamp, _stamp(when, "time"))

    def region(self, subject: str, box: CellBox | None) -> None:
        if box is None:
            return
        node = f"{subject}/region"
        self.add(subject, PROV.atLocation, IRI(node))
        self.add(node, RDF.type, IRI(INTERO.CellRegion))
        if self.map_iri:
            self.add(node, INTERO.onMap, IRI(self.map_iri))
        for prop, value in (
            (INTERO.rowMin, box.row_min),
            (INTERO.rowMax, box.row_max),
            (INTERO.colMin, box.col_min),
            (INTERO.colMax, box.col_max),
        ):
            self.add(node, prop, literal(int(value)))


def write_control_events(
    store: Store,
    *,
    run_id: str,
    started_at: dt.datetime,
    interventions: Sequence[InterventionRecord] = (),
    dissonance: Sequence[DissonanceRecord] = (),
    alerts: Sequence[AlertRecord] = (),
    collisions: Sequence[CollisionRecord] = (),
    map_iri: str | None = None,
    label: str | None = None,
    graph: str = GRAPH_EVENTS,
) -> WrittenEvents:
    """Write one control run's interventions, dissonance events and alerts in one insert.

    Robots are looked up in ``store`` by ``intero:robotId``; the quads are those of
    :func:`control_event_quads`.

    Raises
    ------
    InputError
        As :func:`control_event_quads` (nothing is written then).
    StoreError
        When the store refuses the insert (nothing is written then).
    """
    ids = {i.robot for i in interventions} | {d.robot for d in dissonance}
    ids |= {r for a in alerts for r in a.robots}
    ids |= {r for c in collisions for r in c.robots}
    quads, written = control_event_quads(
        run_id=run_id,
        started_at=started_at,
        robots=robot_iris(store, ids),
        interventions=interventions,
        dissonance=dissonance,
        alerts=alerts,
        collisions=collisions,
        map_iri=map_iri,
        label=label,
        graph=graph,
    )
    added = store.insert(quads)
    logger.info(
        "run %s: %d interventions, %d dissonance events, %d alerts (%d new triples)",
        written.run,
        len(interventions),
        len(dissonance),
        len(alerts),
        added,
    )
    return WrittenEvents(
        run=written.run,
        interventions=written.interventions,
        dissonance=written.dissonance,
        alerts=written.alerts,
        collisions=written.collisions,
        triples=added,
    )


def control_event_quads(
    *,
    run_id: str,
    started_at: dt.datetime,
    robots: Mapping[str, str],
    interventions: Sequence[InterventionRecord] = (),
    dissonance: Sequence[DissonanceRecord] = (),
    alerts: Sequence[AlertRecord] = (),
    collisions: Sequence[CollisionRecord] = (),
    map_iri: str | None = None,
    label: str | None = None,
    graph: str = GRAPH_EVENTS,
) -> tuple[list[Quad], WrittenEvents]:
    """The quads describing one control run, and the IRIs they use (``triples`` left 0).

    Parameters
    ----------
    run_id
        Identifier of the run (letters, digits, ``_ . -``); the run's IRI is
        ``EVENT_BASE + run_id``. The same run gives the same quads (writing it twice adds nothing).
    started_at
        Wall-clock time of the run's start (timezone-aware).
    robots
        Robot id -> IRI of the robots the store knows; other ids are minted under
        ``https://w3id.org/intero/robot/`` (typed ``intero:Robot`` with their id).
    map_iri
        The grid map the regions' cells refer to, when known.

    Raises
    ------
    InputError
        For a malformed run id, a naive datetime, a non-finite number, an intervention without
        text, or a dissonance event naming an intervention key that is not given.
    """
    if not _RUN_ID.match(run_id):
        raise InputError(
            f"run id {run_id!r} must be 1-128 letters, digits, '_', '.' or '-'", source="run_id"
        )
    run = f"{EVENT_BASE}{run_id}"
    w = _Writer(graph, map_iri)
    ids = {i.robot for i in interventions} | {d.robot for d in dissonance}
    ids |= {r for a in alerts for r in a.robots}
    ids |= {r for c in collisions for r in c.robots if ":" not in r and r != "obstacle"}
    robots = dict(robots)
    for rid in sorted(ids - set(robots)):
        node = f"{ROBOT_BASE}{urllib.parse.quote(rid, safe='')}"
        robots[rid] = node
        w.add(node, RDF.type, IRI(INTERO.Robot))
        w.add(node, INTERO.robotId, literal(rid))

    w.add(run, RDF.type, IRI(INTERO.ControlRun))
    w.add(run, RDF.type, IRI(PROV.Activity))
    w.add(run, PROV.startedAtTime, _when(started_at, "started_at"))
    if label:
        w.add(run, RDFS.label, literal(label))

    written = WrittenEvents(run=run)
    for n, iv in enumerate(interventions):
        node = f"{run}/intervention/{n}"
        written.interventions[iv.key] = node
        w.add(run, PROV.wasInformedBy, IRI(node))
        w.add(node, RDF.type, IRI(INTERO.Intervention))
        w.add(node, RDF.type, IRI(PROV.Activity))
        w.add(node, INTERO.robot, IRI(robots[iv.robot]))
        w.add(node, PROV.startedAtTime, _when(iv.started_at, "intervention start"))
        ended = iv.started_at + dt.timedelta(seconds=iv.duration_s)
        w.add(node, PROV.endedAtTime, _when(ended, "intervention end"))
        w.add(node, INTERO.humanIncrement, _number(iv.increment_mps, "humanIncrement"))
        if iv.robot_velocity_mps is not None:
            w.add(node, INTERO.robotVelocity, _number(iv.robot_velocity_mps, "robotVelocity"))
        if not iv.text or not iv.text.strip():
            raise InputError(f"intervention {iv.key!r} has no rationale text", source="text")
        w.add(node, INTERO.rationaleText, literal(iv.text))
        w.add(node, INTERO.recordId, literal(iv.record_id or f"{run_id}-input-{n}"))
        if iv.author:
            person = f"{run}/author/{n}"
            w.add(node, PROV.wasAssociatedWith, IRI(person))
            w.add(person, RDF.type, IRI(PROV.Person))
            w.add(person, RDFS.label, literal(iv.author))
        w.region(node, iv.region)
    for n, ev in enumerate(dissonance):
        node = f"{run}/dissonance/{n}"
        written.dissonance.append(node)
        w.add(node, RDF.type, IRI(INTERO.DissonanceEvent))
        w.add(node, INTERO.robot, IRI(robots[ev.robot]))
        w.add(node, PROV.wasGeneratedBy, IRI(run))
        if ev.intervention is not None:
            if ev.intervention not in written.interventions:
                raise InputError(
                    f"dissonance event {n} names unknown intervention {ev.intervention!r}"
                )
            # An event is an entity: PROV-O's entity-to-activity link is wasInfluencedBy.
            w.add(node, PROV.wasInfluencedBy, IRI(written.interventions[ev.intervention]))
        w.interval(node, ev.start, ev.end)
        w.add(node, INTERO.peakDissonance, _number(ev.peak, "peakDissonance"))
        w.add(node, INTERO.meanDissonance, _number(ev.mean, "meanDissonance"))
        w.add(node, INTERO.duration, _number(ev.duration_s, "duration"))
        w.region(node, ev.region)
    for n, al in enumerate(alerts):
        node = f"{run}/alert/{n}"
        written.alerts.append(node)
        w.add(node, RDF.type, IRI(INTERO.ProximityAlert))
        for rid in al.robots:
            w.add(node, INTERO.robot, IRI(robots[rid]))
        w.add(node, PROV.wasGeneratedBy, IRI(run))
        w.interval(node, al.start, al.end)
        w.add(node, INTERO.minDistance, _number(al.min_distance_m, "minDistance"))
        w.add(node, INTERO.distanceThreshold, _number(al.threshold_m, "distanceThreshold"))
        w.add(node, INTERO.duration, _number(al.duration_s, "duration"))
        w.region(node, al.region)
    for n, co in enumerate(collisions):
        node = f"{run}/collision/{n}"
        written.collisions.append(node)
        w.add(node, RDF.type, IRI(INTERO.Collision))
        for rid in co.robots:
            if rid in robots:
                w.add(node, INTERO.robot, IRI(robots[rid]))
            else:  # an arm or an obstacle the backend touched
                w.add(node, INTERO.collidedWith, literal(rid))
        w.add(node, INTERO.collisionKind, literal(co.kind))
        w.add(node, PROV.wasGeneratedBy, IRI(run))
        w.interval(node, co.start, co.end)
        w.add(node, INTERO.overlap, _number(co.overlap_m, "overlap"))
        w.region(node, co.region)
    return w.quads, written


# -- reading back ----------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class StoredDissonanceEvent:
    iri: str
    run: str | None
    robot: str
    robot_id: str | None
    start: dt.datetime
    end: dt.datetime
    peak: float
    mean: float
    duration_s: float
    region: str | None
    map: str | None
    box: CellBox | None
    interventions: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class StoredAlert:
    iri: str
    run: str | None
    robots: tuple[str, ...]
    start: dt.datetime
    end: dt.datetime
    min_distance_m: float
    threshold_m: float | None
    duration_s: float | None
    region: str | None
    map: str | None
    box: CellBox | None


@dataclass(frozen=True, slots=True)
class StoredIntervention:
    iri: str
    robot_id: str
    started_at: dt.datetime | None
    increment_mps: float | None
    robot_velocity_mps: float | None
    text: str | None
    record_id: str | None


def _filters(robot: str | None, run: str | None) -> dict[str, Term]:
    out: dict[str, Term] = {}
    if robot is not None:
        out["robotFilter"] = literal(robot)
    if run is not None:
        out["runFilter"] = IRI(run)
    return out


def _box(row: Mapping[str, object]) -> CellBox | None:
    keys = ("rowMin", "rowMax", "colMin", "colMax")
    if not all(isinstance(row.get(k), int) for k in keys):
        return None
    return CellBox(*(int(row[k]) for k in keys))  # type: ignore[call-overload]


def _time(value: object) -> dt.datetime:
    if isinstance(value, dt.datetime):
        return value
    return dt.datetime.fromisoformat(str(value).replace("Z", "+00:00"))


def _opt_float(value: object) -> float | None:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def dissonance_events(
    store: Store, *, robot: str | None = None, run: str | None = None
) -> list[StoredDissonanceEvent]:
    """The dissonance events in the store, oldest first (optionally of one robot id / run IRI).

    Raises
    ------
    StoreError
        When the store cannot be queried.
    """
    result = store.select(_query("dissonance_events.rq"), _filters(robot, run))
    out = []
    for row in result.python_rows():
        out.append(
            StoredDissonanceEvent(
                iri=str(row["event"]),
                run=row.get("run"),
                robot=str(row["robot"]),
                robot_id=row.get("robotId"),
                start=_time(row["start"]),
                end=_time(row["end"]),
                peak=float(row["peak"]),
                mean=float(row["mean"]),
                duration_s=float(row["duration"]),
                region=row.get("region"),
                map=row.get("map"),
                box=_box(row),
                interventions=tuple(sorted(str(row.get("interventions") or "").split())),
            )
        )
    return out


def proximity_alerts(
    store: Store, *, robot: str | None = None, run: str | None = None
) -> list[StoredAlert]:
    """The proximity alerts in the store, oldest first (optionally of one robot id / run IRI).

    Raises
    ------
    StoreError
        When the store cannot be queried.
    """
    result = store.select(_query("proximity_alerts.rq"), _filters(robot, run))
    out = []
    for row in result.python_rows():
        out.append(
            StoredAlert(
                iri=str(row["alert"]),
                run=row.get("run"),
                robots=tuple(sorted(str(row.get("robotIds") or "").split())),
                start=_time(row["start"]),
                end=_time(row["end"]),
                min_distance_m=float(row["minDistance"]),
                threshold_m=_opt_float(row.get("threshold")),
                duration_s=_opt_float(row.get("duration")),
                region=row.get("region"),
                map=row.get("map"),
                box=_box(row),
            )
        )
    return out


def interventions(store: Store, *, robot: str | None = None) -> list[StoredIntervention]:
    """The interventions in the store (any source), oldest first, optionally of one robot id.

    Raises
    ------
    StoreError
        When the store cannot be queried.
    """
    result = store.select(_query("interventions.rq"), _filters(robot, None))
    out = []
    for row in result.python_rows():
        started = row.get("started")
        out.append(
            StoredIntervention(
                iri=str(row["intervention"]),
                robot_id=str(row["robotId"]),
                started_at=_time(started) if started is not None else None,
                increment_mps=_opt_float(row.get("increment")),
                robot_velocity_mps=_opt_float(row.get("velocity")),
                text=row.get("text"),
                record_id=row.get("recordId"),
            )
        )
    return out
