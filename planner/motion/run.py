"""The kinematic (non-physics) control run: profiles, shared control, tracking, dissonance.

:func:`simulate_control` is the Python API behind ``intero simulate-control`` (and later the
digital twin): it samples every robot's motion along its timed path with the supervisor's inputs
blended in, tracks all robots on one time grid, raises proximity alerts, measures the robots'
cognitive dissonance and its events, and returns a :class:`ControlRun`. A run can be saved to a
directory (``run.json`` + ``run.npz``) and loaded back to re-render its plots, and its events can be
written to the store (:meth:`ControlRun.write_events`).
"""

from __future__ import annotations

__all__ = ["ControlParams", "ControlRun", "simulate_control", "simulate_on_site"]

import dataclasses
import datetime as dt
import json
import logging
import math
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from kg.events import (
    AlertRecord,
    CellBox,
    DissonanceRecord,
    InterventionRecord,
    WrittenEvents,
    write_control_events,
)
from kg.store import Store
from ontology.errors import InputError
from planner.motion.dissonance import (
    DissonanceEvent,
    DissonanceParams,
    DissonanceStats,
    dissonance,
    dissonance_events,
    dissonance_stats,
)
from planner.motion.plan import TimedPath, parse_plan
from planner.motion.profiles import (
    CellFrame,
    MotionSampler,
    ProfileParams,
    ReleaseHook,
    RobotParams,
    SpeedSource,
    Trajectory,
)
from planner.motion.release import Condition, WaitRelease, resolve_waits, run_lockstep
from planner.motion.shared_control import (
    HumanInput,
    SharedController,
    SharedControlParams,
    parse_human_inputs,
)
from planner.motion.tracking import (
    MonteCarloResult,
    Pair,
    ProximityAlert,
    Tracks,
    monte_carlo,
    occupancy_seconds,
    pairwise_distances,
    proximity_alerts,
    track,
)

if TYPE_CHECKING:
    from kg.hypergraph import TaskSpace

logger = logging.getLogger(__name__)

FloatArray = npt.NDArray[np.float64]
_TRAJ_FIELDS = ("t", "s", "v", "v_planned", "increment", "intensity")


@dataclass(frozen=True, slots=True)
class ControlParams:
    """Everything tunable about a control run.

    Parameters
    ----------
    profile, control, dissonance
        Sampling, pooling-law and dissonance parameters.
    threshold_m, hysteresis_m
        Proximity alert threshold (robot centres, m) and its hysteresis.
    monte_carlo_samples, speed_sigma, seed
        Optional Monte Carlo spread over speed uncertainty (0 samples: off): each draw scales
        every robot's speeds by a factor from ``N(1, speed_sigma)``, drawn with ``seed``.
    """

    profile: ProfileParams = field(default_factory=ProfileParams)
    control: SharedControlParams = field(default_factory=SharedControlParams)
    dissonance: DissonanceParams = field(default_factory=DissonanceParams)
    threshold_m: float = 1.0
    hysteresis_m: float = 0.25
    monte_carlo_samples: int = 0
    speed_sigma: float = 0.1
    seed: int = 0

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ControlParams:
        return cls(
            profile=ProfileParams(**d.get("profile", {})),
            control=SharedControlParams(**d.get("control", {})),
            dissonance=DissonanceParams(**d.get("dissonance", {})),
            threshold_m=float(d.get("threshold_m", 1.0)),
            hysteresis_m=float(d.get("hysteresis_m", 0.25)),
            monte_carlo_samples=int(d.get("monte_carlo_samples", 0)),
            speed_sigma=float(d.get("speed_sigma", 0.1)),
            seed=int(d.get("seed", 0)),
        )


@dataclass(frozen=True)
class ControlRun:
    """The result of :func:`simulate_control`.

    ``trajectories`` are the executed runs (human inputs blended in), ``nominal`` the same plan
    without human input. ``dissonance[robot]`` is aligned with ``trajectories[robot].t``.
    ``dissonance_map`` holds the peak dissonance per cell, ``occupancy`` seconds per cell.
    ``releases`` says when each robot left each wait of its plan in the executed run, and why
    then (:mod:`planner.motion.release`).
    """

    paths: tuple[TimedPath, ...]
    robots: Mapping[str, RobotParams]
    frame: CellFrame
    params: ControlParams
    human_inputs: tuple[HumanInput, ...]
    trajectories: Mapping[str, Trajectory]
    nominal: Mapping[str, Trajectory]
    tracks: Tracks
    distances: Mapping[Pair, FloatArray]
    alerts: tuple[ProximityAlert, ...]
    dissonance: Mapping[str, FloatArray]
    events: tuple[DissonanceEvent, ...]
    stats: DissonanceStats
    occupancy: FloatArray
    dissonance_map: FloatArray
    blocked: npt.NDArray[np.bool_] | None = None
    map_iri: str | None = None
    monte_carlo: MonteCarloResult | None = None
    releases: tuple[WaitRelease, ...] = ()

    # -- summary --------------------------------------------------------------------------------

    def min_distance(self) -> tuple[float, Pair, float] | None:
        """Smallest distance of any pair, the pair and the time, or ``None`` for one robot."""
        best: tuple[float, Pair, float] | None = None
        for pair, d in self.distances.items():
            k = int(np.argmin(d))
            if best is None or float(d[k]) < best[0]:
                best = (float(d[k]), pair, float(self.tracks.t[k]))
        return best

    def summary(self) -> dict[str, Any]:
        """The run as a JSON-ready dict (the content of ``summary.json``)."""
        md = self.min_distance()
        robots = []
        for p in self.paths:
            tr = self.trajectories[p.robot]
            nominal = self.nominal[p.robot]
            moving = tr.v > 0
            robots.append(
                {
                    "id": p.robot,
                    "duration_s": _r(tr.duration),
                    "length_m": _r(tr.length),
                    "start_s": _r(tr.start_time),
                    "arrival_s": _r(tr.arrival_time),
                    "planned_arrival_s": _r(p.planned_arrival),
                    "nominal_arrival_s": _r(nominal.arrival_time),
                    "delay_by_human_s": _r(tr.arrival_time - nominal.arrival_time),
                    "max_speed_mps": _r(float(tr.v.max()) if len(tr.v) else 0.0),
                    "mean_moving_speed_mps": _r(
                        float(tr.v[moving].mean()) if moving.any() else 0.0
                    ),
                    "max_omega_radps": _r(float(np.abs(tr.omega).max()) if len(tr.t) else 0.0),
                    "waits": [
                        {k: _r(v) for k, v in w.to_dict().items() if k != "robot"}
                        for w in self.releases
                        if w.robot == p.robot
                    ],
                }
            )
        return {
            "min_distance_m": _r(md[0]) if md else None,
            "min_distance_at": {"robots": list(md[1]), "t": _r(md[2])} if md else None,
            "threshold_m": self.params.threshold_m,
            "hysteresis_m": self.params.hysteresis_m,
            "alerts": [{k: _r(v) for k, v in a.to_dict().items()} for a in self.alerts],
            "dissonance": {k: _r(v) for k, v in self.stats.to_dict().items()}
            | {"threshold": self.params.dissonance.threshold},
            "dissonance_events": [
                {
                    "robot": e.robot,
                    "start": _r(e.start),
                    "end": _r(e.end),
                    "duration_s": _r(e.duration),
                    "peak": _r(e.peak),
                    "mean": _r(e.mean),
                    "t_peak": _r(e.t_peak),
                    "peak_cell": list(e.peak_cell),
                    "inputs": list(e.inputs),
                }
                for e in self.events
            ],
            "robots": robots,
            "makespan_s": _r(max(tr.arrival_time for tr in self.trajectories.values())),
            "rate_hz": self.params.profile.rate_hz,
            "resolution_m": self.frame.resolution,
            "grid": [self.frame.rows, self.frame.cols],
            "map": self.map_iri,
            "human_inputs": len(self.human_inputs),
            "monte_carlo": {k: _r(v) for k, v in self.monte_carlo.summary().items()}
            if self.monte_carlo
            else None,
        }

    # -- the store ------------------------------------------------------------------------------

    def event_records(
        self, started_at: dt.datetime
    ) -> tuple[list[InterventionRecord], list[DissonanceRecord], list[AlertRecord]]:
        """The run's interventions, dissonance events and alerts as :mod:`kg.events` records."""

        def at(seconds: float) -> dt.datetime:
            return started_at + dt.timedelta(seconds=seconds)

        interventions = []
        for i, h in enumerate(self.human_inputs):
            if not h.text:
                continue  # an intero:Intervention carries the supervisor's rationale text
            tr = self.trajectories[h.robot]
            k = min(round(h.t / tr.dt), len(tr.t) - 1)
            cell = self.frame.cells_of(np.array([tr.x[k], tr.y[k]]))
            interventions.append(
                InterventionRecord(
                    key=str(i),
                    robot=h.robot,
                    started_at=at(h.t),
                    duration_s=h.duration,
                    increment_mps=self.params.control.gain * h.increment,
                    text=h.text,
                    robot_velocity_mps=float(tr.v_planned[k]),
                    author=h.author,
                    record_id=h.id,
                    region=CellBox.around([(int(cell[0]), int(cell[1]))]),
                )
            )
        dissonant = [
            DissonanceRecord(
                robot=e.robot,
                start=at(e.start),
                end=at(e.end),
                peak=e.peak,
                mean=e.mean,
                duration_s=e.duration,
                region=CellBox.around(e.cells),
                intervention=self._informing_input(e),
            )
            for e in self.events
        ]
        alerts = [
            AlertRecord(
                robots=a.robots,
                start=at(a.start),
                end=at(a.end),
                min_distance_m=a.min_distance_m,
                threshold_m=a.threshold_m,
                duration_s=a.duration,
                region=CellBox.around(a.cells),
            )
            for a in self.alerts
        ]
        return interventions, dissonant, alerts

    def _informing_input(self, event: DissonanceEvent) -> str | None:
        """The key of the text-carrying input behind an event: active at its peak, else the one
        overlapping it longest (``None`` when no input with text overlaps it)."""
        best: tuple[float, int] | None = None
        for i in event.inputs:
            h = self.human_inputs[i]
            if not h.text:
                continue
            overlap = min(h.end, event.end) - max(h.t, event.start)
            score = math.inf if h.active(event.t_peak) else overlap
            if best is None or score > best[0]:
                best = (score, i)
        return None if best is None else str(best[1])

    def write_events(
        self,
        store: Store,
        *,
        run_id: str | None = None,
        started_at: dt.datetime | None = None,
        label: str | None = None,
    ) -> WrittenEvents:
        """Store the run's interventions, dissonance events and alerts (graph ``GRAPH_EVENTS``).

        ``started_at`` (default: now, UTC) anchors the run's seconds to wall-clock time.

        Raises
        ------
        StoreError
            When the store refuses the insert (nothing is written then).
        InputError
            For a malformed ``run_id``.
        """
        start = started_at or dt.datetime.now(dt.UTC)
        interventions, dissonant, alerts = self.event_records(start)
        return write_control_events(
            store,
            run_id=run_id or uuid.uuid4().hex,
            started_at=start,
            interventions=interventions,
            dissonance=dissonant,
            alerts=alerts,
            map_iri=self.map_iri,
            label=label,
        )

    # -- files ----------------------------------------------------------------------------------

    def save(self, directory: str | Path) -> Path:
        """Write ``run.json`` and ``run.npz`` to ``directory`` (created); returns the JSON path."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, npt.NDArray[Any]] = {}
        for kind, trajs in (("exec", self.trajectories), ("nominal", self.nominal)):
            for rid, tr in trajs.items():
                for name in _TRAJ_FIELDS:
                    arrays[f"{kind}/{rid}/{name}"] = getattr(tr, name)
                arrays[f"{kind}/{rid}/times"] = np.array([tr.start_time, tr.arrival_time])
        if self.blocked is not None:
            arrays["blocked"] = self.blocked
        if self.monte_carlo is not None:
            mc = self.monte_carlo
            arrays["mc/min_distance_m"] = mc.min_distance_m
            arrays["mc/t"] = mc.t
            arrays["mc/position_std"] = mc.position_std
            arrays["mc/occupancy"] = mc.occupancy
            arrays["mc/meta"] = np.array([mc.samples, mc.sigma, mc.seed, mc.alert_rate])
            for (a, b), band in mc.distance_p05.items():
                arrays[f"mc/p05/{a}|{b}"] = band
            for (a, b), band in mc.distance_p95.items():
                arrays[f"mc/p95/{a}|{b}"] = band
        np.savez_compressed(out / "run.npz", **arrays)  # type: ignore[arg-type]
        doc = {
            "format": "intero-control-run/1",
            "plan": {"robots": [_path_json(p) for p in self.paths]},
            "releases": [w.to_dict() for w in self.releases],
            "robots": {rid: dataclasses.asdict(r) for rid, r in self.robots.items()},
            "frame": dataclasses.asdict(self.frame),
            "params": self.params.to_dict(),
            "inputs": {"inputs": [_input_json(h) for h in self.human_inputs]},
            "map_iri": self.map_iri,
        }
        path = out / "run.json"
        path.write_text(json.dumps(doc, indent=2), encoding="utf-8")
        return path

    @classmethod
    def load(cls, directory: str | Path) -> ControlRun:
        """A run saved by :meth:`save` (analysis recomputed from the saved samples).

        Raises
        ------
        InputError
            When the directory holds no saved run or it is malformed.
        """
        d = Path(directory)
        try:
            doc = json.loads((d / "run.json").read_text(encoding="utf-8"))
            npz = np.load(d / "run.npz")
        except (OSError, ValueError) as exc:
            raise InputError(f"no readable control run here ({exc})", source=str(d)) from exc
        if not isinstance(doc, dict) or doc.get("format") != "intero-control-run/1":
            raise InputError("not an intero control run", source=str(d / "run.json"))
        try:
            paths = parse_plan(doc["plan"], source=str(d / "run.json"))
            robots = {rid: RobotParams(**r) for rid, r in doc["robots"].items()}
            fr = doc["frame"]
            frame = CellFrame(
                rows=int(fr["rows"]),
                cols=int(fr["cols"]),
                resolution=float(fr["resolution"]),
                origin=(float(fr["origin"][0]), float(fr["origin"][1])),
            )
            params = ControlParams.from_dict(doc["params"])
            inputs = parse_human_inputs(doc["inputs"], source=str(d / "run.json"))

            def rebuild(kind: str, path: TimedPath) -> Trajectory:
                key = f"{kind}/{path.robot}"
                t0, t1 = (float(x) for x in npz[f"{key}/times"])
                return _trajectory_from(
                    path,
                    robots[path.robot],
                    frame,
                    params.profile,
                    start=t0,
                    arrival=t1,
                    arrays={name: npz[f"{key}/{name}"] for name in _TRAJ_FIELDS},
                )

            executed = {p.robot: rebuild("exec", p) for p in paths}
            nominal = {p.robot: rebuild("nominal", p) for p in paths}
            blocked = npz["blocked"] if "blocked" in npz.files else None
            releases = tuple(WaitRelease.from_dict(w) for w in doc.get("releases", []))
            mc = None
            if "mc/meta" in npz.files:
                samples, sigma, seed, rate = (float(x) for x in npz["mc/meta"])
                mc = MonteCarloResult(
                    samples=int(samples),
                    sigma=sigma,
                    seed=int(seed),
                    min_distance_m=npz["mc/min_distance_m"],
                    alert_rate=rate,
                    t=npz["mc/t"],
                    position_std=npz["mc/position_std"],
                    occupancy=npz["mc/occupancy"],
                    distance_p05=_bands(npz, "mc/p05/"),
                    distance_p95=_bands(npz, "mc/p95/"),
                )
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"malformed control run ({exc})", source=str(d)) from exc
        return _analyse(
            paths,
            robots,
            frame,
            params,
            inputs,
            executed,
            nominal,
            blocked=blocked,
            map_iri=doc.get("map_iri"),
            mc=mc,
            releases=releases,
        )


def _bands(npz: Any, prefix: str) -> dict[Pair, FloatArray]:
    out: dict[Pair, FloatArray] = {}
    for key in npz.files:
        if key.startswith(prefix):
            a, b = key[len(prefix) :].split("|", 1)
            out[(a, b)] = npz[key]
    return out


def _r(value: Any) -> Any:
    """Round floats for JSON (mm / ms precision is plenty), recursing into lists."""
    if isinstance(value, float):
        return round(value, 4) if math.isfinite(value) else None
    if isinstance(value, list):
        return [_r(v) for v in value]
    return value


def _path_json(p: TimedPath) -> dict[str, Any]:
    return {
        "id": p.robot,
        "path": [list(c) for c in p.cells],
        "times": list(p.times),
        "waits": [
            {"at": list(w.at), "from": w.start, "to": w.end, "reason": w.reason}
            | {k: getattr(w, k) for k in ("robot", "precondition", "task") if getattr(w, k)}
            for w in p.waits
        ],
        "arrival": p.arrival,
    }


def _input_json(h: HumanInput) -> dict[str, Any]:
    d: dict[str, Any] = {
        "robot": h.robot,
        "t": h.t,
        "duration": h.duration,
        "increment": h.increment,
    }
    for key in ("text", "author", "id"):
        if getattr(h, key) is not None:
            d[key] = getattr(h, key)
    return d


def _trajectory_from(
    path: TimedPath,
    robot: RobotParams,
    frame: CellFrame,
    profile: ProfileParams,
    *,
    start: float,
    arrival: float,
    arrays: Mapping[str, FloatArray],
) -> Trajectory:
    from planner.motion.profiles import PathGeometry

    geometry = PathGeometry.from_path(path, frame, reversal_angle_deg=profile.reversal_angle_deg)
    return Trajectory(
        robot=robot,
        geometry=geometry,
        dt=profile.dt,
        start_time=start,
        arrival_time=arrival,
        **{name: np.asarray(arrays[name], dtype=np.float64) for name in _TRAJ_FIELDS},
    )


def _as_paths(plan: Any) -> list[TimedPath]:
    if isinstance(plan, Mapping):
        return parse_plan(plan, source="plan")
    if isinstance(plan, Sequence) and all(isinstance(p, TimedPath) for p in plan):
        return list(plan)
    to_json = getattr(plan, "to_json", None) or getattr(plan, "to_dict", None)
    if callable(to_json):
        return parse_plan(to_json(), source="plan")
    raise InputError(
        f"cannot read a plan from a {type(plan).__name__}: give the plan JSON (a mapping) or a "
        "list of TimedPath",
        source="plan",
    )


def simulate_control(
    plan: Any,
    *,
    human_inputs: Sequence[HumanInput] | Mapping[str, Any] = (),
    params: ControlParams | None = None,
    robots: Mapping[str, RobotParams] | None = None,
    frame: CellFrame | None = None,
    resolution: float | None = None,
    blocked: npt.NDArray[np.bool_] | None = None,
    map_iri: str | None = None,
    speed_limits: FloatArray | None = None,
    speed_source: SpeedSource | None = None,
    task_space: TaskSpace | None = None,
    wait_conditions: Mapping[tuple[str, int], Sequence[Condition]] | None = None,
) -> ControlRun:
    """Run the plan kinematically with the supervisor's inputs and analyse it.

    The robots are simulated together: a wait caused by another robot or a precondition ends
    when its cause holds in the simulation, never before its planned end; other waits keep the
    plan's timing (:mod:`planner.motion.release`). The same holds in every Monte Carlo draw.

    Parameters
    ----------
    plan
        The plan JSON document (a mapping, as ``intero plan`` writes it), a list of
        :class:`TimedPath`, or an object with ``to_json()``/``to_dict()`` giving the document.
    human_inputs
        :class:`HumanInput` items or the human-input document ``{"inputs": [...]}``.
    params
        Sampling, pooling, dissonance, alert and Monte Carlo parameters.
    robots
        Kinematics per robot id (default :class:`RobotParams` for robots not given).
    frame
        The grid's metric frame; default: the smallest grid holding the plan's cells at
        ``resolution`` (default 0.5 m per cell) with origin (0, 0).
    blocked
        Optional occupancy grid (for the plots); its shape must match ``frame``.
    map_iri
        The map's IRI (links the stored events' regions to it).
    speed_limits
        Optional per-cell speed limits (m/s, NaN/inf: none) of ``frame.shape``.
    speed_source
        Optional replayed speeds (see :class:`planner.motion.profiles.SpeedSource`).
    task_space
        The site's task space (``kg.hypergraph.TaskSpace``): what the waits' preconditions and
        tasks are, and the regions they gate.
    wait_conditions
        Release conditions given explicitly for waits ``(robot id, index in its plan waits)``.

    Raises
    ------
    InputError
        For a malformed plan or human input, a human input naming a robot not in the plan, or
        grids whose shape does not match the frame.
    PlanningError
        When a robot cannot drive its path (a zero speed limit on it, or no arrival in time), a
        wait's cause can never hold, or the robots' waits hold each other for good.
    """
    p = params or ControlParams()
    paths = _as_paths(plan)
    ids = [tp.robot for tp in paths]
    if isinstance(human_inputs, Mapping):
        inputs = parse_human_inputs(human_inputs, source="human inputs", robots=ids)
    else:
        inputs = list(human_inputs)
        unknown = sorted({h.robot for h in inputs} - set(ids))
        if unknown:
            raise InputError(f"human inputs for robots not in the plan: {unknown}", source="human")
    if frame is None:
        from planner.motion.profiles import DEFAULT_RESOLUTION_M

        cells = [c for tp in paths for c in tp.cells]
        frame = CellFrame.enclosing(cells, resolution or DEFAULT_RESOLUTION_M)
    if blocked is not None and blocked.shape != frame.shape:
        raise InputError(f"map shape {blocked.shape} != grid {frame.shape}", source="map")
    kin = {rid: (robots or {}).get(rid) or RobotParams(rid) for rid in ids}
    rules = resolve_waits(paths, task_space=task_space, overrides=wait_conditions)
    by_id = {tp.robot: tp for tp in paths}
    grid = frame

    def run(
        *, with_human: bool, scales: Mapping[str, float] | None = None
    ) -> tuple[dict[str, Trajectory], tuple[WaitRelease, ...]]:
        def make(rid: str, hook: ReleaseHook) -> MotionSampler:
            robot = kin[rid]
            mine = [h for h in inputs if h.robot == rid] if with_human else []
            ctl = SharedController(mine, p.control, v_max=robot.max_speed) if mine else None
            return MotionSampler(
                by_id[rid],
                robot,
                grid,
                params=p.profile,
                speed_limits=speed_limits,
                speed_source=speed_source,
                command=ctl,
                speed_scale=1.0 if scales is None else scales[rid],
                release=hook,
            )

        return run_lockstep(ids, make, rules, grid, dt=p.profile.dt)

    executed, releases = run(with_human=True)
    nominal = run(with_human=False)[0] if inputs else executed
    mc = None
    if p.monte_carlo_samples > 0 and len(paths) > 1:

        def draw(scales: Mapping[str, float]) -> Tracks:
            trs = run(with_human=True, scales=scales)[0]
            return track([trs[rid] for rid in ids], grid)

        mc = monte_carlo(
            draw,
            ids,
            frame.shape,
            samples=p.monte_carlo_samples,
            sigma=p.speed_sigma,
            seed=p.seed,
            threshold_m=p.threshold_m,
            hysteresis_m=p.hysteresis_m,
        )
    delayed = [w for w in releases if w.delay > 0.05]
    for w in delayed:
        logger.info(
            "robot %s left its wait at %s %.1f s after the planned %.1f s: %s",
            w.robot,
            list(w.at),
            w.delay,
            w.planned_end,
            w.cause,
        )
    return _analyse(
        paths,
        kin,
        frame,
        p,
        inputs,
        executed,
        nominal,
        blocked=blocked,
        map_iri=map_iri,
        mc=mc,
        releases=releases,
    )


def _analyse(
    paths: Sequence[TimedPath],
    robots: Mapping[str, RobotParams],
    frame: CellFrame,
    p: ControlParams,
    inputs: Sequence[HumanInput],
    executed: Mapping[str, Trajectory],
    nominal: Mapping[str, Trajectory],
    *,
    blocked: npt.NDArray[np.bool_] | None,
    map_iri: str | None,
    mc: MonteCarloResult | None,
    releases: tuple[WaitRelease, ...] = (),
) -> ControlRun:
    trajs = [executed[tp.robot] for tp in paths]
    tracks = track(trajs, frame)
    distances = pairwise_distances(tracks)
    alerts = proximity_alerts(
        tracks, distances, threshold_m=p.threshold_m, hysteresis_m=p.hysteresis_m
    )
    series: dict[str, FloatArray] = {}
    active: dict[str, FloatArray] = {}
    events: list[DissonanceEvent] = []
    dmap = np.zeros(frame.shape, dtype=np.float64)
    for tr in trajs:
        rid = tr.robot.id
        d = dissonance(tr.v_planned, tr.v, tr.intensity, p.dissonance)
        series[rid] = d
        on_way = (tr.t >= tr.start_time - 1e-9) & (tr.t < tr.arrival_time - 1e-9)
        active[rid] = d[on_way]
        cells = frame.cells_of(np.stack([tr.x, tr.y], axis=1))
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < frame.rows)
        inside &= (cells[:, 1] >= 0) & (cells[:, 1] < frame.cols)
        np.maximum.at(dmap, (cells[inside, 0], cells[inside, 1]), d[inside])
        windows = [(i, h.t, h.end) for i, h in enumerate(inputs) if h.robot == rid]
        events.extend(
            dissonance_events(
                rid,
                tr.t,
                d,
                cells,
                dt=tr.dt,
                params=p.dissonance,
                input_windows=windows,
                v_planned=tr.v_planned,
                v_executed=tr.v,
            )
        )
    events.sort(key=lambda e: (e.start, e.robot))
    stats = dissonance_stats(
        active, dt=p.profile.dt, threshold=p.dissonance.threshold, events=len(events)
    )
    logger.info(
        "control run: %d robots, %d alerts, %d dissonance events",
        len(trajs),
        len(alerts),
        len(events),
    )
    return ControlRun(
        paths=tuple(paths),
        robots=dict(robots),
        frame=frame,
        params=p,
        human_inputs=tuple(inputs),
        trajectories=dict(executed),
        nominal=dict(nominal),
        tracks=tracks,
        distances=distances,
        alerts=tuple(alerts),
        dissonance=series,
        events=tuple(events),
        stats=stats,
        occupancy=occupancy_seconds(tracks, frame.shape),
        dissonance_map=dmap,
        blocked=blocked,
        map_iri=map_iri,
        monte_carlo=mc,
        releases=releases,
    )


def simulate_on_site(
    store: Store,
    site: str,
    plan: Any,
    *,
    human_inputs: Sequence[HumanInput] | Mapping[str, Any] = (),
    params: ControlParams | None = None,
    speed_source: SpeedSource | None = None,
) -> ControlRun:
    """:func:`simulate_control` on a site held in the store: its grid map (frame, obstacles),
    its current per-cell speed limits (``kg.compile``), its robots' kinematics and its task space
    (the preconditions and tasks the plan's waits are for).

    Raises
    ------
    StoreError
        When the store holds no usable grid map for ``site``, or malformed task data.
    InputError, PlanningError
        As :func:`simulate_control`.
    """
    from kg.compile import compile_site
    from kg.gridmap import load_site_map
    from kg.hypergraph import compile_task_space, load_hypergraph
    from kg.regions import load_regions
    from planner.motion.robots import robot_params

    paths = _as_paths(plan)
    gm = load_site_map(store, site)
    layers = compile_site(store, site)
    regions = load_regions(store, layers.map_iri, shape=layers.shape, res=layers.resolution)
    space = compile_task_space(load_hypergraph(store), regions)
    return simulate_control(
        paths,
        human_inputs=human_inputs,
        params=params,
        robots=robot_params(store, [p.robot for p in paths]),
        frame=CellFrame.of_map(gm),
        blocked=gm.blocked,
        map_iri=gm.iri,
        speed_limits=np.asarray(layers.speed_limit, dtype=np.float64),
        speed_source=speed_source,
        task_space=space,
    )
