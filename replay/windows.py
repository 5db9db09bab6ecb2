"""Sliding windows over a trial's velocity, and the pairs and triplets a Siamese encoder uses.

The paper segments one trial's velocity profile with a sliding time window, smooths each window with
a Gaussian filter, and builds positive pairs from consecutive windows and negative pairs from random
ones. Here a positive pair is two consecutive windows of one trial that start in the same context;
a negative pair is a window and one of another context, or one of the same trial at least
``far`` windows away. Neighbouring windows (``|i - j| < far``, ``far >= 2``) are never negatives:
they overlap or touch and show the same motion.

Each window also records where it lies in its context run (time since the run began, time left in
it, the contexts before and after): replay asks for a window at such a place.
"""

from __future__ import annotations

__all__ = [
    "Pair",
    "Window",
    "WindowParams",
    "make_pairs",
    "make_triplets",
    "make_windows",
    "window_matrix",
]

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.ndimage import gaussian_filter1d

from kg.arrays import FloatArray
from ontology.errors import InputError
from replay.log import Trial


@dataclass(frozen=True, slots=True)
class WindowParams:
    """Window length and stride (samples), Gaussian sigma (samples; 0: no smoothing).

    ``far``: the least index distance of a same-trial negative (>= 2; default: windows that do not
    overlap, ``ceil(length / stride)``, at least 2).

    Raises
    ------
    InputError
        For a length < 2, a stride < 1, a negative sigma or a ``far`` below 2.
    """

    length: int = 20
    stride: int = 5
    sigma: float = 1.0
    far: int | None = None

    def __post_init__(self) -> None:
        if self.length < 2:
            raise InputError(f"window length must be >= 2, got {self.length}", source="length")
        if self.stride < 1:
            raise InputError(f"stride must be >= 1, got {self.stride}", source="stride")
        if not (math.isfinite(self.sigma) and self.sigma >= 0):
            raise InputError(f"sigma must be >= 0, got {self.sigma}", source="sigma")
        if self.far is not None and self.far < 2:
            raise InputError(f"far must be >= 2, got {self.far}", source="far")

    @property
    def min_far(self) -> int:
        return self.far if self.far is not None else max(2, math.ceil(self.length / self.stride))


@dataclass(frozen=True)
class Window:
    """``length`` samples of one trial from sample ``start``; ``values`` smoothed, ``raw`` not."""

    trial: str
    index: int
    start: int
    context: str
    since: float
    until: float
    previous: str
    following: str
    values: FloatArray
    raw: FloatArray


class Pair(NamedTuple):
    """Indices of two windows in a window list and whether they are a positive pair."""

    a: int
    b: int
    positive: bool


def smooth(values: FloatArray, sigma: float) -> FloatArray:
    """A Gaussian filter (``sigma`` in samples, edges held) over one window."""
    if sigma <= 0:
        return values.astype(np.float64, copy=True)
    return np.asarray(gaussian_filter1d(values, sigma, mode="nearest"), dtype=np.float64)


def make_windows(trial: Trial, params: WindowParams) -> list[Window]:
    """The sliding windows of one trial (none when it is shorter than a window).

    Windows start every ``stride`` samples, and one more ends with the trial's last sample.

    A window's context is the context of its first sample; ``since``/``until`` are the seconds
    from that context run's start to the window's start and from the window's start to the run's
    end.
    """
    n = len(trial)
    runs = trial.segments()
    run_of = np.empty(n, dtype=np.int64)
    for r, (_, a, b) in enumerate(runs):
        run_of[a:b] = r
    dt = trial.dt
    out: list[Window] = []
    starts = list(range(0, n - params.length + 1, params.stride))
    if starts and starts[-1] != n - params.length:
        starts.append(n - params.length)  # a window ending with the trial: how it stops
    for index, start in enumerate(starts):
        r = int(run_of[start])
        context, a, b = runs[r]
        raw = trial.v[start : start + params.length].astype(np.float64, copy=True)
        out.append(
            Window(
                trial=trial.id,
                index=index,
                start=start,
                context=context,
                since=(start - a) * dt,
                until=(b - start) * dt,
                previous=runs[r - 1][0] if r > 0 else "",
                following=runs[r + 1][0] if r + 1 < len(runs) else "",
                values=smooth(raw, params.sigma),
                raw=raw,
            )
        )
    return out


def window_matrix(windows: Sequence[Window], *, raw: bool = False) -> FloatArray:
    """``(n, length)`` values of the windows."""
    if not windows:
        return np.zeros((0, 0))
    return np.stack([w.raw if raw else w.values for w in windows]).astype(np.float64)


def _is_negative(wa: Window, wb: Window, far: int) -> bool:
    if wa.context != wb.context:
        return not (wa.trial == wb.trial and abs(wa.index - wb.index) < far)
    return wa.trial == wb.trial and abs(wa.index - wb.index) >= far


def _positives(windows: Sequence[Window]) -> list[tuple[int, int]]:
    out: list[tuple[int, int]] = []
    for i in range(len(windows) - 1):
        a, b = windows[i], windows[i + 1]
        if a.trial == b.trial and b.index == a.index + 1 and a.context == b.context:
            out.append((i, i + 1))
    return out


def _negative_for(
    i: int, windows: Sequence[Window], far: int, rng: np.random.Generator, tries: int = 64
) -> int | None:
    n = len(windows)
    for j in rng.integers(0, n, size=tries):
        if _is_negative(windows[i], windows[int(j)], far):
            return int(j)
    candidates = [j for j in range(n) if _is_negative(windows[i], windows[j], far)]
    return int(rng.choice(candidates)) if candidates else None


def make_pairs(
    windows: Sequence[Window],
    params: WindowParams,
    *,
    negatives_per_positive: int = 1,
    seed: int = 0,
) -> list[Pair]:
    """Positive pairs (consecutive windows, same trial and context) and sampled negatives.

    Negatives are windows of another context or of the same trial at least ``params.min_far``
    windows away; a neighbouring window is never a negative.
    """
    rng = np.random.default_rng(seed)
    far = params.min_far
    out: list[Pair] = []
    for a, b in _positives(windows):
        out.append(Pair(a, b, True))
        for _ in range(negatives_per_positive):
            j = _negative_for(a, windows, far, rng)
            if j is not None:
                out.append(Pair(a, j, False))
    return out


def make_triplets(
    windows: Sequence[Window], params: WindowParams, *, seed: int = 0
) -> list[tuple[int, int, int]]:
    """``(anchor, positive, negative)``: the positive the next window, the negative as above."""
    rng = np.random.default_rng(seed)
    far = params.min_far
    out: list[tuple[int, int, int]] = []
    for a, b in _positives(windows):
        j = _negative_for(a, windows, far, rng)
        if j is not None:
            out.append((a, b, j))
    return out
