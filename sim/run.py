"""A control run: a plan document executed on a backend, with shared control and the monitors.

:func:`simulate_control` is the Python API behind ``intero simulate-control`` and the twin: it
executes every robot of a :class:`planner.plan.Plan` on a backend (:mod:`sim.backend`; the
kinematic one by default) with the supervisor's inputs blended in, tracks all robots on one time
grid, raises proximity alerts, reports collisions, measures the robots' cognitive dissonance and
its events, and returns a :class:`ControlRun`. A run can be saved to a
directory (``run.json`` + ``run.npz``) and loaded back to re-render its plots, and its events can be
written to the store (:meth:`ControlRun.write_events`).
"""

from __future__ import annotations

__all__ = [
    "ControlParams",
    "ControlRun",
    "check_plan_map",
    "log_sample",
    "simulate_control",
    "simulate_on_site",
]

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

from kg.arrays import BoolGrid, FloatArray
from kg.events import (
    AlertRecord,
    CellBox,
    CollisionRecord,
    DissonanceRecord,
    InterventionRecord,
    WrittenEvents,
    write_control_events,
)
from kg.geometry import PathGeometry
from kg.grid import GridFrame
from kg.store import Store
from kg.trajectory import RobotParams
from ontology.errors import InputError
from planner.plan import Plan, TimedPath
from planner.velocity import (
    CommandHook,
    Motion,
    MotionSampler,
    ProfileParams,
    ReleaseHook,
    SpeedSource,
)
from sim.backend import Backend, ContactEvent
from sim.executive import (
    Condition,
    LockstepResult,
    WaitRelease,
    resolve_waits,
    run_lockstep,
)
from sim.kinematic import KinematicBackend
from sim.monitor.collisions import (
    Collision,
    collisions_between_robots,
    collisions_with_cells,
    from_contacts,
)
from sim.monitor.dissonance import (
    DissonanceEvent,
    DissonanceParams,
    DissonanceStats,
    dissonance,
    dissonance_events,
    dissonance_stats,
)
from sim.monitor.tracking import (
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
from sim.shared_control import (
    HumanInput,
    HumanInputs,
    HumanPolicy,
    SharedController,
    SharedControlParams,
)
from sim.site import SiteModel, load_site_model

if TYPE_CHECKING:
    pass

logger = logging.getLogger(__name__)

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
        default = cls()  # a key left out takes the field's own default
        return cls(
            profile=ProfileParams(**d.get("profile", {})),
            control=SharedControlParams(**d.get("control", {})),
            dissonance=DissonanceParams(**d.get("dissonance", {})),
            threshold_m=float(d.get("threshold_m", default.threshold_m)),
            hysteresis_m=float(d.get("hysteresis_m", default.hysteresis_m)),
            monte_carlo_samples=int(d.get("monte_carlo_samples", default.monte_carlo_samples)),
            speed_sigma=float(d.get("speed_sigma", default.speed_sigma)),
            seed=int(d.get("seed", default.seed)),
        )


@dataclass(frozen=True)
class ControlRun:
    """The result of :func:`simulate_control`.

    ``trajectories`` are the executed runs (human inputs blended in), ``nominal`` the same plan
    without human input. ``dissonance[robot]`` is aligned with ``trajectories[robot].t``.
    ``dissonance_map`` holds the peak dissonance per cell, ``occupancy`` seconds per cell.
    ``releases`` says when each robot left each wait of its plan in the executed run, and why
    then (:mod:`sim.executive`).
    """

    plan: Plan
    params: ControlParams
    human_inputs: tuple[HumanInput, ...]
    trajectories: Mapping[str, Motion]
    nominal: Mapping[str, Motion]
    tracks: Tracks
    distances: Mapping[Pair, FloatArray]
    alerts: tuple[ProximityAlert, ...]
    dissonance: Mapping[str, FloatArray]
    events: tuple[DissonanceEvent, ...]
    stats: DissonanceStats
    occupancy: FloatArray
    dissonance_map: FloatArray
    blocked: npt.NDArray[np.bool_] | None = None
    monte_carlo: MonteCarloResult | None = None
    releases: tuple[WaitRelease, ...] = ()
    collisions: tuple[Collision, ...] = ()
    backend: str = "kinematic"

    @property
    def paths(self) -> tuple[TimedPath, ...]:
        return self.plan.robots

    @property
    def robots(self) -> dict[str, RobotParams]:
        return {p.robot: p.params for p in self.plan.robots}

    @property
    def frame(self) -> GridFrame:
        return self.plan.frame

    @property
    def map_iri(self) -> str | None:
        return self.plan.map.iri

    # -- summary --------------------------------------------------------------------------------

    def min_distance(self) -> tuple[float, Pair, float] | None:
        """Smallest distance of any pair, the pair and the time, or ``None`` for one robot."""
        best: tuple[float, Pair, float] | None = None
        for pair, d in self.distances.items():
            k = int(np.argmin(d))
            if best is None or float(d[k]) < best[0]:
                best = (float(d[k]), pair, float(self.tracks.t[k]))
        return best

    def min_clearance(self) -> float | None:
        """Smallest gap between two robots' footprints (m; negative: they overlapped)."""
        radii = {p.robot: p.params.footprint_radius for p in self.plan.robots}
        gaps = [
            float(d.min()) - radii[a] - radii[b] for (a, b), d in self.distances.items() if len(d)
        ]
        return min(gaps) if gaps else None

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
                    "planned_length_m": _r(p.length_m) if p.length_m is not None else None,
                    "footprint_radius_m": p.params.footprint_radius,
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
            "collisions": [c.to_dict() for c in self.collisions],
            "min_clearance_m": _r(self.min_clearance()),
            "backend": self.backend,
            "makespan_s": _r(max(tr.arrival_time for tr in self.trajectories.values())),
            "planned_makespan_s": _r(self.plan.makespan),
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
    ) -> tuple[
        list[InterventionRecord], list[DissonanceRecord], list[AlertRecord], list[CollisionRecord]
    ]:
        """The run's interventions, dissonance events, alerts and collisions as :mod:`kg.events`
        records."""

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
        collisions = [
            CollisionRecord(
                robots=c.robots,
                kind=c.kind,
                start=at(c.start),
                end=at(c.end),
                overlap_m=c.overlap_m,
                region=self._collision_region(c),
            )
            for c in self.collisions
        ]
        return interventions, dissonant, alerts, collisions

    def _collision_region(self, c: Collision) -> CellBox | None:
        if c.cell is not None:
            return CellBox.around([(c.cell.row, c.cell.col)])
        cells = []
        for rid in c.robots:
            tr = self.trajectories.get(rid)
            if tr is None or not len(tr.t):
                continue
            k = min(max(int(np.searchsorted(tr.t, c.start)), 0), len(tr.t) - 1)
            rc = self.frame.cells_of(np.array([tr.x[k], tr.y[k]]))
            cells.append((int(rc[0]), int(rc[1])))
        return CellBox.around(cells) if cells else None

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
        interventions, dissonant, alerts, collisions = self.event_records(start)
        return write_control_events(
            store,
            run_id=run_id or uuid.uuid4().hex,
            started_at=start,
            interventions=interventions,
            dissonance=dissonant,
            alerts=alerts,
            collisions=collisions,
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
        for kind, trajs in (("exec", self.trajectories),):
            for rid, tr in trajs.items():
                if tr.measured is not None:
                    arrays[f"{kind}/{rid}/measured"] = tr.measured
        doc = {
            "format": "intero-control-run/2",
            "plan": self.plan.to_json(),
            "releases": [w.to_dict() for w in self.releases],
            "params": self.params.to_dict(),
            "inputs": HumanInputs(inputs=self.human_inputs).model_dump(
                mode="json", exclude_none=True
            ),
            "collisions": [c.to_dict() for c in self.collisions],
            "backend": self.backend,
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
        if not isinstance(doc, dict) or doc.get("format") != "intero-control-run/2":
            raise InputError("not an intero control run", source=str(d / "run.json"))
        try:
            plan = Plan.from_json(doc["plan"], source=str(d / "run.json"))
            frame = plan.frame
            params = ControlParams.from_dict(doc["params"])
            inputs = HumanInputs.model_validate(doc["inputs"]).inputs

            def rebuild(kind: str, path: TimedPath) -> Motion:
                key = f"{kind}/{path.robot}"
                t0, t1 = (float(x) for x in npz[f"{key}/times"])
                measured = npz[f"{key}/measured"] if f"{key}/measured" in npz.files else None
                return _trajectory_from(
                    path,
                    frame,
                    params.profile,
                    start=t0,
                    arrival=t1,
                    arrays={name: npz[f"{key}/{name}"] for name in _TRAJ_FIELDS},
                    measured=measured,
                )

            executed = {p.robot: rebuild("exec", p) for p in plan.robots}
            nominal = {p.robot: rebuild("nominal", p) for p in plan.robots}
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
        except (KeyError, TypeError, ValueError, InputError) as exc:
            raise InputError(f"malformed control run ({exc})", source=str(d)) from exc
        return _analyse(
            plan,
            params,
            inputs,
            executed,
            nominal,
            blocked=blocked,
            mc=mc,
            releases=releases,
            backend=str(doc.get("backend", "kinematic")),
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


def _trajectory_from(
    path: TimedPath,
    frame: GridFrame,
    profile: ProfileParams,
    *,
    start: float,
    arrival: float,
    arrays: Mapping[str, FloatArray],
    measured: FloatArray | None = None,
) -> Motion:
    geometry = PathGeometry.from_cells(
        path.cells, frame, reversal_angle_deg=profile.reversal_angle_deg
    )
    return Motion(
        robot=path.params,
        measured=measured,
        geometry=geometry,
        dt=profile.dt,
        start_time=start,
        arrival_time=arrival,
        **{name: np.asarray(arrays[name], dtype=np.float64) for name in _TRAJ_FIELDS},
    )


def simulate_control(
    plan: Plan,
    *,
    human_inputs: Sequence[HumanInput] = (),
    params: ControlParams | None = None,
    site: SiteModel | None = None,
    blocked: BoolGrid | None = None,
    backend: Backend | None = None,
    speed_source: SpeedSource | None = None,
    wait_conditions: Mapping[tuple[str, int], Sequence[Condition]] | None = None,
    policy: HumanPolicy | None = None,
) -> ControlRun:
    """Execute the plan document on a backend with the supervisor's inputs, and analyse it.

    The robots run together: a wait caused by another robot or a precondition ends when its
    cause holds in the run, never before its planned end; other waits keep the plan's timing
    (:mod:`sim.executive`). The same holds in every Monte Carlo draw (which always run on the
    kinematic backend). Everything about the robots and the map comes from the plan; the site,
    when given, adds its speed limits, task space and occupancy.

    Parameters
    ----------
    plan
        The plan document (:class:`planner.plan.Plan`).
    human_inputs
        The supervisor's inputs (:class:`sim.shared_control.HumanInput`).
    params
        Sampling, pooling, dissonance, alert and Monte Carlo parameters.
    site
        The site the plan is on (:func:`sim.site.load_site_model`): blocked cells, speed limits,
        task space. Its frame must be the plan's.
    blocked
        The occupancy grid when no site is given (a map file's), for collisions and plots.
    backend
        Where the robots move (default: a new :class:`sim.kinematic.KinematicBackend`); it is
        closed at the end.
    speed_source
        Optional replayed speeds (see :class:`planner.velocity.SpeedSource`).
    wait_conditions
        Release conditions given explicitly for waits ``(robot id, index in its plan waits)``.
    policy
        A reactive supervisor (:class:`sim.shared_control.HumanPolicy`) that watches the
        executed run and intervenes; the inputs it applied join ``human_inputs`` in the result.

    Raises
    ------
    InputError
        For a human input naming a robot not in the plan, or a site whose frame is not the
        plan's.
    PlanningError
        When a robot cannot drive its path (a zero speed limit on it, or no arrival in time), a
        wait's cause can never hold, or the robots' waits hold each other for good.
    SimulationError
        When the backend cannot run the plan.
    """
    p = params or ControlParams()
    ids = plan.ids
    inputs = list(human_inputs)
    unknown = sorted({h.robot for h in inputs} - set(ids))
    if unknown:
        raise InputError(f"human inputs for robots not in the plan: {unknown}", source="human")
    frame = plan.frame
    if site is not None:
        if site.frame != frame:
            raise InputError(
                f"the plan's frame {frame} is not the site map's {site.frame}", source="frame"
            )
        blocked = site.blocked
    if blocked is not None and blocked.shape != frame.shape:
        raise InputError(f"map shape {blocked.shape} != grid {frame.shape}", source="map")
    speed_limits = site.speed_limit if site is not None else None
    task_space = site.task_space if site is not None else None
    rules = resolve_waits(plan.robots, task_space=task_space, overrides=wait_conditions)
    by_id = {tp.robot: tp for tp in plan.robots}

    def run(
        where: Backend, *, with_human: bool, scales: Mapping[str, float] | None = None
    ) -> LockstepResult:
        def make(rid: str, hook: ReleaseHook) -> MotionSampler:
            robot = by_id[rid].params
            mine = [h for h in inputs if h.robot == rid] if with_human else []
            ctl: CommandHook | None = (
                SharedController(mine, p.control, v_max=robot.max_speed) if mine else None
            )
            if with_human and policy is not None and scales is None:
                if mine:
                    raise InputError(
                        "give either a timeline of human inputs or a reactive policy, not both",
                        source="human",
                    )
                ctl = policy.controller(rid, p.control, v_max=robot.max_speed)
            return MotionSampler(
                by_id[rid],
                robot,
                frame,
                params=p.profile,
                speed_limits=speed_limits,
                speed_source=speed_source,
                command=ctl,
                speed_scale=1.0 if scales is None else scales[rid],
                release=hook,
            )

        try:
            # the policy watches the executed run; Monte Carlo draws replay the inputs it applied
            watcher = policy if with_human and scales is None else None
            return run_lockstep(
                plan, make, rules, where, site=site, dt=p.profile.dt, observer=watcher
            )
        finally:
            where.close()

    executed_backend = backend or KinematicBackend(reversal_angle_deg=p.profile.reversal_angle_deg)
    result = run(executed_backend, with_human=True)
    if policy is not None:
        inputs = [*inputs, *policy.inputs()]
    nominal = (
        run(KinematicBackend(reversal_angle_deg=p.profile.reversal_angle_deg), with_human=False)
        if inputs or not executed_backend.ideal
        else result
    )
    mc = None
    if p.monte_carlo_samples > 0 and len(ids) > 1:

        def draw(scales: Mapping[str, float]) -> Tracks:
            trs = run(
                KinematicBackend(reversal_angle_deg=p.profile.reversal_angle_deg),
                with_human=True,
                scales=scales,
            ).motions
            return track([trs[rid] for rid in ids], frame)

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
    for w in result.releases:
        if w.delay > 0.05:
            logger.info(
                "robot %s left its wait at %s %.1f s after the planned %.1f s: %s",
                w.robot,
                list(w.at),
                w.delay,
                w.planned_end,
                w.cause,
            )
    return _analyse(
        plan,
        p,
        inputs,
        result.motions,
        nominal.motions,
        blocked=blocked,
        mc=mc,
        releases=result.releases,
        contacts=result.contacts,
        backend=executed_backend.name,
    )


def _analyse(
    plan: Plan,
    p: ControlParams,
    inputs: Sequence[HumanInput],
    executed: Mapping[str, Motion],
    nominal: Mapping[str, Motion],
    *,
    blocked: BoolGrid | None,
    mc: MonteCarloResult | None,
    releases: tuple[WaitRelease, ...] = (),
    contacts: Sequence[ContactEvent] = (),
    backend: str = "kinematic",
) -> ControlRun:
    frame = plan.frame
    trajs = [executed[tp.robot] for tp in plan.robots]
    tracks = track(trajs, frame)
    distances = pairwise_distances(tracks)
    radii = {tp.robot: tp.params.footprint_radius for tp in plan.robots}
    collisions = collisions_between_robots(tracks.t, distances, radii)
    if blocked is not None:
        for r, tr in enumerate(trajs):
            collisions.extend(
                collisions_with_cells(
                    tr.robot.id, tracks.t, tracks.xy[r], radii[tr.robot.id], frame, blocked
                )
            )
    collisions.extend(from_contacts(contacts))
    collisions.sort(key=lambda c: (c.start, c.robots))
    for c in collisions:
        logger.warning(
            "collision (%s) of %s from %.2f s to %.2f s, overlap %.3f m",
            c.kind,
            " and ".join(c.robots),
            c.start,
            c.end,
            c.overlap_m,
        )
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
        plan=plan,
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
        monte_carlo=mc,
        releases=releases,
        collisions=tuple(collisions),
        backend=backend,
    )


def simulate_on_site(
    store: Store,
    site: str,
    plan: Plan,
    *,
    human_inputs: Sequence[HumanInput] = (),
    params: ControlParams | None = None,
    backend: Backend | None = None,
    speed_source: SpeedSource | None = None,
    policy: HumanPolicy | None = None,
) -> ControlRun:
    """:func:`simulate_control` on a site held in the store (its map, current speed limits and
    task space, :func:`sim.site.load_site_model`).

    Raises
    ------
    InputError
        When the plan is not on the site's map (its content hash or frame differ).
    StoreError
        When the store holds no usable grid map for ``site``, or malformed task data.
    PlanningError, SimulationError
        As :func:`simulate_control`.
    """
    model = load_site_model(store, site)
    check_plan_map(plan, model.content_hash, model.frame, where=f"site {site}")
    return simulate_control(
        plan,
        human_inputs=human_inputs,
        params=params,
        site=model,
        backend=backend,
        speed_source=speed_source,
        policy=policy,
    )


def check_plan_map(plan: Plan, content_hash: str | None, frame: GridFrame, *, where: str) -> None:
    """Refuse a plan made on another map than the one it is executed on.

    Raises
    ------
    InputError
        Naming the field (``map.content_hash`` or ``frame``) that differs.
    """
    if plan.map.content_hash and content_hash and plan.map.content_hash != content_hash:
        raise InputError(
            f"the plan was made on map {plan.map.content_hash[:12]}..., {where} has map "
            f"{content_hash[:12]}...: plan again on this map",
            source="plan: map.content_hash",
        )
    if plan.frame != frame:
        raise InputError(
            f"the plan's frame {plan.frame} is not the frame of {where} ({frame})",
            source="plan: frame",
        )


def log_sample(
    motion: Motion, k: int, *, trial: str, robot: str, context: str, signed: bool = True
) -> dict[str, Any]:
    """Sample ``k`` of ``motion`` as a line of replay's velocity log (the fields of
    ``replay.log.LogSample`` and ``robot``): ``v`` the executed body speed, negative when reversing
    (``signed``), else the speed along the path."""
    v = motion.v_body if signed else motion.v
    return {
        "trial": trial,
        "t": round(float(motion.t[k]), 4),
        "v": round(float(v[k]), 4),
        "w": round(float(motion.omega[k]), 4),
        "v_robot": round(float(motion.v_planned[k]), 4),
        "v_human": round(float(motion.increment[k]), 4),
        "x": round(float(motion.x[k]), 4),
        "y": round(float(motion.y[k]), 4),
        "yaw": round(float(motion.heading[k]), 4),
        "context": context,
        "robot": robot,
    }
