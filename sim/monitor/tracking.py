"""Tracking every robot's position over time, their distances, and proximity alerts.

In the paper, "using the integral of velocity curves (often approximated with sample-based
approaches, e.g., Monte Carlo) at a pre-defined sampling rate along the designated path, the
distances of the AMRs can be tracked in real time, with proximity thresholds set to trigger
automated alerts". Here positions come from the sampled profiles
(:class:`planner.velocity.Motion`) on one common time grid; a robot stands at its start
before it leaves and at its goal after it arrives. Distances are between robot centres (m).

An alert for a pair opens when their distance falls below ``threshold_m`` and closes when it rises
to ``threshold_m + hysteresis_m`` or more (or the run ends): a distance hovering around the
threshold gives one alert, not a flicker of them.
"""

from __future__ import annotations

__all__ = [
    "MonteCarloResult",
    "ProximityAlert",
    "Tracks",
    "monte_carlo",
    "occupancy_seconds",
    "pairwise_distances",
    "proximity_alerts",
    "track",
]

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from kg.arrays import FloatArray, IntArray
from kg.grid import GridFrame
from ontology.errors import InputError
from planner.velocity import Motion

Pair = tuple[str, str]


@dataclass(frozen=True)
class Tracks:
    """Positions ``xy[r, k] = (x, y)`` of robot ``robots[r]`` at time ``t[k]``, and its cells."""

    robots: tuple[str, ...]
    t: FloatArray
    xy: FloatArray
    cells: IntArray
    dt: float

    def index(self, robot: str) -> int:
        return self.robots.index(robot)


def track(trajectories: Sequence[Motion], frame: GridFrame, *, end: float | None = None) -> Tracks:
    """All robots on one time grid ``0, dt, ..., end`` (default: the last arrival).

    Raises
    ------
    InputError
        When there is no trajectory or their sampling steps differ.
    """
    if not trajectories:
        raise InputError("no robots to track", source="plan")
    dt = trajectories[0].dt
    if any(abs(tr.dt - dt) > 1e-12 for tr in trajectories):
        raise InputError("trajectories are sampled at different rates", source="rate")
    horizon = max(float(tr.t[-1]) for tr in trajectories) if end is None else end
    steps = round(horizon / dt) + 1
    t = np.arange(steps, dtype=np.float64) * dt
    xy = np.stack([tr.at_times(t) for tr in trajectories])
    return Tracks(
        robots=tuple(tr.robot.id for tr in trajectories),
        t=t,
        xy=xy,
        cells=frame.cells_of(xy),
        dt=dt,
    )


def pairwise_distances(tracks: Tracks) -> dict[Pair, FloatArray]:
    """Centre-to-centre distance series (m) for every pair of robots, keyed ``(a, b)``, a < b."""
    out: dict[Pair, FloatArray] = {}
    for i, j in itertools.combinations(range(len(tracks.robots)), 2):
        a, b = tracks.robots[i], tracks.robots[j]
        diff = tracks.xy[i] - tracks.xy[j]
        key = (a, b) if a < b else (b, a)
        out[key] = np.hypot(diff[:, 0], diff[:, 1])
    return out


@dataclass(frozen=True, slots=True)
class ProximityAlert:
    """Two robots closer than the threshold from ``start`` to ``end`` (s).

    ``cells`` are the cells the two robots were in during the alert; ``t_min`` the time of the
    smallest distance ``min_distance_m``.
    """

    robots: Pair
    start: float
    end: float
    min_distance_m: float
    t_min: float
    threshold_m: float
    cells: tuple[tuple[int, int], ...]

    @property
    def duration(self) -> float:
        return self.end - self.start

    def to_dict(self) -> dict[str, object]:
        return {
            "robots": list(self.robots),
            "start": self.start,
            "end": self.end,
            "min_distance_m": self.min_distance_m,
            "t_min": self.t_min,
        }


def proximity_alerts(
    tracks: Tracks,
    distances: Mapping[Pair, FloatArray],
    *,
    threshold_m: float,
    hysteresis_m: float = 0.25,
) -> list[ProximityAlert]:
    """Alerts with hysteresis for every pair (see the module docstring), in order of start.

    Raises
    ------
    InputError
        For a non-positive threshold or a negative hysteresis.
    """
    if not (math.isfinite(threshold_m) and threshold_m > 0):
        raise InputError(f"threshold must be > 0 m, got {threshold_m!r}", source="threshold_m")
    if not (math.isfinite(hysteresis_m) and hysteresis_m >= 0):
        raise InputError("hysteresis must be >= 0 m", source="hysteresis_m")
    alerts: list[ProximityAlert] = []
    release = threshold_m + hysteresis_m
    for pair, d in distances.items():
        open_at: int | None = None
        for k, value in enumerate(d):
            if open_at is None:
                if value < threshold_m:
                    open_at = k
            elif value >= release:
                alerts.append(_alert(tracks, pair, d, open_at, k, threshold_m))
                open_at = None
        if open_at is not None:
            alerts.append(_alert(tracks, pair, d, open_at, len(d) - 1, threshold_m))
    alerts.sort(key=lambda a: (a.start, a.robots))
    return alerts


def _alert(
    tracks: Tracks, pair: Pair, d: FloatArray, a: int, b: int, threshold_m: float
) -> ProximityAlert:
    window = d[a : b + 1]
    k = a + int(np.argmin(window))
    cells: list[tuple[int, int]] = []
    for robot in pair:
        for r, c in tracks.cells[tracks.index(robot), a : b + 1]:
            cells.append((int(r), int(c)))
    return ProximityAlert(
        robots=pair,
        start=float(tracks.t[a]),
        end=float(tracks.t[b]),
        min_distance_m=float(window.min()),
        t_min=float(tracks.t[k]),
        threshold_m=threshold_m,
        cells=tuple(dict.fromkeys(cells)),
    )


def occupancy_seconds(tracks: Tracks, shape: tuple[int, int]) -> FloatArray:
    """Seconds robots spent in each cell (summed over robots): the time-occupancy heatmap."""
    heat = np.zeros(shape, dtype=np.float64)
    cells = tracks.cells.reshape(-1, 2)
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < shape[0]) & (cells[:, 1] >= 0)
    inside &= cells[:, 1] < shape[1]
    np.add.at(heat, (cells[inside, 0], cells[inside, 1]), tracks.dt)
    return heat


@dataclass(frozen=True)
class MonteCarloResult:
    """Spread of a run over speed uncertainty.

    ``min_distance_m[i]`` is the smallest distance of any pair in draw ``i``; ``alert_rate`` the
    fraction of draws with at least one alert; ``position_std[r, k]`` the standard deviation (m)
    of robot ``r``'s position at ``t[k]`` across draws; ``occupancy`` the mean heatmap;
    ``distance_p05[pair]`` and ``distance_p95[pair]`` the 5th and 95th percentile of the pair's
    distance at ``t[k]`` across draws.
    """

    samples: int
    sigma: float
    seed: int
    min_distance_m: FloatArray
    alert_rate: float
    t: FloatArray
    position_std: FloatArray
    occupancy: FloatArray
    distance_p05: Mapping[Pair, FloatArray] = field(default_factory=dict)
    distance_p95: Mapping[Pair, FloatArray] = field(default_factory=dict)

    def summary(self) -> dict[str, float | int]:
        md = self.min_distance_m
        return {
            "samples": self.samples,
            "speed_sigma": self.sigma,
            "seed": self.seed,
            "min_distance_m_p05": float(np.percentile(md, 5)),
            "min_distance_m_median": float(np.median(md)),
            "min_distance_m_p95": float(np.percentile(md, 95)),
            "alert_rate": self.alert_rate,
            "max_position_std_m": float(self.position_std.max()) if self.position_std.size else 0.0,
        }


def monte_carlo(
    simulate: Callable[[Mapping[str, float]], Tracks],
    robots: Sequence[str],
    shape: tuple[int, int],
    *,
    samples: int,
    sigma: float,
    seed: int,
    threshold_m: float,
    hysteresis_m: float = 0.25,
) -> MonteCarloResult:
    """Re-run ``simulate`` with each robot's speeds scaled by ``N(1, sigma)`` draws.

    ``simulate(scales)`` returns the tracks of one draw (``scales[robot]`` multiplies the robot's
    speed limits); factors are clipped to ``[0.2, 3]``. The draws come from
    ``numpy.random.default_rng(seed)``, so a seed gives the same result every time.

    Raises
    ------
    InputError
        For fewer than one sample or a negative sigma.
    """
    if samples < 1:
        raise InputError("Monte Carlo needs at least one sample", source="samples")
    if not (math.isfinite(sigma) and sigma >= 0):
        raise InputError("speed sigma must be >= 0", source="sigma")
    rng = np.random.default_rng(seed)
    mins = np.empty(samples, dtype=np.float64)
    alerts = 0
    runs: list[Tracks] = []
    for i in range(samples):
        factors = np.clip(rng.normal(1.0, sigma, size=len(robots)), 0.2, 3.0)
        tr = simulate(dict(zip(robots, (float(f) for f in factors), strict=True)))
        dist = pairwise_distances(tr)
        mins[i] = min((float(d.min()) for d in dist.values()), default=math.inf)
        if proximity_alerts(tr, dist, threshold_m=threshold_m, hysteresis_m=hysteresis_m):
            alerts += 1
        runs.append(tr)
    horizon = max(float(r.t[-1]) for r in runs)
    dt = runs[0].dt
    t = np.arange(round(horizon / dt) + 1, dtype=np.float64) * dt
    stacked = np.stack([_pad(r, len(t)) for r in runs])  # (samples, robots, K, 2)
    std = np.sqrt(((stacked - stacked.mean(axis=0)) ** 2).sum(axis=-1).mean(axis=0))
    occupancy = np.mean([occupancy_seconds(r, shape) for r in runs], axis=0)
    p05: dict[Pair, FloatArray] = {}
    p95: dict[Pair, FloatArray] = {}
    names = runs[0].robots
    for i, j in itertools.combinations(range(len(names)), 2):
        diff = stacked[:, i] - stacked[:, j]  # (samples, K, 2)
        spread = np.hypot(diff[..., 0], diff[..., 1])
        key = (names[i], names[j]) if names[i] < names[j] else (names[j], names[i])
        p05[key] = np.percentile(spread, 5, axis=0)
        p95[key] = np.percentile(spread, 95, axis=0)
    return MonteCarloResult(
        samples=samples,
        sigma=sigma,
        seed=seed,
        min_distance_m=mins,
        alert_rate=alerts / samples,
        t=t,
        position_std=std,
        occupancy=occupancy,
        distance_p05=p05,
        distance_p95=p95,
    )


def _pad(tracks: Tracks, steps: int) -> FloatArray:
    xy = tracks.xy
    if xy.shape[1] >= steps:
        return xy[:, :steps]
    tail = np.repeat(xy[:, -1:], steps - xy.shape[1], axis=1)
    return np.concatenate([xy, tail], axis=1)
