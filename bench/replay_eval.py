"""Velocity replay benchmark: RMSE of replayed vs demonstrated speed on held-out trials.

Demonstrations come from :mod:`bench.replay_data` (the real kinematic shared-control run with
scripted supervisors); training trials use seeds ``0..n-1``, held-out trials other seeds. Each
method replays, for every held-out trial, a profile for that trial's own context sequence and
durations; all profiles get the same post-processing (clipped to the robot's top speed and the
store's speed limit of the context, held to the robot's acceleration limit from rest to rest), so
the table compares what each method knows about the contexts:

- ``constant``: the mean training speed everywhere;
- ``context mean``: the mean training speed of the context;
- ``window NN``: the nearest training window (raw samples) by place in the context run, chosen
  and stitched by the same rules as intero's (k = 1, no encoder, no decoder);
- ``DMP``: a dynamic movement primitive (``movement_primitives``, 30 weights) fitted to the
  training stretch of the context whose duration is nearest, run for the wanted duration;
- ``intero (contrastive|triplet)``: the Siamese GRU encoder + GRU decoder, embeddings retrieved
  from an in-memory Oxigraph store by SPARQL and nearest neighbours (:mod:`replay.replay`).

Training time is wall and process CPU time on this machine with ``torch.set_num_threads(1)``
(the machine is shared: wall time includes waiting for a core); RMSE/MAE in m/s,
medians over ``--seeds`` training seeds.

Splits (all from :mod:`bench.replay_data`, each trial its own seed, so its own layout, context
lengths and supervisor levels): training seeds ``0..n-1``; validation ``TEST_SEED_BASE + 0..23``
(``--test-seed 0 --test 24``), on which the replay parameters were chosen, for each method on
its own (intero: ``ReplayParams()``: horizon 3.5 s, the envelope rule, alignment by at most 4
samples; window NN: its best, 3.25 s without alignment, :data:`NN_PARAMS`); test
``TEST_SEED_BASE + 500..515`` (the default), only scored. Writes ``replay_tsne.png`` and
``replay_profile.png`` to ``--out``.

Usage: ``OMP_NUM_THREADS=1 .venv/bin/python bench/replay_eval.py [--train 1 6] [--seeds 3]``
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from importlib.metadata import version
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.replay_data import ROBOT, demonstrations, held_out
from kg import ensure_ontology, open_store
from replay.log import Trial
from replay.model import ModelParams, VelocityModel, train_model
from replay.replay import (
    ReplayedProfile,
    Replayer,
    ReplayParams,
    accel_limited,
)
from replay.store import ContextCandidates, StoreRetriever, register_model
from replay.windows import WindowParams, make_windows

WINDOW = WindowParams(length=20, stride=2, sigma=1.0)
# The window-lookup baseline's own best rules on the validation seeds: horizon 3.25 s, windows
# not shifted (RMSE 0.063 with one training trial, 0.0505 with six; with intero's 3.5 s and
# alignment 0.0675 and 0.0502; at the former 4 s 0.090 and 0.052).
NN_PARAMS = ReplayParams(k=1, keep=1, horizon_s=3.25, align=False)
Segments = Sequence[tuple[str, float]]
ProfileFn = Callable[[Segments], np.ndarray]


def _post(v: np.ndarray, caps: np.ndarray, dt: float) -> np.ndarray:
    return accel_limited(
        np.clip(v, 0.0, np.minimum(caps, ROBOT.max_speed)),
        ROBOT.max_acceleration * dt,
        start=0.0,
        end=0.0,
    )


def _caps(segments: Segments, limits: dict[str, float], dt: float) -> np.ndarray:
    return np.concatenate(
        [np.full(round(d / dt), limits.get(c, math.inf)) for c, d in segments] or [np.zeros(0)]
    )


def score(fn: ProfileFn, test: Sequence[Trial]) -> tuple[float, float]:
    errors = []
    for trial in test:
        v = fn(trial.context_durations())
        m = min(len(v), len(trial.v))
        errors.append(v[:m] - trial.v[:m])
    e = np.concatenate(errors)
    return float(np.sqrt(np.mean(e**2))), float(np.mean(np.abs(e)))


def constant(train: Sequence[Trial], limits: dict[str, float], dt: float) -> ProfileFn:
    mean = float(np.mean(np.concatenate([t.v for t in train])))

    def fn(segments: Segments) -> np.ndarray:
        caps = _caps(segments, limits, dt)
        return _post(np.full(len(caps), mean), caps, dt)

    return fn


def context_mean(train: Sequence[Trial], limits: dict[str, float], dt: float) -> ProfileFn:
    speeds: dict[str, list[float]] = {}
    for t in train:
        for c, v in zip(t.context, t.v, strict=True):
            speeds.setdefault(c, []).append(float(v))
    overall = float(np.mean(np.concatenate([t.v for t in train])))
    means = {c: float(np.mean(v)) for c, v in speeds.items()}

    def fn(segments: Segments) -> np.ndarray:
        v = np.concatenate([np.full(round(d / dt), means.get(c, overall)) for c, d in segments])
        return _post(v, _caps(segments, limits, dt), dt)

    return fn


def dmp(train: Sequence[Trial], limits: dict[str, float], dt: float) -> ProfileFn:
    from movement_primitives.dmp import DMP

    stretches: dict[str, list[np.ndarray]] = {}
    for t in train:
        for c, a, b in t.segments():
            if b - a >= 3:
                stretches.setdefault(c, []).append(t.v[a:b])

    def fn(segments: Segments) -> np.ndarray:
        parts = []
        for c, d in segments:
            n = round(d / dt)
            demos = stretches.get(c)
            if not demos or n == 0:
                parts.append(np.full(n, limits.get(c, ROBOT.max_speed)))
                continue
            demo = min(demos, key=lambda y: abs(len(y) - n))
            tt = np.arange(len(demo)) * dt
            prim = DMP(n_dims=1, execution_time=tt[-1], dt=dt, n_weights_per_dim=30)
            prim.imitate(tt, demo[:, None])
            prim.execution_time_ = max((n - 1) * dt, dt)
            _, y = prim.open_loop()
            y = y[:, 0]
            parts.append(np.interp(np.arange(n), np.arange(len(y)), y))
        return _post(np.concatenate(parts), _caps(segments, limits, dt), dt)

    return fn


class _RawWindows:
    """Candidates whose 'vectors' are the raw training windows (the window-lookup baseline)."""

    def __init__(self, model: VelocityModel, train: Sequence[Trial], ret: StoreRetriever) -> None:
        self.windows = [w for t in train for w in make_windows(t, model.window)]
        self.model = model
        self.ret = ret

    def candidates(self, context: str) -> ContextCandidates:
        real = self.ret.candidates(context)
        rows = [i for i, w in enumerate(self.windows) if w.context == context]
        bank = self.model.bank.rows(rows)
        vectors = (
            np.stack([self.windows[i].raw for i in rows])
            if rows
            else np.zeros((0, self.model.window.length))
        )
        return ContextCandidates(
            context, dataclasses.replace(bank, vectors=vectors), real.speed_limit
        )


def _replay_fn(replayer: Replayer) -> ProfileFn:
    def fn(segments: Segments) -> np.ndarray:
        prof: ReplayedProfile = replayer.profile(
            segments,
            max_speed=ROBOT.max_speed,
            max_acceleration=ROBOT.max_acceleration,
            start_speed=0.0,
            end_speed=0.0,
        )
        return prof.v

    return fn


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--train", type=int, nargs="+", default=[1, 6], help="training trial counts")
    ap.add_argument("--test", type=int, default=16, help="held-out trials")
    ap.add_argument("--test-seed", type=int, default=500, help="first held-out seed offset")
    ap.add_argument("--seeds", type=int, default=3, help="training seeds per method")
    ap.add_argument("--epochs", type=int, default=150)
    ap.add_argument("--out", type=Path, default=Path("bench/out"))
    args = ap.parse_args(argv)

    print(
        f"python {platform.python_version()}, torch {version('torch')}, "
        f"movement_primitives {version('movement_primitives')}, numpy {np.__version__}, "
        f"{platform.machine()}"
    )
    # Replay parameters were chosen on held-out seeds 0..23; the table uses seeds from 500 on.
    test = held_out(args.test, seed=args.test_seed)
    dt = test[0].dt
    store = open_store()
    ensure_ontology(store)
    plotted = False
    for n_train in args.train:
        train = demonstrations(n_train, seed=0)
        rows: list[tuple[str, float, float, float, float]] = []
        limits: dict[str, float] = {}
        models: dict[str, list[tuple[float, float, float, VelocityModel, Replayer, float]]] = {}
        for loss in ("contrastive", "triplet"):
            for seed in range(args.seeds):
                params = ModelParams(epochs=args.epochs, loss=loss)  # type: ignore[arg-type]
                model = train_model(train, window=WINDOW, params=params, seed=seed)
                assert model.report is not None
                vec = args.out / f"replay_{n_train}_{loss}_{seed}.vectors.npz"
                register_model(store, model, vec)
                ret = StoreRetriever(store, model)
                for c in model.bank.contexts():
                    lim = ret.candidates(c).speed_limit
                    if lim is not None:
                        limits[c] = lim
                replayer = Replayer(model, ret, params=ReplayParams())
                rmse, mae = score(_replay_fn(replayer), test)
                models.setdefault(loss, []).append(
                    (rmse, mae, model.report.seconds, model, replayer, model.report.cpu_seconds)
                )
        base_model = models["contrastive"][0][3]
        base_ret = models["contrastive"][0][4].retriever
        assert isinstance(base_ret, StoreRetriever)
        nn = Replayer(
            base_model,
            _RawWindows(base_model, train, base_ret),
            params=NN_PARAMS,
            decode=lambda x: x,
        )
        t0, c0 = time.perf_counter(), time.process_time()
        dmp_rmse, dmp_mae = score(dmp(train, limits, dt), test)
        dmp_s, dmp_cpu = time.perf_counter() - t0, time.process_time() - c0
        for name, fn in (
            ("constant", constant(train, limits, dt)),
            ("context mean", context_mean(train, limits, dt)),
            ("window NN", _replay_fn(nn)),
        ):
            r, m = score(fn, test)
            rows.append((name, r, m, 0.0, 0.0))
        rows.append(("DMP (movement_primitives)", dmp_rmse, dmp_mae, dmp_s, dmp_cpu))
        for loss, runs in models.items():
            rows.append(
                (
                    f"intero ({loss})",
                    statistics.median(x[0] for x in runs),
                    statistics.median(x[1] for x in runs),
                    statistics.median(x[2] for x in runs),
                    statistics.median(x[5] for x in runs),
                )
            )
        ref = {r[0]: r[1] for r in rows}["context mean"]
        samples = sum(len(t) for t in test)
        print(
            f"\ntrained on {n_train} trial(s) ({sum(len(t) for t in train)} samples), "
            f"{len(test)} held-out trials ({samples} samples), {args.seeds} seed(s) per intero "
            f"variant, {args.epochs} epochs"
        )
        head = f"{'method':28s} {'RMSE m/s':>9s} {'MAE m/s':>9s} {'RMSE/ctx-mean':>14s}"
        print(f"{head} {'train wall s':>13s} {'train CPU s':>12s}")
        for name, r, m, s, c in rows:
            print(f"{name:28s} {r:9.4f} {m:9.4f} {r / ref:14.2f} {s:13.1f} {c:12.1f}")
        if not plotted:
            from replay.plots import plot_profiles, plot_tsne

            best = min(models["contrastive"], key=lambda x: x[0])
            plot_tsne(best[3].bank, args.out / "replay_tsne.png")
            trial = test[0]
            seg = trial.context_durations()
            plot_profiles(
                trial,
                [
                    (
                        "intero",
                        best[4].profile(
                            seg,
                            max_speed=ROBOT.max_speed,
                            max_acceleration=ROBOT.max_acceleration,
                            start_speed=0.0,
                            end_speed=0.0,
                        ),
                    ),
                ],
                args.out / "replay_profile.png",
            )
            plotted = True
    store.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
