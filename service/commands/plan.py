"""``intero plan``: single-robot A* on a map file or a site held in the store, with its knowledge.

``intero plan --map FILE|--site IRI [--start R,C --goal R,C | --scen FILE.scen]
[--knowledge/--no-knowledge] [--connectivity 8|4] [--weight W] [--resolution M]
[--format json|jsonl]``

- With ``--start``/``--goal``: ``{"path": [[r, c], ...], "cost", "length_m", "expanded",
  "seconds", "explanation": [...], ...}``; ``cost`` is metres-equivalent (step length in metres x
  cell multipliers), so on a 1 m MovingAI map it is the benchmark's length.
- With ``--scen``: one JSON line per scenario line, ``{"index", "start", "goal", "cost",
  "expanded", "seconds", "optimal"}`` (MovingAI's x is the column, y the row).
- ``--knowledge`` (default) compiles what the store knows about the map (facts on its regions, the
  site's zones) into the cost layers; ``--no-knowledge`` plans on the map alone.
- Multi-robot planning (``--robots FILE.json`` / ``--agents N`` / ``--time-limit S``) is handed
  to :mod:`service.commands.plan_multi`.

Unreachable goals exit 4 naming why (start or goal blocked, disconnected, blocked by which
facts); a malformed map or scenario exits 2 naming the file and line.
"""

from __future__ import annotations

__all__ = ["load_layers", "parse_cell", "raise_if", "register", "run"]

import argparse
import json
import logging
import time
from pathlib import Path
from typing import Any

from kg.compile import CompiledLayers, compile_layers, compile_site
from kg.gridmap import GridMap, load_map, load_site_map
from ontology.errors import InputError
from planner.astar import GridSearch
from planner.errors import NoPathError
from service import jsonout
from service.context import CliContext
from service.errors import EXIT_NO_PLAN
from service.progress import progress
from service.schemas import load_model, parse_model
from service.schemas.plan import PlanRequest
from service.schemas.robots import RobotsFile
from service.usecases.plan import plan, plan_mapf

logger = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``plan`` to the ``intero`` parser."""
    p = subparsers.add_parser(
        "plan",
        help="plan a path on a map or site, using what the store knows",
        description="Plan a path with A* on a map file or a site held in the store. Cells are "
        "row,column; costs are metres-equivalent (step length x cell multipliers). With "
        "--knowledge (default) the store's facts about the map shape the cost layers and the "
        "result explains which facts changed the route.",
    )
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--map", type=Path, metavar="FILE", help=".map, .yaml, .npy, .pgm, .png")
    where.add_argument("--site", metavar="IRI", help="a site (or grid map) held in the store")
    p.add_argument("--start", metavar="R,C", help="start cell (row, column)")
    p.add_argument("--goal", metavar="R,C", help="goal cell (row, column)")
    p.add_argument("--scen", type=Path, metavar="FILE.scen", help="MovingAI scenario file")
    p.add_argument(
        "--knowledge",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="use the store's knowledge about the map (default: yes)",
    )
    p.add_argument("--connectivity", type=int, choices=(8, 4), default=8)
    p.add_argument("--weight", type=float, default=1.0, metavar="W", help="weighted A* (>= 1)")
    p.add_argument(
        "--resolution", type=float, metavar="M", help="cell size in metres (default: the map's)"
    )
    p.add_argument("--format", choices=("json", "jsonl"), help="default: json, jsonl with --scen")
    p.add_argument("--robot", metavar="ID", help="the robot's id (its limits from the store)")
    p.add_argument("--speed", type=float, metavar="M/S", help="the robot's top speed")
    p.add_argument("--radius", type=float, metavar="M", help="the robot's footprint radius")
    p.add_argument(
        "--objective",
        choices=("time", "distance"),
        help="minimise driving time under the speed limits, or distance (default: time when "
        "--speed or --robot says how fast the robot is, else distance)",
    )
    multi = p.add_argument_group("multi-robot planning")
    multi.add_argument("--robots", type=Path, metavar="FILE.json", help="robots and their goals")
    multi.add_argument("--agents", type=int, metavar="N", help="first N agents of --scen")
    multi.add_argument("--time-limit", type=float, metavar="S", help="planning time limit (s)")
    multi.add_argument(
        "--method",
        choices=("pp", "cbs", "lacam"),
        help="pp: prioritized space-time A* (default); cbs: conflict-based search, optimal sum of"
        " costs for small teams of point agents (with --agents); lacam: LaCAM* for large teams"
        " of point agents (with --agents)",
    )
    p.set_defaults(func=run)


def parse_cell(text: str | None, option: str) -> tuple[int, int]:
    """``"R,C"`` -> ``(R, C)``.

    Raises
    ------
    InputError
        When the text is missing or not two integers.
    """
    if text is None:
        raise InputError("missing (give R,C)", source=option)
    parts = text.replace(" ", "").split(",")
    try:
        if len(parts) != 2:
            raise ValueError(text)
        return (int(parts[0]), int(parts[1]))
    except ValueError:
        raise InputError(f"expected R,C (two integers), got {text!r}", source=option) from None


def load_layers(args: argparse.Namespace, ctx: CliContext) -> tuple[GridMap, CompiledLayers | None]:
    """The map of ``--map``/``--site`` and, with ``--knowledge``, its compiled layers.

    Raises
    ------
    MapFormatError
        For a malformed map file.
    InputError
        For ``--resolution`` with ``--site`` or a non-positive resolution.
    StoreError
        When the store fails or does not hold the site.
    """
    if args.resolution is not None and not args.resolution > 0:
        raise InputError(f"must be positive, got {args.resolution}", source="--resolution")
    if args.site:
        if args.resolution is not None:
            raise InputError("a site's resolution comes from the store", source="--resolution")
        store = ctx.store()
        gm = load_site_map(store, args.site)
        return gm, compile_site(store, args.site) if args.knowledge else None
    gm = load_map(args.map, resolution=args.resolution)
    return gm, compile_layers(ctx.store(), gm) if args.knowledge else None


def _write(ctx: CliContext, doc: Any, fmt: str) -> None:
    text = jsonout.dumps(doc) if fmt == "json" else json.dumps(doc, allow_nan=False)
    ctx.out.write(text + "\n")


def _request(args: argparse.Namespace) -> PlanRequest:
    fields: dict[str, Any] = {
        "site": args.site,
        "map": str(args.map) if args.map is not None else None,
        "resolution": args.resolution,
        "use_knowledge": args.knowledge,
        "connectivity": args.connectivity,
        "weight": args.weight,
        "method": args.method or "pp",
        "time_limit": args.time_limit,
        "speed": args.speed,
        "radius_m": args.radius,
        "objective": getattr(args, "objective", None),  # callers may build their own Namespace
    }
    if args.robot is not None:
        fields["robot"] = args.robot
    if args.robots is not None:
        fields["robots"] = [r.model_dump() for r in load_model(RobotsFile, args.robots).robots]
        where = str(args.robots)
    else:
        fields["start"] = parse_cell(args.start, "--start")
        fields["goal"] = parse_cell(args.goal, "--goal")
        where = None
    return parse_model(PlanRequest, fields, source=where)


def run(args: argparse.Namespace, ctx: CliContext) -> int:
    """Run ``intero plan``; returns the exit code.

    Raises
    ------
    NoPathError, MapfUnsolvedError
        When the goal cannot be reached or no conflict-free plan exists (exit code 4).
    InputError, MapFormatError
        For bad options or files (exit code 2).
    """
    fmt = args.format or ("jsonl" if args.scen is not None and args.agents is None else "json")
    if args.agents is not None or (args.scen is not None and args.robots is not None):
        raise_if(args.map is None, "--scen --agents needs --map FILE.map", "--map")
        raise_if(args.scen is None, "--agents needs --scen FILE.scen", "--scen")
        raise_if(args.robots is not None, "give --robots or --scen --agents", "--robots")
        doc = plan_mapf(
            str(args.map),
            str(args.scen),
            args.agents,
            connectivity=args.connectivity,
            method=args.method or "pp",
            time_limit=args.time_limit,
        )
        _write(ctx, doc.to_json(), fmt)
        return 0
    if args.scen is not None:
        raise_if(bool(args.start or args.goal), "give either --scen or --start/--goal", "--scen")
        raise_if(not (args.weight >= 1.0), f"must be >= 1, got {args.weight}", "--weight")
        gm, layers = load_layers(args, ctx)
        return _run_scen(args, ctx, gm, layers)
    if args.method in ("cbs", "lacam") and args.robots is None:
        raise InputError(
            f"--method {args.method} plans MAPF instances: use it with --scen --agents",
            source="--method",
        )
    request = _request(args)
    doc = plan(ctx.store, request)
    for r in doc.robots:
        for w in r.waits:
            logger.info(
                "%s waits at %s %.2f-%.2f s: %s", r.robot, list(w.at), w.start, w.end, w.reason
            )
    _write(ctx, doc.to_json(), fmt)
    return 0


def raise_if(condition: bool, message: str, option: str) -> None:
    """An :class:`InputError` about ``option`` when ``condition`` holds."""
    if condition:
        raise InputError(message, source=option)


def _run_scen(
    args: argparse.Namespace, ctx: CliContext, gm: GridMap, layers: CompiledLayers | None
) -> int:
    from planner.scenario import read_scenario

    entries = read_scenario(args.scen)
    if layers is not None:
        search = GridSearch(layers.blocked, layers.cost, connectivity=args.connectivity)
    else:
        search = GridSearch(gm.blocked, gm.costs, connectivity=args.connectivity)
    fmt = args.format or "jsonl"
    docs: list[dict[str, Any]] = []
    failed = 0
    rows = progress(enumerate(entries), total=len(entries), desc="scenarios", stream=ctx.err)
    for index, entry in rows:
        if (entry.height, entry.width) != gm.shape:
            raise InputError(
                f"scenario is for a {entry.width}x{entry.height} map, the map is "
                f"{gm.cols}x{gm.rows}",
                source=str(args.scen),
                line=entry.line,
            )
        doc: dict[str, Any] = {
            "index": index,
            "start": list(entry.start),
            "goal": list(entry.goal),
        }
        t0 = time.perf_counter()
        try:
            r = search.astar(entry.start, entry.goal, weight=args.weight)
        except NoPathError as exc:
            failed += 1
            doc.update({"cost": None, "expanded": 0, "error": str(exc), "reason": exc.reason})
        else:
            doc.update(
                {
                    "cost": r.cost * gm.resolution,
                    "expanded": r.expanded,
                    "seconds": time.perf_counter() - t0,
                }
            )
        doc["optimal"] = entry.optimal
        if fmt == "jsonl":
            _write(ctx, doc, fmt)
        else:
            docs.append(doc)
    if fmt == "json":
        _write(ctx, docs, fmt)
    if failed:
        ctx.err.write(f"intero: {failed} of {len(entries)} scenario lines have no path\n")
        return EXIT_NO_PLAN
    return 0
