"""Multi-agent path finding: intero's prioritized space-time A* against independent A*.

Maps and instances:

- ``random-32-32-20`` (MovingAI MAPF benchmark, read from ``../shared/data/movingai/``) with its
  one scenario file ``random-32-32-20-random-1.scen`` (409 lines). For ``N`` agents the
  instances are the consecutive disjoint blocks of ``N`` lines: lines 1..N (the standard "first
  N agents"), N+1..2N, ... (at most ``--max-instances`` blocks). No line is used twice for one N.
- ``warehouse``: a generated 33 x 57 warehouse-like map (shelf blocks 2 x 8 in rows, 1-cell
  aisles, a 3-cell border corridor); instances are seeded random distinct start/goal cells.

Each instance is solved with a 1 s limit (``--time-limit``), 8-connected moves of one time step
(no corner cutting; ``--connectivity 4`` for the classic 4-connected benchmark). Every solution is
checked by ``planner.validate_plan`` (vertex, swap, diagonal-crossing conflicts, blocked cells,
moves). The peer is independent A* (each agent's shortest path alone): its conflict count shows
what the coordination removes. For small teams (``--cbs-max``) CBS gives the optimal sum of costs
on the same instances, so the last column is prioritized planning's suboptimality. Times are
medians of ``--repeats`` runs per instance. No published MAPF solver is installable here from
PyPI for comparison (``cbs-mapf`` solves the anonymous variant), so none is run.

Run: ``.venv/bin/python bench/mapf.py [--connectivity 8] [--agents 2,5,10,20,30,40,50]``.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from kg.gridmap import load_map  # noqa: E402
from planner.errors import MapfUnsolvedError  # noqa: E402
from planner.mapf import independent_paths, solve_mapf  # noqa: E402
from planner.scenario import read_scenario  # noqa: E402
from planner.spacetime import warm_up  # noqa: E402
from planner.validate_plan import plan_conflicts  # noqa: E402

DATA = ROOT / ".." / "shared" / "data" / "movingai"

Cell = tuple[int, int]


def warehouse_map() -> np.ndarray:
    """A 33 x 57 warehouse: 2 x 8 shelf blocks separated by 1-cell aisles, open border."""
    rows, cols = 33, 57
    free = np.ones((rows, cols), dtype=bool)
    for r0 in range(3, rows - 3, 3):
        for c0 in range(3, cols - 3, 9):
            free[r0 : r0 + 2, c0 : c0 + 8] = False
    return free


def random_instances(
    free: np.ndarray, n: int, count: int, seed: int
) -> list[tuple[list[Cell], list[Cell]]]:
    rng = np.random.default_rng(seed)
    cells = [tuple(int(v) for v in c) for c in np.argwhere(free)]
    out = []
    for _ in range(count):
        pick = rng.choice(len(cells), size=2 * n, replace=False)
        out.append(([cells[i] for i in pick[:n]], [cells[i] for i in pick[n:]]))  # type: ignore[misc]
    return out


def scenario_instances(n: int, limit: int) -> list[tuple[list[Cell], list[Cell]]]:
    entries = read_scenario(DATA / "random-32-32-20-random-1.scen")
    blocks = min(limit, len(entries) // n)
    return [
        (
            [e.start for e in entries[k * n : (k + 1) * n]],
            [e.goal for e in entries[k * n : (k + 1) * n]],
        )
        for k in range(blocks)
    ]


def run_row(
    name: str,
    free: np.ndarray,
    n: int,
    instances: list[tuple[list[Cell], list[Cell]]],
    *,
    time_limit: float,
    connectivity: int,
    repeats: int,
    cbs_max: int = 0,
) -> dict[str, object]:
    cbs_solved = 0
    cbs_ratio: list[float] = []
    solved = 0
    invalid = 0
    makespans: list[int] = []
    costs: list[int] = []
    times: list[float] = []
    base_conflicts: list[int] = []
    base_clean = 0
    for starts, goals in instances:
        base = independent_paths(free, starts, goals, connectivity=connectivity)
        conflicts = [
            c for c in plan_conflicts(free, base, connectivity=connectivity) if len(c.robots) == 2
        ]
        base_conflicts.append(len(conflicts))
        base_clean += not conflicts
        runs: list[float] = []
        result = None
        for _ in range(repeats):
            try:
                result = solve_mapf(
                    free, starts, goals, connectivity=connectivity, time_limit=time_limit
                )
            except MapfUnsolvedError:
                result = None
                runs.append(float("inf"))
                break
            runs.append(result.seconds)
        if result is None:
            continue
        seconds = statistics.median(runs)
        if plan_conflicts(free, result.paths, connectivity=connectivity):
            invalid += 1
            continue
        if seconds > time_limit:
            continue
        solved += 1
        if n <= cbs_max:
            try:
                opt = solve_mapf(
                    free,
                    starts,
                    goals,
                    connectivity=connectivity,
                    time_limit=time_limit,
                    method="cbs",
                )
            except MapfUnsolvedError:
                opt = None
            if opt is not None and not plan_conflicts(free, opt.paths, connectivity=connectivity):
                cbs_solved += 1
                cbs_ratio.append(result.sum_of_costs / max(1, opt.sum_of_costs))
        makespans.append(result.makespan)
        costs.append(result.sum_of_costs)
        times.append(seconds)
    k = len(instances)
    return {
        "map": name,
        "agents": n,
        "instances": k,
        "solved": solved,
        "rate": solved / k if k else 0.0,
        "invalid": invalid,
        "makespan": statistics.mean(makespans) if makespans else float("nan"),
        "soc": statistics.mean(costs) if costs else float("nan"),
        "t_med": statistics.median(times) if times else float("nan"),
        "t_max": max(times) if times else float("nan"),
        "ind_conf": statistics.mean(base_conflicts) if base_conflicts else float("nan"),
        "ind_ok": base_clean,
        "cbs": f"{cbs_solved}/{k} x{statistics.mean(cbs_ratio):.3f}"
        if cbs_ratio
        else ("-" if n > cbs_max else f"0/{k}"),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", default="2,5,10,20,30,40,50")
    ap.add_argument("--connectivity", type=int, default=8, choices=(4, 8))
    ap.add_argument("--time-limit", type=float, default=1.0)
    ap.add_argument("--max-instances", type=int, default=25)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--maps", default="random,warehouse")
    ap.add_argument(
        "--cbs-max", type=int, default=10, help="also run CBS (optimal SoC) up to this many agents"
    )
    args = ap.parse_args(argv)
    warm_up()
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
        f"{platform.machine()}; connectivity {args.connectivity}, limit {args.time_limit:g} s, "
        f"time = median of {args.repeats} runs"
    )
    ns = [int(x) for x in args.agents.split(",")]
    rows: list[dict[str, object]] = []
    t0 = time.perf_counter()
    if "random" in args.maps:
        scen = DATA / "random-32-32-20-random-1.scen"
        if not scen.exists():
            print(f"skipping random-32-32-20: {DATA} is absent")
        else:
            free = ~load_map(DATA / "random-32-32-20.map").blocked
            for n in ns:
                rows.append(
                    run_row(
                        "random-32-32-20",
                        free,
                        n,
                        scenario_instances(n, args.max_instances),
                        time_limit=args.time_limit,
                        connectivity=args.connectivity,
                        repeats=args.repeats,
                        cbs_max=args.cbs_max,
                    )
                )
    if "warehouse" in args.maps:
        free = warehouse_map()
        for n in ns:
            rows.append(
                run_row(
                    "warehouse-33-57",
                    free,
                    n,
                    random_instances(free, n, min(args.max_instances, 10), seed=n),
                    time_limit=args.time_limit,
                    connectivity=args.connectivity,
                    repeats=args.repeats,
                    cbs_max=args.cbs_max,
                )
            )
    header = (
        f"{'map':<16} {'N':>3} {'inst':>4} {'solved':>6} {'rate':>6} {'bad':>3} "
        f"{'makespan':>8} {'SoC':>8} {'t_med s':>8} {'t_max s':>8} | "
        f"{'indep. A* conflicts':>19} {'conflict-free':>13} | {'CBS solved, PP SoC/CBS SoC':>26}"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        print(
            f"{r['map']:<16} {r['agents']:>3} {r['instances']:>4} {r['solved']:>6} "
            f"{r['rate']:>6.0%} {r['invalid']:>3} {r['makespan']:>8.1f} {r['soc']:>8.1f} "
            f"{r['t_med']:>8.4f} {r['t_max']:>8.4f} | {r['ind_conf']:>19.1f} "
            f"{r['ind_ok']:>6}/{r['instances']:<6} | {r['cbs']:>26}"
        )
    print(f"total {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
