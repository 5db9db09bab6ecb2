"""Cognitive dissonance: the documented function, zero without input, growth with it, events."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ontology.errors import InputError
from sim.monitor.dissonance import (
    DissonanceParams,
    dissonance,
    dissonance_events,
    dissonance_field,
    dissonance_stats,
)
from sim.run import ControlParams, simulate_control
from sim.shared_control import HumanInput, SharedControlParams
from tests.sim.plandoc import plan_of

PLAN = plan_of(
    {
        "robots": [
            {
                "id": "a",
                "path": [[0, c] for c in range(60)],
                "times": [float(c) for c in range(60)],
            },
            {
                "id": "b",
                "path": [[4, c] for c in range(60)],
                "times": [float(c) for c in range(60)],
            },
        ]
    }
)


def test_hand_computed_values() -> None:
    # delta = |0.6 - 0.8| / (0.8 + 0.05) ; D = 0.5 * delta
    assert dissonance(0.8, 0.6, 0.5)[()] == pytest.approx(0.5 * 0.2 / 0.85)
    # squared intensity weighting, delta capped at 1
    p = DissonanceParams(intensity_exponent=2.0, softening_speed=0.1)
    assert dissonance(0.0, 0.5, 0.5, p)[()] == pytest.approx(0.25)
    assert dissonance(0.8, 0.6, 0.0)[()] == 0.0
    # the same slow-down weighs more at a lower belief speed
    assert dissonance(0.4, 0.2, 0.5)[()] > dissonance(1.0, 0.8, 0.5)[()]


@given(v=st.floats(0.0, 1.5), i1=st.floats(0.0, 1.0), i2=st.floats(0.0, 1.0))
def test_field_is_zero_without_input_and_monotone_in_intensity(
    v: float, i1: float, i2: float
) -> None:
    lo, hi = sorted((i1, i2))
    ctl = SharedControlParams()
    f = dissonance_field(np.array([v]), np.array([0.0, lo, hi]), control=ctl, v_max=1.5)
    assert f[0, 0] == 0.0
    assert 0.0 <= f[1, 0] <= f[2, 0] + 1e-12 <= 1.0 + 1e-12


def test_zero_without_human_input() -> None:
    run = simulate_control(PLAN)
    for d in run.dissonance.values():
        assert np.all(d == 0.0)
    assert run.stats.mean == 0.0 and run.stats.peak == 0.0 and run.stats.seconds_above == 0.0
    assert run.events == ()
    assert run.summary()["dissonance"]["events"] == 0


def test_grows_with_the_human_input() -> None:
    peaks, means = [], []
    for inc in (-0.1, -0.2, -0.4, -0.6, -0.8):
        run = simulate_control(
            PLAN,
            human_inputs=[HumanInput(robot="a", t=5.0, duration=6.0, increment=inc, text="mud")],
            params=ControlParams(),
        )
        peaks.append(run.stats.peak)
        means.append(run.stats.mean)
        assert np.all(run.dissonance["b"] == 0.0)
    assert all(x < y for x, y in itertools.pairwise(peaks))
    assert all(x < y for x, y in itertools.pairwise(means))
    assert peaks[0] > 0


def test_events_need_the_threshold_for_the_minimum_duration() -> None:
    t = np.arange(50) * 0.1
    d = np.zeros(50)
    d[5:8] = 0.3  # 0.3 s: too short
    d[20:40] = np.linspace(0.15, 0.5, 20)  # 2 s
    cells = np.tile([[1, 2]], (50, 1))
    cells[30:] = [1, 3]
    params = DissonanceParams(threshold=0.1, min_duration_s=0.5)
    (ev,) = dissonance_events(
        "a", t, d, cells, dt=0.1, params=params, input_windows=[(0, 1.5, 3.0), (1, 4.5, 5.0)]
    )
    assert ev.start == pytest.approx(2.0) and ev.end == pytest.approx(4.0)
    assert ev.peak == pytest.approx(0.5) and ev.t_peak == pytest.approx(3.9)
    assert ev.mean == pytest.approx(d[20:40].mean())
    assert ev.cells == ((1, 2), (1, 3))
    assert ev.inputs == (0,)
    stats = dissonance_stats({"a": d}, dt=0.1, threshold=0.1, events=1)
    assert stats.seconds_above == pytest.approx(2.3)
    assert stats.peak == pytest.approx(0.5)
    with pytest.raises(InputError):
        DissonanceParams(threshold=0.0)
