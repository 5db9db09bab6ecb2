"""Benchmark intero's grid A* against networkx, scikit-image's MCP, pyastar2d (C++) and tcod (C).

Run: ``OMP_NUM_THREADS=1 .venv/bin/python bench/astar.py [--queries N] [--quick]``

Datasets: the MovingAI maps den520d, brc202d, ost003d (random start/goal pairs), arena with its
``.scen`` file (read from ``../shared/data/movingai``), and a 1024 x 1024 random-cost grid
(integer costs 1..9, 20 % blocked). Every engine is compared with intero under the engine's own
cost convention (intero can run each of them), and the path each engine returns is re-costed
with an independent evaluator and checked equal to intero's optimal cost:

==============  =========================================================================
networkx        graph built beforehand (not timed), MovingAI convention, octile heuristic
skimage MCP     MCP_Geometric: step length x mean of the two cells' costs, corner cutting
pyastar2d       cost of the cell entered, diagonal step 1 (Chebyshev), corner cutting
tcod            SimpleGraph: cost of the cell entered x 2 (orthogonal) or x 3 (diagonal)
==============  =========================================================================

Reported: the median time per query (each query timed as the best of a few repeats, engines
interleaved), the ratio engine / intero (> 1: intero is faster), and whether all costs matched.
Also: the first plan in a fresh process (``intero plan`` as a subprocess), compiling every
cost layer of a 256 x 256 site from an Oxigraph store, and replanning after one new fact on a
1024 x 1024 site (the same generator at 4x scale, compiled from the store, time objective at
1 m/s): a 20 x 20 region (400 cells) centred on a point of the current route turns to mud
(2.5 x cost, 0.3 m/s) or keep-out, at 9 points from 10 % to 90 % of the route. Timed: the
repair (``update`` + ``path``) of :class:`planner.replan.FieldReplanner` (A* on the goal's kept
cost-to-go field), :class:`~planner.replan.RouteReplanner` (two D* Lite searches raced) and the
goal-rooted :class:`~planner.replan.Replanner` (D* Lite) against a fresh A* on the changed
layers (search only, its set-up not timed), best of the repeats for each fact, medians over the
18 facts; every repaired cost is checked equal to the fresh one.
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from kg.gridmap import load_map  # noqa: E402
from planner import astar as astar_mod  # noqa: E402
from planner.astar import SQRT2, GridSearch  # noqa: E402
from planner.errors import NoPathError  # noqa: E402
from planner.scenario import read_scenario  # noqa: E402

DATA = REPO / ".." / "shared" / "data" / "movingai"
Cell = tuple[int, int]


def _best(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


# -- reference engines -----------------------------------------------------------------------------


def networkx_graph(blocked: np.ndarray) -> Any:
    """MovingAI-convention graph (octile, no corner cutting) for networkx."""
    import networkx as nx

    rows, cols = blocked.shape
    free = ~blocked
    g = nx.Graph()
    g.add_nodes_from((int(r), int(c)) for r, c in np.argwhere(free))
    for dr, dc in [(0, 1), (1, 0), (1, 1), (1, -1)]:
        r0, r1 = 0, rows - dr
        c0, c1 = max(0, -dc), cols - max(0, dc)
        ok = free[r0:r1, c0:c1] & free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        if dr and dc:
            ok &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
        w = SQRT2 if dr and dc else 1.0
        for r, c in np.argwhere(ok):
            a = (int(r + r0), int(c + c0))
            g.add_edge(a, (a[0] + dr, a[1] + dc), weight=w)
    return g


def networkx_query(g: Any, s: Cell, t: Cell) -> list[Cell]:
    import networkx as nx

    def octile(a: Cell, b: Cell) -> float:
        dx, dy = abs(a[0] - b[0]), abs(a[1] - b[1])
        return max(dx, dy) + (SQRT2 - 1) * min(dx, dy)

    return list(nx.astar_path(g, s, t, heuristic=octile, weight="weight"))


def mcp_query(costs: np.ndarray, s: Cell, t: Cell) -> list[Cell]:
    from skimage.graph import MCP_Geometric

    mcp = MCP_Geometric(costs, fully_connected=True)
    mcp.find_costs([s], [t])
    return [tuple(p) for p in mcp.traceback(t)]  # type: ignore[misc]


def pyastar_query(weights: np.ndarray, s: Cell, t: Cell) -> np.ndarray:
    import pyastar2d

    return pyastar2d.astar_path(weights, s, t, allow_diagonal=True)


def tcod_query(cost: np.ndarray, s: Cell, t: Cell) -> np.ndarray:
    import tcod

    graph = tcod.path.SimpleGraph(cost=cost, cardinal=2, diagonal=3, greed=1)
    pf = tcod.path.Pathfinder(graph)
    pf.add_root(s)
    return pf.path_to(t)


# -- one dataset -----------------------------------------------------------------------------------


def _pairs(blocked: np.ndarray, n: int, seed: int) -> list[tuple[Cell, Cell]]:
    rng = np.random.default_rng(seed)
    free = np.argwhere(~blocked)
    gs = GridSearch(blocked)
    field_cache: list[tuple[Cell, Cell]] = []
    while len(field_cache) < n:
        a, b = free[rng.choice(len(free), 2, replace=False)]
        s, t = (int(a[0]), int(a[1])), (int(b[0]), int(b[1]))
        try:
            gs.astar(s, t)
        except NoPathError:
            continue
        field_cache.append((s, t))
    return field_cache


def run_dataset(
    name: str,
    blocked: np.ndarray,
    costs: np.ndarray | None,
    pairs: list[tuple[Cell, Cell]],
    *,
    repeats: int,
    nx_queries: int,
    expected: list[float] | None = None,
) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    mult = np.ones(blocked.shape) if costs is None else costs
    conventions: dict[str, GridSearch] = {
        "movingai": GridSearch(blocked, mult),
        "mcp": GridSearch(blocked, mult, corner_cutting=True),
        "pyastar2d": GridSearch(
            blocked, mult, diagonal_cost=1.0, edge_cost="target", corner_cutting=True
        ),
        "tcod": GridSearch(
            blocked, mult, diagonal_cost=1.5, edge_cost="target", corner_cutting=True
        ),
    }
    for gs in conventions.values():  # load the kernels before timing
        gs.astar(pairs[0][0], pairs[0][0])
    weights32 = np.where(blocked, np.inf, mult).astype(np.float32)
    mcp_costs = np.where(blocked, np.inf, mult)
    tcod_cost = np.where(blocked, 0, np.rint(mult)).astype(np.int32)
    integral = bool(np.all(mult[~blocked] == np.rint(mult[~blocked])))
    nxg = None
    if nx_queries:
        t0 = time.perf_counter()
        nxg = networkx_graph(blocked) if costs is None else None
        build = time.perf_counter() - t0
        if nxg is not None:
            print(f"  [{name}] networkx graph built in {build:.1f} s (not timed)")

    def engine_rows(
        engine: str,
        convention: str,
        query: Callable[[Cell, Cell], Any],
        cost_of: Callable[[Any], float],
        scale: float,
        n_queries: int,
        reps: int,
    ) -> None:
        gs = conventions[convention]
        ours_t, ref_t, ok = [], [], True
        for k, (s, t) in enumerate(pairs[:n_queries]):
            t_ours, r = _best(lambda s=s, t=t, gs=gs: gs.astar(s, t), reps)
            t_ref, path = _best(lambda s=s, t=t: query(s, t), reps)
            ours_t.append(t_ours)
            ref_t.append(t_ref)
            ref_cost = cost_of(path)
            if abs(ref_cost - scale * r.cost) > 1e-6 * max(1.0, ref_cost):
                ok = False
            if expected is not None and convention == "movingai":
                ok &= abs(r.cost - expected[k]) < 1e-6
        m_ours, m_ref = statistics.median(ours_t), statistics.median(ref_t)
        rows.append(
            {
                "dataset": name,
                "engine": engine,
                "convention": convention,
                "queries": len(ours_t),
                "intero_ms": 1e3 * m_ours,
                "ref_ms": 1e3 * m_ref,
                "ratio": m_ref / m_ours,
                "costs_equal": ok,
            }
        )

    def path_cost(convention: str) -> Callable[[Any], float]:
        gs = conventions[convention]
        return lambda p: gs.path_cost(np.asarray(p, dtype=np.int64))

    if nxg is not None:
        engine_rows(
            "networkx.astar_path",
            "movingai",
            lambda s, t: networkx_query(nxg, s, t),
            path_cost("movingai"),
            1.0,
            nx_queries,
            1,
        )
    elif nx_queries and costs is not None:
        import networkx as nx

        t0 = time.perf_counter()
        g = nx.Graph()
        gs_m = conventions["movingai"]
        rr, cc = blocked.shape
        free = ~blocked
        for dr, dc in [(0, 1), (1, 0), (1, 1), (1, -1)]:
            c0, c1 = max(0, -dc), cc - max(0, dc)
            ok = free[0 : rr - dr, c0:c1] & free[dr:rr, c0 + dc : c1 + dc]
            if dr and dc:
                ok &= free[dr:rr, c0:c1] & free[0 : rr - dr, c0 + dc : c1 + dc]
            step = SQRT2 if dr and dc else 1.0
            idx = np.argwhere(ok)
            a_r, a_c = idx[:, 0], idx[:, 1] + c0
            w = step * (mult[a_r, a_c] + mult[a_r + dr, a_c + dc]) / 2
            g.add_weighted_edges_from(
                ((int(x), int(y)), (int(x + dr), int(y + dc)), float(v))
                for x, y, v in zip(a_r, a_c, w, strict=True)
            )
        print(f"  [{name}] networkx graph built in {time.perf_counter() - t0:.1f} s (not timed)")
        hmin = gs_m.min_multiplier

        def nx_cost_query(s: Cell, t: Cell) -> list[Cell]:
            def octile(a: Cell, b: Cell) -> float:
                dx, dy = abs(a[0] - b[0]), abs(a[1] - b[1])
                return hmin * (max(dx, dy) + (SQRT2 - 1) * min(dx, dy))

            return list(nx.astar_path(g, s, t, heuristic=octile, weight="weight"))

        engine_rows(
            "networkx.astar_path",
            "movingai",
            nx_cost_query,
            path_cost("movingai"),
            1.0,
            nx_queries,
            1,
        )
    engine_rows(
        "skimage MCP_Geometric",
        "mcp",
        lambda s, t: mcp_query(mcp_costs, s, t),
        path_cost("mcp"),
        1.0,
        len(pairs),
        repeats,
    )
    engine_rows(
        "pyastar2d (C++)",
        "pyastar2d",
        lambda s, t: pyastar_query(weights32, s, t),
        path_cost("pyastar2d"),
        1.0,
        len(pairs),
        repeats,
    )
    if integral:
        engine_rows(
            "tcod SimpleGraph (C)",
            "tcod",
            lambda s, t: tcod_query(tcod_cost, s, t),
            lambda p: 2.0 * conventions["tcod"].path_cost(np.asarray(p, dtype=np.int64)),
            2.0,
            len(pairs),
            repeats,
        )
    return rows


# -- extras ----------------------------------------------------------------------------------------


def first_plan_seconds(runs: int) -> list[tuple[str, float]]:
    """Wall time of ``intero plan`` in fresh processes (median of ``runs``)."""
    out = []
    exe = Path(sys.executable).with_name("intero")
    m = DATA / "den520d.map"
    gm = load_map(m)
    free = np.argwhere(~gm.blocked)
    s, t = free[0], free[-1]
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in (("--no-knowledge", ["--no-knowledge"]), ("--knowledge", [])):
            times = []
            for _ in range(runs):
                cmd = [str(exe), "--store", f"{tmp}/store", "plan", "--map", str(m)]
                cmd += ["--start", f"{s[0]},{s[1]}", "--goal", f"{t[0]},{t[1]}", *extra]
                t0 = time.perf_counter()
                subprocess.run(cmd, check=True, capture_output=True)
                times.append(time.perf_counter() - t0)
            out.append((label, statistics.median(times)))
    return out


def synthetic_site(n: int = 256, seed: int = 7) -> str:
    """An n x n site (256 by default): zones, obstacles, keep-out zones, hazards, lanes, facts.

    Sizes scale with ``n / 256``, so a 1024 x 1024 site has the same layout at 4x the cells.
    """
    rng = np.random.default_rng(seed)
    k = max(1, n // 256)
    terrains = ["Mud", "Gravel", "LooseGravel", "Sand", "Puddle", "Debris", "Ramp", "Rebar"]
    hazards = ["WorkersPresent", "LimitedVisibility", "LocalisationLoss", "Excavation"]
    lines = [
        "@prefix intero: <https://w3id.org/intero/ns#> .",
        "@prefix bot: <https://w3id.org/bot#> .",
        "@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .",
        "@prefix time: <http://www.w3.org/2006/time#> .",
        "@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .",
        "@prefix s: <https://example.org/bench#> .",
        f"s:map a intero:GridMap ; intero:rows {n} ; intero:cols {n} ; intero:resolution 0.5e0 .",
        "s:site a intero:Site ; intero:hasGridMap s:map .",
    ]

    def rect(name: str) -> str:
        r0, c0 = (int(v) for v in rng.integers(0, n - 20 * k, 2))
        h, w = (k * int(v) for v in rng.integers(3, 30, 2))
        return (
            f"s:{name} a intero:CellRegion ; intero:onMap s:map ; intero:rowMin {r0} ; "
            f"intero:rowMax {r0 + h} ; intero:colMin {c0} ; intero:colMax {c0 + w} ."
        )

    def thing(name: str, kind: str, props: str, region: str) -> None:
        lines.append(f"s:{name} a intero:{kind} ;{props} intero:hasRegion s:{name}r .")
        lines.append(region)

    for i in range(60):
        t = terrains[i % len(terrains)]
        thing(f"z{i}", "Zone", f" intero:hasTerrain intero:{t} ;", rect(f"z{i}r"))
    for i in range(12):
        thing(f"h{i}", "Zone", f" intero:hasHazard intero:{hazards[i % 4]} ;", rect(f"h{i}r"))
    for i in range(30):
        margin = " intero:safetyMargin 1.0e0 ;" if i % 3 == 0 else ""
        if i % 2:
            r, c = (int(v) for v in rng.integers(5, n - 5, 2))
            region = (
                f"s:o{i}r a intero:CellRegion ; intero:onMap s:map ; intero:centerRow {r} ; "
                f"intero:centerCol {c} ; intero:radius {1.5 * k}e0 ."
            )
        else:
            region = rect(f"o{i}r")
        thing(f"o{i}", "MaterialStack", margin, region)
    for i in range(6):
        thing(f"k{i}", "KeepOutZone", " intero:keepOut true ;", rect(f"k{i}r"))
    lane = " intero:preferred true ; intero:preferenceFactor 0.8e0 ; intero:speedLimit 0.8e0 ;"
    for i in range(4):
        thing(f"l{i}", "Pathway", lane, rect(f"l{i}r"))
    stamp = "^^xsd:dateTimeStamp"
    for i in range(40):
        zone = f"s:z{int(rng.integers(0, 60))}"
        end = f' ; time:hasEnd [ time:inXSDDateTimeStamp "2020-01-01T00:00:00Z"{stamp} ]'
        end = end if i % 4 == 0 else ""
        obj = f"intero:{terrains[i % len(terrains)]}" if i % 2 else "0.3e0"
        pred = "intero:hasTerrain" if i % 2 else "intero:speedLimit"
        lines.append(
            f"s:f{i} a rdf:Statement, intero:Fact ; rdf:subject {zone} ; rdf:predicate {pred} ; "
            f"rdf:object {obj} ; intero:polarity true ; intero:validDuring [ time:hasBeginning "
            f'[ time:inXSDDateTimeStamp "2019-01-01T00:00:00Z"{stamp} ]{end} ] .'
        )
    return "\n".join(lines) + "\n"


def compile_bench(runs: int) -> dict[str, float]:
    from kg import OxigraphStore, ensure_ontology
    from kg.compile import compile_site

    store = OxigraphStore()
    ensure_ontology(store)
    store.load(synthetic_site(), format="turtle")
    iri = "https://example.org/bench#site"
    compile_site(store, iri, use_cache=False)  # imports, ontology numbers
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        layers = compile_site(store, iri, use_cache=False)
        times.append(time.perf_counter() - t0)
    compile_site(store, iri)
    store.load(
        "@prefix intero: <https://w3id.org/intero/ns#> . @prefix rdf: "
        "<http://www.w3.org/1999/02/22-rdf-syntax-ns#> . <https://example.org/bench#fx> a "
        "rdf:Statement ; rdf:subject <https://example.org/bench#z3> ; rdf:predicate "
        "intero:hasTerrain ; rdf:object intero:Ice .",
        format="turtle",
    )
    t0 = time.perf_counter()
    inc = compile_site(store, iri)
    t_inc = time.perf_counter() - t0
    return {
        "full_s": statistics.median(times),
        "incremental_s": t_inc,
        "incremental_cells": float(inc.recompiled_cells),
        "effects": float(len(layers.effects)),
    }


def replan_bench(repeats: int, points: int) -> dict[str, Any]:
    """Replanning after one new fact on a 1024 x 1024 site vs a fresh A* (see the module docs)."""
    from kg import OxigraphStore, ensure_ontology
    from kg.compile import compile_site
    from planner.knowledge import cell_speeds, time_multipliers
    from planner.replan import FieldReplanner, Replanner, RouteReplanner
    from planner.replan import warm_up as replan_warm_up

    replan_warm_up()
    n = 1024
    store = OxigraphStore()
    ensure_ontology(store)
    store.load(synthetic_site(n), format="turtle")
    layers = compile_site(store, "https://example.org/bench#site", use_cache=False)
    speeds = cell_speeds(layers.speed_limit, layers.shape, 1.0)
    blocked, mult = time_multipliers(layers.blocked, layers.cost, speeds)
    free = np.argwhere(~blocked)

    def nearest(cell: Cell) -> Cell:
        i = int(np.argmin(np.abs(free - np.array(cell)).sum(axis=1)))
        return (int(free[i][0]), int(free[i][1]))

    start, goal = nearest((40, 40)), nearest((n - 40, n - 40))
    costs = np.where(blocked, np.inf, mult)
    t0 = time.perf_counter()
    route = RouteReplanner(costs, start, goal)
    first = route.path()
    prepare = time.perf_counter() - t0
    alone = Replanner(costs, goal)
    alone.path(start)
    t0 = time.perf_counter()
    field = FieldReplanner(costs, goal)
    field.path(start)
    prepare_field = time.perf_counter() - t0
    mud = 2.5 / 0.3  # the ontology's Mud: cost x 2.5, 0.3 m/s
    rows: list[dict[str, Any]] = []
    for frac in np.linspace(0.1, 0.9, points):
        r, c = (int(v) for v in first.path[int(len(first.path) * frac)])
        box = [(i, j) for i in range(r - 10, r + 10) for j in range(c - 10, c + 10)]
        cells = np.array([(i, j) for i, j in box if 0 <= i < n and 0 <= j < n])
        cells = cells[np.isfinite(costs[cells[:, 0], cells[:, 1]])]
        old = costs[cells[:, 0], cells[:, 1]].copy()
        for kind, value in (("mud", mud), ("keep-out", math.inf)):
            new = np.maximum(old, value)
            changed = costs.copy()
            changed[cells[:, 0], cells[:, 1]] = new
            b2 = ~np.isfinite(changed)
            fresh_search = GridSearch(b2, np.where(b2, 1.0, changed))
            t_fresh, fresh = _best(lambda fs=fresh_search: fs.astar(start, goal), repeats)
            times: dict[str, float] = {}
            results: dict[str, Any] = {}
            for name, planner, query in (
                ("field", field, start),
                ("route", route, None),
                ("goal-rooted", alone, start),
            ):
                best = math.inf
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    planner.update(cells, new)
                    got = planner.path() if query is None else planner.path(query)
                    best = min(best, time.perf_counter() - t0)
                    planner.update(cells, old)  # undo, untimed, for the next repeat
                    planner.path() if query is None else planner.path(query)
                times[name], results[name] = best, got
            rows.append(
                {
                    "at": float(frac),
                    "kind": kind,
                    "fresh_s": t_fresh,
                    "fresh_expanded": fresh.expanded,
                    "field_s": times["field"],
                    "field_expanded": results["field"].expanded,
                    "route_s": times["route"],
                    "route_expanded": results["route"].expanded,
                    "alone_s": times["goal-rooted"],
                    "costs_equal": all(
                        abs(results[k].cost - fresh.cost) <= 1e-9 * fresh.cost for k in results
                    ),
                }
            )
    return {
        "rows": rows,
        "prepare_s": prepare,
        "prepare_field_s": prepare_field,
        "first_expanded": first.expanded,
    }


# -- main ------------------------------------------------------------------------------------------


def _versions() -> str:
    names = ["numpy", "numba", "networkx", "scikit-image", "pyastar2d", "tcod", "pyoxigraph"]
    parts = [f"python {platform.python_version()}"]
    for n in names:
        try:
            parts.append(f"{n} {md.version(n)}")
        except md.PackageNotFoundError:
            parts.append(f"{n} (missing)")
    return ", ".join(parts)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--queries", type=int, default=20, help="queries per MovingAI map")
    parser.add_argument("--random-queries", type=int, default=10, help="queries on 1024x1024")
    parser.add_argument("--nx-queries", type=int, default=3, help="networkx queries per map")
    parser.add_argument("--repeats", type=int, default=3, help="timing repeats per query")
    parser.add_argument("--quick", action="store_true", help="fewer queries, no networkx 1024")
    parser.add_argument(
        "--replan-only", action="store_true", help="only the replanning bench (1024 x 1024 site)"
    )
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    print(_versions())
    print(f"intero kernels: {astar_mod.kernels()[2]} ({platform.machine()}, {os.cpu_count()} cpus)")
    if args.replan_only:
        return 0 if print_replan(replan_bench(args.repeats, 5 if args.quick else 9)) else 1
    if not DATA.is_dir():
        print(f"missing {DATA}: MovingAI maps are needed")
        return 2
    rows: list[dict[str, Any]] = []
    nq = 5 if args.quick else args.queries
    for map_name in ("den520d", "brc202d", "ost003d"):
        gm = load_map(DATA / f"{map_name}.map")
        print(f"- {map_name} {gm.rows}x{gm.cols}")
        rows += run_dataset(
            map_name, gm.blocked, None, _pairs(gm.blocked, nq, 1),
            repeats=args.repeats, nx_queries=args.nx_queries,
        )  # fmt: skip
    arena = load_map(DATA / "arena.map")
    entries = read_scenario(DATA / "arena.map.scen")
    print(f"- arena {arena.rows}x{arena.cols} with its .scen ({len(entries)} lines)")
    rows += run_dataset(
        "arena.scen", arena.blocked, None, [(e.start, e.goal) for e in entries],
        repeats=args.repeats, nx_queries=len(entries), expected=[e.optimal for e in entries],
    )  # fmt: skip
    rng = np.random.default_rng(2024)
    n = 1024
    blocked = rng.random((n, n)) < 0.2
    costs = rng.integers(1, 10, (n, n)).astype(np.float64)
    print(f"- random {n}x{n}, integer costs 1..9, 20% blocked")
    pairs = _pairs(blocked, 3 if args.quick else args.random_queries, 3)
    rows += run_dataset(
        "random1024", blocked, costs, pairs, repeats=args.repeats,
        nx_queries=0 if args.quick else args.nx_queries,
    )  # fmt: skip
    # JIT vs ahead-of-time kernels on the same queries (the compiled-path choice)
    gs = GridSearch(blocked, costs)
    kern: dict[str, float] = {}
    for backend in ("jit", "auto"):
        astar_mod.use_backend(backend)
        gs.astar(pairs[0][0], pairs[0][0])
        name = astar_mod.kernels()[2]
        kern[name] = statistics.median(
            _best(lambda s=s, t=t: gs.astar(s, t), 3)[0] for s, t in pairs
        )
    astar_mod.use_backend("auto")

    print()
    head = f"{'dataset':<12} {'reference':<24} {'convention':<10} {'n':>4} {'intero ms':>10} "
    head += f"{'ref ms':>10} {'ref/intero':>10}  costs equal"
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['dataset']:<12} {r['engine']:<24} {r['convention']:<10} {r['queries']:>4} "
            f"{r['intero_ms']:>10.3f} {r['ref_ms']:>10.3f} {r['ratio']:>10.2f}  "
            f"{'yes' if r['costs_equal'] else 'NO'}"
        )
    print()
    print("kernels on random1024 (median ms/query): "
          + ", ".join(f"{k} {1e3 * v:.2f}" for k, v in kern.items()))  # fmt: skip
    for label, sec in first_plan_seconds(3):
        print(f"first plan in a fresh process (intero plan den520d {label}): {sec:.2f} s")
    c = compile_bench(5)
    print(
        f"compile all layers of a 256x256 site ({int(c['effects'])} effects): "
        f"{1e3 * c['full_s']:.1f} ms full, {1e3 * c['incremental_s']:.1f} ms after one new fact "
        f"({int(c['incremental_cells'])} cells recomputed)"
    )
    replan_ok = print_replan(replan_bench(args.repeats, 5 if args.quick else 9))
    return 0 if all(r["costs_equal"] for r in rows) and replan_ok else 1


def print_replan(res: dict[str, Any]) -> bool:
    """Print the replanning table; True when every repaired cost equals the fresh one."""
    rows = res["rows"]
    print()
    print(
        "replanning after one new fact, 1024x1024 site, time objective at 1 m/s; set-up, not "
        f"timed below: cost-to-go field {1e3 * res['prepare_field_s']:.0f} ms, the two D* Lite "
        f"searches {1e3 * res['prepare_s']:.0f} ms"
    )
    head = f"{'at':>5} {'fact':<9} {'fresh ms':>9} {'expanded':>9} {'field ms':>9} "
    head += f"{'expanded':>9} {'fresh/field':>11} {'D*Lite race ms':>14} {'D*Lite ms':>10}"
    head += "  costs equal"
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['at']:>5.0%} {r['kind']:<9} {1e3 * r['fresh_s']:>9.2f} {r['fresh_expanded']:>9} "
            f"{1e3 * r['field_s']:>9.2f} {r['field_expanded']:>9} "
            f"{r['fresh_s'] / r['field_s']:>11.1f} {1e3 * r['route_s']:>14.2f} "
            f"{1e3 * r['alone_s']:>10.2f}  {'yes' if r['costs_equal'] else 'NO'}"
        )
    fresh = statistics.median(r["fresh_s"] for r in rows)
    print(f"median over {len(rows)} facts: fresh A* {1e3 * fresh:.2f} ms")
    for key, name in (
        ("field_s", "FieldReplanner (A* on the kept cost-to-go field)"),
        ("route_s", "RouteReplanner (two D* Lite raced)"),
        ("alone_s", "Replanner (goal-rooted D* Lite)"),
    ):
        med = statistics.median(r[key] for r in rows)
        ratios = sorted(r["fresh_s"] / r[key] for r in rows)
        print(
            f"  {name}: {1e3 * med:.2f} ms, {fresh / med:.1f}x faster than fresh "
            f"(per-fact ratios: median {statistics.median(ratios):.1f}x, worst {ratios[0]:.1f}x)"
        )
    return all(r["costs_equal"] for r in rows)


if __name__ == "__main__":
    raise SystemExit(main())
