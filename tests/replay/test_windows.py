"""Sliding windows, Gaussian smoothing, and pairs that never take neighbours as negatives."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ontology.errors import InputError
from replay.windows import WindowParams, make_pairs, make_triplets, make_windows, smooth
from tests.replay.conftest import make_trial


def test_windows_cover_the_trial_and_know_their_place() -> None:
    trial = make_trial([("paved", 10), ("mud", 13)])
    ws = make_windows(trial, WindowParams(length=6, stride=4, sigma=0))
    starts = [w.start for w in ws]
    assert starts == [0, 4, 8, 12, 16, 17]  # the last one ends with the trial
    assert all(len(w.values) == 6 for w in ws)
    w = ws[3]  # starts at sample 12, the third sample of the mud run (10..22)
    assert (w.context, w.previous, w.following) == ("mud", "paved", "")
    assert w.since == pytest.approx(0.2) and w.until == pytest.approx(1.1)
    np.testing.assert_array_equal(w.values, trial.v[12:18])
    assert make_windows(make_trial([("mud", 5)]), WindowParams(length=6)) == []


def test_gaussian_filter_smooths_and_keeps_the_mean() -> None:
    rng = np.random.default_rng(1)
    x = 0.5 + rng.normal(0, 0.1, 200)
    y = smooth(x, 2.0)
    assert y.std() < 0.5 * x.std()
    assert y.mean() == pytest.approx(x.mean(), abs=0.01)
    np.testing.assert_array_equal(smooth(x, 0.0), x)


def test_bad_window_params() -> None:
    for kwargs in ({"length": 1}, {"stride": 0}, {"sigma": -1.0}, {"far": 1}):
        with pytest.raises(InputError):
            WindowParams(**kwargs)  # type: ignore[arg-type]
    assert WindowParams(length=20, stride=4).min_far == 5
    assert WindowParams(length=4, stride=4).min_far == 2


runs = st.lists(
    st.tuples(st.sampled_from(["paved", "mud", "gravel"]), st.integers(1, 30)),
    min_size=1,
    max_size=6,
)


@settings(max_examples=60, deadline=None)
@given(
    trials=st.lists(runs, min_size=1, max_size=3),
    length=st.integers(2, 10),
    stride=st.integers(1, 6),
    far=st.one_of(st.none(), st.integers(2, 6)),
    seed=st.integers(0, 10_000),
)
def test_pairs_never_take_neighbours_as_negatives(
    trials: list[list[tuple[str, int]]], length: int, stride: int, far: int | None, seed: int
) -> None:
    params = WindowParams(length=length, stride=stride, far=far)
    ws = [
        w for i, r in enumerate(trials) for w in make_windows(make_trial(r, trial=f"t{i}"), params)
    ]
    pairs = make_pairs(ws, params, negatives_per_positive=2, seed=seed)
    for a, b, positive in pairs:
        wa, wb = ws[a], ws[b]
        if positive:
            assert wa.trial == wb.trial and wb.index == wa.index + 1 and wa.context == wb.context
        else:
            if wa.trial == wb.trial:
                assert abs(wa.index - wb.index) >= params.min_far
            else:
                assert wa.context != wb.context
    expected = sum(
        1
        for i in range(len(ws) - 1)
        if ws[i].trial == ws[i + 1].trial
        and ws[i + 1].index == ws[i].index + 1
        and ws[i].context == ws[i + 1].context
    )
    assert sum(p.positive for p in pairs) == expected
    for a, p, n in make_triplets(ws, params, seed=seed):
        assert ws[p].index == ws[a].index + 1
        assert ws[n].context != ws[a].context or abs(ws[n].index - ws[a].index) >= params.min_far


def test_pairs_are_seeded() -> None:
    params = WindowParams(length=4, stride=2)
    ws = make_windows(make_trial([("paved", 30), ("mud", 30), ("paved", 30)]), params)
    assert make_pairs(ws, params, seed=5) == make_pairs(ws, params, seed=5)
    assert make_pairs(ws, params, seed=5) != make_pairs(ws, params, seed=6)
    assert any(not p.positive for p in make_pairs(ws, params, seed=5))
