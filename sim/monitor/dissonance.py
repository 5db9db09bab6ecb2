"""Cognitive dissonance: the gap between what the robot believed and what was executed.

The paper "defines cognitive dissonance as an abstracted form of a robotic internal state variable
and factorizes it based on the intensity of human inputs": it arises "from discrepancies between
its self-belief in the decision space and the final actions convergent with human input", and "the
factorized cognitive dissonance of mobile robot reasoning and action (as parameterized by the
intensity of human inputs) is demonstrated using a contour plot".

Per time step, with the robot's planned (believed) speed ``v_p``, the executed speed ``v_e`` and
the human input's intensity ``I`` in ``[0, 1]``::

    delta = min(1, |v_e - v_p| / (|v_p| + v_0))     # relative discrepancy, belief vs. action
    D     = I ** gamma * delta                      # factorised by the intensity of the input

``v_0`` (m/s) keeps ``delta`` finite when the robot believes it should stand still. ``D`` lies in
``[0, 1]``, is 0 without human input (``I = 0``) and does not decrease as the input grows (both
``I`` and ``|v_e - v_p|`` grow with ``|u|`` until the executed speed is clipped, after which only
``I`` does). The same slow-down weighs more when the robot believed in a lower speed.

A dissonance event is a stretch where ``D >= threshold`` for at least ``min_duration_s``.
"""

from __future__ import annotations

__all__ = [
    "DissonanceEvent",
    "DissonanceParams",
    "DissonanceStats",
    "dissonance",
    "dissonance_events",
    "dissonance_field",
    "dissonance_stats",
]

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from kg.arrays import FloatArray
from ontology.errors import InputError
from sim.shared_control import SharedControlParams, blend


@dataclass(frozen=True, slots=True)
class DissonanceParams:
    """Parameters of the dissonance function and of its events.

    Parameters
    ----------
    softening_speed
        ``v_0`` in m/s (> 0).
    intensity_exponent
        ``gamma`` (> 0); 1 weighs the intensity linearly.
    threshold
        ``D`` at or above which a step counts as dissonant.
    min_duration_s
        Shortest dissonant stretch reported as an event.

    Raises
    ------
    InputError
        When a parameter is out of range.
    """

    softening_speed: float = 0.05
    intensity_exponent: float = 1.0
    threshold: float = 0.1
    min_duration_s: float = 0.5

    def __post_init__(self) -> None:
        if not self.softening_speed > 0:
            raise InputError("softening speed must be > 0", source="softening_speed")
        if not self.intensity_exponent > 0:
            raise InputError("intensity exponent must be > 0", source="intensity_exponent")
        if not 0 < self.threshold <= 1:
            raise InputError("threshold must be in (0, 1]", source="threshold")
        if not (math.isfinite(self.min_duration_s) and self.min_duration_s >= 0):
            raise InputError("minimum duration must be >= 0", source="min_duration_s")


def dissonance(
    v_planned: npt.ArrayLike,
    v_executed: npt.ArrayLike,
    intensity: npt.ArrayLike,
    params: DissonanceParams | None = None,
) -> FloatArray:
    """``D = I**gamma * min(1, |v_e - v_p| / (|v_p| + v_0))``, element-wise.

    Examples
    --------
    >>> round(float(dissonance(0.8, 0.6, 0.5)[()]), 6)  # 0.5 * 0.2 / 0.85
    0.117647
    >>> float(dissonance(0.8, 0.6, 0.0)[()])
    0.0
    """
    p = params or DissonanceParams()
    vp = np.asarray(v_planned, dtype=np.float64)
    ve = np.asarray(v_executed, dtype=np.float64)
    inten = np.clip(np.asarray(intensity, dtype=np.float64), 0.0, 1.0)
    delta = np.minimum(1.0, np.abs(ve - vp) / (np.abs(vp) + p.softening_speed))
    return np.asarray(inten**p.intensity_exponent * delta, dtype=np.float64)


def dissonance_field(
    belief_speeds: FloatArray,
    intensities: FloatArray,
    *,
    control: SharedControlParams,
    v_max: float,
    params: DissonanceParams | None = None,
    slow_down: bool = True,
) -> FloatArray:
    """``D`` over a grid of (robot belief speed, human input intensity), by the pooling law.

    The human's increment of intensity ``I`` is ``-I * u_sat`` (``+`` when ``slow_down`` is
    false), executed through :func:`planner.motion.shared_control.blend`; the result has shape
    ``(len(intensities), len(belief_speeds))`` (rows: intensity), ready for ``contourf``.
    """
    sat = control.intensity_saturation or v_max
    vb, inten = np.meshgrid(belief_speeds, intensities)
    sign = -1.0 if slow_down else 1.0
    increment = sign * inten * sat / control.gain
    executed = blend(vb, increment, control, v_max=v_max)
    return dissonance(vb, executed, inten, params)


@dataclass(frozen=True, slots=True)
class DissonanceEvent:
    """A stretch of one robot's run with ``D >= threshold``.

    ``start`` is the first dissonant sample's time, ``end`` the end of the last one's step.
    ``cells`` are the cells the robot was in; ``inputs`` the indices of the human inputs active
    during the event; ``peak_cell`` where ``D`` peaked.
    """

    robot: str
    start: float
    end: float
    peak: float
    mean: float
    t_peak: float
    peak_cell: tuple[int, int]
    cells: tuple[tuple[int, int], ...]
    inputs: tuple[int, ...]
    planned_speed_at_peak: float
    executed_speed_at_peak: float

    @property
    def duration(self) -> float:
        return self.end - self.start


def dissonance_events(
    robot: str,
    t: FloatArray,
    d: FloatArray,
    cells: npt.NDArray[np.int64],
    *,
    dt: float,
    params: DissonanceParams | None = None,
    input_windows: Sequence[tuple[int, float, float]] = (),
    v_planned: FloatArray | None = None,
    v_executed: FloatArray | None = None,
) -> list[DissonanceEvent]:
    """The events of one robot's dissonance series ``d`` sampled at ``t`` (step ``dt``).

    ``cells`` is ``(len(t), 2)``; ``input_windows`` are ``(index, start, end)`` of the robot's
    human inputs, matched to the events they overlap.
    """
    p = params or DissonanceParams()
    above = d >= p.threshold
    events: list[DissonanceEvent] = []
    if not above.any():
        return events
    edges = np.diff(np.concatenate([[0], above.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)  # exclusive
    for a, b in zip(starts, ends, strict=True):
        start, end = float(t[a]), float(t[b - 1] + dt)
        if end - start < p.min_duration_s - 1e-9:
            continue
        seg = d[a:b]
        k = a + int(np.argmax(seg))
        visited: list[tuple[int, int]] = []
        for r, c in cells[a:b]:
            rc = (int(r), int(c))
            if not visited or visited[-1] != rc:
                visited.append(rc)
        overlapping = tuple(i for i, ws, we in input_windows if ws < end and we > start)
        events.append(
            DissonanceEvent(
                robot=robot,
                start=start,
                end=end,
                peak=float(seg.max()),
                mean=float(seg.mean()),
                t_peak=float(t[k]),
                peak_cell=(int(cells[k][0]), int(cells[k][1])),
                cells=tuple(dict.fromkeys(visited)),
                inputs=overlapping,
                planned_speed_at_peak=float(v_planned[k]) if v_planned is not None else math.nan,
                executed_speed_at_peak=float(v_executed[k]) if v_executed is not None else math.nan,
            )
        )
    return events


@dataclass(frozen=True, slots=True)
class DissonanceStats:
    """Aggregates of a run: mean and peak ``D`` over all robots' active samples, time above."""

    mean: float
    peak: float
    seconds_above: float
    events: int

    def to_dict(self) -> dict[str, float | int]:
        return {
            "mean": self.mean,
            "peak": self.peak,
            "seconds_above": self.seconds_above,
            "events": self.events,
        }


def dissonance_stats(
    series: Mapping[str, FloatArray],
    *,
    dt: float,
    threshold: float,
    events: int,
) -> DissonanceStats:
    """Mean, peak and seconds with ``D >= threshold`` over every robot's samples.

    Each robot's series runs from its start to its arrival, so the mean is over the time robots
    were on their way.
    """
    values = [np.asarray(s, dtype=np.float64) for s in series.values() if len(s)]
    if not values:
        return DissonanceStats(0.0, 0.0, 0.0, events)
    allv = np.concatenate(values)
    return DissonanceStats(
        mean=float(allv.mean()),
        peak=float(allv.max()),
        seconds_above=float(np.count_nonzero(allv >= threshold) * dt),
        events=events,
    )
