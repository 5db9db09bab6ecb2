"""Event-driven release of waits: a robot leaves a wait when its cause holds in the simulation.

A plan's waits have reasons. When a wait exists because of another robot or a precondition, the
kinematic simulation releases it when that cause actually holds in the simulated state, and never
before the wait's planned end (the plan's ``to``):

- ``PathwayClearedBy`` X: X has left the gated region for good (its centre is outside the region
  and past the last cell of its path inside it) and has reached the cell the plan has it in at
  the wait's end (the clearance the plan's footprint check relied on);
- ``WorkspaceFree`` of the waiting robot's own task: no other robot's centre is in the gated
  region, and every robot the plan has in the region during the wait has reached where the plan
  has it at the wait's end;
- ``WorkspaceFree`` kept for another robot X: X has reached where the plan has it at the wait's
  end;
- ``TaskCompleted`` T: T is completed (the robot carrying it out has ended its dwell for T);
- ``ObjectAvailableAt`` O: the tasks that bring O to the zone are completed;
- task T of another robot: T is completed (without a task space, a task wait naming another robot
  waits for that robot's task, one naming no robot is its own dwell);
- robot X (giving way): X has reached the cell the plan has it in at the wait's end.

A *dwell* (a wait whose task is the robot's own: a service at the goal, a hand-over) lasts its
planned duration from the robot's arrival and completes its task when it ends. A wait with no
machine-readable cause keeps the plan's timing (:func:`planner.velocity.planned_release`).
The same rules hold in every Monte Carlo draw.

Causes come from the wait's ``robot`` / ``precondition`` / ``task`` fields
(:class:`planner.plan.Wait`) only; precondition kinds, gated regions and task owners from the
site's task space (:class:`kg.hypergraph.TaskSpace`) when one is given. Without a task space a
precondition wait falls back to its ``robot`` field (plan progress).

Robots are stepped in lockstep (:class:`planner.velocity.MotionSampler`) with an execution
backend (:mod:`sim.backend`) moving them; causes are checked
on the state one sampling step earlier (``1 / rate_hz``), like a controller acting on its last
reading, so the outcome does not depend on the order in which robots are stepped.
"""

from __future__ import annotations

__all__ = [
    "Condition",
    "LockstepResult",
    "Region",
    "RegionCleared",
    "RegionFree",
    "RobotProgress",
    "StepObserver",
    "TasksDone",
    "WaitRelease",
    "WaitRule",
    "resolve_waits",
    "run_lockstep",
]

import logging
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import numpy.typing as npt

from kg.grid import Cell, GridFrame, Pose
from planner.errors import PlanningError
from planner.plan import Plan, TimedPath, Wait
from planner.velocity import Motion, MotionSampler, ReleaseHook
from sim.backend import Backend, ContactEvent, RobotCommand, RobotState

if TYPE_CHECKING:
    from kg.hypergraph import TaskSpace
    from sim.site import SiteModel

logger = logging.getLogger(__name__)

_EPS = 1e-9
#: How long every robot may stand waiting for tasks the backend carries out itself (the twin's
#: arm) before the run counts as stuck: unlike waits on robots, those can still end.
BACKEND_PATIENCE_S = 300.0


@dataclass(frozen=True)
class Region:
    """A set of grid cells (a gated zone)."""

    cells: frozenset[Cell]
    name: str = ""

    @classmethod
    def from_mask(cls, mask: npt.NDArray[np.bool_], name: str = "") -> Region:
        rows, cols = np.nonzero(mask)
        return cls(frozenset(Cell(int(r), int(c)) for r, c in zip(rows, cols, strict=True)), name)

    @classmethod
    def box(cls, rows: tuple[int, int], cols: tuple[int, int], name: str = "") -> Region:
        """The cells ``rows[0]..rows[1]`` x ``cols[0]..cols[1]`` (inclusive)."""
        return cls(
            frozenset(
                Cell(r, c) for r in range(rows[0], rows[1] + 1) for c in range(cols[0], cols[1] + 1)
            ),
            name,
        )

    def __contains__(self, cell: object) -> bool:
        return cell in self.cells


@dataclass(frozen=True)
class RegionCleared:
    """Every robot of ``robots`` has left ``region`` for good (``PathwayClearedBy``)."""

    robots: tuple[str, ...]
    region: Region
    label: str = ""


@dataclass(frozen=True)
class RegionFree:
    """No robot but the waiting one has its centre in ``region`` (``WorkspaceFree``)."""

    region: Region
    label: str = ""


@dataclass(frozen=True)
class TasksDone:
    """Every task of ``tasks`` is completed (its carrying robot has ended its dwell for it)."""

    tasks: tuple[str, ...]
    label: str = ""


@dataclass(frozen=True)
class RobotProgress:
    """Robot ``robot`` has reached entry ``entry`` of its plan path."""

    robot: str
    entry: int
    label: str = ""


Condition = RegionCleared | RegionFree | TasksDone | RobotProgress


@dataclass(frozen=True)
class WaitRule:
    """How one wait of ``robot`` ends: when all ``conditions`` hold (and not before its planned
    end), or -- with no conditions -- by the plan's timing. ``completes`` names the tasks whose
    completion is the end of this wait (a dwell)."""

    robot: str
    wait: Wait
    conditions: tuple[Condition, ...] = ()
    completes: tuple[str, ...] = ()
    cause: str = ""

    @property
    def event_driven(self) -> bool:
        return bool(self.conditions)


@dataclass(frozen=True, slots=True)
class WaitRelease:
    """When a robot actually left a wait of its plan, and why then."""

    robot: str
    at: Cell
    planned_end: float
    arrival: float
    released: float
    event_driven: bool
    cause: str

    @property
    def delay(self) -> float:
        """Seconds after the planned end (0 when it left as planned)."""
        return max(0.0, self.released - self.planned_end)

    def to_dict(self) -> dict[str, Any]:
        return {
            "robot": self.robot,
            "at": list(self.at),
            "planned_end_s": self.planned_end,
            "arrival_s": self.arrival,
            "released_s": self.released,
            "delay_s": self.delay,
            "event_driven": self.event_driven,
            "cause": self.cause,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> WaitRelease:
        return cls(
            robot=str(d["robot"]),
            at=Cell(int(d["at"][0]), int(d["at"][1])),
            planned_end=float(d["planned_end_s"]),
            arrival=float(d["arrival_s"]),
            released=float(d["released_s"]),
            event_driven=bool(d["event_driven"]),
            cause=str(d["cause"]),
        )


# -- resolving the causes ------------------------------------------------------------------------


@dataclass(frozen=True)
class _Cause:
    robot: str | None
    precondition: str | None
    task: str | None


def _cause_of(w: Wait) -> _Cause:
    return _Cause(w.robot, w.precondition, w.task)


def _entry_at(path: TimedPath, t: float) -> int:
    """The last entry of ``path`` the plan has the robot reach by ``t`` (-1: none)."""
    j = -1
    for i, ti in enumerate(path.times):
        if ti <= t + _EPS:
            j = i
    return j


def _progress(path: TimedPath | None, w: Wait, label: str) -> list[Condition]:
    if path is None:
        return []
    j = _entry_at(path, w.end)
    return [] if j < 0 else [RobotProgress(path.robot, j, label)]


def _robot_ids(iris: Iterable[str], space: TaskSpace) -> list[str]:
    out = []
    for iri in iris:
        info = space.robots.get(iri)
        out.append(info.robot_id if info is not None else iri)
    return out


def _task_owners(task: str, space: TaskSpace) -> set[str]:
    """Ids of the mobile robots whose dwell completes ``task`` (an arm's task: its recipient)."""
    info = space.tasks.get(task)
    if info is None:
        return set()
    mobile = [r for r in info.assigned_to if not (r in space.robots and space.robots[r].is_arm)]
    return set(_robot_ids(mobile or list(info.recipient), space))


def _completing_waits(
    paths: Sequence[TimedPath], causes: Mapping[tuple[str, int], _Cause], space: TaskSpace | None
) -> dict[str, tuple[str, int]]:
    """For each task of a wait: the wait (robot, index) whose end completes it."""
    by_task: dict[str, list[tuple[str, int, Wait]]] = {}
    for p in paths:
        for i, w in enumerate(p.waits):
            task = causes[(p.robot, i)].task
            if task is not None:
                by_task.setdefault(task, []).append((p.robot, i, w))
    out: dict[str, tuple[str, int]] = {}
    for task, found in by_task.items():
        if space is not None and task in space.tasks:
            owners = _task_owners(task, space)
            mine = [(r, i) for r, i, _ in found if r in owners]
            if mine:
                out[task] = mine[0]
            continue
        # Without the task space: a wait for a task that names another robot waits for that
        # robot's task; one that names none is its robot's own dwell (the earliest, if several).
        own = [x for x in found if x[2].robot is None or x[2].robot == x[0]]
        if own:
            r, i, _ = min(own, key=lambda x: (x[2].end, -x[2].start))
            out[task] = (r, i)
    return out


def resolve_waits(
    paths: Sequence[TimedPath],
    *,
    task_space: TaskSpace | None = None,
    overrides: Mapping[tuple[str, int], Sequence[Condition]] | None = None,
) -> dict[str, dict[Wait, WaitRule]]:
    """The release rule of every wait of the plan, by robot (see the module docstring).

    Parameters
    ----------
    paths
        The plan's timed paths.
    task_space
        The site's task space: precondition kinds, gated regions, task owners.
    overrides
        Conditions given explicitly for waits ``(robot, index in its waits)``; they replace what
        the wait's cause would give.

    Raises
    ------
    PlanningError
        When a cause can never hold: a robot that must clear a region ends its path inside it.
    """
    by_id = {p.robot: p for p in paths}
    causes = {(p.robot, i): _cause_of(w) for p in paths for i, w in enumerate(p.waits)}
    completing = _completing_waits(paths, causes, task_space)
    out: dict[str, dict[Wait, WaitRule]] = {}
    for p in paths:
        rules: dict[Wait, WaitRule] = {}
        for i, w in enumerate(p.waits):
            if overrides is not None and (p.robot, i) in overrides:
                given = tuple(overrides[(p.robot, i)])
                rule = WaitRule(p.robot, w, given, cause=w.reason or "given conditions")
            else:
                rule = _rule(p, i, w, causes[(p.robot, i)], by_id, completing, task_space)
            _check(rule, by_id)
            rules[w] = rule
            logger.debug(
                "robot %s wait at %s: %s", p.robot, list(w.at), rule.cause or "planned timing"
            )
        out[p.robot] = rules
    return out


def _rule(
    p: TimedPath,
    index: int,
    w: Wait,
    cause: _Cause,
    by_id: Mapping[str, TimedPath],
    completing: Mapping[str, tuple[str, int]],
    space: TaskSpace | None,
) -> WaitRule:
    me = p.robot
    others = {r: path for r, path in by_id.items() if r != me}
    if cause.precondition is not None:
        conds, label = _precondition(p, w, cause, others, completing, space)
        if conds:
            return WaitRule(me, w, tuple(conds), cause=label)
    if cause.task is not None:
        owner = completing.get(cause.task)
        if owner == (me, index):
            return WaitRule(me, w, completes=(cause.task,), cause=f"dwell for task {cause.task}")
        if owner is not None:
            done = TasksDone((cause.task,), f"task {cause.task} completed")
            return WaitRule(me, w, (done,), cause=done.label)
        logger.info(
            "robot %s: task %s of a wait is not in the plan; planned timing", me, cause.task
        )
    if cause.robot is not None and cause.robot in others:
        conds = _progress(others[cause.robot], w, f"{cause.robot} where planned at {w.end:g} s")
        if conds:
            return WaitRule(me, w, tuple(conds), cause=conds[0].label)
    return WaitRule(me, w)


def _precondition(
    p: TimedPath,
    w: Wait,
    cause: _Cause,
    others: Mapping[str, TimedPath],
    completing: Mapping[str, tuple[str, int]],
    space: TaskSpace | None,
) -> tuple[list[Condition], str]:
    iri = cause.precondition
    assert iri is not None
    info = space.preconditions.get(iri) if space is not None else None
    if info is None or space is None:
        # Only the robot it is for is known: keep to the plan's order of the two robots.
        if cause.robot is not None and cause.robot in others:
            label = f"precondition {iri}: {cause.robot} where planned at {w.end:g} s"
            return _progress(others[cause.robot], w, label), label
        return [], ""
    what = f"precondition {iri} ({info.label})"
    mask = np.zeros(space.zone_ids.shape, dtype=bool)
    for z in info.gates:
        mask |= space.zone_mask(z)
    region = Region.from_mask(mask, ", ".join(space.label(z) for z in info.gates))
    if info.kind == "PathwayClearedBy":
        clearing = [r for r in _robot_ids(info.cleared_by, space) if r in others]
        if not clearing or not region.cells:
            return [], ""
        # The gate alone is not the whole of what the plan relied on: it checked the footprints
        # against where the clearing robots are at the wait's end, not just outside the region.
        conds: list[Condition] = [RegionCleared(tuple(clearing), region, what)]
        for r in clearing:
            conds.extend(_progress(others[r], w, f"{what}: {r} as planned"))
        return conds, what
    if info.kind == "WorkspaceFree":
        owners = {r for t in info.applies_to for r in _task_owners(t, space)}
        if p.robot not in owners:
            # Another robot's workspace, kept free for it: let it go first, as planned.
            robot = cause.robot or next((r for r in sorted(owners) if r in others), None)
            if robot is None or robot not in others:
                return [], ""
            return _progress(others[robot], w, f"{what}: {robot} as planned"), what
        conds = [RegionFree(region, what)] if region.cells else []
        for other in others.values():
            if _inside_during(other, region, w.start, w.end):
                conds.extend(_progress(other, w, f"{what}: {other.robot} as planned"))
        return conds, what
    tasks: list[str] = []
    if info.kind == "TaskCompleted":
        tasks = list(info.requires_task)
    elif info.kind == "ObjectAvailableAt":
        for obj in info.requires_object:
            located = space.objects.get(obj)
            if located is not None and set(located.located_in) & set(info.at_zone):
                continue
            tasks.extend(
                t.iri
                for t in space.tasks.values()
                if obj in t.handles and t.to_zone in info.at_zone
            )
    else:
        return [], ""
    known = [t for t in tasks if t in completing]
    for t in set(tasks) - set(known):
        logger.info("%s: task %s has no dwell in the plan, not waited for", what, t)
    return ([TasksDone(tuple(known), what)] if known else []), what


def _inside_during(path: TimedPath, region: Region, t0: float, t1: float) -> bool:
    """Whether the plan has the robot in ``region`` at some time of ``[t0, t1]``."""
    for i, cell in enumerate(path.cells):
        reached = path.times[i]
        left = path.times[i + 1] if i + 1 < len(path.cells) else math.inf
        if cell in region and reached <= t1 + _EPS and left >= t0 - _EPS:
            return True
    return False


def _check(rule: WaitRule, by_id: Mapping[str, TimedPath]) -> None:
    for c in rule.conditions:
        if isinstance(c, RegionCleared):
            for r in c.robots:
                path = by_id.get(r)
                if path is not None and path.cells[-1] in c.region:
                    raise PlanningError(
                        f"robot {rule.robot}: {c.label or 'its wait'} can never hold: {r} ends "
                        f"its path inside {c.region.name or 'the region'}"
                    )


# -- the lockstep simulation ---------------------------------------------------------------------


class StepObserver(Protocol):
    """Something that watches the robots during a run (a reactive supervisor): called with the
    states at ``t = 0`` and after every step, before the samplers decide the next one."""

    def observe(self, t: float, states: Mapping[str, RobotState]) -> None: ...


class _Coordinator:
    def __init__(
        self,
        rules: Mapping[str, Mapping[Wait, WaitRule]],
        frame: GridFrame,
        dt: float,
        backend: Backend,
    ) -> None:
        self.rules = rules
        self.frame = frame
        self.dt = dt
        self.backend = backend
        self.samplers: dict[str, MotionSampler] = {}
        self.poses: dict[str, list[Pose]] = {}
        self.completed: dict[str, float] = {}
        self.releases: list[WaitRelease] = []
        self.blocked: dict[str, str] = {}
        self.backend_held: set[str] = set()  # waiting for a task the backend is carrying out
        self._last_inside: dict[tuple[str, Region], float | None] = {}

    def hook(self, robot: str) -> ReleaseHook:
        def may_leave(waits: Sequence[Wait], arrival: float, t: float) -> bool:
            return self._may_leave(robot, waits, arrival, t)

        return may_leave

    def _backend_says(self, tasks: Sequence[str]) -> bool | None:
        """Whether the backend has seen all ``tasks`` done (None: it models none of them)."""
        seen = [self.backend.task_done(task) for task in tasks]
        known = [x for x in seen if x is not None]
        return None if not known else all(known)

    def _may_leave(self, robot: str, waits: Sequence[Wait], arrival: float, t: float) -> bool:
        rules = self.rules.get(robot, {})
        k = max(round(t / self.dt) - 1, 0)  # the state one step earlier
        for w in waits:
            rule = rules.get(w)
            if rule is not None and rule.event_driven:
                if t < w.end - _EPS:
                    return False
                for c in rule.conditions:
                    if not self._holds(c, robot, k):
                        self.blocked[robot] = rule.cause or w.reason
                        return False
                continue
            # A dwell whose task the backend carries out (an arm's hand-over in the twin) ends
            # when the backend has seen it done; other waits keep the plan's timing.
            done = self._backend_says(rule.completes) if rule is not None else None
            if done is False:
                self.blocked[robot] = rule.cause if rule is not None else w.reason
                self.backend_held.add(robot)
                return False
            if done is None and t < max(w.end, arrival + w.duration) - _EPS:
                return False
        for w in waits:
            rule = rules.get(w)
            for task in rule.completes if rule is not None else ():
                self.completed.setdefault(task, t)
            self.releases.append(
                WaitRelease(
                    robot=robot,
                    at=w.cell,
                    planned_end=w.end,
                    arrival=arrival,
                    released=t,
                    event_driven=rule is not None and rule.event_driven,
                    cause=(rule.cause if rule is not None else "") or w.reason or "planned",
                )
            )
        return True

    def _cell(self, robot: str, k: int) -> Cell:
        poses = self.poses[robot]
        pose = poses[min(k, len(poses) - 1)]
        return self.frame.cell_of(pose.x, pose.y)

    def _last_inside_s(self, robot: str, region: Region) -> float | None:
        key = (robot, region)
        if key not in self._last_inside:
            g = self.samplers[robot].geometry
            inside = [i for i, v in enumerate(g.vertices) if v in region]
            self._last_inside[key] = float(g.s[inside[-1]]) if inside else None
        return self._last_inside[key]

    def _holds(self, c: Condition, me: str, k: int) -> bool:
        if isinstance(c, RobotProgress):
            sampler = self.samplers.get(c.robot)
            if sampler is None:
                return True
            g = sampler.geometry
            target = float(g.s[g.entry_vertex[c.entry]])
            return sampler.s_at(k) >= target - _EPS - sampler.tolerance_m
        if isinstance(c, RegionCleared):
            for r in c.robots:
                if r not in self.samplers:
                    continue
                last = self._last_inside_s(r, c.region)
                if last is not None and self.samplers[r].s_at(k) <= last + _EPS:
                    return False
                if self._cell(r, k) in c.region:
                    return False
            return True
        if isinstance(c, RegionFree):
            return all(self._cell(r, k) not in c.region for r in self.samplers if r != me)
        done = self._backend_says(c.tasks)
        if done is False:
            self.backend_held.add(me)
        if done is not None:
            return done
        done_by = k * self.dt + _EPS
        return all(self.completed.get(task, math.inf) <= done_by for task in c.tasks)


@dataclass(frozen=True)
class LockstepResult:
    """What :func:`run_lockstep` observed: each robot's motion (with the backend's measured poses
    where it is not ideal), the releases of the waits, and the backend's contacts."""

    motions: dict[str, Motion]
    releases: tuple[WaitRelease, ...]
    contacts: tuple[ContactEvent, ...]


def run_lockstep(
    plan: Plan,
    make: Callable[[str, ReleaseHook], MotionSampler],
    rules: Mapping[str, Mapping[Wait, WaitRule]],
    backend: Backend,
    *,
    site: SiteModel | None = None,
    dt: float,
    observer: StepObserver | None = None,
) -> LockstepResult:
    """Step the robots' samplers and the backend together, releasing waits by ``rules``.

    ``make(robot, hook)`` builds the robot's sampler (sampling step ``dt``) with ``hook`` as its
    release hook. At every step each sampler decides its robot's speed from the robot's last
    measured progress, the backend moves the robots, and the samplers observe where they are.
    ``observer`` (optional) sees the backend's states after every step.

    Raises
    ------
    PlanningError
        When the robots' waits hold each other (every robot still on its way stands at a wait
        whose cause cannot change any more), or a robot does not arrive in time.
    SimulationError
        When the backend cannot run the plan.
    """
    ids = plan.ids
    coordinator = _Coordinator(rules, plan.frame, dt, backend)
    samplers = {rid: make(rid, coordinator.hook(rid)) for rid in ids}
    coordinator.samplers = samplers
    states = backend.reset(plan, site)
    for rid in ids:
        samplers[rid].tolerance_m = backend.tolerance_m
        coordinator.poses[rid] = [states[rid].pose]
    if observer is not None:
        observer.observe(0.0, states)
    contacts: list[ContactEvent] = []
    stalled = 0
    k = 0
    while True:
        coordinator.blocked = {}
        coordinator.backend_held = set()
        for rid in ids:
            samplers[rid].step()
        active = [rid for rid in ids if not samplers[rid].done]
        if not active:
            break
        commands = {rid: RobotCommand(samplers[rid].command) for rid in ids}
        states = backend.step(commands, dt)
        k += 1
        if observer is not None:
            observer.observe(k * dt, states)
        contacts.extend(backend.contacts())
        for rid in ids:
            coordinator.poses[rid].append(states[rid].pose)
            if not samplers[rid].done:
                samplers[rid].observe(states[rid].s)
        if all(rid in coordinator.blocked and samplers[rid].waiting for rid in active):
            stalled += 1
            # everyone stood still over two steps: nothing can change -- unless the backend is
            # still carrying out a task someone waits for
            patience = 2
            if coordinator.backend_held & set(active):
                patience = max(2, round(BACKEND_PATIENCE_S / dt))
            if stalled >= patience:
                held = "; ".join(f"{rid} ({coordinator.blocked[rid]})" for rid in active)
                raise PlanningError(f"the robots' waits hold each other for good: {held}")
        else:
            stalled = 0
    releases = sorted(coordinator.releases, key=lambda r: (r.released, r.robot))
    motions = {}
    for rid in ids:
        measured = None
        if not backend.ideal:
            measured = np.array([[p.x, p.y, p.yaw] for p in coordinator.poses[rid]])
        motions[rid] = samplers[rid].motion(measured)
    return LockstepResult(motions, tuple(releases), tuple(contacts))
