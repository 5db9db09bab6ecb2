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
robot's top speed). The sampler (:func:`planner.velocity.time_parametrise`) further clips the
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
    "HumanInputs",
    "HumanPolicy",
    "SharedControlParams",
    "SharedController",
    "blend",
    "input_intensity",
]

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Protocol, TypeVar

import numpy as np
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field

from kg.arrays import FloatArray
from ontology.errors import InputError
from planner.velocity import Command, CommandHook

if TYPE_CHECKING:
    from collections.abc import Mapping

    from sim.backend import RobotState

_Num = TypeVar("_Num", float, FloatArray)

MAX_TEXT_CHARS = 10_000


def _id_text(value: Any) -> Any:
    # robot ids written as numbers in hand-made files
    return str(value) if isinstance(value, int) and not isinstance(value, bool) else value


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


def _blank_to_none(value: str | None) -> str | None:
    return value if value is not None and value.strip() else None


_Text = Annotated[str | None, Field(max_length=MAX_TEXT_CHARS), AfterValidator(_blank_to_none)]


class HumanInput(BaseModel):
    """One supervisor input on one robot: an increment held from ``t`` for ``duration`` seconds."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    robot: Annotated[str, Field(min_length=1), BeforeValidator(_id_text)]
    t: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    duration: Annotated[float, Field(gt=0, allow_inf_nan=False)]
    increment: Annotated[float, Field(allow_inf_nan=False)]
    text: _Text = None
    author: _Text = None
    id: _Text = None

    @property
    def end(self) -> float:
        return self.t + self.duration

    def active(self, t: float) -> bool:
        return self.t <= t < self.end


class HumanInputs(BaseModel):
    """The human input document ``{"inputs": [...]}`` (see the module docstring)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    inputs: tuple[HumanInput, ...] = ()

    def check_robots(self, robots: Sequence[str], *, source: str | None = None) -> None:
        """Every input names a robot of ``robots``.

        Raises
        ------
        InputError
            Naming the first input (``inputs[2].robot``) whose robot is not one of them.
        """
        for i, h in enumerate(self.inputs):
            if h.robot not in robots:
                where = f"inputs[{i}].robot"
                raise InputError(
                    f"robot {h.robot!r} is not in the plan (robots: {', '.join(robots)})",
                    source=f"{source}: {where}" if source else where,
                )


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


class HumanPolicy(Protocol):
    """A supervisor who reacts to what the robots do, beside the fixed JSON timeline
    (:class:`HumanInputs`): it watches every step (:meth:`observe`, the executive's
    :class:`sim.executive.StepObserver`), drives each robot's shared control through the
    controller it gives (:meth:`controller`), and afterwards says which inputs it applied
    (:meth:`inputs`), as :class:`HumanInput` with their rationale texts."""

    def observe(self, t: float, states: Mapping[str, RobotState]) -> None: ...

    def controller(
        self, robot: str, params: SharedControlParams, *, v_max: float
    ) -> CommandHook | None: ...

    def inputs(self) -> tuple[HumanInput, ...]: ...
