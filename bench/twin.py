"""The pybullet twin on the example hand-over: real-time factor, tracking, kinematic vs physics.

Run: ``.venv/bin/python bench/twin.py [--repeats 3]``

The example site (``examples/site``, loaded into an in-memory Oxigraph store with the ontology)
and the example plan (``examples/motion/handover_plan.json``: amr1 delivers the tiles, reverses out
of the pathway, amr2 comes in when its preconditions hold, the Panda places the tiles on it, amr2
carries them away), executed by the same executive on both backends, headless (pybullet DIRECT).

Reported, with the versions and the machine:

- the real-time factor of the twin (simulated seconds / wall seconds of the whole run: executive,
  monitors and physics; and of the physics backend alone), median of ``--repeats`` runs;
- per robot, the cross-track error of the twin's measured pose against the planned path
  (mean and max, m) -- the distance from each measured position to the nearest point of the path;
- per robot, the arrival at the end of its path and every wait's release, planned, kinematic and
  physics (s), and the physics - kinematic difference; the twin's task events (picked, placed);
- the hand-over's outcome (the material on amr2 and gone with it, contacts);
- the unsynchronised variant (the arm keeps the plan's clock): its collision report.
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from kg import OxigraphStore, ensure_ontology  # noqa: E402
from planner.plan import Plan  # noqa: E402
from sim.pybullet.backend import PybulletBackend, TwinParams  # noqa: E402
from sim.run import ControlRun, simulate_control  # noqa: E402
from sim.site import SiteModel, load_site_model  # noqa: E402

SITE = "https://example.org/site/riverside#riverside"
PLAN = REPO / "examples" / "motion" / "handover_plan.json"


def _site() -> SiteModel:
    store = OxigraphStore()
    ensure_ontology(store)
    for path in sorted((REPO / "examples" / "site").glob("*.ttl")):
        store.load(path)
    model = load_site_model(store, SITE)
    store.close()
    return model


def _cross_track(run: ControlRun) -> dict[str, tuple[float, float]]:
    out = {}
    for rid, m in run.trajectories.items():
        assert m.measured is not None
        pts = m.geometry.position(np.linspace(0, m.geometry.length, 4000))
        err = [float(np.min(np.hypot(pts[:, 0] - x, pts[:, 1] - y))) for x, y in m.measured[:, :2]]
        out[rid] = (float(np.mean(err)), float(np.max(err)))
    return out


def _sim_seconds(run: ControlRun) -> float:
    return max(float(m.t[-1]) for m in run.trajectories.values())


def _twin(
    plan: Plan, site: SiteModel, **kw: Any
) -> tuple[ControlRun, PybulletBackend, float, float]:
    """The run, its backend, wall and CPU seconds (CPU: what contention on a shared machine
    does not inflate)."""
    backend = PybulletBackend(TwinParams(**kw))
    t0, c0 = time.perf_counter(), time.process_time()
    run = simulate_control(plan, site=site, backend=backend)
    return run, backend, time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    print(f"python {platform.python_version()} on {platform.machine()}, {os.cpu_count()} cores")
    for pkg in ("pybullet", "numpy", "pyoxigraph"):
        try:
            print(f"  {pkg} {md.version(pkg)}")
        except md.PackageNotFoundError:
            print(f"  {pkg} (not installed)")
    site = _site()
    plan = Plan.model_validate_json(PLAN.read_text(encoding="utf-8"))

    t0 = time.perf_counter()
    kin = simulate_control(plan, site=site)
    kin_wall = time.perf_counter() - t0
    print(f"\nkinematic: {_sim_seconds(kin):.1f} s simulated in {kin_wall:.2f} s wall")

    runs = [_twin(plan, site) for _ in range(args.repeats)]
    rtf = [_sim_seconds(r) / wall for r, _, wall, _ in runs]
    rtf_cpu = [_sim_seconds(r) / cpu for r, _, _, cpu in runs]
    rtf_backend = [b.t / b.wall_s for _, b, _, _ in runs]
    run, backend, *_ = runs[0]
    print(
        f"\npybullet twin (DIRECT, {backend.params.physics_hz:g} Hz physics), {args.repeats} runs:"
    )
    walls = ", ".join(f"{w:.2f}" for _, _, w, _ in runs)
    print(f"  simulated {_sim_seconds(run):.1f} s; wall {walls} s")
    print(
        f"  real-time factor, whole run: median {statistics.median(rtf):.1f}x "
        f"(runs {', '.join(f'{x:.1f}' for x in rtf)})"
    )
    print(
        f"  real-time factor, whole run on CPU time: median {statistics.median(rtf_cpu):.1f}x "
        f"(runs {', '.join(f'{x:.1f}' for x in rtf_cpu)})"
    )
    print(
        f"  real-time factor, physics backend alone: median {statistics.median(rtf_backend):.1f}x"
    )

    print("\ncross-track error of the twin's measured pose against the planned path (m):")
    for rid, (mean, mx) in _cross_track(run).items():
        print(f"  {rid}: mean {mean:.3f}, max {mx:.3f}")

    print(
        "\narrival at the end of the path (s): planned, kinematic, pybullet, pybullet - kinematic"
    )
    for p in plan.robots:
        k, b = kin.trajectories[p.robot].arrival_time, run.trajectories[p.robot].arrival_time
        print(f"  {p.robot}: {p.planned_arrival:.2f}, {k:.2f}, {b:.2f}, {b - k:+.2f}")
    print("wait releases (s): robot at cell, cause: planned end, kinematic, pybullet, difference")
    kin_rel = {(r.robot, tuple(r.at), r.planned_end): r for r in kin.releases}
    for r in run.releases:
        kr = kin_rel.get((r.robot, tuple(r.at), r.planned_end))
        kt = f"{kr.released:.2f}" if kr else "-"
        diff = f"{r.released - kr.released:+.2f}" if kr else "-"
        cause = r.cause or "timed"
        print(
            f"  {r.robot} at {list(r.at)}, {cause}: {r.planned_end:.2f}, {kt}, "
            f"{r.released:.2f}, {diff}"
        )
    print("twin's task events (s):")
    for e in backend.events:
        if e.get("event") != "contact":
            print(f"  {e['t']:.2f} {e['event']} ({e.get('task', '').rsplit('#', 1)[-1]})")

    print("\nhand-over outcome:")
    for o in backend.outcome():
        print(
            f"  {o['material'].rsplit('#', 1)[-1]} ({o['mass_kg']:g} kg): picked {o['picked']}, "
            f"placed {o['placed']}, carried by {o['carrier']}, recipient arrived "
            f"{o['recipient_arrived']}, delivered {o['delivered']}"
        )
    contacts = [c for c in run.collisions if c.kind == "contact"]
    print(f"  collisions: {len(run.collisions)} ({len(contacts)} physics contacts)")
    print(f"  alerts: {backend.alerts or 'none'}")

    un, ub, uwall, _ = _twin(plan, site, synchronised=False)
    print("\nunsynchronised variant (the arm keeps the plan's clock):")
    print(f"  {_sim_seconds(un):.1f} s simulated in {uwall:.2f} s wall")
    for c in un.collisions:
        print(
            f"  collision {c.kind}: {' / '.join(c.robots)} from {c.start:.2f} to {c.end:.2f} s, "
            f"overlap {c.overlap_m:.3f} m"
        )
    if not un.collisions:
        print("  no collision reported")
    for o in ub.outcome():
        print(f"  delivered {o['delivered']}, carried by {o['carrier']}")


if __name__ == "__main__":
    main()
