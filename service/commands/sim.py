"""Digital-twin commands: ``intero sim handover`` and ``intero sim load``.

``intero sim handover [--site IRI] [--plan PLAN.json | --robots ROBOTS.json] [--human FILE.json]
[--gui] [--out DIR] [--seed S] [--backend pybullet|kinematic] [--unsynchronised]`` executes a
hand-over plan on the site through the executive (shared control, wait release, monitors) on the
pybullet twin: the delivering robot brings the material, the arm picks it, the recipient comes in
when its preconditions hold, the arm places the material on it and it carries it away. Without
``--site`` it runs the example site (``examples/site``), loading the ontology and the example data
into the store when the store is empty, with the example plan (``examples/motion/
handover_plan.json``) unless ``--plan`` or ``--robots`` (plan here, with the store's knowledge)
is given. ``--unsynchronised`` runs the arm on the plan's clock instead of the recipient's arrival
(the paper's failure: they collide). Writes ``DIR/summary.json`` (success, collisions, minimum
distance, alerts, dissonance, simulated and wall seconds, robots, the twin's own observations),
``DIR/log.jsonl`` (one line per robot and sample in replay's schema: trial, t, v, w, v_robot,
v_human, x, y, yaw, context, plus the wheel and arm joint positions), ``DIR/twin_events.jsonl``
(contacts and the arm's task events), the plots, and the events into the store.

``intero sim load [--items LOAD.json] [--speed V] [--radius R] [--out DIR] [--gui]`` plans a
weight-balanced placement of the items on the robot's tray and drives it, a naive loader's
(:func:`sim.loading.plan_side_stacked`: stacked high on the right-hand side) and a one-layer
first fit through the same turn, left and right (speed within the robot's maximum, ramps at its
maximum acceleration), reporting the turn's lateral acceleration, each item's displacement on the
tray (m) and tilt against it (degrees), the robot's tilt, and whether the load slid or tipped.
"""

from __future__ import annotations

__all__ = ["register"]

import argparse
import json
import logging
import time
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from kg import ensure_ontology
from ontology.errors import InputError
from planner.plan import Plan
from service import jsonout
from service.context import CliContext
from service.schemas import load_model, parse_model
from service.schemas.plan import PlanRequest
from service.schemas.robots import RobotsFile
from service.schemas.simulate import SimulateRequest
from service.usecases.simulate import simulate
from sim.run import log_sample
from sim.shared_control import HumanInputs

logger = logging.getLogger(__name__)

_REPO = Path(__file__).resolve().parents[2]
EXAMPLE_SITE = "https://example.org/site/riverside#riverside"
EXAMPLE_DATA = _REPO / "examples" / "site"
EXAMPLE_PLAN = _REPO / "examples" / "motion" / "handover_plan.json"


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``sim handover`` and ``sim load`` to the ``intero`` parser."""
    sim = subparsers.add_parser(
        "sim",
        help="digital twin: the hand-over and the loading scenario in pybullet",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = sim.add_subparsers(dest="sim_command", required=True, metavar="{handover,load}")
    h = sub.add_parser("handover", help="run the hand-over on the twin", description=__doc__)
    h.add_argument("--site", metavar="IRI", help=f"site in the store (default: {EXAMPLE_SITE})")
    which = h.add_mutually_exclusive_group()
    which.add_argument("--plan", type=Path, metavar="PLAN.json", help="plan document to run")
    which.add_argument(
        "--robots", type=Path, metavar="ROBOTS.json", help="plan these robots on the site first"
    )
    h.add_argument("--human", type=Path, metavar="FILE.json", help="scripted supervisor inputs")
    h.add_argument("--gui", action="store_true", help="open the pybullet window (keyboard input)")
    h.add_argument("--out", type=Path, default=Path("sim-handover"), metavar="DIR")
    h.add_argument("--seed", type=int, default=0, help="seed (Monte Carlo draws; default 0)")
    h.add_argument("--backend", choices=("pybullet", "kinematic"), default="pybullet")
    h.add_argument(
        "--unsynchronised",
        action="store_true",
        help="the arm keeps the plan's clock instead of waiting for the recipient",
    )
    h.add_argument("--threshold-m", type=float, default=1.0, metavar="D", help="alert distance")
    h.add_argument("--no-store", action="store_true", help="do not write events to the store")
    h.add_argument("--no-plots", action="store_true", help="do not render the PNG plots")
    h.set_defaults(func=_handover)

    ld = sub.add_parser("load", help="balanced vs naive loading in a turn", description=__doc__)
    ld.add_argument(
        "--items",
        type=Path,
        metavar="LOAD.json",
        help="robot, tray, manoeuvre and items (default: examples/loading/tile_kit.json)",
    )
    ld.add_argument("--out", type=Path, default=Path("sim-load"), metavar="DIR")
    ld.add_argument("--gui", action="store_true", help="open the pybullet window")
    ld.add_argument("--speed", type=float, default=None, help="speed in the turn (m/s)")
    ld.add_argument("--radius", type=float, default=None, help="turn radius (m)")
    ld.set_defaults(func=_load)


# -- hand-over -----------------------------------------------------------------------------------


def _ensure_example(ctx: CliContext, site: str) -> None:
    """An empty store gets the ontology and the example site (only for the example site)."""
    store = ctx.store()
    if site != EXAMPLE_SITE or store.count() > 0:
        return
    ensure_ontology(store)
    for path in sorted(EXAMPLE_DATA.glob("*.ttl")):
        store.load(path)
    logger.info("loaded the ontology and %s into the empty store", EXAMPLE_DATA)


def _plan_for(args: argparse.Namespace, ctx: CliContext, site: str) -> Plan:
    if args.plan is not None:
        return load_model(Plan, args.plan)
    if args.robots is not None:
        from service.usecases.plan import plan

        robots = load_model(RobotsFile, args.robots)
        req = parse_model(
            PlanRequest, {"site": site, "robots": robots.robots}, source="sim handover"
        )
        return plan(ctx.store, req)
    if site == EXAMPLE_SITE:
        return load_model(Plan, EXAMPLE_PLAN)
    raise InputError("give --plan PLAN.json or --robots ROBOTS.json for this site", source="--plan")


def _log_lines(run: Any, backend: Any, trial: str) -> list[dict[str, Any]]:
    """Replay's schema, one line per robot and sample (a trial per robot: ``TRIAL/ROBOT``), the
    context the surface under the robot (its terrain label; ``"unknown"`` where the backend does not
    say); robot, arc length and the twin's joint positions as extras."""
    samples = backend.samples if backend is not None else []
    lines: list[dict[str, Any]] = []
    for rid, m in run.trajectories.items():
        for k in range(len(m.t)):
            twin = samples[k - 1] if 0 < k <= len(samples) else None
            line = log_sample(m, k, trial=f"{trial}/{rid}", robot=rid, context="unknown")
            line["s"] = round(float(m.s[k]), 4)
            line["intensity"] = round(float(m.intensity[k]), 4)
            if twin is not None and rid in twin["robots"]:
                r = twin["robots"][rid]
                line["context"] = str(r["surface"] or "unknown")
                line["wheels"] = [round(q, 4) for q in r["wheels"]]
                line["tilt"] = round(r["tilt"], 5)
                line["arms"] = {
                    a: {"joints": [round(q, 4) for q in v["joints"]], "phase": v["phase"]}
                    for a, v in twin["arms"].items()
                }
            lines.append(line)
    return lines


def _handover(args: argparse.Namespace, ctx: CliContext) -> int:
    site = args.site or EXAMPLE_SITE
    _ensure_example(ctx, site)
    plan = _plan_for(args, ctx, site)
    human = load_model(HumanInputs, args.human) if args.human else HumanInputs()
    backend = None
    if args.backend == "pybullet":
        from sim.pybullet.backend import PybulletBackend, TwinParams

        backend = PybulletBackend(
            TwinParams(gui=args.gui, realtime=args.gui, synchronised=not args.unsynchronised)
        )
    fields = {
        "plan": plan,
        "human": human,
        "site": site,
        "backend": args.backend,
        "threshold_m": args.threshold_m,
        "seed": args.seed,
        "store_events": not args.no_store,
        "label": f"twin hand-over on {site}",
    }
    req = parse_model(SimulateRequest, fields, source="sim handover")
    args.out.mkdir(parents=True, exist_ok=True)
    wall0 = time.perf_counter()
    run, summary = simulate(ctx.store, req, out=args.out, plots=not args.no_plots, backend=backend)
    wall = time.perf_counter() - wall0
    doc = summary.model_dump(mode="json", exclude_none=False)
    sim_s = max((float(m.t[-1]) for m in run.trajectories.values()), default=0.0)
    twin: dict[str, Any] = {}
    success = not doc["collisions"]
    if backend is not None:
        outcome = backend.outcome()
        success = success and bool(outcome) and all(o["delivered"] for o in outcome)
        twin = {
            "outcome": outcome,
            "alerts": backend.alerts,
            "events": [e for e in backend.events if e.get("event") != "contact"],
            "contacts": [e for e in backend.events if e.get("event") == "contact"],
            "physics_hz": backend.params.physics_hz,
            "physics_steps": backend.physics_steps,
            "backend_wall_seconds": round(backend.wall_s, 3),
            "backend_cpu_seconds": round(backend.cpu_s, 3),
            "real_time_factor": round(backend.t / backend.wall_s, 2) if backend.wall_s else None,
            "real_time_factor_cpu": round(backend.t / backend.cpu_s, 2) if backend.cpu_s else None,
            "synchronised": backend.params.synchronised,
            "keyboard_inputs": backend.keyboard_inputs,
        }
        with (args.out / "twin_events.jsonl").open("w", encoding="utf-8") as fh:
            for e in backend.events:
                fh.write(json.dumps(e) + "\n")
    doc.update(
        {
            "success": success,
            "sim_seconds": round(sim_s, 3),
            "wall_seconds": round(wall, 3),
            "twin": twin,
        }
    )
    doc["alerts"] = list(doc.get("alerts") or []) + [
        {"kind": "twin", "message": a} for a in twin.get("alerts", [])
    ]
    trial = args.out.name or "handover"
    with (args.out / "log.jsonl").open("w", encoding="utf-8") as fh:
        for line in _log_lines(run, backend, trial):
            fh.write(json.dumps(line) + "\n")
    text = jsonout.dumps(doc)
    (args.out / "summary.json").write_text(text + "\n", encoding="utf-8")
    print(text, file=ctx.out)
    return 0


# -- loading -------------------------------------------------------------------------------------


class _ItemIn(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = Field(min_length=1)
    mass_kg: float = Field(gt=0, allow_inf_nan=False)
    size_m: tuple[float, float, float]
    flippable: bool = False
    friction: float = Field(default=0.6, gt=0, le=2, allow_inf_nan=False)


class _TrayIn(BaseModel):
    model_config = ConfigDict(extra="forbid")

    length: float = Field(gt=0, allow_inf_nan=False)
    width: float = Field(gt=0, allow_inf_nan=False)
    friction: float = Field(default=1.0, gt=0, le=2, allow_inf_nan=False)


class _RobotIn(BaseModel):
    """The carrying robot: its stored geometry and limits, and its own mass (the store has none)."""

    model_config = ConfigDict(extra="forbid")

    id: str = Field(min_length=1)
    wheel_base: float = Field(gt=0, allow_inf_nan=False)
    wheel_radius: float = Field(gt=0, allow_inf_nan=False)
    footprint_radius: float = Field(gt=0, allow_inf_nan=False)
    max_speed: float = Field(gt=0, allow_inf_nan=False)
    max_acceleration: float = Field(gt=0, allow_inf_nan=False)
    mass_kg: float = Field(gt=0, allow_inf_nan=False)


class _ManoeuvreIn(BaseModel):
    model_config = ConfigDict(extra="forbid")

    speed: float = Field(gt=0, allow_inf_nan=False)
    radius: float = Field(gt=0, allow_inf_nan=False)


class _LoadIn(BaseModel):
    """The loading scenario's input file (``examples/loading/tile_kit.json``)."""

    model_config = ConfigDict(extra="forbid")

    description: str = ""
    robot: _RobotIn
    tray: _TrayIn
    manoeuvre: _ManoeuvreIn
    items: list[_ItemIn] = Field(min_length=1)
    max_stack_m: float = Field(default=0.6, gt=0, allow_inf_nan=False)


EXAMPLE_LOAD = _REPO / "examples" / "loading" / "tile_kit.json"


def _load(args: argparse.Namespace, ctx: CliContext) -> int:
    from sim.loading import Item, Tray, plan_balanced, plan_first_fit, plan_side_stacked
    from sim.pybullet.loading import Manoeuvre, run_load

    source = args.items or EXAMPLE_LOAD
    spec = load_model(_LoadIn, source)
    speed = args.speed if args.speed is not None else spec.manoeuvre.speed
    radius = args.radius if args.radius is not None else spec.manoeuvre.radius
    if speed > spec.robot.max_speed:
        raise InputError(
            f"speed {speed} m/s is above {spec.robot.id}'s maximum {spec.robot.max_speed} m/s",
            source="--speed" if args.speed is not None else f"{source}: manoeuvre.speed",
        )
    items = [Item(i.name, i.mass_kg, i.size_m, i.flippable, i.friction) for i in spec.items]
    tray = Tray(spec.tray.length, spec.tray.width, spec.tray.friction)
    turns = [
        Manoeuvre(
            speed=speed, radius=radius, max_acceleration=spec.robot.max_acceleration, left=left
        )
        for left in (True, False)
    ]
    plans = {
        "balanced": plan_balanced(items, tray),
        "side_stacked": plan_side_stacked(items, tray, max_height=spec.max_stack_m),
        "first_fit": plan_first_fit(items, tray),
    }
    out: dict[str, Any] = {
        "scenario": str(source),
        "robot": spec.robot.model_dump(),
        "manoeuvre": turns[0].to_dict() | {"turn": "left and right"},
    }
    for name, plan in plans.items():
        runs: dict[str, dict[str, Any]] = {}
        for man in turns:
            result = run_load(
                plan,
                manoeuvre=man,
                wheel_base=spec.robot.wheel_base,
                wheel_radius=spec.robot.wheel_radius,
                footprint_radius=spec.robot.footprint_radius,
                robot_mass=spec.robot.mass_kg,
                gui=args.gui,
            )
            runs["left" if man.left else "right"] = result.to_dict()
        worst = {
            "max_displacement_m": max(float(r["max_displacement_m"]) for r in runs.values()),
            "max_load_tilt_deg": max(float(r["max_load_tilt_deg"]) for r in runs.values()),
            "max_robot_tilt_deg": max(float(r["max_robot_tilt_deg"]) for r in runs.values()),
            "tipped": any(bool(r["tipped"]) for r in runs.values()),
            "slid": any(bool(r["slid"]) for r in runs.values()),
        }
        out[name] = {"plan": plan.to_dict(), "runs": runs, "worst": worst}
    held = not (out["balanced"]["worst"]["tipped"] or out["balanced"]["worst"]["slid"])
    failed = out["side_stacked"]["worst"]["tipped"] or out["side_stacked"]["worst"]["slid"]
    out["balanced_holds_where_naive_fails"] = bool(held and failed)
    args.out.mkdir(parents=True, exist_ok=True)
    _plot_layouts(out, args.out / "layouts.png")
    text = jsonout.dumps(out)
    (args.out / "summary.json").write_text(text + "\n", encoding="utf-8")
    print(text, file=ctx.out)
    return 0


def _plot_layouts(doc: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    names = ("balanced", "side_stacked", "first_fit")
    fig, axes = plt.subplots(1, len(names), figsize=(13, 4))
    for ax, name in zip(axes, names, strict=True):
        plan = doc[name]["plan"]
        tl, tw = plan["tray"]["length"], plan["tray"]["width"]
        ax.add_patch(Rectangle((-tl / 2, -tw / 2), tl, tw, fill=False, lw=2))
        heaviest = max(pl["mass_kg"] for pl in plan["placements"])
        for pl in plan["placements"]:
            sx, sy = pl["size"][0], pl["size"][1]
            shade = 0.2 + 0.7 * pl["mass_kg"] / heaviest
            ax.add_patch(
                Rectangle(
                    (pl["x"] - sx / 2, pl["y"] - sy / 2), sx, sy, color=(shade, 0.3, 0.2, 0.5)
                )
            )
            ax.text(
                pl["x"],
                pl["y"] + 0.03 * pl["base"] / 0.15,
                f"{pl['item']}\n{pl['mass_kg']:g} kg"
                + (f" @ {pl['base'] * 100:.0f} cm" if pl["base"] > 0 else ""),
                ha="center",
                va="center",
                fontsize=7,
            )
        cx, cy, _ = plan["com_m"]
        ax.plot([cx], [cy], "k+", ms=14, mew=2)
        run = doc[name]["worst"]
        ax.set_title(
            f"{name}: COM offset {plan['offset_m'] * 100:.1f} cm, "
            f"height {plan['com_m'][2] * 100:.0f} cm\n"
            f"load tilt {run['max_load_tilt_deg']:.1f} deg, "
            f"displacement {run['max_displacement_m'] * 100:.1f} cm"
            + (" TIPPED" if run["tipped"] else "")
            + (" SLID" if run["slid"] else ""),
            fontsize=9,
        )
        ax.set_xlim(-tl / 2 - 0.05, tl / 2 + 0.05)
        ax.set_ylim(-tw / 2 - 0.05, tw / 2 + 0.05)
        ax.set_aspect("equal")
        ax.set_xlabel("x forward (m)")
    axes[0].set_ylabel("y left (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
