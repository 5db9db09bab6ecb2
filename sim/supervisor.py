"""A scripted supervisor who knows the site's hidden truth and corrects robots as a person would.

The hidden truth (:class:`HiddenTruth`, a JSON file next to the site's data) says what the site
model does not: a stretch that is really muddy (safe only below some speed), a debris hazard
where no robot should drive. Only this supervisor ever reads it: the planner, the NLP and the
store never see it; the supervisor is given no store either, so its policy can depend only on
what the robots do against the truth.

During a run the executive shows it the robots' states after every step
(:class:`sim.executive.StepObserver`); it reacts like a person at a joystick:

- a robot that drives faster than ``max_speed + speed_tolerance`` inside a ``slow`` area, or
  faster than ``crawl_speed`` within its footprint radius of a ``keep_out`` area, for
  ``reaction_s`` seconds (the supervisor's reaction delay), gets a correction: a negative
  velocity increment (in ``notch`` steps) that brings the pooled velocity of the shared-control
  law (:func:`sim.shared_control.blend`) down to ``aim`` times the safe speed, held while the
  robot is in the area and for at least ``correction_s`` seconds, released ``release_s`` after
  it left;
- when the robot is still too fast under a held correction, the supervisor pushes harder: a new
  input (a new intervention);
- each input carries a rationale chosen from a phrase bank (``sim/data/supervisor_phrases.json``)
  in varied wording; :meth:`ScriptedSupervisor.rationale` answers a rationale request for an
  input with the text, where the robot was and (where the truth says the supervisor marks the
  place on the map) a radius around it.
"""

from __future__ import annotations

__all__ = [
    "HiddenTruth",
    "PhraseBank",
    "Rationale",
    "ScriptedSupervisor",
    "SupervisorParams",
    "TruthArea",
    "load_phrase_bank",
    "load_truth",
]

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Annotated, Literal, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from kg.grid import Cell, GridFrame, Pose
from ontology.errors import InputError
from planner.velocity import Command, CommandHook
from sim.backend import RobotState
from sim.shared_control import HumanInput, SharedControlParams, blend, input_intensity

PHRASES = Path(__file__).parent / "data" / "supervisor_phrases.json"

_Span = tuple[Annotated[int, Field(ge=0)], Annotated[int, Field(ge=0)]]


class TruthArea(BaseModel):
    """One thing the supervisor knows about a place: a cell box ``rows`` x ``cols`` (inclusive)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = Field(min_length=1)
    kind: Literal["slow", "keep_out"]
    rows: _Span
    cols: _Span
    max_speed: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    phrases: str = Field(min_length=1, description="the phrase bank's key for the rationale")
    mark_radius_m: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    """How far around the robot the supervisor marks the place on the map when it explains
    (``None``: it only says "here", the place is where the robot is)."""

    @model_validator(mode="after")
    def _check(self) -> TruthArea:
        if self.rows[0] > self.rows[1] or self.cols[0] > self.cols[1]:
            raise ValueError("rows and cols are [min, max] with min <= max")
        if self.kind == "slow" and self.max_speed is None:
            raise ValueError("a slow area needs max_speed")
        return self

    def contains(self, cell: Cell) -> bool:
        return self.rows[0] <= cell.row <= self.rows[1] and self.cols[0] <= cell.col <= self.cols[1]

    def distance_m(self, pose: Pose, frame: GridFrame) -> float:
        """Metres from ``pose`` to the area's cells (0 inside)."""
        a = frame.center((self.rows[0], self.cols[0]))
        b = frame.center((self.rows[1], self.cols[1]))
        half = frame.resolution / 2
        x0, x1 = min(a.x, b.x) - half, max(a.x, b.x) + half
        y0, y1 = min(a.y, b.y) - half, max(a.y, b.y) + half
        dx = max(x0 - pose.x, 0.0, pose.x - x1)
        dy = max(y0 - pose.y, 0.0, pose.y - y1)
        return math.hypot(dx, dy)


class HiddenTruth(BaseModel):
    """The hidden-truth file: ``{"site": IRI, "author": ..., "areas": [TruthArea, ...]}``."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    site: str = Field(min_length=1)
    author: str = "site supervisor"
    areas: tuple[TruthArea, ...] = Field(min_length=1)


class PhraseBank(BaseModel):
    """Rationale wordings by kind; ``{speed}`` is replaced by the area's safe speed."""

    model_config = ConfigDict(frozen=True)

    phrases: dict[str, tuple[str, ...]]

    def pick(self, key: str, rng: np.random.Generator, *, avoid: str | None = None) -> str:
        options = self.phrases.get(key)
        if not options:
            raise InputError(f"the phrase bank has no phrases for {key!r}", source="phrases")
        choices = [p for p in options if p != avoid] or list(options)
        return choices[int(rng.integers(len(choices)))]


def _read_json(path: Path, what: str) -> object:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"cannot read the {what}: {exc}", source=str(path)) from exc
    except json.JSONDecodeError as exc:
        raise InputError(
            f"not JSON: {exc.msg}", source=str(path), line=exc.lineno, column=exc.colno
        ) from exc


def load_truth(path: str | Path) -> HiddenTruth:
    """Read a hidden-truth file.

    Raises
    ------
    InputError
        For a missing or malformed file, naming the field.
    """
    p = Path(path)
    try:
        return HiddenTruth.model_validate(_read_json(p, "hidden truth"))
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(x) for x in err["loc"])
        raise InputError(f"{where}: {err['msg']}", source=str(p)) from exc


@cache
def load_phrase_bank(path: Path = PHRASES) -> PhraseBank:
    """The supervisor's phrase bank (default: the package's own)."""
    doc = _read_json(path, "phrase bank")
    if not isinstance(doc, dict):
        raise InputError("the phrase bank is a JSON object", source=str(path))
    entries = {k: tuple(v) for k, v in doc.items() if not k.startswith("_")}
    return PhraseBank(phrases=entries)


@dataclass(frozen=True, slots=True)
class SupervisorParams:
    """How the scripted supervisor reacts (see the module docstring); times in s, speeds in m/s."""

    reaction_s: float = 1.0
    correction_s: float = 4.0
    release_s: float = 1.5
    speed_tolerance: float = 0.05
    crawl_speed: float = 0.1
    notch: float = 0.05
    aim: float = 0.8
    """The fraction of the safe speed a correction aims at (people brake below the limit)."""
    keep_out_margin_m: float = 0.25
    seed: int = 0


class Rationale(NamedTuple):
    """The supervisor's answer to a rationale request for one of its inputs."""

    robot: str
    text: str
    t: float
    pose: Pose
    radius_m: float | None
    area: str


@dataclass
class _Correction:
    robot: str
    area: TruthArea
    start: float
    increment: float
    text: str
    pose: Pose
    last_inside: float
    end: float | None = None

    def until(self, params: SupervisorParams) -> float:
        return max(self.start + params.correction_s, self.last_inside + params.release_s)

    def active(self, t: float) -> bool:
        return self.start <= t and (self.end is None or t < self.end)


class ScriptedSupervisor:
    """The reactive policy (:class:`sim.shared_control.HumanPolicy`) of a supervisor who knows
    ``truth``. ``frame`` is the site map's; ``radii`` the robots' footprint radii (m).

    It is given the truth, the map frame and the robots' sizes, never a store.
    """

    def __init__(
        self,
        truth: HiddenTruth,
        frame: GridFrame,
        radii: Mapping[str, float],
        *,
        params: SupervisorParams | None = None,
        bank: PhraseBank | None = None,
        id_prefix: str = "sup",
    ) -> None:
        self.truth = truth
        self.frame = frame
        self.radii = dict(radii)
        self.params = params or SupervisorParams()
        self.bank = bank or load_phrase_bank()
        for area in truth.areas:
            self.bank.pick(area.phrases, np.random.default_rng(0))  # every key is in the bank
        self._rng = np.random.default_rng(self.params.seed)
        self._id_prefix = id_prefix
        self._onset: dict[str, tuple[str, float]] = {}
        self._open: dict[str, _Correction] = {}
        self._done: list[_Correction] = []
        self._last_text: str | None = None
        self._share: dict[str, float] = {}

    # -- watching --------------------------------------------------------------------------------

    def _target(self, area: TruthArea) -> float:
        if area.kind == "slow":
            assert area.max_speed is not None
            return area.max_speed
        return self.params.crawl_speed

    def _near(self, area: TruthArea, robot: str, pose: Pose, cell: Cell) -> bool:
        if area.kind == "slow":
            return area.contains(cell)
        reach = self.radii.get(robot, 0.0) + self.params.keep_out_margin_m
        return area.distance_m(pose, self.frame) <= reach

    def _violated(self, robot: str, state: RobotState) -> TruthArea | None:
        cell = self.frame.cell_of(state.pose.x, state.pose.y)
        speed = abs(state.v)
        for area in self.truth.areas:
            if not self._near(area, robot, state.pose, cell):
                continue
            if speed > self._target(area) + self.params.speed_tolerance:
                return area
        return None

    def observe(self, t: float, states: Mapping[str, RobotState]) -> None:
        """React to the robots' states at ``t`` (the executive calls this after every step)."""
        p = self.params
        for robot, state in states.items():
            cell = self.frame.cell_of(state.pose.x, state.pose.y)
            current = self._open.get(robot)
            if current is not None:
                if self._near(current.area, robot, state.pose, cell):
                    current.last_inside = t
                if t >= current.until(p):
                    current.end = t
                    self._done.append(current)
                    del self._open[robot]
                    current = None
            area = self._violated(robot, state)
            if area is None:
                self._onset.pop(robot, None)
                continue
            seen = self._onset.get(robot)
            if seen is None or seen[0] != area.name:
                self._onset[robot] = (area.name, t)
                continue
            if t - seen[1] < p.reaction_s - 1e-9:
                continue
            self._onset.pop(robot, None)
            started = self._start(robot, area, t, state)
            if current is not None:  # still too fast under a held correction: push harder
                current.end = t
                self._done.append(current)
            self._open[robot] = started

    def _start(self, robot: str, area: TruthArea, t: float, state: RobotState) -> _Correction:
        p = self.params
        share = self._share.get(robot, 0.5)
        held = self._held(robot, t)
        # the increment that brings the pooled velocity down to the safe speed, in notches
        needed = (abs(state.v) - p.aim * self._target(area)) / share + held
        steps = max(1, math.ceil(needed / p.notch - 1e-9))
        text = self.bank.pick(area.phrases, self._rng, avoid=self._last_text)
        self._last_text = text
        speed = f"{area.max_speed:g}" if area.max_speed is not None else ""
        return _Correction(
            robot=robot,
            area=area,
            start=t,
            increment=round(-steps * p.notch, 6),
            text=text.replace("{speed}", speed),
            pose=state.pose,
            last_inside=t,
        )

    def _held(self, robot: str, t: float) -> float:
        """The magnitude of the correction held on ``robot`` just before ``t``."""
        c = self._open.get(robot)
        return -c.increment if c is not None and c.start <= t else 0.0

    # -- acting ----------------------------------------------------------------------------------

    def increment_at(self, robot: str, t: float) -> float:
        """The supervisor's increment on ``robot`` at ``t`` (input units)."""
        total = sum(c.increment for c in self._done if c.robot == robot and c.active(t))
        c = self._open.get(robot)
        if c is not None and c.active(t):
            total += c.increment
        return total

    def controller(
        self, robot: str, params: SharedControlParams, *, v_max: float
    ) -> CommandHook | None:
        """The shared-control hook of ``robot``: the pooling law with this supervisor's input."""
        self._share[robot] = params.human_share * params.gain

        def command(t: float, v_robot: float) -> Command:
            u = self.increment_at(robot, t)
            if u == 0.0:
                return Command(v_robot, 0.0, 0.0)
            return Command(
                blend(v_robot, u, params, v_max=v_max),
                params.gain * u,
                input_intensity(u, params, v_max=v_max),
            )

        return command

    # -- afterwards ------------------------------------------------------------------------------

    def _all(self) -> list[_Correction]:
        out = list(self._done)
        for c in self._open.values():
            out.append(c)
        return sorted(out, key=lambda c: (c.start, c.robot))

    def inputs(self) -> tuple[HumanInput, ...]:
        """The inputs applied so far (one per intervention), with their rationale texts."""
        out = []
        for i, c in enumerate(self._all()):
            end = c.end if c.end is not None else c.until(self.params)
            out.append(
                HumanInput(
                    robot=c.robot,
                    t=c.start,
                    duration=max(end - c.start, 1e-3),
                    increment=c.increment,
                    text=c.text,
                    author=self.truth.author,
                    id=f"{self._id_prefix}-{i + 1}",
                )
            )
        return tuple(out)

    def rationale(self, index: int) -> Rationale:
        """The answer to a rationale request for input ``index`` of :meth:`inputs`: what the
        supervisor typed, where the robot was, and for a hazard the radius it marks there.

        Raises
        ------
        InputError
            For an index that is not one of its inputs.
        """
        corrections = self._all()
        if not 0 <= index < len(corrections):
            raise InputError(f"no input {index} (there are {len(corrections)})", source="input")
        c = corrections[index]
        return Rationale(c.robot, c.text, c.start, c.pose, c.area.mark_radius_m, c.area.name)
