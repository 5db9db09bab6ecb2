"""SIPP gives exactly the plans it gave before its search loop moved into numba: the same cells,
arrival and departure times (to the last bit), headings and expansions on random instances
(obstacles, speed limits, acceleration or none, 4/8-connectivity, moving and parked reservations,
gates, via points, dwells, minimum arrivals), and the same site plans (the hand-over with tasks and
preconditions; the service bench's two robots on the 128 x 128 site).

The expected outputs in ``data/sipp_expected.json`` were produced by the pure-Python search
(``planner/sipp.py`` and ``planner/_sipp_kernels.py`` of main at 37ec33f, before the kernel) with
``python -m tests.planner.test_sipp_regression``; regenerate them only from a search whose results
are the reference.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from planner.sipp import Reservations, SippSearch, motion_model
from planner.site import RobotSpec, load_site_problem
from planner.tasks import plan_site_problem

DATA = Path(__file__).parent / "data" / "sipp_expected.json"
RIVERSIDE = "https://example.org/site/riverside#"
N_SEARCHES = 60


def _track(rng: np.random.Generator, rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """A random piecewise-linear motion (with stops) of another robot."""
    n = int(rng.integers(2, 12))
    p = np.array([rng.integers(0, rows), rng.integers(0, cols)], dtype=np.float64)
    points = [p.copy()]
    times = [float(rng.choice([0.0, rng.uniform(0.0, 3.0)]))]
    for _ in range(n - 1):
        if rng.random() < 0.2:
            step = np.zeros(2)  # a stop
        else:
            step = rng.integers(-1, 2, size=2).astype(np.float64) * rng.integers(1, 4)
        p = np.clip(p + step, 0, [rows - 1, cols - 1])
        points.append(p.copy())
        times.append(times[-1] + float(rng.uniform(0.3, 4.0)))
    return np.asarray(times), np.asarray(points)


def _instance(seed: int) -> tuple[SippSearch, dict[str, Any]]:
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(8, 28)), int(rng.integers(8, 28))
    free = rng.random((rows, cols)) > rng.uniform(0.0, 0.3)
    limit = np.full((rows, cols), math.inf)
    for _ in range(int(rng.integers(0, 3))):
        r0, c0 = int(rng.integers(0, rows)), int(rng.integers(0, cols))
        limit[r0 : r0 + int(rng.integers(1, 8)), c0 : c0 + int(rng.integers(1, 8))] = rng.choice(
            [0.0, 0.3, 0.5, 0.8]
        )
    accel = None if seed % 3 == 0 else float(rng.choice([0.5, 1.0, 3.0]))
    model = motion_model(
        free,
        connectivity=4 if seed % 5 == 0 else 8,
        speed=float(rng.uniform(0.5, 1.5)),
        resolution=float(rng.choice([0.5, 1.0])),
        speed_limit=limit,
        acceleration=accel,
    )
    res = Reservations()
    for j in range(int(rng.integers(0, 5))):
        times, points = _track(rng, rows, cols)
        res.add(
            f"r{j}",
            times,
            points,
            float(rng.uniform(0.2, 0.9)),
            margin=float(rng.choice([0.0, 0.3])),
        )
    if rng.random() < 0.3:
        res.add_static("arm", (int(rng.integers(0, rows)), int(rng.integers(0, cols))), 0.6)
    gate_group = np.full(rows * cols, -1, dtype=np.int32)
    gate_open: list[list[tuple[float, float]]] = []
    if rng.random() < 0.4:
        mask = np.zeros((rows, cols), dtype=bool)
        r0, c0 = int(rng.integers(0, rows)), int(rng.integers(0, cols))
        mask[r0 : r0 + int(rng.integers(2, 9)), c0 : c0 + int(rng.integers(2, 9))] = True
        gate_group[mask.ravel()] = 0
        a = float(rng.uniform(0.0, 10.0))
        gate_open.append([(0.0, a), (a + float(rng.uniform(1.0, 15.0)), math.inf)])
    search = SippSearch(
        model,
        res,
        float(rng.uniform(0.2, 0.9)),
        gate_group=gate_group,
        gate_open=gate_open,
        horizon_s=math.inf if rng.random() < 0.7 else float(rng.uniform(30.0, 200.0)),
    )
    cells = np.flatnonzero(model.free.ravel())
    start, goal = (model.rc(int(c)) for c in rng.choice(cells, size=2, replace=cells.size < 2))
    stop = bool(rng.random() < 0.8)
    heading = -1
    if accel is not None and rng.random() < 0.25:
        moves = np.flatnonzero(model.durations[model.cell(start)] > 0)
        if moves.size:
            heading = int(rng.choice(moves))
    query = {
        "start": start,
        "goal": goal,
        "t_start": float(rng.choice([0.0, rng.uniform(0.0, 5.0)])),
        "heading": heading,
        "min_arrival": float(rng.choice([0.0, 0.0, rng.uniform(0.0, 40.0)])),
        "dwell": float(rng.choice([math.inf, 0.0, rng.uniform(0.5, 5.0)])),
        "stop": stop,
    }
    return search, query


def _search_result(seed: int) -> dict[str, Any] | None:
    search, q = _instance(seed)
    path = search.search(
        q["start"],
        q["goal"],
        t_start=q["t_start"],
        heading=q["heading"],
        min_arrival=q["min_arrival"],
        dwell=q["dwell"],
        stop=q["stop"],
        max_expansions=20_000,
    )
    if path is None:
        return None
    return {
        "cells": path.cells,
        "arrive": path.arrive,
        "depart": path.depart,
        "moving_at_end": path.moving_at_end,
        "heading": path.heading,
        "expansions": path.expansions,
    }


def _site_plan(case: str) -> dict[str, Any]:
    from tests.planner.handover import handover_store, read_robots

    store = handover_store()
    specs = read_robots()
    if case == "bench":
        # bench/service.py's /plan request: two robots across the site grown to 128 x 128
        store.update(
            """PREFIX intero: <https://w3id.org/intero/ns#>
            DELETE { ?m intero:rows ?r ; intero:cols ?c }
            INSERT { ?m intero:rows 128 ; intero:cols 128 }
            WHERE { ?m a intero:GridMap ; intero:rows ?r ; intero:cols ?c }"""
        )
        specs = [
            RobotSpec("amr1", (5, 90), goal=(120, 20), radius_m=0.35, acceleration=1.0),
            RobotSpec("amr2", (120, 10), goal=(6, 100), radius_m=0.35, acceleration=1.0),
        ]
    plan = plan_site_problem(load_site_problem(store, RIVERSIDE + "riverside"), specs)
    return {
        "order": plan.order,
        "makespan": plan.makespan,
        "robots": [
            {
                "id": r.id,
                "cells": [list(c) for c in r.cells],
                "times": r.times_s,
                "arrival": r.arrival_s,
                "waits": [w.model_dump(mode="json") for w in r.waits],
            }
            for r in plan.robots
        ],
    }


def _expected() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(DATA.read_text(encoding="utf-8"))
    return data


def _json(value: Any) -> Any:
    """``value`` as it reads back from JSON (tuples become lists, inf stays inf)."""
    return json.loads(json.dumps(value))


@pytest.mark.parametrize("seed", range(N_SEARCHES))
def test_searches_are_unchanged(seed: int) -> None:
    assert _json(_search_result(seed)) == _expected()["searches"][str(seed)]


@pytest.mark.parametrize("case", ["handover", "bench"])
def test_site_plans_are_unchanged(case: str) -> None:
    assert _json(_site_plan(case)) == _expected()["sites"][case]


@pytest.mark.parametrize("seed", range(12))
def test_the_heuristic_is_scipy_s_dijkstra_to_the_bit(seed: int) -> None:
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    from planner.sipp import _DC, _DR

    rng = np.random.default_rng(seed)
    rows, cols = (int(v) for v in rng.integers(5, 50, size=2))
    free = rng.random((rows, cols)) > 0.25
    limit = np.where(rng.random((rows, cols)) < 0.3, rng.uniform(0.1, 1, (rows, cols)), np.inf)
    model = motion_model(
        free,
        connectivity=8 if seed % 2 else 4,
        speed=float(rng.uniform(0.3, 2.0)),
        resolution=0.37,
        speed_limit=limit,
        acceleration=None if seed % 3 else 0.7,
    )
    goal = model.rc(int(rng.choice(np.flatnonzero(free.ravel()))))
    src, kk = np.nonzero(model.durations > 0)
    dst = (src // cols + _DR[kk]) * cols + (src % cols + _DC[kk])
    n = rows * cols
    graph = csr_matrix((model.durations[src, kk], (dst, src)), shape=(n, n))
    expected = np.asarray(dijkstra(graph, indices=model.cell(goal)), dtype=np.float64)
    got = model.seconds_to(goal)
    assert np.isinf(got).any() and np.isfinite(got).sum() > 1
    assert np.array_equal(got, expected)


def test_the_instances_exercise_the_search() -> None:
    # the instances are not trivial: most find a path, some after waits, some do not
    found = [r for r in _expected()["searches"].values() if r is not None]
    assert len(found) > N_SEARCHES // 2 and len(found) < N_SEARCHES
    assert any(any(d > a for a, d in zip(r["arrive"], r["depart"], strict=True)) for r in found)
    assert sum(r["expansions"] for r in found) > 2000


if __name__ == "__main__":
    out = {
        "searches": {str(s): _search_result(s) for s in range(N_SEARCHES)},
        "sites": {c: _site_plan(c) for c in ("handover", "bench")},
    }
    DATA.parent.mkdir(exist_ok=True)
    DATA.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    sys.stdout.write(f"wrote {DATA}\n")
