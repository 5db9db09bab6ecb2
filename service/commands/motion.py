"""Motion commands: ``simulate-control`` (kinematic shared-control run) and ``plot``.

``intero simulate-control --plan PLAN.json [--human INPUT.json] [--threshold-m D] [--out DIR]
[--map FILE | --site IRI] [--resolution M]`` samples every robot of the plan along its path,
blends the supervisor's inputs in, tracks distances and raises proximity alerts, measures the
robots' cognitive dissonance, writes ``DIR/summary.json``, the PNG plots and the run
(``run.json`` + ``run.npz``) to ``DIR``, and stores the dissonance events, alerts and interventions
in the store's events graph.

The plan JSON carries no map resolution: it comes from ``--map FILE`` (the file's cell size, or
``--resolution`` for formats without one, such as MovingAI ``.map``), from ``--site IRI`` (the
site's grid map in the store, with its per-cell speed limits), or from ``--resolution`` alone;
with none of them the cells are taken as 0.5 m (``DEFAULT_RESOLUTION_M``). Robot kinematics come
from the store with ``--site`` (``intero:maxSpeed`` ...), else the defaults of ``RobotParams``.

``intero plot DIR`` re-renders the plots of a saved run.
"""

from __future__ import annotations

__all__ = ["register"]

import argparse
import datetime as dt
import logging
from pathlib import Path

from ontology.errors import InputError
from service import jsonout
from service.context import CliContext

logger = logging.getLogger(__name__)


def _timestamp(text: str) -> dt.datetime:
    """An ISO 8601 time with a time zone (argparse type)."""
    try:
        value = dt.datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"not an ISO 8601 time: {text!r}") from exc
    if value.tzinfo is None:
        raise argparse.ArgumentTypeError(f"give a time zone (e.g. ...Z): {text!r}")
    return value


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``simulate-control`` and ``plot`` to the ``intero`` parser."""
    p = subparsers.add_parser(
        "simulate-control",
        help="kinematic shared-control run of a plan: alerts, dissonance, plots, stored events",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--plan", required=True, type=Path, metavar="PLAN.json", help="plan JSON")
    p.add_argument("--human", type=Path, metavar="INPUT.json", help="human inputs JSON")
    p.add_argument(
        "--threshold-m", type=float, default=1.0, metavar="D", help="alert distance (default 1.0)"
    )
    p.add_argument(
        "--hysteresis-m", type=float, default=0.25, metavar="H", help="alert hysteresis (0.25)"
    )
    p.add_argument(
        "--out", type=Path, default=Path("control-run"), metavar="DIR", help="output directory"
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument("--map", type=Path, metavar="FILE", help="grid map file")
    where.add_argument("--site", metavar="IRI", help="site (or grid map) IRI in the store")
    p.add_argument(
        "--resolution", type=float, metavar="M", help="cell size in m (default: map's, else 0.5)"
    )
    p.add_argument("--rate", type=float, default=10.0, metavar="HZ", help="sampling rate (10)")
    p.add_argument("--robot-weight", type=float, default=0.5, help="pooling weight w_r (0.5)")
    p.add_argument("--human-weight", type=float, default=0.5, help="pooling weight w_h (0.5)")
    p.add_argument("--gain", type=float, default=1.0, help="m/s per human input unit (1.0)")
    p.add_argument(
        "--dissonance-threshold", type=float, default=0.1, metavar="D", help="event level (0.1)"
    )
    p.add_argument(
        "--min-event-s", type=float, default=0.5, metavar="S", help="shortest event (0.5 s)"
    )
    p.add_argument(
        "--monte-carlo", type=int, default=0, metavar="N", help="Monte Carlo draws (0: off)"
    )
    p.add_argument("--speed-sigma", type=float, default=0.1, help="speed uncertainty (0.1)")
    p.add_argument("--seed", type=int, default=0, help="Monte Carlo seed (0)")
    p.add_argument("--run-id", metavar="ID", help="run id for the stored events (default: new)")
    p.add_argument(
        "--start-time",
        type=_timestamp,
        metavar="ISO8601",
        help="wall-clock time of the plan's t = 0, for the stored events (default: now)",
    )
    p.add_argument("--no-store", action="store_true", help="do not write events to the store")
    p.add_argument("--no-plots", action="store_true", help="do not render the PNG plots")
    p.set_defaults(func=_simulate)

    p = subparsers.add_parser("plot", help="re-render the plots of a saved simulate-control run")
    p.add_argument("run", type=Path, metavar="DIR", help="directory of a simulate-control run")
    p.add_argument("--out", type=Path, metavar="DIR", help="write here (default: the run dir)")
    p.add_argument(
        "--only", nargs="+", metavar="NAME", help="only these plots (paths, heatmap, ...)"
    )
    p.set_defaults(func=_plot)


def _simulate(args: argparse.Namespace, ctx: CliContext) -> int:
    from planner.motion import (
        CellFrame,
        ControlParams,
        ControlRun,
        DissonanceParams,
        ProfileParams,
        SharedControlParams,
        read_human_inputs,
        read_plan,
        simulate_control,
        simulate_on_site,
    )

    paths = read_plan(args.plan)
    ids = [p.robot for p in paths]
    inputs = read_human_inputs(args.human, robots=ids) if args.human else []
    params = ControlParams(
        profile=ProfileParams(rate_hz=args.rate),
        control=SharedControlParams(
            robot_weight=args.robot_weight, human_weight=args.human_weight, gain=args.gain
        ),
        dissonance=DissonanceParams(
            threshold=args.dissonance_threshold, min_duration_s=args.min_event_s
        ),
        threshold_m=args.threshold_m,
        hysteresis_m=args.hysteresis_m,
        monte_carlo_samples=args.monte_carlo,
        speed_sigma=args.speed_sigma,
        seed=args.seed,
    )
    run: ControlRun | None = None
    frame = None
    blocked = None
    map_iri = None
    if args.map is not None:
        from kg.gridmap import load_map

        gm = load_map(args.map, resolution=args.resolution)
        frame, blocked, map_iri = CellFrame.of_map(gm), gm.blocked, gm.iri
    elif args.site is not None:
        if args.resolution is not None:
            raise InputError(
                "the site's map has its own cell size; drop --resolution", source="--resolution"
            )
        run = simulate_on_site(ctx.store(), args.site, paths, human_inputs=inputs, params=params)
    elif args.resolution is not None:
        cells = [c for p in paths for c in p.cells]
        frame = CellFrame.enclosing(cells, args.resolution)

    if run is None:
        run = simulate_control(
            paths, human_inputs=inputs, params=params, frame=frame, blocked=blocked, map_iri=map_iri
        )
    out: Path = args.out
    run.save(out)
    summary = run.summary()
    if not args.no_plots:
        from planner.motion.plots import render_run

        written = render_run(run, out)
        summary["plots"] = {name: str(path) for name, path in written.items()}
    if not args.no_store:
        stored = run.write_events(
            ctx.store(),
            run_id=args.run_id,
            label=f"control run of {args.plan}",
            started_at=args.start_time,
        )
        summary["store"] = {
            "run": stored.run,
            "dissonance_events": stored.dissonance,
            "alerts": stored.alerts,
            "interventions": list(stored.interventions.values()),
        }
    text = jsonout.dumps(summary)
    (out / "summary.json").write_text(text + "\n", encoding="utf-8")
    print(text, file=ctx.out)
    return 0


def _plot(args: argparse.Namespace, ctx: CliContext) -> int:
    from planner.motion import ControlRun
    from planner.motion.plots import PLOTS, render_run

    run = ControlRun.load(args.run)
    if args.only:
        unknown = sorted(set(args.only) - set(PLOTS))
        if unknown:
            raise InputError(
                f"unknown plot(s) {unknown}; known: {', '.join(PLOTS)}", source="--only"
            )
    written = render_run(run, args.out or args.run, only=args.only)
    for path in written.values():
        print(path, file=ctx.out)
    return 0
