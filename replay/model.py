"""The velocity encoder-decoder: a Siamese GRU encoder and a GRU sequence decoder (torch).

The paper feeds window pairs through a Siamese network of GRU modules, trained with a contrastive
loss on the Euclidean distance of the embeddings, and maps embeddings back to velocities with a
regression model trained with mean squared error. Here:

- :class:`WindowEncoder` (the shared branch of the Siamese network): a GRU over the window's
  samples, its last hidden state projected to an ``embedding_dim`` vector.
- :class:`WindowDecoder`: a GRU that unrolls an embedding into the window's full velocity profile
  (``length`` values), not one scalar per window.
- Losses: :func:`contrastive_loss` ``y d^2 + (1 - y) max(0, m - d)^2`` and :func:`triplet_loss`
  ``max(0, d(a, p) - d(a, n) + m)``; the encoder and decoder train together, the metric loss plus
  ``recon_weight`` times the decoder's MSE (so the embeddings keep what the decoder needs).

:func:`train_model` returns a :class:`VelocityModel`: both networks, their parameters and the
:class:`EmbeddingBank` of every training window (embedding, context, trial, window index and
its place in its context run).
"""

from __future__ import annotations

__all__ = [
    "EmbeddingBank",
    "ModelParams",
    "TrainReport",
    "VelocityModel",
    "WindowDecoder",
    "WindowEncoder",
    "contrastive_loss",
    "train_model",
    "triplet_loss",
]

import dataclasses
import logging
import math
import pickle
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
import torch
from torch import nn

from kg.arrays import FloatArray
from ontology.errors import InputError
from replay.errors import ReplayError
from replay.log import Trial
from replay.windows import Window, WindowParams, make_pairs, make_triplets, make_windows

logger = logging.getLogger(__name__)

MetricLoss = Literal["contrastive", "triplet"]
FORMAT_VERSION = 1


@dataclass(frozen=True, slots=True)
class ModelParams:
    """Network sizes and training settings.

    ``margin`` is the metric loss's margin (embedding-space distance); ``loss`` picks the
    contrastive or the triplet loss; ``threads`` caps torch's intra-op threads (shared machine).

    Raises
    ------
    InputError
        For non-positive sizes, epochs, learning rate or margin.
    """

    hidden: int = 32
    embedding_dim: int = 8
    epochs: int = 150
    learning_rate: float = 1e-2
    batch_size: int = 256
    margin: float = 1.0
    loss: MetricLoss = "contrastive"
    recon_weight: float = 10.0
    threads: int = 1

    def __post_init__(self) -> None:
        for name in ("hidden", "embedding_dim", "epochs", "batch_size", "threads"):
            if int(getattr(self, name)) < 1:
                raise InputError(f"{name} must be >= 1, got {getattr(self, name)}", source=name)
        for name in ("learning_rate", "margin"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be > 0, got {value}", source=name)
        if self.loss not in ("contrastive", "triplet"):
            raise InputError(f"unknown loss {self.loss!r}", source="loss")
        if not (math.isfinite(self.recon_weight) and self.recon_weight >= 0):
            raise InputError("recon_weight must be >= 0", source="recon_weight")


class WindowEncoder(nn.Module):
    """``(batch, length)`` velocity windows -> ``(batch, embedding_dim)`` embeddings."""

    def __init__(self, hidden: int, embedding_dim: int) -> None:
        super().__init__()
        self.gru = nn.GRU(input_size=1, hidden_size=hidden, batch_first=True)
        self.head = nn.Linear(hidden, embedding_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        _, h = self.gru(x.unsqueeze(-1))
        out: torch.Tensor = self.head(h[-1])
        return out


class WindowDecoder(nn.Module):
    """``(batch, embedding_dim)`` embeddings -> ``(batch, length)`` velocity windows.

    The embedding sets the GRU's initial state and is fed at every step with the step's phase
    ``k / (length - 1)``, so each output sample knows where in the window it is.
    """

    def __init__(self, hidden: int, embedding_dim: int, length: int) -> None:
        super().__init__()
        self.length = length
        self.init = nn.Linear(embedding_dim, hidden)
        self.gru = nn.GRU(input_size=embedding_dim + 1, hidden_size=hidden, batch_first=True)
        self.out = nn.Linear(hidden, 1)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        n = z.shape[0]
        phase = torch.linspace(0.0, 1.0, self.length, dtype=z.dtype).view(1, -1, 1)
        steps = torch.cat([z.unsqueeze(1).expand(n, self.length, -1), phase.expand(n, -1, 1)], -1)
        h0 = torch.tanh(self.init(z)).unsqueeze(0)
        y, _ = self.gru(steps, h0)
        out: torch.Tensor = self.out(y).squeeze(-1)
        return out


def contrastive_loss(
    za: torch.Tensor, zb: torch.Tensor, positive: torch.Tensor, margin: float
) -> torch.Tensor:
    """Mean of ``y d^2 + (1 - y) max(0, margin - d)^2`` with ``d`` the Euclidean distance."""
    d = torch.sqrt(((za - zb) ** 2).sum(-1) + 1e-12)
    y = positive.to(za.dtype)
    return (y * d**2 + (1 - y) * torch.clamp(margin - d, min=0.0) ** 2).mean()


def triplet_loss(
    za: torch.Tensor, zp: torch.Tensor, zn: torch.Tensor, margin: float
) -> torch.Tensor:
    """Mean of ``max(0, d(a, p) - d(a, n) + margin)`` (Euclidean distances)."""
    dp = torch.sqrt(((za - zp) ** 2).sum(-1) + 1e-12)
    dn = torch.sqrt(((za - zn) ** 2).sum(-1) + 1e-12)
    return torch.clamp(dp - dn + margin, min=0.0).mean()


@dataclass(frozen=True)
class EmbeddingBank:
    """The stored embeddings: row ``i`` is training window ``i`` (see :class:`Window`)."""

    vectors: FloatArray
    trial: tuple[str, ...]
    index: tuple[int, ...]
    context: tuple[str, ...]
    since: FloatArray
    until: FloatArray
    previous: tuple[str, ...]
    following: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.trial)

    def contexts(self) -> list[str]:
        return sorted(set(self.context))

    def rows(self, rows: Sequence[int]) -> EmbeddingBank:
        r = list(rows)
        return EmbeddingBank(
            vectors=self.vectors[r] if r else np.zeros((0, self.vectors.shape[1])),
            trial=tuple(self.trial[i] for i in r),
            index=tuple(self.index[i] for i in r),
            context=tuple(self.context[i] for i in r),
            since=self.since[r],
            until=self.until[r],
            previous=tuple(self.previous[i] for i in r),
            following=tuple(self.following[i] for i in r),
        )

    def to_arrays(self) -> dict[str, npt.NDArray[Any]]:
        """Plain numpy arrays (no objects: loadable without pickle)."""
        return {
            "vectors": self.vectors,
            "trial": np.array(self.trial, dtype=np.str_),
            "index": np.array(self.index, dtype=np.int64),
            "context": np.array(self.context, dtype=np.str_),
            "since": self.since,
            "until": self.until,
            "previous": np.array(self.previous, dtype=np.str_),
            "following": np.array(self.following, dtype=np.str_),
        }

    @classmethod
    def from_arrays(cls, a: dict[str, npt.NDArray[Any]] | Any) -> EmbeddingBank:
        return cls(
            vectors=np.asarray(a["vectors"], dtype=np.float64),
            trial=tuple(str(s) for s in a["trial"]),
            index=tuple(int(i) for i in a["index"]),
            context=tuple(str(s) for s in a["context"]),
            since=np.asarray(a["since"], dtype=np.float64),
            until=np.asarray(a["until"], dtype=np.float64),
            previous=tuple(str(s) for s in a["previous"]),
            following=tuple(str(s) for s in a["following"]),
        )


@dataclass(frozen=True)
class TrainReport:
    """Loss per epoch (metric, reconstruction MSE in (m/s)^2, validation MSE), wall and CPU time."""

    metric: tuple[float, ...]
    recon: tuple[float, ...]
    val_recon: tuple[float, ...]
    seconds: float
    cpu_seconds: float
    windows: int
    pairs: int


@dataclass
class VelocityModel:
    """A trained encoder and decoder, their parameters and the bank of training embeddings.

    Velocities are scaled by ``v_scale`` inside the networks; everything outside is in m/s.
    """

    window: WindowParams
    params: ModelParams
    dt: float
    v_scale: float
    encoder: WindowEncoder
    decoder: WindowDecoder
    bank: EmbeddingBank
    seed: int
    model_id: str
    report: TrainReport | None = field(default=None, compare=False)

    def encode(self, windows: FloatArray) -> FloatArray:
        """Embeddings of ``(n, length)`` smoothed velocity windows (m/s)."""
        with torch.no_grad():
            x = torch.as_tensor(np.asarray(windows) / self.v_scale, dtype=torch.float32)
            return np.asarray(self.encoder(x).double().numpy(), dtype=np.float64)

    def decode(self, vectors: FloatArray) -> FloatArray:
        """``(n, length)`` velocity windows (m/s) of ``(n, embedding_dim)`` embeddings."""
        with torch.no_grad():
            z = torch.as_tensor(np.asarray(vectors), dtype=torch.float32).reshape(
                -1, self.params.embedding_dim
            )
            out = self.decoder(z).double().numpy() * self.v_scale
            return np.asarray(out, dtype=np.float64)

    def save(self, path: str | Path) -> Path:
        """Write the model (weights, parameters, bank) to a torch file."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        doc = {
            "format": FORMAT_VERSION,
            "model_id": self.model_id,
            "seed": self.seed,
            "dt": self.dt,
            "v_scale": self.v_scale,
            "window": dataclasses.asdict(self.window),
            "params": dataclasses.asdict(self.params),
            "encoder": self.encoder.state_dict(),
            "decoder": self.decoder.state_dict(),
            "bank": {
                k: (torch.from_numpy(v) if v.dtype.kind in "fi" else v.tolist())
                for k, v in self.bank.to_arrays().items()
            },
        }
        torch.save(doc, p)
        return p

    @classmethod
    def load(cls, path: str | Path) -> VelocityModel:
        """Read a model written by :meth:`save`.

        Raises
        ------
        InputError
            When the file is not such a model.
        OSError
            When it cannot be read.
        """
        p = Path(path)
        try:
            doc = torch.load(p, map_location="cpu", weights_only=True)
        except (RuntimeError, ValueError, EOFError, pickle.UnpicklingError) as exc:
            raise InputError(f"not a replay model: {exc}", source=str(p)) from exc
        if not isinstance(doc, dict) or doc.get("format") != FORMAT_VERSION:
            raise InputError("not a replay model (unknown format)", source=str(p))
        window = WindowParams(**doc["window"])
        params = ModelParams(**doc["params"])
        encoder = WindowEncoder(params.hidden, params.embedding_dim)
        decoder = WindowDecoder(params.hidden, params.embedding_dim, window.length)
        encoder.load_state_dict(doc["encoder"])
        decoder.load_state_dict(doc["decoder"])
        encoder.eval()
        decoder.eval()
        arrays = {
            k: (v.numpy() if isinstance(v, torch.Tensor) else np.array(v, dtype=np.str_))
            for k, v in doc["bank"].items()
        }
        return cls(
            window=window,
            params=params,
            dt=float(doc["dt"]),
            v_scale=float(doc["v_scale"]),
            encoder=encoder,
            decoder=decoder,
            bank=EmbeddingBank.from_arrays(arrays),
            seed=int(doc["seed"]),
            model_id=str(doc["model_id"]),
        )


def _windows_of(trials: Sequence[Trial], window: WindowParams) -> list[Window]:
    return [w for trial in trials for w in make_windows(trial, window)]


def train_model(
    trials: Sequence[Trial],
    *,
    window: WindowParams | None = None,
    params: ModelParams | None = None,
    val_trials: Sequence[Trial] = (),
    seed: int = 0,
    progress: Callable[[int, float], None] | None = None,
) -> VelocityModel:
    """Train the encoder and decoder on the windows of ``trials``.

    ``progress(epoch, loss)`` is called after every epoch (for a progress bar). The weights of
    the epoch with the lowest validation MSE are kept when ``val_trials`` are given.

    Raises
    ------
    ReplayError
        When the trials give no positive pair (too short for one window, or no two consecutive
        windows in one context).
    """
    wp = window or WindowParams()
    mp = params or ModelParams()
    torch.set_num_threads(mp.threads)
    torch.manual_seed(seed)
    started = time.perf_counter()
    cpu_started = time.process_time()
    windows = _windows_of(trials, wp)
    if len(windows) < 2:
        raise ReplayError(
            f"the trials give {len(windows)} window(s) of {wp.length} samples: too short to train"
        )
    dts = [t.dt for t in trials if len(t) > 1]
    dt = float(np.median(dts)) if dts else 0.1
    values = np.stack([w.values for w in windows])
    v_scale = max(float(np.abs(values).max()), 1e-3)
    x = torch.as_tensor(values / v_scale, dtype=torch.float32)
    val_windows = _windows_of(val_trials, wp)
    x_val = (
        torch.as_tensor(np.stack([w.values for w in val_windows]) / v_scale, dtype=torch.float32)
        if val_windows
        else None
    )
    encoder = WindowEncoder(mp.hidden, mp.embedding_dim)
    decoder = WindowDecoder(mp.hidden, mp.embedding_dim, wp.length)
    opt = torch.optim.Adam([*encoder.parameters(), *decoder.parameters()], lr=mp.learning_rate)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=mp.epochs)
    gen = torch.Generator().manual_seed(seed)
    metric_hist: list[float] = []
    recon_hist: list[float] = []
    val_hist: list[float] = []
    best: tuple[float, dict[str, Any], dict[str, Any]] | None = None
    n_pairs = 0
    for epoch in range(mp.epochs):
        # Fresh negatives every epoch: more distinct pairs from one trial.
        if mp.loss == "contrastive":
            pairs = make_pairs(windows, wp, seed=seed * 100_003 + epoch)
            if not pairs:
                raise ReplayError("no positive pair: no two consecutive windows in one context")
            idx = torch.as_tensor([(p.a, p.b) for p in pairs], dtype=torch.long)
            labels = torch.as_tensor([p.positive for p in pairs], dtype=torch.float32)
        else:
            triplets = make_triplets(windows, wp, seed=seed * 100_003 + epoch)
            if not triplets:
                raise ReplayError("no triplet: no two consecutive windows in one context")
            idx = torch.as_tensor(triplets, dtype=torch.long)
            labels = torch.ones(len(triplets))
        n_pairs = len(idx)
        order = torch.randperm(len(idx), generator=gen)
        encoder.train()
        decoder.train()
        m_sum = r_sum = 0.0
        batches = 0
        for b0 in range(0, len(order), mp.batch_size):
            sel = order[b0 : b0 + mp.batch_size]
            rows = idx[sel]
            used = torch.unique(rows.flatten())
            z_all = encoder(x[used])
            pos = torch.full((len(x),), -1, dtype=torch.long)
            pos[used] = torch.arange(len(used))
            if mp.loss == "contrastive":
                metric = contrastive_loss(
                    z_all[pos[rows[:, 0]]], z_all[pos[rows[:, 1]]], labels[sel], mp.margin
                )
            else:
                metric = triplet_loss(
                    z_all[pos[rows[:, 0]]],
                    z_all[pos[rows[:, 1]]],
                    z_all[pos[rows[:, 2]]],
                    mp.margin,
                )
            recon = ((decoder(z_all) - x[used]) ** 2).mean()
            loss = metric + mp.recon_weight * recon
            opt.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_([*encoder.parameters(), *decoder.parameters()], 5.0)
            opt.step()
            m_sum += float(metric.detach())
            r_sum += float(recon.detach()) * v_scale**2
            batches += 1
        sched.step()
        metric_hist.append(m_sum / batches)
        recon_hist.append(r_sum / batches)
        if x_val is not None:
            encoder.eval()
            decoder.eval()
            with torch.no_grad():
                val = float(((decoder(encoder(x_val)) - x_val) ** 2).mean()) * v_scale**2
            val_hist.append(val)
            if best is None or val < best[0]:
                best = (
                    val,
                    {k: v.clone() for k, v in encoder.state_dict().items()},
                    {k: v.clone() for k, v in decoder.state_dict().items()},
                )
        if progress is not None:
            progress(epoch, metric_hist[-1] + mp.recon_weight * recon_hist[-1] / v_scale**2)
    if best is not None:
        encoder.load_state_dict(best[1])
        decoder.load_state_dict(best[2])
    encoder.eval()
    decoder.eval()
    with torch.no_grad():
        vectors = encoder(x).double().numpy()
    bank = EmbeddingBank(
        vectors=vectors,
        trial=tuple(w.trial for w in windows),
        index=tuple(w.index for w in windows),
        context=tuple(w.context for w in windows),
        since=np.array([w.since for w in windows]),
        until=np.array([w.until for w in windows]),
        previous=tuple(w.previous for w in windows),
        following=tuple(w.following for w in windows),
    )
    seconds = time.perf_counter() - started
    logger.info(
        "trained on %d windows (%d pairs/epoch) in %.1f s, final MSE %.5f",
        len(windows),
        n_pairs,
        seconds,
        recon_hist[-1],
    )
    model_id = uuid.uuid4().hex
    return VelocityModel(
        window=wp,
        params=mp,
        dt=dt,
        v_scale=v_scale,
        encoder=encoder,
        decoder=decoder,
        bank=bank,
        seed=seed,
        model_id=model_id,
        report=TrainReport(
            metric=tuple(metric_hist),
            recon=tuple(recon_hist),
            val_recon=tuple(val_hist),
            seconds=seconds,
            cpu_seconds=time.process_time() - cpu_started,
            windows=len(windows),
            pairs=n_pairs,
        ),
    )
