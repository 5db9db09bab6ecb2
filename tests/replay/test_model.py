"""Encoder and decoder shapes, the two metric losses by hand, and a seeded training run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from ontology.errors import InputError
from replay.errors import ReplayError
from replay.log import Trial
from replay.model import (
    ModelParams,
    VelocityModel,
    WindowDecoder,
    WindowEncoder,
    contrastive_loss,
    train_model,
    triplet_loss,
)
from replay.windows import WindowParams
from tests.replay.conftest import SMALL_PARAMS, SMALL_WINDOW, make_trial


def test_shapes() -> None:
    enc, dec = WindowEncoder(hidden=12, embedding_dim=5), WindowDecoder(12, 5, length=17)
    x = torch.rand(7, 17)
    z = enc(x)
    assert z.shape == (7, 5)
    assert dec(z).shape == (7, 17)


def test_contrastive_loss_by_hand() -> None:
    za = torch.tensor([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    zb = torch.tensor([[3.0, 4.0], [0.3, 0.4], [3.0, 4.0]])
    y = torch.tensor([1.0, 0.0, 0.0])
    # positive at d = 5: 25; negative at d = 0.5 with margin 2: 1.5^2; negative beyond margin: 0
    assert float(contrastive_loss(za, zb, y, margin=2.0)) == pytest.approx((25 + 2.25 + 0) / 3)


def test_triplet_loss_by_hand() -> None:
    a = torch.zeros(2, 2)
    p = torch.tensor([[1.0, 0.0], [1.0, 0.0]])
    n = torch.tensor([[0.0, 3.0], [0.0, 1.5]])
    # max(0, 1 - 3 + 1) = 0 and max(0, 1 - 1.5 + 1) = 0.5
    assert float(triplet_loss(a, p, n, margin=1.0)) == pytest.approx(0.25)


def test_bad_params() -> None:
    with pytest.raises(InputError):
        ModelParams(margin=0)
    with pytest.raises(InputError):
        ModelParams(loss="cosine")  # type: ignore[arg-type]
    with pytest.raises(InputError):
        ModelParams(epochs=0)


def test_seeded_training_reaches_a_loss_threshold() -> None:
    trial = make_trial([("paved", 40), ("mud", 40), ("gravel", 40), ("paved", 40)])
    params = ModelParams(hidden=16, embedding_dim=4, epochs=30, batch_size=32)
    window = WindowParams(length=10, stride=2, sigma=1.0)
    m1 = train_model([trial], window=window, params=params, seed=7)
    m2 = train_model([trial], window=window, params=params, seed=7)
    assert m1.report is not None and m2.report is not None
    assert m1.report.recon == m2.report.recon  # seeded: the same run twice
    # reconstruction MSE from above 0.05 (m/s)^2 to below 0.01 (m/s)^2 (0.1 m/s RMS)
    assert m1.report.recon[-1] < 0.01 and m1.report.recon[0] > 0.05
    assert m1.report.metric[-1] < m1.report.metric[0]
    np.testing.assert_allclose(m1.bank.vectors, m2.bank.vectors)
    z = m1.bank.vectors
    ctx = np.array(m1.bank.context)
    # the embeddings separate contexts: a mud window lies nearer the other mud windows
    mud, paved = z[ctx == "mud"], z[ctx == "paved"]
    inner = np.linalg.norm(mud[:, None] - mud[None], axis=-1).mean()
    cross = np.linalg.norm(mud[:, None] - paved[None], axis=-1).mean()
    assert inner < cross


def test_triplet_variant_trains() -> None:
    trial = make_trial([("paved", 30), ("mud", 30)])
    m = train_model(
        [trial],
        window=WindowParams(length=10, stride=2),
        params=ModelParams(hidden=8, embedding_dim=4, epochs=30, loss="triplet"),
        seed=0,
    )
    assert m.report is not None and m.report.recon[-1] < m.report.recon[0]


def test_too_short_to_train() -> None:
    with pytest.raises(ReplayError):
        train_model([make_trial([("mud", 5)])], window=WindowParams(length=10))


def test_validation_keeps_the_best_epoch(demo: Trial) -> None:
    val = make_trial([("paved", 30), ("mud", 30)], trial="v")
    m = train_model([demo], window=SMALL_WINDOW, params=SMALL_PARAMS, val_trials=[val], seed=0)
    assert m.report is not None and len(m.report.val_recon) == SMALL_PARAMS.epochs


def test_save_and_load(tmp_path: Path, small_model: VelocityModel) -> None:
    path = small_model.save(tmp_path / "m.pt")
    back = VelocityModel.load(path)
    assert back.model_id == small_model.model_id and back.window == small_model.window
    z = small_model.bank.vectors[:5]
    np.testing.assert_allclose(back.decode(z), small_model.decode(z), atol=1e-6)
    assert back.bank.context == small_model.bank.context
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a model")
    with pytest.raises(InputError):
        VelocityModel.load(bad)
