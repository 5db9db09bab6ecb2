"""``intero replay``: learn velocity profiles from demonstrations and replay them by context.

- ``intero replay train --log FILE... --out MODEL.pt [--epochs N] [--seed S]`` reads velocity logs
  (JSON Lines or CSV, :mod:`replay.log`), splits them by trial (``--val``, ``--test``; the test
  trials are written to ``MODEL.test.jsonl``), trains the Siamese GRU encoder and GRU decoder,
  writes the model and its vectors (``MODEL.vectors.npz``) and stores the embeddings with their
  context in the store. ``--tsne PNG`` draws the embeddings.
- ``intero replay profile --model MODEL.pt --contexts mud,gravel,... [--duration S]
  --out PROFILE.json [--bag DIR] [--plot PNG]`` replays a profile for the contexts (each
  ``--duration`` seconds, or ``--durations 4,6,...``), retrieving the embeddings from the store;
  ``--bag`` also writes it as ROS 2 ``geometry_msgs/Twist`` messages to a rosbag2.
- ``intero replay eval --model MODEL.pt --log TEST_FILE`` replays each test trial's own context
  sequence and durations and prints ``{"rmse", "mae", "samples"}`` (m/s).

Speeds are clipped to ``--max-speed`` and the store's speed limit of each context and held to
``--max-accel`` (the defaults of an unknown robot: 1.0 m/s, 0.5 m/s^2).
"""

from __future__ import annotations

__all__ = ["register"]

import argparse
import json
import logging
from pathlib import Path
from typing import TYPE_CHECKING

from tqdm import tqdm

from ontology.errors import InputError
from service import jsonout
from service.context import CliContext

if TYPE_CHECKING:
    from replay.replay import Replayer

logger = logging.getLogger(__name__)

_DEFAULT_SPEED = 1.0
_DEFAULT_ACCEL = 0.5


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``replay train|profile|eval`` to the ``intero`` parser."""
    p = subparsers.add_parser("replay", help="learn and replay human-refined velocity profiles")
    sub = p.add_subparsers(dest="replay_command", metavar="ACTION")
    sub.required = True

    t = sub.add_parser("train", help="train the velocity encoder-decoder on velocity logs")
    t.add_argument("--log", type=Path, nargs="+", required=True, metavar="FILE")
    t.add_argument("--out", type=Path, required=True, metavar="MODEL.pt")
    t.add_argument("--epochs", type=int, default=150)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--loss", choices=("contrastive", "triplet"), default="contrastive")
    t.add_argument("--margin", type=float, default=1.0, help="metric loss margin")
    t.add_argument("--window", type=int, default=20, help="window length (samples)")
    t.add_argument("--stride", type=int, default=2, help="window stride (samples)")
    t.add_argument("--sigma", type=float, default=1.0, help="Gaussian filter sigma (samples)")
    t.add_argument("--val", type=float, default=None, help="validation share of the trials")
    t.add_argument("--test", type=float, default=0.0, help="test share (-> MODEL.test.jsonl)")
    t.add_argument("--tsne", type=Path, metavar="PNG", help="draw a t-SNE of the embeddings")
    t.set_defaults(func=_train)

    r = sub.add_parser("profile", help="replay a velocity profile for a context sequence")
    r.add_argument("--model", type=Path, required=True, metavar="MODEL.pt")
    r.add_argument("--contexts", required=True, help="comma-separated contexts, e.g. mud,gravel")
    durations = r.add_mutually_exclusive_group()
    durations.add_argument("--duration", type=float, default=5.0, help="seconds per context")
    durations.add_argument("--durations", help="comma-separated seconds, one per context")
    r.add_argument("--out", type=Path, required=True, metavar="PROFILE.json")
    r.add_argument("--bag", type=Path, metavar="DIR", help="also write a rosbag2 of Twists")
    r.add_argument("--topic", default="/cmd_vel", help="rosbag2 topic")
    r.add_argument("--plot", type=Path, metavar="PNG", help="draw the profile")
    _limits(r)
    r.set_defaults(func=_profile)

    e = sub.add_parser("eval", help="RMSE of replayed vs demonstrated speed on test trials")
    e.add_argument("--model", type=Path, required=True, metavar="MODEL.pt")
    e.add_argument("--log", type=Path, nargs="+", required=True, metavar="TEST_FILE")
    e.add_argument("--plot", type=Path, metavar="PNG", help="draw the first trial's replay")
    _limits(e)
    e.set_defaults(func=_eval)


def _limits(p: argparse.ArgumentParser) -> None:
    p.add_argument("--max-speed", type=float, default=_DEFAULT_SPEED, help="robot top speed m/s")
    p.add_argument("--max-accel", type=float, default=_DEFAULT_ACCEL, help="robot m/s^2")


def _train(args: argparse.Namespace, ctx: CliContext) -> int:
    from kg import ensure_ontology
    from replay.log import read_logs, split_trials, write_log
    from replay.model import ModelParams, train_model
    from replay.store import model_iri, register_model, vector_file_for
    from replay.windows import WindowParams

    trials = read_logs(args.log)
    val = args.val if args.val is not None else (0.2 if len(trials) > 2 else 0.0)
    split = split_trials(trials, val=val, test=args.test, seed=args.seed)
    window = WindowParams(length=args.window, stride=args.stride, sigma=args.sigma)
    params = ModelParams(epochs=args.epochs, loss=args.loss, margin=args.margin)
    show = ctx.err.isatty()
    with tqdm(total=args.epochs, desc="training", file=ctx.err, disable=not show) as bar:

        def step(_epoch: int, loss: float) -> None:
            bar.set_postfix(loss=f"{loss:.4f}", refresh=False)
            bar.update(1)

        model = train_model(
            split.train,
            window=window,
            params=params,
            val_trials=split.val,
            seed=args.seed,
            progress=step,
        )
    model.save(args.out)
    store = ctx.store()
    ensure_ontology(store)
    vectors = vector_file_for(args.out)
    quads = register_model(store, model, vectors)
    report = model.report
    doc: dict[str, object] = {
        "model": str(args.out),
        "model_iri": str(model_iri(model)),
        "vectors": str(vectors),
        "quads": quads,
        "trials": {
            "train": [t.id for t in split.train],
            "val": [t.id for t in split.val],
            "test": [t.id for t in split.test],
        },
        "windows": len(model.bank),
        "contexts": model.bank.contexts(),
    }
    if report is not None:
        doc["seconds"] = round(report.seconds, 2)
        doc["final_mse"] = round(report.recon[-1], 6)
        if report.val_recon:
            doc["best_val_mse"] = round(min(report.val_recon), 6)
    if split.test:
        test_path = args.out.with_name(f"{args.out.stem}.test.jsonl")
        write_log(test_path, split.test)
        doc["test_log"] = str(test_path)
    if args.tsne is not None:
        from replay.plots import plot_tsne

        doc["tsne"] = str(plot_tsne(model.bank, args.tsne, seed=args.seed))
    print(jsonout.dumps(doc), file=ctx.out)
    return 0


def _replayer(args: argparse.Namespace, ctx: CliContext) -> Replayer:
    from replay.model import VelocityModel
    from replay.replay import Replayer
    from replay.store import StoreRetriever

    model = VelocityModel.load(args.model)
    return Replayer(model, StoreRetriever(ctx.store(), model))


def _profile(args: argparse.Namespace, ctx: CliContext) -> int:
    from replay.store import model_iri

    contexts = [c.strip().lower() for c in args.contexts.split(",") if c.strip()]
    if not contexts:
        raise InputError("no contexts given", source="--contexts")
    if args.durations:
        try:
            seconds = [float(x) for x in args.durations.split(",")]
        except ValueError as exc:
            raise InputError(f"not a list of numbers: {exc}", source="--durations") from exc
        if len(seconds) != len(contexts):
            raise InputError(
                f"{len(seconds)} durations for {len(contexts)} contexts", source="--durations"
            )
    else:
        seconds = [args.duration] * len(contexts)
    if args.bag is not None and args.bag.exists():
        raise InputError("exists already: a rosbag2 is a new directory", source=str(args.bag))
    replayer = _replayer(args, ctx)
    prof = replayer.profile(
        list(zip(contexts, seconds, strict=True)),
        max_speed=args.max_speed,
        max_acceleration=args.max_accel,
        start_speed=0.0,
        end_speed=0.0,
    )
    doc = prof.document(model=str(model_iri(replayer.model)))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(doc.model_dump_json(indent=None) + "\n", encoding="utf-8")
    summary: dict[str, object] = {
        "profile": str(args.out),
        "samples": len(prof.v),
        "duration_s": round(len(prof.v) * prof.dt, 3),
        "max_speed_mps": round(float(prof.v.max()), 4) if len(prof.v) else 0.0,
        "unknown_contexts": list(prof.unknown),
    }
    if args.bag is not None:
        from replay.rosbag import write_twist_bag

        summary["bag"] = str(write_twist_bag(prof, args.bag, topic=args.topic))
    if args.plot is not None:
        from replay.plots import plot_profile

        summary["plot"] = str(plot_profile(prof, args.plot))
    if prof.unknown:
        logger.warning("nothing stored for context(s) %s: replayed their limits", prof.unknown)
    print(jsonout.dumps(summary), file=ctx.out)
    return 0


def _eval(args: argparse.Namespace, ctx: CliContext) -> int:
    from replay.log import read_logs
    from replay.replay import evaluate

    trials = read_logs(args.log)
    replayer = _replayer(args, ctx)
    result = evaluate(replayer, trials, max_speed=args.max_speed, max_acceleration=args.max_accel)
    if args.plot is not None:
        from replay.plots import plot_profiles

        trial = trials[0]
        prof = replayer.profile(
            trial.context_durations(),
            max_speed=args.max_speed,
            max_acceleration=args.max_accel,
            start_speed=0.0,
            end_speed=0.0,
        )
        plot_profiles(trial, [("replayed", prof)], args.plot)
    print(json.dumps(result), file=ctx.out)
    return 0
