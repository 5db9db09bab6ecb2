"""PNG views of velocity replay: t-SNE of the embeddings, replayed vs demonstrated profiles.

Imported on demand (it pulls in matplotlib and scikit-learn). t-SNE runs single-threaded: set
``OMP_NUM_THREADS=1`` before the process starts (the Makefile does).
"""

from __future__ import annotations

__all__ = ["plot_profile", "plot_profiles", "plot_tsne"]

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt
from sklearn.manifold import TSNE

from replay.log import Trial
from replay.model import EmbeddingBank
from replay.replay import ReplayedProfile


def plot_tsne(bank: EmbeddingBank, path: str | Path, *, seed: int = 0) -> Path:
    """A 2-D t-SNE of the stored embeddings, one colour per context."""
    p = Path(path)
    n = len(bank)
    xy: npt.NDArray[np.float64]
    if n > 3:
        perplexity = float(min(30.0, max(2.0, (n - 1) / 3)))
        xy = TSNE(
            n_components=2, perplexity=perplexity, random_state=seed, init="pca"
        ).fit_transform(bank.vectors)
    else:
        xy = np.zeros((n, 2))
    fig, ax = plt.subplots(figsize=(6, 5))
    for context in bank.contexts():
        sel = np.array(bank.context) == context
        ax.scatter(xy[sel, 0], xy[sel, 1], s=10, label=context)
    ax.set_title(f"t-SNE of {n} velocity embeddings")
    ax.legend(markerscale=2, fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])
    fig.tight_layout()
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def plot_profiles(
    trial: Trial,
    profiles: Sequence[tuple[str, ReplayedProfile]],
    path: str | Path,
) -> Path:
    """The demonstrated speed of ``trial`` and replayed profiles over time, contexts shaded."""
    p = Path(path)
    fig, ax = plt.subplots(figsize=(10, 4))
    colours = plt.get_cmap("tab10")
    names = sorted(set(trial.context))
    for c, a, b in trial.segments():
        ax.axvspan(
            trial.t[a],
            trial.t[min(b, len(trial.t) - 1)],
            alpha=0.12,
            color=colours(names.index(c) % 10),
        )
        ax.text(trial.t[a], 1.02, c, fontsize=7, transform=ax.get_xaxis_transform())
    ax.plot(trial.t, trial.v, color="black", lw=1.2, label="demonstrated")
    for name, prof in profiles:
        ax.plot(prof.t, prof.v, lw=1.2, label=name)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("v (m/s)")
    ax.set_title(f"replayed vs demonstrated speed, trial {trial.id}", pad=14)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def plot_profile(profile: ReplayedProfile, path: str | Path) -> Path:
    """One replayed profile over time, its contexts shaded."""
    p = Path(path)
    fig, ax = plt.subplots(figsize=(10, 4))
    colours = plt.get_cmap("tab10")
    names = sorted(set(profile.context))
    start = 0
    for k in range(1, len(profile.context) + 1):
        if k == len(profile.context) or profile.context[k] != profile.context[start]:
            c = profile.context[start]
            ax.axvspan(
                profile.t[start],
                profile.t[k - 1] + profile.dt,
                alpha=0.12,
                color=colours(names.index(c) % 10),
            )
            ax.text(profile.t[start], 1.02, c, fontsize=7, transform=ax.get_xaxis_transform())
            start = k
    ax.plot(profile.t, profile.v, lw=1.2)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("v (m/s)")
    ax.set_title("replayed speed", pad=14)
    fig.tight_layout()
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p
