"""The twin as a backend of the executive: the hand-over on the harbour yard, the tracking, the
contract the executive relies on (the unsynchronised variant runs through the CLI, with the
store: tests/sim/test_pybullet_cli.py)."""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from kg import OxigraphStore, ensure_ontology
from kg.grid import Pose
from planner.plan import Plan
from sim.backend import Backend, RobotCommand
from sim.pybullet.backend import PybulletBackend, TwinParams
from sim.run import ControlRun, simulate_control
from sim.site import SiteModel, load_site_model

pytestmark = pytest.mark.sim

DATA = Path(__file__).resolve().parents[1] / "data"
YARD = "https://example.org/site/harbour-yard#yard"
HY = "https://example.org/site/harbour-yard#"


@pytest.fixture(scope="module")
def site() -> Iterator[SiteModel]:
    store = OxigraphStore()
    ensure_ontology(store)
    store.load(DATA / "harbour_yard.ttl")
    yield load_site_model(store, YARD)
    store.close()


@pytest.fixture(scope="module")
def plan() -> Plan:
    return Plan.model_validate(json.loads((DATA / "harbour_yard_plan.json").read_text()))


def _run(plan: Plan, site: SiteModel, **kw: object) -> tuple[ControlRun, PybulletBackend]:
    backend = PybulletBackend(TwinParams(**kw))  # type: ignore[arg-type]
    run = simulate_control(plan, site=site, backend=backend)
    return run, backend


@pytest.fixture(scope="module")
def synchronised(plan: Plan, site: SiteModel) -> tuple[ControlRun, PybulletBackend]:
    return _run(plan, site)


def test_the_backend_is_a_backend() -> None:
    backend: Backend = PybulletBackend()
    assert backend.name == "pybullet" and not backend.ideal and backend.tolerance_m > 0


def test_handover_completes_without_contact(
    synchronised: tuple[ControlRun, PybulletBackend],
) -> None:
    run, backend = synchronised
    (outcome,) = backend.outcome()
    assert outcome["picked"] and outcome["placed"]
    assert outcome["carrier"] == "tug2" and outcome["recipient_arrived"] and outcome["delivered"]
    assert not [c for c in run.collisions if c.kind == "contact"]
    events = [e["event"] for e in backend.events]
    assert events == ["grasped", "picked", "released", "placed"]
    # the material is the store's: 4 kg, and the arm's 5 kg payload is not exceeded
    assert outcome["mass_kg"] == 4.0 and not backend.alerts


def test_physics_tracks_the_plan(synchronised: tuple[ControlRun, PybulletBackend]) -> None:
    run, backend = synchronised
    for rid, m in run.trajectories.items():
        assert m.measured is not None
        pts = m.geometry.position(np.linspace(0, m.geometry.length, 2000))
        err = [float(np.min(np.hypot(pts[:, 0] - x, pts[:, 1] - y))) for x, y in m.measured[:, :2]]
        assert max(err) < 0.25, rid  # cross-track error of the measured pose
        assert float(np.mean(err)) < 0.06, rid
        planned = run.plan.robot(rid).planned_arrival
        assert abs(m.arrival_time - planned) < 0.3 * planned, rid
    assert backend.t > 20 and backend.physics_steps == pytest.approx(backend.t * 240, rel=0.02)


def test_step_and_state_contract(plan: Plan, site: SiteModel) -> None:
    backend = PybulletBackend()
    try:
        states = backend.reset(plan, site)
        assert set(states) == set(plan.ids)
        first = plan.frame.center(plan.robot("tug1").cells[0])
        st0 = states["tug1"]
        assert isinstance(st0.pose, Pose)
        assert math.hypot(st0.pose.x - first.x, st0.pose.y - first.y) < 0.05
        seen = [st0.s]
        for _ in range(20):
            states = backend.step({"tug1": RobotCommand(0.5)}, 0.1)
            seen.append(states["tug1"].s)
        assert all(b >= a for a, b in itertools.pairwise(seen))
        assert seen[-1] > 0.5
        assert abs(states["tug2"].v) < 0.02  # no command: it stands
        assert backend.task_done(HY + "passCrate") is False
        assert backend.task_done("https://example.org/other#task") is None
        assert backend.contacts() == []
    finally:
        backend.close()
    assert backend.client is None
