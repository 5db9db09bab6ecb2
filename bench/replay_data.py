"""Seeded supervisor demonstrations for velocity replay, from the real kinematic shared-control run.

Each trial is one robot driving an L-shaped path of grid cells (0.5 m) whose stretches carry a
terrain or zone context: ``paved``, ``gravel``, ``mud``, ``ramp`` and, at the end, ``handover``
(the approach to a handover point). A scripted supervisor watches where the robot is and gives
increments (m/s; the pooling law passes half of them to the wheels) that depend on the context.
The robot already keeps the store's speed limits (gravel 0.8, mud 0.3, ramp 0.4 m/s); the
supervisor refines its speed:

- paved: no input;
- gravel: a moderate slow-down (about -0.3, the supervisor's own level per trial, small jitter);
- mud: a hard slow-down with jitter (about -0.2, +-0.08 every half second: down to ~0.2 m/s);
- ramp: slow and steady (about -0.1, tiny jitter);
- handover: a deceleration ramp over 2-3 s to a creep (about -1.6), released 1 m before the
  handover point, where the robot's own braking stops it.

The supervisor reacts 0.2-0.6 s after the robot enters a stretch and lets go when it leaves.
Inputs are timed, so the script runs :func:`sim.run.simulate_control` once to see when
the robot enters a stretch, adds the inputs for it, and runs again to see when it leaves (the
inputs of earlier stretches do not change: a later input cannot move an earlier time).

Logged per sample (the replay log schema, :mod:`replay.log`): ``t, v`` (executed speed plus
0.01 m/s sensor noise), ``w`` (rad/s), ``v_robot`` (the robot's own speed), ``v_human`` (the
increment reaching the pooling law, m/s), ``x, y, yaw`` and ``context``. Held-out trials come
from other seeds than training ones (:data:`TEST_SEED_BASE`).

Usage: ``python bench/replay_data.py --trials 6 --seed 0 --out train.jsonl``
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from kg import ensure_ontology, open_store
from kg.grid import Cell, GridFrame
from kg.trajectory import RobotParams
from planner.plan import MapRef, Plan, TimedPath
from planner.velocity import Motion
from replay.log import Trial, write_log
from replay.store import terrain_of
from sim.run import simulate_control
from sim.shared_control import HumanInput
from sim.site import SiteModel

RESOLUTION_M = 0.5
ROBOT = RobotParams(id="amr1", max_speed=1.0, max_acceleration=0.5)
CONTEXTS = ("paved", "gravel", "mud", "ramp", "handover")
TEST_SEED_BASE = 10_000
_CHUNK_S = 0.5
_HORIZON_S = 120.0


def _layout(rng: np.random.Generator) -> list[str]:
    """The context of every cell along the path: paved between the terrains, handover last."""
    middle = list(rng.permutation(["gravel", "mud", "ramp"]))
    length = {
        "paved": (4, 9),
        "gravel": (6, 12),
        "mud": (5, 9),
        "ramp": (5, 9),
        "handover": (5, 8),
    }
    order = ["paved"]
    for c in middle:
        order += [c, "paved"]
    order.append("handover")
    cells: list[str] = []
    for c in order:
        lo, hi = length[c]
        cells += [c] * int(rng.integers(lo, hi + 1))
    return cells


def _path_cells(n: int, rng: np.random.Generator) -> list[Cell]:
    """An L: east along row ``rows - 1``, then north, turning after a random share of the cells."""
    turn = int(rng.integers(n // 3, 2 * n // 3))
    rows = n - turn + 1
    out = [Cell(rows - 1, c) for c in range(turn)]
    out += [Cell(rows - 1 - k, turn - 1) for k in range(1, n - turn + 1)]
    return out


def _inputs_for(
    context: str,
    start: float,
    rng: np.random.Generator,
    level: dict[str, float],
) -> list[HumanInput]:
    t0 = start + float(rng.uniform(0.2, 0.6))
    out: list[HumanInput] = []
    k = 0
    while t0 + k * _CHUNK_S < start + _HORIZON_S:
        t = t0 + k * _CHUNK_S
        if context == "gravel":
            u = level["gravel"] + rng.normal(0.0, 0.04)
        elif context == "mud":
            u = level["mud"] + rng.normal(0.0, 0.08)
        elif context == "ramp":
            u = level["ramp"] + rng.normal(0.0, 0.02)
        elif context == "handover":
            ramp_s = level["handover_ramp"]
            u = level["handover"] * min(1.0, (k * _CHUNK_S + _CHUNK_S) / ramp_s)
        else:
            return []
        out.append(HumanInput(robot=ROBOT.id, t=t, duration=_CHUNK_S, increment=float(u)))
        k += 1
    return out


def _contexts_at(tr: Motion, frame: GridFrame, by_cell: dict[Cell, str]) -> list[str]:
    cells = frame.cells_of(np.stack([tr.x, tr.y], axis=1))
    out = []
    last = "paved"
    for r, c in cells:
        last = by_cell.get(Cell(int(r), int(c)), last)
        out.append(last)
    return out


def store_speed_limits() -> dict[str, float]:
    """The speed limits (m/s) the ontology gives the contexts that name a terrain type."""
    store = open_store()
    ensure_ontology(store)
    out = {}
    for context in CONTEXTS:
        limit = terrain_of(store, context)[1]
        if limit is not None:
            out[context] = limit
    store.close()
    return out


def demonstration(
    seed: int,
    trial_id: str | None = None,
    *,
    sensor_noise: float = 0.01,
    speed_limits: dict[str, float] | None = None,
) -> Trial:
    """One supervisor demonstration (a trial) drawn with ``seed``.

    The robot's own speed obeys the store's speed limits of the contexts (``speed_limits``,
    default :func:`store_speed_limits`), as a knowledge-aware plan would; the supervisor refines
    it.
    """
    if speed_limits is None:
        speed_limits = store_speed_limits()
    rng = np.random.default_rng(seed)
    layout = _layout(rng)
    cells = _path_cells(len(layout), rng)
    by_cell = {c: str(x) for c, x in zip(cells, layout, strict=True)}
    frame = GridFrame(
        rows=max(c.row for c in cells) + 1,
        cols=max(c.col for c in cells) + 1,
        resolution=RESOLUTION_M,
    )
    times = [i * RESOLUTION_M / ROBOT.max_speed for i in range(len(cells))]
    path = TimedPath(robot=ROBOT.id, params=ROBOT, cells=tuple(cells), times=tuple(times))
    plan = Plan(
        map=MapRef(iri="https://example.org/bench/replay-map"),
        frame=frame,
        robots=(path,),
        makespan=times[-1],
        sum_of_costs=times[-1],
    )
    level = {
        "gravel": float(rng.uniform(-0.4, -0.2)),
        "mud": float(rng.uniform(-0.25, -0.15)),
        "ramp": float(rng.uniform(-0.15, -0.05)),
        "handover": float(rng.uniform(-1.7, -1.5)),
        "handover_ramp": float(rng.uniform(2.0, 3.0)),
    }
    inputs: list[HumanInput] = []
    runs = [(layout[0], 0)]
    for i in range(1, len(layout)):
        if layout[i] != runs[-1][0]:
            runs.append((layout[i], i))

    limits = np.full(frame.shape, np.inf)
    for cell, context in by_cell.items():
        limits[cell.row, cell.col] = speed_limits.get(context, np.inf)

    site = SiteModel(
        map_iri="https://example.org/bench/replay-map",
        content_hash=None,
        frame=frame,
        blocked=np.zeros(frame.shape, dtype=bool),
        speed_limit=limits,
    )

    def simulate() -> Motion:
        run = simulate_control(plan, human_inputs=inputs, site=site)
        return run.trajectories[ROBOT.id]

    tr = simulate()
    for j, (context, first) in enumerate(runs):
        if context == "paved":
            continue
        s_entry = _arc(first)
        t_entry = float(np.interp(s_entry, tr.s, tr.t))
        new = _inputs_for(context, t_entry, rng, level)
        kept = inputs
        inputs = kept + new
        tr = simulate()
        if j + 1 < len(runs):
            # The supervisor lets go when the robot leaves the stretch.
            t_exit = float(np.interp(_arc(runs[j + 1][1]), tr.s, tr.t))
            inputs = kept + [
                h.model_copy(update={"duration": min(h.duration, t_exit - h.t)})
                for h in new
                if h.t < t_exit
            ]
            tr = simulate()
        else:
            # At the handover point the robot's own braking takes over: let go 1 m before it.
            s_release = max(s_entry, float(tr.s[-1]) - 1.0)
            t_exit = float(np.interp(s_release, tr.s, tr.t))
            inputs = kept + [
                h.model_copy(update={"duration": min(h.duration, t_exit - h.t)})
                for h in new
                if h.t < t_exit
            ]
            tr = simulate()
    contexts = _contexts_at(tr, frame, by_cell)
    v = np.maximum(tr.v + rng.normal(0.0, sensor_noise, len(tr.v)), 0.0)
    return Trial(
        id=trial_id or f"demo-{seed}",
        t=tr.t - tr.t[0],
        v=v,
        w=tr.omega,
        v_robot=tr.v_planned,
        v_human=tr.increment,
        x=tr.x,
        y=tr.y,
        yaw=tr.heading,
        context=tuple(contexts),
    )


def _arc(index: int) -> float:
    """Arc length (m) where the robot enters path cell ``index`` (half a cell before its centre)."""
    return max(0.0, (index - 0.5) * RESOLUTION_M)


def demonstrations(n: int, *, seed: int = 0, prefix: str = "demo") -> list[Trial]:
    """``n`` trials with seeds ``seed, seed + 1, ...`` (ids ``{prefix}-{seed}``)."""
    limits = store_speed_limits()
    return [demonstration(seed + i, f"{prefix}-{seed + i}", speed_limits=limits) for i in range(n)]


def held_out(n: int, *, seed: int = 0) -> list[Trial]:
    """``n`` held-out trials, from seeds no training set of :func:`demonstrations` uses."""
    return demonstrations(n, seed=TEST_SEED_BASE + seed, prefix="test")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--trials", type=int, default=6)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--held-out", action="store_true", help="draw from the held-out seeds")
    ap.add_argument("--out", type=Path, required=True, help=".jsonl or .csv")
    args = ap.parse_args(argv)
    trials = (held_out if args.held_out else demonstrations)(args.trials, seed=args.seed)
    write_log(args.out, trials)
    total = sum(len(t) for t in trials)
    print(f"{len(trials)} trials, {total} samples ({total * trials[0].dt:.0f} s) -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
