"""The demonstration generator: the replay log schema, from the real shared-control run, seeded."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bench.replay_data import CONTEXTS, TEST_SEED_BASE, demonstration, held_out, main
from replay.log import Trial, read_log


def test_a_demonstration_has_every_context_and_the_supervisors_refinements(demo: Trial) -> None:
    assert set(demo.context) == set(CONTEXTS)
    assert demo.context[0] == "paved" and demo.context[-1] == "handover"
    np.testing.assert_allclose(np.diff(demo.t), 0.1, atol=1e-9)
    ctx = np.array(demo.context)
    # the supervisor slows the robot below its own speed on mud, and leaves paved alone
    assert demo.v_human[ctx == "mud"].mean() < -0.1
    assert np.all(demo.v_human[ctx == "paved"] == 0.0)
    assert 0.1 < np.median(demo.v[ctx == "mud"]) < 0.3
    assert np.max(demo.v[ctx == "paved"]) > 0.95 > np.max(demo.v[ctx == "gravel"])
    assert demo.v[-1] < 0.05  # stopped at the handover point
    assert np.abs(demo.w).max() > 0.1  # the L-shaped path turns


def test_seeded_and_held_out_differs() -> None:
    a, b = demonstration(3), demonstration(3)
    np.testing.assert_array_equal(a.v, b.v)
    (test,) = held_out(1)
    assert test.id == f"test-{TEST_SEED_BASE}"
    assert len(test) != len(a) or not np.array_equal(test.v, a.v)


def test_writes_the_log_schema(tmp_path: Path) -> None:
    out = tmp_path / "demo.csv"
    assert main(["--trials", "1", "--seed", "5", "--out", str(out)]) == 0
    (trial,) = read_log(out)
    assert trial.id == "demo-5" and set(trial.context) == set(CONTEXTS)
