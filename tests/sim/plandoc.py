"""Test helper: a plan document from a hand-written robots list (what the tests used to pass as
loose JSON with ``robots=`` and ``frame=`` beside it)."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from kg.grid import Cell, GridFrame
from kg.gridmap import load_site_map
from kg.robots import robot_params
from kg.store import Store
from kg.trajectory import RobotParams
from planner.plan import Plan, TimedPath, Wait
from sim.shared_control import HumanInput, HumanInputs

RESOLUTION = 0.5  # the old executor default for a plan without a map


def plan_of(
    doc: Mapping[str, Any],
    *,
    robots: Mapping[str, RobotParams] | None = None,
    frame: GridFrame | None = None,
    resolution: float = RESOLUTION,
    map_ref: Mapping[str, Any] | None = None,
) -> Plan:
    """``doc`` (``{"robots": [{"id", "path", "times", "waits"?}, ...]}``) as a :class:`Plan`:
    each robot's params from ``robots`` (default limits otherwise), the frame given or the
    smallest one (origin 0, 0) holding every cell at ``resolution``."""
    return Plan.model_validate(
        plan_json(doc, robots=robots, frame=frame, resolution=resolution, map_ref=map_ref)
    )


def plan_json(
    doc: Mapping[str, Any],
    *,
    robots: Mapping[str, RobotParams] | None = None,
    frame: GridFrame | None = None,
    resolution: float = RESOLUTION,
    map_ref: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The plan document of :func:`plan_of`, as JSON data (not validated)."""
    entries = []
    for r in doc["robots"]:
        given = (robots or {}).get(r["id"])
        params = _params_json(given) if given is not None else {"id": r["id"]}
        entries.append({"params": params} | dict(r))
    if frame is None:
        cells = [c for r in doc["robots"] for c in r["path"]]
        frame = GridFrame(
            rows=max(max(c[0] for c in cells), 0) + 1,
            cols=max(max(c[1] for c in cells), 0) + 1,
            resolution=resolution,
        )
    arrivals = [float(r["times"][-1]) if r.get("times") else 0.0 for r in doc["robots"]]
    return {
        "schema": "intero-plan/1",
        "map": dict(map_ref or {}),
        "frame": {
            "rows": frame.rows,
            "cols": frame.cols,
            "resolution": frame.resolution,
            "origin": list(frame.origin),
        },
        "robots": entries,
        "makespan": max(arrivals),
        "sum_of_costs": sum(arrivals),
    }


def _params_json(p: RobotParams) -> dict[str, Any]:
    return {
        "id": p.id,
        "max_speed": p.max_speed,
        "max_acceleration": p.max_acceleration,
        "footprint_radius": p.footprint_radius,
        "wheel_base": p.wheel_base,
        "wheel_radius": p.wheel_radius,
    }


def inputs_of(doc: Mapping[str, Any]) -> tuple[HumanInput, ...]:
    """The human-input document ``{"inputs": [...]}`` as validated inputs."""
    return tuple(HumanInputs.model_validate(doc).inputs)


def handover_plan(store: Store, site: str, path: Path) -> Plan:
    """The example plan at ``path`` on ``site``: a plan document as it is, or a robots-only
    document (the planner's old output) with the store's robot limits and the site map's frame."""
    doc = json.loads(path.read_text(encoding="utf-8"))
    if "schema" in doc:
        return Plan.from_json(doc, source=str(path))
    ids = [r["id"] for r in doc["robots"]]
    gm = load_site_map(store, site)
    return plan_of(
        doc,
        robots=robot_params(store, ids),
        frame=GridFrame.of_map(gm),
        map_ref={"iri": gm.iri, "content_hash": gm.content_hash, "source": site},
    )


def timed(
    robot: str,
    cells: Sequence[Sequence[int]],
    times: Sequence[float] | None = None,
    *,
    params: RobotParams | None = None,
    waits: Sequence[Wait] = (),
) -> TimedPath:
    """A timed path of ``robot`` (default: one second a cell, default limits)."""
    return TimedPath(
        robot=robot,
        params=params or RobotParams(robot),
        cells=tuple(Cell(int(c[0]), int(c[1])) for c in cells),
        times=tuple(float(t) for t in (times if times is not None else range(len(cells)))),
        waits=tuple(waits),
    )
