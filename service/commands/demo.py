"""``intero demo``: the loop closed over episodes, with the numbers and the pictures.

``intero [--store DIR | --endpoint URL] demo [--out DIR] [--episodes N]
[--backend pybullet|kinematic] [--site example|harbour]`` loads the ontology and the site into the
store (without ``--store`` / ``--endpoint``: a fresh one in ``DIR/store``), then runs the
hand-over ``N`` times: episode 1 with the site model only, while a scripted supervisor who knows
the site's hidden truth (``examples/site/hidden_truth.json``, ``examples/harbour/
hidden_truth.json``; only the supervisor reads it) corrects the robots and says why; its rationale
is ingested where it happened, replay learns its velocity profiles, and every later episode plans
and drives with what was learned. Writes ``DIR/episode_K/``, ``DIR/summary.json``
(``{"episodes": [...]}``), ``DIR/details.json`` (timings, rationales, what the NLP misread), the
plots and ``DIR/index.html``, and prints a short table.
"""

from __future__ import annotations

__all__ = ["register"]

import argparse
import dataclasses
import logging
import shutil
from pathlib import Path

from service.context import CliContext

logger = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``demo`` to the ``intero`` parser."""
    p = subparsers.add_parser(
        "demo",
        help="episodes of the hand-over in which the supervisor's rationale is learned",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--out", type=Path, default=Path("out/demo"), metavar="DIR")
    p.add_argument("--episodes", type=int, default=5, metavar="N", help="episodes (default 5)")
    p.add_argument("--backend", choices=("pybullet", "kinematic"), default="pybullet")
    p.add_argument("--site", choices=("example", "harbour"), default="example")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-replay", action="store_true", help="do not learn velocity profiles")
    p.add_argument("--no-plots", action="store_true", help="numbers only (no PNG, no HTML)")
    p.add_argument(
        "--replay-epochs", type=int, default=40, metavar="E", help="replay training epochs"
    )
    p.set_defaults(func=_demo)


def _demo(args: argparse.Namespace, ctx: CliContext) -> int:
    from ontology.errors import InputError
    from service.commands.ingest import _ingestor
    from service.report import print_table, write_report
    from service.usecases.episodes import DEMO_SITES, EpisodeOptions, run_episodes

    if args.episodes < 1:
        raise InputError(f"must be >= 1, got {args.episodes}", source="--episodes")
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    if not ctx.settings.endpoint and not ctx.settings.store_from_user:
        # a fresh store of its own, so the demo can run again and again
        fresh = out / "store"
        if fresh.exists():
            shutil.rmtree(fresh)
        ctx.settings = dataclasses.replace(ctx.settings, store_dir=fresh)
    options = EpisodeOptions(
        episodes=args.episodes,
        backend=args.backend,
        seed=args.seed,
        replay=not args.no_replay,
        replay_epochs=args.replay_epochs,
        plots=not args.no_plots,
    )

    def say(msg: str) -> None:
        print(msg, file=ctx.err, flush=True)

    result = run_episodes(
        ctx.store, _ingestor(ctx), DEMO_SITES[args.site], out, options, progress=say
    )
    written = write_report(result, out, plots=not args.no_plots, store=ctx.store())
    print_table(result, written, file=ctx.out)
    return 0
