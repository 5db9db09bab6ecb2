"""Fixtures for velocity replay: synthetic trials, one real demonstration, a small trained model."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import pytest

from bench.replay_data import demonstration, store_speed_limits
from kg import OxigraphStore, ensure_ontology
from replay.log import Trial
from replay.model import ModelParams, VelocityModel, train_model
from replay.store import register_model
from replay.windows import WindowParams


def make_trial(
    contexts: Sequence[tuple[str, int]], *, trial: str = "t0", dt: float = 0.1, seed: int = 0
) -> Trial:
    """A trial of ``(context, samples)`` runs: speed 1.0 on paved, 0.3 on mud, 0.6 elsewhere."""
    rng = np.random.default_rng(seed)
    level = {"paved": 1.0, "mud": 0.3}
    labels = [c for c, n in contexts for _ in range(n)]
    v = np.array([level.get(c, 0.6) for c in labels]) + rng.normal(0, 0.01, len(labels))
    n = len(labels)
    zeros = np.zeros(n)
    return Trial(
        id=trial,
        t=np.arange(n) * dt,
        v=v,
        w=zeros,
        v_robot=np.ones(n),
        v_human=v - 1.0,
        x=np.cumsum(v) * dt,
        y=zeros,
        yaw=zeros,
        context=tuple(labels),
    )


@pytest.fixture(scope="session")
def demo() -> Trial:
    """One supervisor demonstration from the real kinematic shared-control run."""
    return demonstration(0, "demo-0", speed_limits=store_speed_limits())


SMALL_WINDOW = WindowParams(length=20, stride=4, sigma=1.0)
SMALL_PARAMS = ModelParams(hidden=16, embedding_dim=6, epochs=40, learning_rate=1e-2)


@pytest.fixture(scope="session")
def small_model(demo: Trial) -> VelocityModel:
    return train_model([demo], window=SMALL_WINDOW, params=SMALL_PARAMS, seed=0)


@pytest.fixture
def replay_store(tmp_path: Path, small_model: VelocityModel) -> Iterator[OxigraphStore]:
    """An on-disk Oxigraph store with the ontology and the small model's embeddings."""
    store = OxigraphStore(tmp_path / "store")
    ensure_ontology(store)
    register_model(store, small_model, tmp_path / "small.vectors.npz")
    yield store
    store.close()
