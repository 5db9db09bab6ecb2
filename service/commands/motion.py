"""Motion commands: ``simulate-control`` (a plan document executed with shared control) and
``plot``.

``intero simulate-control --plan PLAN.json [--human INPUT.json] [--threshold-m D] [--out DIR]
[--map FILE | --site IRI] [--backend kinematic|pybullet]`` executes every robot of the plan
document (``intero plan`` output) on the plan's own map, at the plan's own robot limits, with
the supervisor's inputs blended in; tracks distances and raises proximity alerts; reports
collisions; measures the robots' cognitive dissonance; writes ``DIR/summary.json``, the PNG plots
and the run (``run.json`` + ``run.npz``) to ``DIR``; and stores the interventions, dissonance
events, alerts and collisions in the store's events graph.

The map is the plan's ``map.source`` (a site in the store or a map file); ``--site`` / ``--map``
say where it is when it moved. A plan whose map cannot be found, or whose map's content hash
differs from the plan's, is refused (exit 2, naming the field).

``intero plot DIR`` re-renders the plots of a saved run.
"""

from __future__ import annotations

__all__ = ["register"]

import argparse
import datetime as dt
import logging
from pathlib import Path
from typing import Any

from ontology.errors import InputError
from planner.plan import Plan
from service import jsonout
from service.context import CliContext
from service.schemas import load_model, parse_model
from service.schemas.simulate import SimulateRequest
from service.usecases.simulate import simulate
from sim.shared_control import HumanInputs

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


def _default(name: str) -> Any:
    """The run request's default for ``name``: ControlParams' own (see SimulateRequest)."""
    return SimulateRequest.model_fields[name].default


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
        "--threshold-m",
        type=float,
        default=_default("threshold_m"),
        metavar="D",
        help="alert distance (default %(default)s)",
    )
    p.add_argument(
        "--hysteresis-m",
        type=float,
        default=_default("hysteresis_m"),
        metavar="H",
        help="alert hysteresis (%(default)s)",
    )
    p.add_argument(
        "--out", type=Path, default=Path("control-run"), metavar="DIR", help="output directory"
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument("--map", type=Path, metavar="FILE", help="grid map file (default: plan's)")
    where.add_argument("--site", metavar="IRI", help="site IRI in the store (default: plan's)")
    p.add_argument(
        "--backend",
        choices=("kinematic", "pybullet"),
        default="kinematic",
        help="where the robots move (default: kinematic)",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=_default("rate_hz"),
        metavar="HZ",
        help="sampling rate (%(default)g)",
    )
    p.add_argument(
        "--robot-weight",
        type=float,
        default=_default("robot_weight"),
        help="pooling weight w_r (%(default)s)",
    )
    p.add_argument(
        "--human-weight",
        type=float,
        default=_default("human_weight"),
        help="pooling weight w_h (%(default)s)",
    )
    p.add_argument(
        "--gain",
        type=float,
        default=_default("gain"),
        help="m/s per human input unit (%(default)s)",
    )
    p.add_argument(
        "--dissonance-threshold",
        type=float,
        default=_default("dissonance_threshold"),
        metavar="D",
        help="event level (%(default)s)",
    )
    p.add_argument(
        "--min-event-s",
        type=float,
        default=_default("min_event_s"),
        metavar="S",
        help="shortest event (%(default)s s)",
    )
    p.add_argument(
        "--monte-carlo",
        type=int,
        default=_default("monte_carlo"),
        metavar="N",
        help="Monte Carlo draws (0: off)",
    )
    p.add_argument(
        "--speed-sigma",
        type=float,
        default=_default("speed_sigma"),
        help="speed uncertainty (%(default)s)",
    )
    p.add_argument(
        "--seed", type=int, default=_default("seed"), help="Monte Carlo seed (%(default)s)"
    )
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


def control_fields(args: argparse.Namespace) -> dict[str, object]:
    """The run parameters of ``simulate-control``'s flags, by their :class:`SimulateRequest`
    field names."""
    return {
        "rate_hz": args.rate,
        "robot_weight": args.robot_weight,
        "human_weight": args.human_weight,
        "gain": args.gain,
        "threshold_m": args.threshold_m,
        "hysteresis_m": args.hysteresis_m,
        "dissonance_threshold": args.dissonance_threshold,
        "min_event_s": args.min_event_s,
        "monte_carlo": args.monte_carlo,
        "speed_sigma": args.speed_sigma,
        "seed": args.seed,
    }


def _simulate(args: argparse.Namespace, ctx: CliContext) -> int:
    plan = load_model(Plan, args.plan)
    human = load_model(HumanInputs, args.human) if args.human else HumanInputs()
    fields = {
        "plan": plan,
        "human": human,
        "site": args.site,
        "map": str(args.map) if args.map is not None else None,
        "backend": args.backend,
        **control_fields(args),
        "store_events": not args.no_store,
        "run_id": args.run_id,
        "start_time": args.start_time,
        "label": f"control run of {args.plan}",
    }
    req = parse_model(SimulateRequest, fields, source="simulate-control")
    _run, summary = simulate(ctx.store, req, out=args.out, plots=not args.no_plots)
    text = jsonout.dumps(summary.model_dump(mode="json", exclude_none=False))
    (args.out / "summary.json").write_text(text + "\n", encoding="utf-8")
    print(text, file=ctx.out)
    return 0


def _plot(args: argparse.Namespace, ctx: CliContext) -> int:
    from sim.plots import PLOTS, render_run
    from sim.run import ControlRun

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
