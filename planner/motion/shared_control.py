"""Convergent shared control: the robot's velocity and the supervisor's increments, pooled.

The paper proposes "a shared control framework with an average pooling of velocities from human
agency (scaled as increments) and robotic autonomy (scaled in absolute terms)", in which, "rather
than allowing human interventions to override robotic decisions, the proposed shared control
integrates human inputs as tributaries that converge with autonomous decisions to produce a
collaborative output forwarded to the robot's actuators".

The law implemented here, per time step, for a robot with autonomous velocity ``v_r`` (absolute,
m/s) and a human input ``u`` (an increment, in input units)::

    v_h    = v_r + g * u                                   # the human's velocity: an increment
    v_exec = clip((w_r * v_r + w_h * v_h) / (w_r + w_h), 0, v_max)
           = clip(v_r + w_h / (w_r + w_h) * g * u, 0, v_max)
    I      = clip(|g * u| / u_sat, 0, 1)                   # intensity of the human input

``g`` is the input gain in m/s per input unit (1.0: the input file's increments are already m/s; a
keyboard or gamepad step would use its own scale, the paper's "input scaling values [...] to map
keyboard inputs to linear and angular velocities"); ``w_r``, ``w_h`` the pooling weights (equal
weights: the plain average); ``u_sat`` the increment at which the intensity saturates (default: the
robot's top speed). The sampler (:func:`planner.motion.profiles.time_parametrise`) further clips the
executed velocity to the robot's acceleration limit, the per-cell speed limits and what it needs to
stop at the next wait. Without human input ``v_exec = v_r`` and ``I = 0``.

Human input file::

    {"inputs": [{"robot": "amr2", "t": 12.0, "duration": 6.0, "increment": -0.4,
                 "text": "loose gravel by the gate, slow down", "author": "...", "id": "..."}]}

``t`` and ``duration`` in seconds from the start of the plan, ``increment`` in input units (m/s with
the default gain); ``text``, ``author`` and ``id`` are optional.
"""

from __future__ import annotations

__all__ = [
    "HumanInput",
    "SharedControlParams",
    "SharedController",
    "blend",
    "input_intensity",
    "parse_human_inputs",
    "read_human_inputs",
]

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from ontology.errors import InputError
from planner.motion.profiles import Command

FloatArray = npt.NDArray[np.float64]
_Num = TypeVar("_Num", float, FloatArray)

_INPUT_FIELDS = frozenset({"robot", "t", "duration", "increment", "text", "author", "id"})
MAX_TEXT_CHARS = 10_000


@dataclass(frozen=True, slots=True)
class SharedControlParams:
    """Weights and scales of the pooling law (see the module docstring).

    Parameters
    ----------
    robot_weight, human_weight
        ``w_r`` and ``w_h`` (>= 0, not both 0). Equal weights are the paper's average pooling.
    gain
        ``g``: metres per second per input unit.
    intensity_saturation
        ``u_sat`` in m/s: the increment magnitude of intensity 1 (``None``: the robot's top speed).

    Raises
    ------
    InputError
        For a negative weight, both weights zero, or a non-positive gain or saturation.
    """

    robot_weight: float = 0.5
    human_weight: float = 0.5
    gain: float = 1.0
    intensity_saturation: float | None = None

    def __post_init__(self) -> None:
        if self.robot_weight < 0 or self.human_weight < 0:
            raise InputError("pooling weights must be >= 0", source="weights")
        if self.robot_weight + self.human_weight <= 0:
            raise InputError("pooling weights must not both be 0", source="weights")
        if not (math.isfinite(self.gain) and self.gain > 0):
            raise InputError(f"gain must be positive, got {self.gain!r}", source="gain")
        if self.intensity_saturation is not None and not self.intensity_saturation > 0:
            raise InputError("intensity saturation must be positive", source="intensity")

    @property
    def human_share(self) -> float:
        """``w_h / (w_r + w_h)``: the fraction of the human's increment that reaches the wheels."""
        return self.human_weight / (self.robot_weight + self.human_weight)


def blend(v_robot: _Num, increment: _Num, params: SharedControlParams, *, v_max: float) -> _Num:
    """The executed velocity of the pooling law: ``clip(v_r + w_h/(w_r+w_h) * g * u, 0, v_max)``.

    Works element-wise on arrays.

    Examples
    --------
    >>> round(blend(0.8, -0.4, SharedControlParams(), v_max=1.0), 9)
    0.6
    >>> blend(0.8, -0.4, SharedControlParams(robot_weight=1, human_weight=3), v_max=1.0)
    0.5
    """
    w_r, w_h = params.robot_weight, params.human_weight
    v_human = v_robot + params.gain * increment
    pooled = (w_r * v_robot + w_h * v_human) / (w_r + w_h)
    if isinstance(pooled, np.ndarray):
        return np.clip(pooled, 0.0, v_max)
    return min(max(float(pooled), 0.0), v_max)


def input_intensity(increment: _Num, params: SharedControlParams, *, v_max: float) -> _Num:
    """The human input's intensity ``clip(|g u| / u_sat, 0, 1)`` (``u_sat`` defaults to ``v_max``).

    Examples
    --------
    >>> input_intensity(-0.4, SharedControlParams(), v_max=0.8)
    0.5
    """
    sat = params.intensity_saturation or v_max
    value = np.abs(params.gain * np.asarray(increment, dtype=np.float64)) / sat
    out = np.clip(value, 0.0, 1.0)
    if isinstance(increment, np.ndarray):
        return out
    return float(out)


@dataclass(frozen=True, slots=True)
class HumanInput:
    """One supervisor input on one robot: an increment held from ``t`` for ``duration`` seconds."""

    robot: str
    t: float
    duration: float
    increment: float
    text: str | None = None
    author: str | None = None
    id: str | None = None

    @property
    def end(self) -> float:
        return self.t + self.duration

    def active(self, t: float) -> bool:
        return self.t <= t < self.end


class SharedController:
    """The pooling law for one robot and its human inputs, as a sampler command hook.

    Overlapping inputs add their increments. Inputs apply while ``t <= time < t + duration``.
    """

    def __init__(
        self,
        inputs: Iterable[HumanInput],
        params: SharedControlParams,
        *,
        v_max: float,
    ) -> None:
        self.inputs = tuple(inputs)
        self.params = params
        self.v_max = v_max

    def increment_at(self, t: float) -> float:
        """The summed raw increment (input units) active at ``t``."""
        return sum(h.increment for h in self.inputs if h.active(t))

    def __call__(self, t: float, v_robot: float) -> Command:
        u = self.increment_at(t)
        if u == 0.0:
            return Command(v_robot, 0.0, 0.0)
        return Command(
            blend(v_robot, u, self.params, v_max=self.v_max),
            self.params.gain * u,
            input_intensity(u, self.params, v_max=self.v_max),
        )


def _fail(message: str, source: str | None, field: str) -> InputError:
    return InputError(message, source=f"{source}: {field}" if source else field)


def _number(obj: Mapping[str, Any], key: str, source: str | None, field: str) -> float:
    value = obj.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _fail(f"expected a finite number, got {value!r}", source, f"{field}.{key}")
    return float(value)


def _opt_text(obj: Mapping[str, Any], key: str, source: str | None, field: str) -> str | None:
    value = obj.get(key)
    if value is None:
        return None
    if not isinstance(value, str):
        raise _fail("expected a string", source, f"{field}.{key}")
    if len(value) > MAX_TEXT_CHARS:
        raise _fail(f"longer than {MAX_TEXT_CHARS} characters", source, f"{field}.{key}")
    return value if value.strip() else None


def parse_human_inputs(
    doc: Any, *, source: str | None = None, robots: Sequence[str] | None = None
) -> list[HumanInput]:
    """The human inputs of a document ``{"inputs": [...]}`` (see the module docstring).

    Parameters
    ----------
    doc
        Parsed JSON.
    source
        File name for messages.
    robots
        When given, every input must name one of these robots.

    Raises
    ------
    InputError
        For a missing or malformed field, an unknown key, a negative time or duration, or an
        unknown robot; the message names the file and the field.
    """
    if not isinstance(doc, Mapping) or not isinstance(doc.get("inputs"), Sequence):
        raise _fail("expected an object with an 'inputs' list", source, "inputs")
    out: list[HumanInput] = []
    for i, obj in enumerate(doc["inputs"]):
        field = f"inputs[{i}]"
        if not isinstance(obj, Mapping):
            raise _fail("expected an object", source, field)
        unknown = sorted(set(obj) - _INPUT_FIELDS)
        if unknown:
            raise _fail(f"unknown key(s) {unknown} (known: {sorted(_INPUT_FIELDS)})", source, field)
        robot = obj.get("robot")
        if isinstance(robot, int) and not isinstance(robot, bool):
            robot = str(robot)
        if not isinstance(robot, str) or not robot.strip():
            raise _fail("missing robot id", source, f"{field}.robot")
        if robots is not None and robot not in robots:
            raise _fail(
                f"robot {robot!r} is not in the plan (robots: {', '.join(robots)})",
                source,
                f"{field}.robot",
            )
        t = _number(obj, "t", source, field)
        duration = _number(obj, "duration", source, field)
        if t < 0:
            raise _fail("t must be >= 0", source, f"{field}.t")
        if duration <= 0:
            raise _fail("duration must be > 0", source, f"{field}.duration")
        out.append(
            HumanInput(
                robot=robot,
                t=t,
                duration=duration,
                increment=_number(obj, "increment", source, field),
                text=_opt_text(obj, "text", source, field),
                author=_opt_text(obj, "author", source, field),
                id=_opt_text(obj, "id", source, field),
            )
        )
    return out


def read_human_inputs(path: str | Path, *, robots: Sequence[str] | None = None) -> list[HumanInput]:
    """Read a human-input JSON file.

    Raises
    ------
    InputError
        When the file is not JSON (line and column given) or not a human-input document.
    OSError
        When the file cannot be read.
    """
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InputError(
            f"not valid JSON: {exc.msg}", source=str(p), line=exc.lineno, column=exc.colno
        ) from exc
    return parse_human_inputs(doc, source=str(p), robots=robots)
