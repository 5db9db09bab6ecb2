"""Tracking: distances of crossing robots, alerts with hysteresis, heatmap, Monte Carlo."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.grid import Cell, GridFrame
from kg.trajectory import RobotParams
from ontology.errors import InputError
from planner.velocity import time_parametrise
from sim.monitor.tracking import (
    Tracks,
    monte_carlo,
    occupancy_seconds,
    pairwise_distances,
    proximity_alerts,
    track,
)
from tests.sim.plandoc import timed

FRAME = GridFrame(rows=11, cols=11, resolution=0.5)


def crossing(speed_b: float = 1.0) -> list:
    a = timed("a", [Cell(5, c) for c in range(11)])
    b = timed("b", [Cell(r, 5) for r in range(11)])
    return [
        time_parametrise(a, RobotParams("a"), FRAME),
        time_parametrise(b, RobotParams("b", max_speed=speed_b), FRAME),
    ]


def test_crossing_robots_distance_and_a_single_alert() -> None:
    trs = crossing()
    tracks = track(trs, FRAME)
    d = pairwise_distances(tracks)[("a", "b")]
    # same profile on perpendicular lines through the crossing at 2.5 m: d = sqrt(2) |2.5 - s|
    s = np.interp(tracks.t, trs[0].t, trs[0].s)
    np.testing.assert_allclose(d, math.sqrt(2) * np.abs(2.5 - s), atol=1e-9)
    alerts = proximity_alerts(tracks, {("a", "b"): d}, threshold_m=1.0, hysteresis_m=0.25)
    assert len(alerts) == 1
    (al,) = alerts
    assert al.robots == ("a", "b")
    assert al.start < al.t_min < al.end
    assert al.min_distance_m == pytest.approx(d.min())
    # opens at the first sample below 1.0, closes at the first one at or above 1.25 after it
    k0 = int(np.flatnonzero(d < 1.0)[0])
    k1 = k0 + int(np.flatnonzero(d[k0:] >= 1.25)[0])
    assert al.start == pytest.approx(tracks.t[k0])
    assert al.end == pytest.approx(tracks.t[k1])
    assert (5, 5) in al.cells


def test_hysteresis_gives_one_alert_for_a_hovering_distance() -> None:
    t = np.arange(200) * 0.1
    dist = 1.0 + 0.1 * np.sin(t * 3.0)  # hovers around the 1.0 m threshold
    dist[:20] = 3.0
    dist[-20:] = 3.0
    xy = np.zeros((2, len(t), 2))
    xy[1, :, 0] = dist
    tracks = Tracks(("a", "b"), t, xy, FRAME.cells_of(xy), 0.1)
    d = pairwise_distances(tracks)
    one = proximity_alerts(tracks, d, threshold_m=1.0, hysteresis_m=0.25)
    assert len(one) == 1
    assert one[0].start == pytest.approx(t[np.flatnonzero(dist < 1.0)[0]])
    assert one[0].end == pytest.approx(t[180])
    flicker = proximity_alerts(tracks, d, threshold_m=1.0, hysteresis_m=0.0)
    assert len(flicker) > 3
    with pytest.raises(InputError):
        proximity_alerts(tracks, d, threshold_m=0.0)


def test_alert_still_open_at_the_end_closes_with_the_run() -> None:
    t = np.arange(10) * 0.1
    xy = np.zeros((2, 10, 2))
    xy[1, :, 0] = np.linspace(2.0, 0.5, 10)
    tracks = Tracks(("a", "b"), t, xy, FRAME.cells_of(xy), 0.1)
    (al,) = proximity_alerts(tracks, pairwise_distances(tracks), threshold_m=1.0)
    assert al.end == pytest.approx(0.9)
    assert al.min_distance_m == pytest.approx(0.5)


def test_robots_stand_at_start_and_goal_outside_their_run() -> None:
    late = timed("b", [Cell(0, c) for c in range(3)], (5.0, 6.0, 7.0))
    early = timed("a", [Cell(2, 0), Cell(2, 1)], (0.0, 1.0))
    trs = [
        time_parametrise(early, RobotParams("a"), FRAME),
        time_parametrise(late, RobotParams("b"), FRAME),
    ]
    tracks = track(trs, FRAME)
    b = tracks.index("b")
    before = tracks.t < 5.0
    assert np.all(tracks.cells[b, before] == [0, 0])
    assert np.all(tracks.cells[tracks.index("a"), -1] == [2, 1])
    assert tracks.t[-1] == pytest.approx(trs[1].t[-1])


def test_occupancy_counts_every_robot_second() -> None:
    tracks = track(crossing(), FRAME)
    heat = occupancy_seconds(tracks, FRAME.shape)
    assert heat.sum() == pytest.approx(2 * len(tracks.t) * tracks.dt)
    assert heat[5, 5] > 0 and heat[0, 0] == 0


def test_monte_carlo_is_seeded_and_spreads() -> None:
    a = timed("a", [Cell(5, c) for c in range(11)])
    b = timed("b", [Cell(r, 5) for r in range(11)])

    def draw(scales: dict[str, float]) -> Tracks:
        trs = [
            time_parametrise(p, RobotParams(p.robot), FRAME, speed_scale=scales[p.robot])
            for p in (a, b)
        ]
        return track(trs, FRAME)

    kw = {"samples": 12, "sigma": 0.2, "threshold_m": 1.0}
    one = monte_carlo(draw, ["a", "b"], FRAME.shape, seed=7, **kw)
    two = monte_carlo(draw, ["a", "b"], FRAME.shape, seed=7, **kw)
    other = monte_carlo(draw, ["a", "b"], FRAME.shape, seed=8, **kw)
    np.testing.assert_array_equal(one.min_distance_m, two.min_distance_m)
    assert not np.array_equal(one.min_distance_m, other.min_distance_m)
    assert one.position_std.max() > 0
    # without uncertainty every draw is the deterministic run
    flat = monte_carlo(draw, ["a", "b"], FRAME.shape, seed=1, samples=3, sigma=0.0, threshold_m=1)
    base = pairwise_distances(draw({"a": 1.0, "b": 1.0}))[("a", "b")].min()
    np.testing.assert_allclose(flat.min_distance_m, base)
    assert flat.position_std.max() == pytest.approx(0.0)
    assert one.summary()["samples"] == 12
    lo, hi = one.distance_p05[("a", "b")], one.distance_p95[("a", "b")]
    assert lo.shape == one.t.shape and np.all(lo <= hi + 1e-12) and np.any(hi - lo > 0.1)
    with pytest.raises(InputError):
        monte_carlo(draw, ["a", "b"], FRAME.shape, seed=1, samples=0, sigma=0.1, threshold_m=1)


@settings(max_examples=80, deadline=None)
@given(
    d=st.lists(st.floats(0.0, 3.0), min_size=1, max_size=120),
    threshold=st.floats(0.2, 2.0),
    hysteresis=st.floats(0.0, 0.6),
)
def test_alerts_cover_every_close_sample_and_release_only_above_the_band(
    d: list[float], threshold: float, hysteresis: float
) -> None:
    dist = np.asarray(d)
    t = np.arange(len(dist)) * 0.1
    xy = np.zeros((2, len(dist), 2))
    xy[1, :, 0] = dist
    tracks = Tracks(("a", "b"), t, xy, FRAME.cells_of(xy), 0.1)
    alerts = proximity_alerts(
        tracks, pairwise_distances(tracks), threshold_m=threshold, hysteresis_m=hysteresis
    )
    k = np.round(t / 0.1).astype(int)
    covered = np.zeros(len(dist), dtype=bool)
    for n, al in enumerate(alerts):
        a, b = round(al.start / 0.1), round(al.end / 0.1)
        assert dist[a] < threshold  # opens on a close sample
        assert al.min_distance_m == pytest.approx(dist[a : b + 1].min())
        # stays open (no release) until its end
        assert np.all(dist[a:b] < threshold + hysteresis)
        assert b == len(dist) - 1 or dist[b] >= threshold + hysteresis
        if n:
            assert alerts[n - 1].end <= al.start
        covered[(k >= a) & (k <= b)] = True
    assert np.all(covered[dist < threshold])
