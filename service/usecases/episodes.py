"""The loop closed over episodes: text -> store -> plan -> twin -> dissonance -> store -> plan.

:func:`run_episodes` runs the hand-over scenario of a site several times on one store. Episode 1
plans with the site model only; a scripted supervisor who knows the site's hidden truth
(:mod:`sim.supervisor`) watches the run and corrects the robots; every dissonance event asks it
why, and its rationale is ingested with the robot's pose at the time (so the facts land where it
happened). Episodes 2..N plan again with what the store has learned, and replay
(:mod:`replay`) learns the supervisor's velocity profiles from the episodes' logs and drives the
robots' speeds through the planner's ``SpeedSource`` hook. The hidden truth is read here and
handed to the supervisor only: the planner, the NLP and the store never see it.

Each episode writes ``DIR/episode_K/`` (the run, its plots, its replay log, ``episode.json``);
:func:`run_episodes` returns the per-episode rows of ``DIR/summary.json``.
"""

from __future__ import annotations

__all__ = [
    "DEMO_SITES",
    "DemoSite",
    "EpisodeOptions",
    "EpisodeRow",
    "EpisodesResult",
    "Misread",
    "run_episodes",
]

import dataclasses
import datetime as dt
import json
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict

from kg import ensure_ontology
from kg.compile import compile_site
from kg.grid import Cell
from kg.store import Store
from nlp.records import RationaleRecord
from ontology.errors import InputError
from ontology.namespaces import INTERO
from planner.errors import PlanningError
from planner.plan import Plan
from planner.velocity import SpeedSource
from replay.errors import ReplayError
from service.schemas.plan import PlanRequest
from service.schemas.robots import RobotsFile
from service.usecases.ingest import Ingestor
from service.usecases.plan import plan as plan_site
from sim.backend import Backend
from sim.run import ControlParams, ControlRun, check_plan_map, log_sample, simulate_control
from sim.site import SiteModel, TwinSite, load_site_model
from sim.supervisor import HiddenTruth, ScriptedSupervisor, SupervisorParams, load_truth

logger = logging.getLogger(__name__)

StoreFactory = Callable[[], Store]

_REPO = Path(__file__).resolve().parents[2]
SOURCE = "supervisor"
"""Source name of the supervisor's facts (graph ``.../graph/source/supervisor``)."""
OPEN_GROUND = "open ground"
"""The replay context of a cell in no zone."""


@dataclass(frozen=True)
class DemoSite:
    """A site the demo can run: its data files, the hand-over robots and the hidden truth."""

    key: str
    site: str
    data: tuple[Path, ...]
    robots: Path
    truth: Path


DEMO_SITES: dict[str, DemoSite] = {
    "example": DemoSite(
        "example",
        "https://example.org/site/riverside#riverside",
        tuple(_REPO / "examples" / "site" / f for f in ("site.ttl", "robots.ttl", "tasks.ttl")),
        _REPO / "examples" / "handover" / "robots.json",
        _REPO / "examples" / "site" / "hidden_truth.json",
    ),
    "harbour": DemoSite(
        "harbour",
        "https://example.org/site/harbour-yard#yard",
        (_REPO / "tests" / "data" / "harbour_yard.ttl",),
        _REPO / "examples" / "harbour" / "robots.json",
        _REPO / "examples" / "harbour" / "hidden_truth.json",
    ),
}


@dataclass(frozen=True)
class EpisodeOptions:
    """How many episodes, on which backend; replay training settings; the supervisor's."""

    episodes: int = 5
    backend: str = "kinematic"
    seed: int = 0
    replay: bool = True
    replay_epochs: int = 40
    plots: bool = True
    supervisor: SupervisorParams = field(default_factory=SupervisorParams)
    control: ControlParams = field(default_factory=ControlParams)


class EpisodeRow(BaseModel):
    """One row of ``summary.json`` (the schema of issue 15)."""

    model_config = ConfigDict(extra="forbid")

    episode: int
    interventions: int
    human_input_energy: float
    dissonance_mean: float
    dissonance_peak: float
    seconds_above: float
    alerts: int
    min_distance_m: float | None
    collisions: list[dict[str, Any]]
    task_completed: bool
    task_seconds: float | None
    facts_learned: int


@dataclass(frozen=True)
class Misread:
    """A rationale the NLP got wrong: no fact, or a fact about another place than the robot's."""

    episode: int
    text: str
    robot: str
    area: str
    facts: tuple[dict[str, Any], ...]
    reason: str | None
    why: str


@dataclass
class EpisodesResult:
    """What :func:`run_episodes` did: the rows, what each episode learned and ran, timings."""

    site: DemoSite
    backend: str
    rows: list[EpisodeRow]
    runs: list[ControlRun | None]
    """Per episode (``None`` where the run failed)."""
    plans: list[Plan]
    models: list[SiteModel]
    keep_out: list[npt.NDArray[np.bool_]]
    """Per episode: the cells the store's facts (not the site data) keep robots out of."""
    rationales: list[list[dict[str, Any]]]
    misreads: list[Misread]
    truth: HiddenTruth
    wall_seconds: float = 0.0
    replay_model: Path | None = None
    seconds: dict[str, float] = field(default_factory=dict)


def prepare_store(store: Store, site: DemoSite) -> None:
    """Load the ontology and the site's data into ``store`` unless it holds the site already."""
    ensure_ontology(store)
    ask = "ASK { GRAPH ?g { ?s ?p ?o } FILTER(?s = ?site) }"
    from kg.terms import IRI

    if store.ask(ask, bindings={"site": IRI(site.site)}):
        return
    for path in site.data:
        store.load(path)
    logger.info("loaded %s into the store", ", ".join(p.name for p in site.data))


def _backend(name: str) -> Backend | None:
    if name == "kinematic":
        return None
    if name != "pybullet":
        raise InputError(f"unknown backend {name!r} (pybullet or kinematic)", source="--backend")
    try:
        from sim.pybullet.backend import PybulletBackend
    except ImportError as exc:  # pragma: no cover - pybullet is a dependency
        raise InputError(
            f"backend pybullet is not available here ({exc})", source="backend"
        ) from exc
    return PybulletBackend()


def _contexts(store: Store, site: str, model: SiteModel) -> Callable[[Cell], str]:
    """The replay context of a cell as the store knows it now: the terrain a current fact gives
    it (``mud``, ``slippery``, ...), else the label of the zone it is in, else open ground."""
    shape = model.frame.shape
    labels = np.full(shape, OPEN_GROUND, dtype=object)
    space = model.task_space
    if space is not None and space.zone_ids.shape == shape:
        names = np.array(
            [OPEN_GROUND, *(space.label(z).lower() for z in space.zone_order)], dtype=object
        )
        labels = names[space.zone_ids]
    for e in compile_site(store, site).effects:
        if e.is_fact and e.predicate == str(INTERO.hasTerrain):
            labels[e.full_mask(shape)] = e.obj.rsplit("#", 1)[-1].rsplit("/", 1)[-1].lower()

    def context(cell: Cell) -> str:
        if not (0 <= cell.row < shape[0] and 0 <= cell.col < shape[1]):
            return OPEN_GROUND
        return str(labels[cell.row, cell.col])

    return context


def _log_lines(
    run: ControlRun, trial: str, context: Callable[[Cell], str], *, every: int = 1
) -> list[str]:
    """The run in replay's log schema: one trial per robot and stretch of driving
    (``TRIAL/ROBOT/N``; standing at waits is not a velocity profile), every ``every``-th sample."""
    lines = []
    frame = run.frame
    for rid, m in run.trajectories.items():
        cells = frame.cells_of(np.stack([m.x, m.y], axis=1))
        moving = (np.abs(m.v) > 1e-6) | (np.abs(m.v_planned) > 1e-6)
        stretch = 0
        for k in range(len(m.t)):
            if not moving[k]:
                if k > 0 and moving[k - 1]:
                    stretch += 1
                continue
            if k % every:
                continue
            here = context(Cell(int(cells[k, 0]), int(cells[k, 1])))
            sample = log_sample(
                m, k, trial=f"{trial}/{rid}/{stretch}", robot=rid, context=here, signed=False
            )
            lines.append(json.dumps(sample))
    return lines


def _train_replay(
    store: Store, logs: Sequence[Path], out: Path, *, epochs: int, seed: int
) -> tuple[Any, Path]:
    from replay.log import read_logs
    from replay.model import ModelParams, train_model
    from replay.store import register_model, vector_file_for

    trials = [t for t in read_logs(logs) if len(t) > 1]
    model = train_model(trials, params=ModelParams(epochs=epochs), seed=seed)
    path = out / "replay_model.pt"
    model.save(path)
    register_model(store, model, vector_file_for(path))
    return model, path


def _refined_contexts(logs: Sequence[Path], *, share: float = 0.5) -> set[str]:
    """The contexts whose driving the supervisor shaped: in some log, at least ``share`` of the
    samples in the context carry its input (a correction at one spot of a large context, such
    as a crawl past a hazard, is no profile of the context)."""
    out: set[str] = set()
    for path in logs:
        seen: dict[str, list[int]] = {}
        with path.open(encoding="utf-8") as fh:
            for line in fh:
                doc = json.loads(line)
                n = seen.setdefault(str(doc["context"]), [0, 0])
                n[0] += 1
                n[1] += doc["v_human"] != 0
        out |= {c for c, (total, shaped) in seen.items() if shaped >= share * total}
    return out


def _speed_source(
    store: Store, model: Any, plan: Plan, label: Callable[[Cell], str], refined: set[str]
) -> SpeedSource:
    """Replayed speeds where the supervisor refined them (elsewhere the plan's own profile)."""
    from replay.replay import Replayer, ReplaySpeedSource
    from replay.store import StoreRetriever

    replayer = Replayer(model, StoreRetriever(store, model))

    def context(cell: Cell) -> str | None:
        c = label(cell)
        return c if c in refined else None

    return ReplaySpeedSource(
        replayer,
        {p.robot: list(p.cells) for p in plan.robots},
        context,
        resolution=plan.frame.resolution,
    )


def _completed(run: ControlRun, backend: Backend | None) -> bool:
    for m in run.trajectories.values():
        if float(m.s[-1]) < m.geometry.length - max(0.5, run.frame.resolution):
            return False
    outcome = getattr(backend, "outcome", None)
    if callable(outcome):
        got = outcome()
        if not got or not all(o.get("delivered") for o in got):
            return False
    return True


def _row(episode: int, run: ControlRun | None, completed: bool, facts: int) -> EpisodeRow:
    if run is None:
        return EpisodeRow(
            episode=episode,
            interventions=0,
            human_input_energy=0.0,
            dissonance_mean=0.0,
            dissonance_peak=0.0,
            seconds_above=0.0,
            alerts=0,
            min_distance_m=None,
            collisions=[],
            task_completed=False,
            task_seconds=None,
            facts_learned=facts,
        )
    energy = sum(float(np.sum(np.square(m.increment))) * m.dt for m in run.trajectories.values())
    md = run.min_distance()
    stats = run.stats
    return EpisodeRow(
        episode=episode,
        interventions=len(run.human_inputs),
        human_input_energy=round(energy, 4),
        dissonance_mean=round(stats.mean, 5),
        dissonance_peak=round(stats.peak, 5),
        seconds_above=round(stats.seconds_above, 3),
        alerts=len(run.alerts),
        min_distance_m=None if md is None else round(md[0], 4),
        collisions=[c.to_dict() for c in run.collisions],
        task_completed=completed,
        task_seconds=round(max(m.arrival_time for m in run.trajectories.values()), 3),
        facts_learned=facts,
    )


def _requests(run: ControlRun) -> list[int]:
    """The inputs whose rationale the dissonance events ask for (each once, in order)."""
    asked: list[int] = []
    for e in run.events:
        for i in e.inputs:
            if i not in asked:
                asked.append(i)
    return sorted(asked)


def _misread(episode: int, answer: Any, result: Any, model: SiteModel) -> Misread | None:
    """Whether the NLP got the supervisor's rationale wrong: no fact, a place name it could not
    resolve, or (for a rationale that only says "here") facts about another zone than the one
    the robot was in."""

    def miss(why: str) -> Misread:
        facts = tuple(result.facts)
        return Misread(episode, answer.text, answer.robot, answer.area, facts, result.reason, why)

    if not result.facts:
        return miss("no fact")
    unresolved = [
        str(f["place"].get("label"))
        for f in result.facts
        if isinstance(f.get("place"), dict) and not f["place"].get("resolved", True)
    ]
    if unresolved:
        return miss("a place name it could not resolve: " + ", ".join(unresolved))
    subjects = {str(f.get("subject", "")) for f in result.facts}
    if answer.radius_m is not None:
        elsewhere = sorted(x for x in subjects if "/region/" not in x)
        if elsewhere:
            return miss(f"facts about {elsewhere}, not the place marked around the robot")
        return None
    space = model.task_space
    if space is None or not space.zone_order:
        return None
    cell = model.frame.cell_of(answer.pose.x, answer.pose.y)
    rows, cols = space.zone_ids.shape
    z = (
        int(space.zone_ids[cell.row, cell.col])
        if 0 <= cell.row < rows and 0 <= cell.col < cols
        else 0
    )
    if z == 0:
        return None
    zone = space.zone_order[z - 1]
    if zone not in subjects:
        return miss(f"the facts are about {sorted(subjects)}, the robot was in {zone}")
    return None


def run_episodes(
    store: StoreFactory,
    ingestor: Ingestor,
    site: DemoSite,
    out: Path,
    options: EpisodeOptions | None = None,
    *,
    progress: Callable[[str], None] | None = None,
) -> EpisodesResult:
    """Run ``options.episodes`` episodes of the hand-over on ``site`` (see the module docstring).

    Raises
    ------
    InputError
        For a bad hidden-truth or robots file, or an unknown backend.
    StoreError
        When the store fails.
    """
    opts = options or EpisodeOptions()
    if opts.episodes < 1:
        raise InputError(f"episodes must be >= 1, got {opts.episodes}", source="--episodes")
    say = progress or (lambda _msg: None)
    wall0 = time.perf_counter()
    truth = load_truth(site.truth)  # handed to the supervisor only
    robots = RobotsFile.model_validate_json(site.robots.read_text(encoding="utf-8"))
    prepare_store(store(), site)
    out.mkdir(parents=True, exist_ok=True)
    result = EpisodesResult(site, opts.backend, [], [], [], [], [], [], [], truth)
    model: Any = None
    ground: TwinSite | None = None
    logs: list[Path] = []
    seconds = {"plan": 0.0, "run": 0.0, "ingest": 0.0, "replay": 0.0, "plots": 0.0}
    for episode in range(1, opts.episodes + 1):
        here = out / f"episode_{episode}"
        here.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        req = PlanRequest.model_validate({"site": site.site, "robots": robots.robots})
        plan = plan_site(store, req)
        model_now = load_site_model(store(), site.site)
        layers = compile_site(store(), site.site)
        learned = np.zeros(model_now.frame.shape, dtype=np.bool_)
        for e in layers.effects:
            if e.is_fact and e.layer == "blocked":
                learned |= e.full_mask(model_now.frame.shape)
        result.keep_out.append(learned)
        seconds["plan"] += time.perf_counter() - t0
        speed = None
        if model is not None:
            speed = _speed_source(
                store(),
                model,
                plan,
                _contexts(store(), site.site, model_now),
                _refined_contexts(logs),
            )
        supervisor = ScriptedSupervisor(
            truth,
            plan.frame,
            {p.robot: p.params.footprint_radius for p in plan.robots},
            params=dataclasses.replace(opts.supervisor, seed=opts.seed + episode),
            id_prefix=f"{site.key}-ep{episode}",
        )
        backend = _backend(opts.backend)
        t0 = time.perf_counter()
        run: ControlRun | None = None
        if ground is None:
            ground = model_now.twin
        # The twin's ground stays the site as built: what the store learns changes the plans,
        # not the mud under the wheels (the twin would otherwise build learned terrain as physics)
        executed = dataclasses.replace(model_now, twin=ground)
        # a run that has not ended after five times its plan has failed (robots stuck)
        cap = max(300.0, 5.0 * plan.makespan)
        profile = dataclasses.replace(opts.control.profile, max_duration_s=cap)
        try:
            check_plan_map(plan, model_now.content_hash, model_now.frame, where=site.site)
            run = simulate_control(
                plan,
                params=dataclasses.replace(opts.control, profile=profile),
                site=executed,
                backend=backend,
                speed_source=speed,
                policy=supervisor,
            )
        except PlanningError as exc:
            logger.error("episode %d: the run did not finish: %s", episode, exc)
        seconds["run"] += time.perf_counter() - t0
        completed = run is not None and _completed(run, backend)
        # -- rationale requests, ingestion ---------------------------------------------------
        t0 = time.perf_counter()
        answers: list[dict[str, Any]] = []
        facts = 0
        if run is not None:
            started = dt.datetime.now(dt.UTC) - dt.timedelta(
                seconds=max(m.t[-1] for m in run.trajectories.values()) + 5.0
            )
            # the events go to the store without the texts: each rationale is stored once,
            # as the intervention the ingestion below records (with its facts)
            silent = dataclasses.replace(
                run,
                human_inputs=tuple(h.model_copy(update={"text": None}) for h in run.human_inputs),
            )
            silent.write_events(
                store(),
                run_id=f"{site.key}-episode-{episode}-{int(time.time())}",
                started_at=started,
                label=f"demo episode {episode} on {site.site}",
            )
            asked = _requests(run)
            records = []
            for i in asked:
                a = supervisor.rationale(i)
                records.append(
                    (
                        a,
                        RationaleRecord(
                            text=a.text,
                            id=f"{site.key}-ep{episode}-{i + 1}-{int(time.time())}",
                            site=site.site,
                            pose=(a.pose.x, a.pose.y),
                            radius_m=a.radius_m,
                            robot=a.robot,
                            author=truth.author,
                            time=started + dt.timedelta(seconds=a.t),
                        ),
                    )
                )
            if records:
                outcomes, _ = ingestor.ingest([r for _, r in records], source=SOURCE)
                for (a, _rec), o in zip(records, outcomes, strict=True):
                    facts += len(o.result.facts)
                    answers.append(
                        {
                            "robot": a.robot,
                            "t": round(a.t, 2),
                            "text": a.text,
                            "pose": [round(a.pose.x, 2), round(a.pose.y, 2)],
                            "radius_m": a.radius_m,
                            "truth": a.area,
                            "facts": o.result.facts,
                        }
                    )
                    bad = _misread(episode, a, o.result, model_now)
                    if bad is not None:
                        result.misreads.append(bad)
        seconds["ingest"] += time.perf_counter() - t0
        # -- replay: the logs, a model of the supervisor's profiles ---------------------------
        if run is not None:
            trial = f"{site.key}-ep{episode}"
            # labelled with what the store knows after this episode's rationale
            context = _contexts(store(), site.site, model_now)
            log = here / "log.jsonl"
            log.write_text("\n".join(_log_lines(run, trial, context)) + "\n", encoding="utf-8")
            # replay trains on the log at 2 Hz: the profiles a supervisor shapes are slow
            light = here / "replay_train.jsonl"
            every = max(1, round(opts.control.profile.rate_hz / 2))
            light.write_text(
                "\n".join(_log_lines(run, trial, context, every=every)) + "\n", encoding="utf-8"
            )
            logs.append(light)
            if opts.replay and run.human_inputs and episode < opts.episodes:
                t0 = time.perf_counter()
                try:
                    model, path = _train_replay(
                        store(), logs, out, epochs=opts.replay_epochs, seed=opts.seed
                    )
                    result.replay_model = path
                except ReplayError as exc:
                    logger.warning("episode %d: no replay model from these logs: %s", episode, exc)
                seconds["replay"] += time.perf_counter() - t0
        # -- the episode's files -------------------------------------------------------------
        row = _row(episode, run, completed, facts)
        if run is not None:
            t0 = time.perf_counter()
            run.save(here)
            if opts.plots:
                from sim.plots import render_run

                render_run(run, here, only=("velocities", "dissonance"))
            seconds["plots"] += time.perf_counter() - t0
        result.runs.append(run)
        result.plans.append(plan)
        result.models.append(model_now)
        result.rows.append(row)
        result.rationales.append(answers)
        doc = {
            "row": row.model_dump(mode="json"),
            "rationales": answers,
            "replay_used": speed is not None,
            "plan_facts": list(plan.knowledge.facts),
        }
        (here / "episode.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        say(
            f"episode {episode}: {row.interventions} interventions, dissonance mean "
            f"{row.dissonance_mean:.3f} peak {row.dissonance_peak:.2f}, "
            f"{'completed' if row.task_completed else 'NOT completed'} in "
            f"{row.task_seconds} s, {len(row.collisions)} collisions, {facts} facts learned"
        )
    result.wall_seconds = time.perf_counter() - wall0
    result.seconds = {k: round(v, 2) for k, v in seconds.items()}
    return result
