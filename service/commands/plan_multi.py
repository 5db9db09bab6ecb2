"""Multi-robot planning for ``intero plan`` (called by :mod:`service.commands.plan` when
``--robots``, ``--agents`` or ``--time-limit`` is given).

- ``intero plan --site IRI|--map FILE --robots FILE.json [--format json]``: site robots with goals
  or tasks; tasks, preconditions and arms come from the store (``--site``). JSON on stdout
  (``--format jsonl``: on one line); the waits and their reasons are also logged (``-v``).
- ``intero plan --map FILE.map --scen FILE.scen --agents N [--time-limit S] --format json``:
  a MovingAI MAPF instance made of the first ``N`` lines of the scenario.

No plan within the limits raises a :class:`planner.errors.PlanningError` (exit code 4).
"""

from __future__ import annotations

__all__ = ["read_robots", "run"]

import argparse
import json
import logging
from pathlib import Path
from typing import Any

from ontology.errors import InputError
from planner.tasks import RobotSpec
from service import jsonout
from service.context import CliContext

logger = logging.getLogger(__name__)

_DEFAULT_MAPF_LIMIT = 60.0
_DEFAULT_SITE_LIMIT = 60.0


def run(args: argparse.Namespace, ctx: CliContext) -> int:
    """Plan several robots or agents and print the plan.

    Raises
    ------
    InputError
        For a bad robots or scenario file, or missing options.
    PlanningError
        When no plan exists within the limits (exit code 4).
    """
    if getattr(args, "agents", None) is not None or (
        getattr(args, "scen", None) is not None and getattr(args, "robots", None) is None
    ):
        return _run_mapf(args, ctx)
    if getattr(args, "robots", None) is None:
        raise InputError(
            "--robots FILE.json is needed (or --scen with --agents)", source="--robots"
        )
    return _run_robots(args, ctx)


def _connectivity(args: argparse.Namespace) -> int:
    value = getattr(args, "connectivity", None)
    return 8 if value is None else int(value)


def _run_mapf(args: argparse.Namespace, ctx: CliContext) -> int:
    from kg.gridmap import load_map
    from planner.mapf import solve_mapf
    from planner.scenario import read_scenario

    if getattr(args, "map", None) is None:
        raise InputError("--scen needs --map FILE.map", source="--map")
    if getattr(args, "scen", None) is None:
        raise InputError("--agents needs --scen FILE.scen", source="--scen")
    n = getattr(args, "agents", None)
    gm = load_map(args.map)
    entries = read_scenario(args.scen)
    if n is None:
        n = len(entries)
    if n < 1 or n > len(entries):
        raise InputError(
            f"--agents must be between 1 and {len(entries)} (lines in the scenario), not {n}",
            source="--agents",
        )
    chosen = entries[:n]
    for e in chosen:
        if (e.height, e.width) != gm.shape:
            raise InputError(
                f"the scenario is for a {e.width}x{e.height} map, --map is {gm.cols}x{gm.rows}",
                source=str(args.scen),
                line=e.line,
            )
    limit = getattr(args, "time_limit", None)
    result = solve_mapf(
        ~gm.blocked,
        [e.start for e in chosen],
        [e.goal for e in chosen],
        connectivity=_connectivity(args),
        time_limit=_DEFAULT_MAPF_LIMIT if limit is None else float(limit),
        method=getattr(args, "method", None) or "pp",
    )
    data = result.to_json([e.start for e in chosen], [e.goal for e in chosen])
    ctx.out.write(json.dumps(data) + "\n")
    logger.info(
        "%d agents on %s: makespan %d, sum of costs %d, %.3f s (%d priority order(s))",
        n,
        Path(args.map).name,
        result.makespan,
        result.sum_of_costs,
        result.seconds,
        result.attempts,
    )
    return 0


def read_robots(path: str | Path) -> list[RobotSpec]:
    """The robots of a ``robots.json`` file.

    Raises
    ------
    InputError
        When the file cannot be read or parsed, or a field is missing or malformed (names the
        file, line and field).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read robots file ({exc.strerror})", source=str(p)) from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(exc.msg, source=str(p), line=exc.lineno, column=exc.colno) from exc
    if not isinstance(data, dict) or not isinstance(data.get("robots"), list):
        raise InputError('expected {"robots": [...]}', source=str(p))
    out: list[RobotSpec] = []
    for i, item in enumerate(data["robots"]):
        where = f"{p}: robots[{i}]"
        if not isinstance(item, dict):
            raise InputError("each robot must be an object", source=where)
        out.append(_robot(item, where))
    if not out:
        raise InputError("no robots", source=str(p))
    return out


def _cell(value: Any, where: str) -> tuple[int, int]:
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)
    ):
        raise InputError(f"expected [row, col] integers, got {value!r}", source=where)
    return (int(value[0]), int(value[1]))


def _number(item: dict[str, Any], key: str, default: float, where: str) -> float:
    value = item.get(key, default)
    if not isinstance(value, int | float) or isinstance(value, bool) or value < 0:
        raise InputError(f"expected a non-negative number, got {value!r}", source=f"{where}.{key}")
    return float(value)


def _robot(item: dict[str, Any], where: str) -> RobotSpec:
    rid = item.get("id")
    if not isinstance(rid, str) or not rid:
        raise InputError("missing robot id", source=f"{where}.id")
    if "start" not in item:
        raise InputError("missing start [row, col]", source=f"{where}.start")
    start = _cell(item["start"], f"{where}.start")
    goal = _cell(item["goal"], f"{where}.goal") if item.get("goal") is not None else None
    task = item.get("task")
    if task is not None and (not isinstance(task, str) or ":" not in task):
        raise InputError(f"task must be an IRI, got {task!r}", source=f"{where}.task")
    if goal is None and task is None:
        raise InputError("a robot needs a goal or a task", source=where)
    speed = _number(item, "speed", 1.0, where)
    if speed <= 0:
        raise InputError("speed must be positive", source=f"{where}.speed")
    return RobotSpec(
        id=rid,
        start=start,
        goal=goal,
        task=task,
        speed=speed,
        radius_m=_number(item, "radius_m", 0.0, where),
    )


def _run_robots(args: argparse.Namespace, ctx: CliContext) -> int:
    from planner.tasks import PlanOptions, load_site_problem, plan_site_robots

    if getattr(args, "method", None) == "cbs":
        raise InputError(
            "CBS plans point agents only; site robots have footprints and tasks: use --method pp",
            source="--method",
        )
    specs = read_robots(args.robots)
    limit = getattr(args, "time_limit", None)
    options = PlanOptions(
        connectivity=_connectivity(args),
        time_limit=_DEFAULT_SITE_LIMIT if limit is None else float(limit),
    )
    site = getattr(args, "site", None)
    if site:
        problem = load_site_problem(ctx.store(), site)
        result = plan_site_robots(
            problem.passable,
            specs,
            resolution=problem.resolution,
            task_space=problem.task_space,
            speed_limit=problem.speed_limit,
            options=options,
        )
    elif getattr(args, "map", None) is not None:
        from kg.gridmap import load_map

        gm = load_map(args.map)
        if any(s.task for s in specs):
            raise InputError(
                "robots with tasks need --site IRI (tasks live in the store)",
                source=str(args.robots),
            )
        result = plan_site_robots(~gm.blocked, specs, resolution=gm.resolution, options=options)
    else:
        raise InputError("--robots needs --site IRI or --map FILE", source="--site")
    doc = result.to_json()
    ctx.out.write((json.dumps(doc) if args.format == "jsonl" else jsonout.dumps(doc)) + "\n")
    for r in result.robots:
        for w in r.waits:
            logger.info(
                "%s waits at %s %.2f-%.2f s: %s", r.id, list(w.at), w.start_s, w.end_s, w.reason
            )
    return 0
