"""Multi-agent path finding: intero's PP, CBS and LaCAM* against independent A* and LaCAM3.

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

LaCAM suite (``--suites lacam``): intero's LaCAM* (:mod:`planner.lacam`) against LaCAM3
(C++, Okumura; source in ``../shared/peers/lacam3/``, copied to a temporary folder and built
with cmake and ``g++ -j2``; skipped with a message where cmake or g++ is missing), both
4-connected, one thread, on ``random-32-32-20`` with ``random-1`` (the first N agents) and on
``den520d`` with seeded random start/goal pairs on its largest 4-connected component (written
as a ``.scen`` file for LaCAM3, so both solve the same instance). LaCAM3 runs with ``-t``
``--lacam3-limit`` (1 s) and reports its first-solution time and final sum of costs; intero
gets a 10 s limit to find a first solution and ``--lacam3-limit`` seconds to refine it. Also
beside them: prioritized planning (``--pp-limit``) and CBS (up to ``--cbs-max`` agents) on the
same instances, and the lower bound (the sum of the agents' BFS distances). Every intero
solution is checked by ``planner.validate_plan``. Times and costs are medians of
``--repeats`` runs (seeds 0, 1, ...).

Site suite (``--suites site``): the site planner (:mod:`planner.tasks`) with its default
continuous-time SIPP search (:mod:`planner.sipp`) against its tick search (``PlanOptions(search=
"ticks")``, a space-time grid of 0.25 s ticks) on the same requests: the hand-over of
``examples/handover`` (the riverside site of ``examples/site``, two AMRs with footprints, four
preconditions, the Panda arm) and a generated 120 x 120 site (0.5 m cells, seeded rectangles of
obstacles and 0.3 m/s zones, ``--site-robots`` robots of 0.3 m footprint at 1 m/s, 1 m/s^2, to
seeded goals). Per search: planning time (median of ``--repeats``), makespan and sum of arrival
times (s), the independent validator's conflicts (``planner.validate_plan.document_conflicts``:
paths and continuous-time separation of the plan document, the arm as a static body) and the
largest gap between a robot's planned arrival and the one its acceleration profile gives
(``planner.knowledge.profile_arrival``: at rest at every wait). "sipp, no acceleration" plans the
same robots as if speed changes took no time (the tick search's kinematics), which isolates what
continuous time alone changes.

Run: ``.venv/bin/python bench/mapf.py [--suites pp,lacam,site] [--connectivity 8]
[--agents 2,5,10,20,30,40,50] [--lacam-agents 20,50,100,200,300,400]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from kg.grid import GridFrame  # noqa: E402
from kg.gridmap import load_map  # noqa: E402
from kg.trajectory import RobotParams  # noqa: E402
from planner._lacam_kernels import bfs_distances  # noqa: E402
from planner.errors import MapfUnsolvedError, PlanningError  # noqa: E402
from planner.footprint import inflate  # noqa: E402
from planner.knowledge import cell_speeds, profile_arrival  # noqa: E402
from planner.lacam import lacam_graph, run_lacam  # noqa: E402
from planner.lacam import warm_up as lacam_warm_up  # noqa: E402
from planner.mapf import independent_paths, solve_mapf  # noqa: E402
from planner.plan import MapRef  # noqa: E402
from planner.scenario import read_scenario  # noqa: E402
from planner.site import PlanOptions, RobotSpec, load_site_problem  # noqa: E402
from planner.spacetime import warm_up  # noqa: E402
from planner.tasks import plan_site_robots  # noqa: E402
from planner.validate_plan import (  # noqa: E402
    StaticBody,
    document_conflicts,
    plan_conflicts,
)
from service.schemas import load_model  # noqa: E402
from service.schemas.robots import RobotsFile  # noqa: E402

DATA = ROOT / ".." / "shared" / "data" / "movingai"
PEER = ROOT / ".." / "shared" / "peers" / "lacam3"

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
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--agents", default="2,5,10,20,30,40,50")
    ap.add_argument("--connectivity", type=int, default=8, choices=(4, 8))
    ap.add_argument("--time-limit", type=float, default=1.0)
    ap.add_argument("--max-instances", type=int, default=25)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--maps", default="random,warehouse")
    ap.add_argument(
        "--cbs-max", type=int, default=10, help="also run CBS (optimal SoC) up to this many agents"
    )
    ap.add_argument(
        "--suites",
        default="pp,lacam,site",
        help="pp (with CBS), lacam (vs LaCAM3), site (SIPP vs the tick search)",
    )
    ap.add_argument("--site-robots", type=int, default=12)
    ap.add_argument("--lacam-agents", default="20,50,100,200,300,400")
    ap.add_argument("--lacam-maps", default="random-32-32-20,den520d")
    ap.add_argument("--lacam3-limit", type=float, default=1.0)
    ap.add_argument("--pp-limit", type=float, default=10.0)
    args = ap.parse_args(argv)
    if "pp" in args.suites:
        pp_suite(args)
    if "lacam" in args.suites:
        lacam_suite(args)
    if "site" in args.suites:
        site_suite(args)
    return 0


def pp_suite(args: argparse.Namespace) -> None:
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


# -- LaCAM suite -----------------------------------------------------------------------------


def build_lacam3(workdir: Path) -> Path | None:
    """LaCAM3 built in ``workdir``; None (and a message) when that is not possible."""
    missing = [tool for tool in ("cmake", "g++", "make") if shutil.which(tool) is None]
    if missing:
        print(f"LaCAM3 skipped: {', '.join(missing)} not found")
        return None
    if not PEER.exists():
        print(f"LaCAM3 skipped: {PEER} is absent")
        return None
    src = workdir / "lacam3"
    shutil.copytree(PEER, src)
    t0 = time.perf_counter()
    try:
        for cmd in (
            ["cmake", "-B", "build", "-DCMAKE_BUILD_TYPE=Release"],
            ["make", "-C", "build", "-j2", "main"],
        ):
            subprocess.run(cmd, cwd=src, check=True, capture_output=True, timeout=900)
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired, OSError) as exc:
        print(f"LaCAM3 skipped: the build failed ({exc})")
        return None
    gxx = subprocess.run(["g++", "--version"], capture_output=True, text=True, check=False)
    print(
        f"LaCAM3 (Kei18/lacam3 1a269b7) built in {time.perf_counter() - t0:.0f} s with "
        f"{gxx.stdout.splitlines()[0] if gxx.stdout else 'g++'}"
    )
    return src / "build" / "main"


def run_lacam3(
    binary: Path, map_file: Path, scen: Path, n: int, limit: float, seed: int, out: Path
) -> dict[str, float] | None:
    """LaCAM3's ``result.txt`` keys as numbers; None when it did not solve."""
    cmd = [
        str(binary), "-m", str(map_file), "-i", str(scen), "-N", str(n), "-t", f"{limit:g}",
        "-s", str(seed), "--no-multi-thread", "-o", str(out),
    ]  # fmt: skip
    subprocess.run(cmd, capture_output=True, check=False, timeout=120 + 2 * limit)
    if not out.exists():
        return None
    values: dict[str, float] = {}
    for line in out.read_text(encoding="utf-8").splitlines():
        key, _, value = line.partition("=")
        try:
            values[key] = float(value)
        except ValueError:
            continue
    out.unlink()
    return values if values.get("solved") == 1 else None


def largest_component_instance(
    free: np.ndarray, n: int, seed: int
) -> tuple[list[Cell], list[Cell]]:
    """``n`` distinct starts and ``n`` distinct goals drawn (seeded) from the largest
    4-connected component."""
    graph = lacam_graph(free, connectivity=4)
    label = np.full(len(graph.cells), -1, dtype=np.int64)
    sizes: list[int] = []
    for root in range(len(graph.cells)):
        if label[root] >= 0:
            continue
        comp = len(sizes)
        label[root] = comp
        stack = [root]
        size = 0
        while stack:
            v = stack.pop()
            size += 1
            for k in range(int(graph.deg[v])):
                w = int(graph.nbr[v, k])
                if label[w] < 0:
                    label[w] = comp
                    stack.append(w)
        sizes.append(size)
    big = int(np.argmax(sizes))
    cells = graph.cells[label == big]
    rng = np.random.default_rng(seed)
    pick_s = rng.choice(len(cells), size=n, replace=False)
    pick_g = rng.choice(len(cells), size=n, replace=False)
    starts = [(int(cells[i, 0]), int(cells[i, 1])) for i in pick_s]
    goals = [(int(cells[i, 0]), int(cells[i, 1])) for i in pick_g]
    return starts, goals


def write_scen(
    path: Path, map_name: str, shape: tuple[int, int], pairs: list[tuple[Cell, Cell]]
) -> None:
    rows, cols = shape
    lines = ["version 1"]
    for (sr, sc), (gr, gc) in pairs:
        lines.append(f"0\t{map_name}\t{cols}\t{rows}\t{sc}\t{sr}\t{gc}\t{gr}\t0")
    path.write_text("\n".join(lines) + "\n", encoding="ascii")


def _median(values: list[float]) -> float:
    return statistics.median(values) if values else float("nan")


def lacam_suite(args: argparse.Namespace) -> None:
    lacam_warm_up()
    warm_up()
    ns = [int(x) for x in args.lacam_agents.split(",")]
    print(
        f"LaCAM suite: python {platform.python_version()}, numpy {np.__version__}, numba "
        f"{numba.__version__}; 4-connected; LaCAM3 -t {args.lacam3_limit:g} --no-multi-thread; "
        f"intero lacam: 10 s to a first solution + {args.lacam3_limit:g} s refinement; "
        f"medians of {args.repeats} runs"
    )
    with tempfile.TemporaryDirectory(prefix="lacam3-") as tmp:
        work = Path(tmp)
        binary = build_lacam3(work)
        header = (
            f"{'map':<16} {'N':>3} | {'L3 first ms':>11} {'L3 SoC':>7} | {'lacam first ms':>14} "
            f"{'lacam SoC':>9} {'ratio':>6} {'following off':>13} | {'PP SoC':>7} {'PP s':>6} "
            f"{'CBS SoC':>7} | {'LB':>6}"
        )
        lines: list[str] = []
        for name in args.lacam_maps.split(","):
            map_file = DATA / f"{name}.map"
            if not map_file.exists():
                print(f"skipping {name}: {map_file} is absent")
                continue
            free = ~load_map(map_file).blocked
            if name == "random-32-32-20":
                scen = DATA / "random-32-32-20-random-1.scen"
                entries = read_scenario(scen)
                all_pairs = [(e.start, e.goal) for e in entries]
            else:
                starts, goals = largest_component_instance(free, max(ns), seed=520)
                all_pairs = list(zip(starts, goals, strict=True))
                scen = work / f"{name}-seeded.scen"
                write_scen(scen, map_file.name, free.shape, all_pairs)
            for n in ns:
                if n > len(all_pairs):
                    continue
                starts = [p[0] for p in all_pairs[:n]]
                goals = [p[1] for p in all_pairs[:n]]
                lines.append(
                    lacam_row(args, name, free, map_file, scen, binary, work, starts, goals)
                )
                if len(lines) == 1:
                    print(header)
                print(lines[-1], flush=True)
        print()
        print(header)
        print("-" * len(header))
        for line in lines:
            print(line)
        print(
            "ratio = lacam SoC / LaCAM3 SoC; following off = lacam SoC with allow_following="
            "False; LB = sum of BFS distances (each agent alone)"
        )


def lacam_row(
    args: argparse.Namespace,
    name: str,
    free: np.ndarray,
    map_file: Path,
    scen: Path,
    binary: Path | None,
    work: Path,
    starts: list[Cell],
    goals: list[Cell],
) -> str:
    n = len(starts)
    limit = args.lacam3_limit
    l3_first: list[float] = []
    l3_soc: list[float] = []
    if binary is not None:
        for seed in range(args.repeats):
            res = run_lacam3(binary, map_file, scen, n, limit, seed, work / "result.txt")
            if res is not None:
                l3_first.append(res["comp_time_initial_solution"])
                l3_soc.append(res["soc"])
    first: list[float] = []
    soc: list[float] = []
    soc_nf: list[float] = []
    for seed in range(args.repeats):
        for following in (True, False):
            try:
                run = run_lacam(
                    free,
                    starts,
                    goals,
                    connectivity=4,
                    time_limit=10.0,
                    refine_seconds=limit,
                    allow_following=following,
                    seed=seed,
                )
            except MapfUnsolvedError:
                continue
            if plan_conflicts(free, run.result.paths, connectivity=4):
                print(f"  INVALID lacam plan: {name} N={n} seed {seed} following {following}")
                continue
            if following:
                first.append(run.first_seconds * 1000)
                soc.append(run.result.sum_of_costs)
            else:
                soc_nf.append(run.result.sum_of_costs)
    graph = lacam_graph(free, connectivity=4)
    goal_v = np.array([graph.index[c] for c in goals], dtype=np.int32)
    start_v = np.array([graph.index[c] for c in starts], dtype=np.int32)
    lower = int(bfs_distances(graph.nbr, graph.deg, goal_v)[np.arange(n), start_v].sum())
    pp = "-"
    pp_s = "-"
    try:
        res_pp = solve_mapf(free, starts, goals, connectivity=4, time_limit=args.pp_limit)
        if not plan_conflicts(free, res_pp.paths, connectivity=4):
            pp, pp_s = str(res_pp.sum_of_costs), f"{res_pp.seconds:.2f}"
    except MapfUnsolvedError:
        pp_s = f">{args.pp_limit:g}"
    cbs = "-"
    if n <= args.cbs_max:
        try:
            res_cbs = solve_mapf(free, starts, goals, connectivity=4, time_limit=10.0, method="cbs")
            cbs = str(res_cbs.sum_of_costs)
        except MapfUnsolvedError:
            cbs = "none"
    l3f = f"{_median(l3_first):.0f}" if l3_first else "-"
    l3s = f"{_median(l3_soc):.0f}" if l3_soc else "-"
    ratio = f"{_median(soc) / _median(l3_soc):.3f}" if soc and l3_soc else "-"
    return (
        f"{name:<16} {n:>3} | {l3f:>11} {l3s:>7} | "
        f"{(f'{_median(first):.1f}' if first else 'none'):>14} "
        f"{(f'{_median(soc):.0f}' if soc else '-'):>9} {ratio:>6} "
        f"{(f'{_median(soc_nf):.0f}' if soc_nf else 'none'):>13} | {pp:>7} {pp_s:>6} "
        f"{cbs:>7} | {lower:>6}"
    )


# -- site suite: SIPP against the tick search -------------------------------------------------


def generated_site(seed: int, size: int = 120) -> tuple[np.ndarray, np.ndarray]:
    """``(passable, speed_limit)``: seeded obstacle rectangles and 0.3 m/s zones."""
    rng = np.random.default_rng(seed)
    free = np.ones((size, size), dtype=bool)
    for _ in range(size // 4):
        r, c = rng.integers(0, size - 8, 2)
        h, w = rng.integers(2, 9, 2)
        free[r : r + h, c : c + w] = False
    limit = np.full((size, size), np.inf)
    for _ in range(size // 20):
        r, c = rng.integers(0, size - 20, 2)
        limit[r : r + 20, c : c + 12] = 0.3
    return free, limit


def site_requests(
    free: np.ndarray, n: int, seed: int, radius_m: float, resolution: float
) -> list[RobotSpec]:
    """``n`` robots with seeded starts and goals on one component, 3 cells apart."""
    from scipy.ndimage import label

    clear = ~inflate(~free, radius_m, resolution)
    labels, _ = label(clear)
    biggest = np.argmax(np.bincount(labels.ravel())[1:]) + 1
    cells = np.argwhere(labels == biggest)
    rng = np.random.default_rng(seed)
    chosen: list[tuple[int, int]] = []
    for i in rng.permutation(len(cells)):
        cell = (int(cells[i][0]), int(cells[i][1]))
        if all(max(abs(cell[0] - o[0]), abs(cell[1] - o[1])) >= 3 for o in chosen):
            chosen.append(cell)
        if len(chosen) == 2 * n:
            break
    return [
        RobotSpec(
            f"r{i}",
            chosen[i],
            goal=chosen[n + i],
            speed=1.0,
            radius_m=radius_m,
            acceleration=1.0,
        )
        for i in range(n)
    ]


def site_suite(args: argparse.Namespace) -> None:
    from kg import OxigraphStore
    from kg.robots import robot_params

    print(
        f"site suite: python {platform.python_version()}, numpy {np.__version__}, numba "
        f"{numba.__version__}; SIPP (continuous time) vs the tick search (0.25 s ticks); "
        f"times = median of {args.repeats} runs"
    )
    cases: list[tuple[str, dict[str, Any], list[RobotSpec], list[StaticBody]]] = []
    store = OxigraphStore()
    for f in sorted((ROOT / "examples" / "site").glob("*.ttl")):
        store.load(f)
    site = "https://example.org/site/riverside#riverside"
    problem = load_site_problem(store, site)
    robots = load_model(RobotsFile, ROOT / "examples" / "handover" / "robots.json").robots
    params = robot_params(store, [r.id for r in robots])
    specs = [
        RobotSpec(
            r.id,
            r.start,
            task=r.task,
            speed=r.speed or params[r.id].max_speed,
            radius_m=r.radius_m if r.radius_m is not None else params[r.id].footprint_radius,
            acceleration=params[r.id].max_acceleration,
        )
        for r in robots
    ]
    arms = [
        StaticBody(info.robot_id, info.start, info.radius_m or 0.0)
        for info in problem.task_space.robots.values()
        if info.is_arm and info.start is not None
    ]
    kwargs: dict[str, Any] = {
        "passable": problem.passable,
        "resolution": problem.resolution,
        "task_space": problem.task_space,
        "speed_limit": problem.speed_limit,
        "arm_reach": problem.arm_reach,
    }
    cases.append(("handover (riverside)", kwargs, specs, arms))
    free, limit = generated_site(seed=7)
    gen = site_requests(free, args.site_robots, seed=7, radius_m=0.3, resolution=0.5)
    kwargs = {"passable": free, "resolution": 0.5, "speed_limit": limit}
    cases.append((f"generated 120x120, {len(gen)} robots", kwargs, gen, []))
    header = (
        f"{'site':<30} {'search':<22} {'plan s':>8} {'makespan s':>10} {'sum arr. s':>10} "
        f"{'conflicts':>9} {'|planned-profile| max s':>23}"
    )
    print(header)
    print("-" * len(header))
    for name, kw, reqs, static in cases:
        passable = kw["passable"]
        rows, cols = passable.shape
        frame = GridFrame(rows=rows, cols=cols, resolution=kw["resolution"])
        speeds = cell_speeds(kw.get("speed_limit"), passable.shape, 1.0)
        for label, search, accel in (
            ("sipp", "sipp", True),
            ("sipp, no acceleration", "sipp", False),
            ("ticks", "ticks", True),
        ):
            times: list[float] = []
            result = None
            specs = reqs if accel else [dataclasses.replace(r, acceleration=None) for r in reqs]
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                try:
                    result = plan_site_robots(
                        kw["passable"],
                        specs,
                        resolution=kw["resolution"],
                        task_space=kw.get("task_space"),
                        speed_limit=kw.get("speed_limit"),
                        arm_reach=kw.get("arm_reach"),
                        options=PlanOptions(search=search, time_limit=120.0),  # type: ignore[arg-type]
                    )
                except PlanningError as exc:
                    print(f"{name:<30} {label:<22} failed: {exc}")
                    result = None
                    break
                times.append(time.perf_counter() - t0)
            if result is None:
                continue
            rp = {
                r.id: RobotParams(id=r.id, footprint_radius=r.radius_m, max_speed=r.speed)
                for r in reqs
            }
            doc = result.to_plan(frame=frame, map_ref=MapRef(), params=rp)
            bad = document_conflicts(doc, passable, static=static)
            gap = max(
                abs(
                    r.arrival_s
                    - profile_arrival(
                        r.cells, r.times_s, r.waits, speeds, kw["resolution"], acceleration=1.0
                    )
                )
                for r in result.robots
            )
            print(
                f"{name:<30} {label:<22} {_median(times):>8.3f} {result.makespan:>10.2f} "
                f"{result.sum_of_costs:>10.2f} {len(bad):>9} {gap:>23.2f}",
                flush=True,
            )


if __name__ == "__main__":
    raise SystemExit(main())
