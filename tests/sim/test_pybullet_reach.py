"""The twin reaches as the planner does (kg.reach): the arm stays on its stored cell, the material
rides and lands where the arm reaches the decks, and a hand-over out of reach is refused."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterator
from pathlib import Path

import pybullet as p
import pytest

from kg import OxigraphStore, ensure_ontology
from kg.reach import reach_point
from planner.plan import Plan
from service.errors import EXIT_INPUT, exit_code
from sim.errors import OutOfReachError
from sim.pybullet.arm import grip_point
from sim.pybullet.backend import PybulletBackend
from sim.site import SiteModel, load_site_model
from tests.planner.handover import SITE, handover_store
from tests.sim.plandoc import handover_plan

pytestmark = pytest.mark.sim

DATA = Path(__file__).resolve().parents[1] / "data"
EXAMPLE_PLAN = Path(__file__).resolve().parents[2] / "examples" / "motion" / "handover_plan.json"
YARD = "https://example.org/site/harbour-yard#yard"


@pytest.fixture(scope="module")
def yard() -> Iterator[tuple[SiteModel, Plan]]:
    store = OxigraphStore()
    ensure_ontology(store)
    store.load(DATA / "harbour_yard.ttl")
    plan = Plan.model_validate(json.loads((DATA / "harbour_yard_plan.json").read_text()))
    yield load_site_model(store, YARD), plan
    store.close()


def _arm_on(site: SiteModel, cell: tuple[int, int]) -> PybulletBackend:
    assert site.twin is not None
    arm = dataclasses.replace(site.twin.arms[0], cell=cell)
    return PybulletBackend(twin=dataclasses.replace(site.twin, arms=(arm,)))


@pytest.mark.parametrize(
    ("cell", "says"),
    [
        # both tugs (footprint 0.3 m) stand at (19, 26): their centres 1.50 m from (22, 26)
        ((22, 26), r"deck 1\.20 m from arm sorter, beyond the arm's 0\.855 m reach"),
        # 1.12 m from (21, 27): 4 cm of deck within reach, and the crate is 25 cm
        ((21, 27), r"only 0\.04 m deep, too little for the 0\.25 m material"),
    ],
)
def test_a_hand_over_out_of_reach_is_refused_not_moved(
    yard: tuple[SiteModel, Plan], cell: tuple[int, int], says: str
) -> None:
    site, plan = yard
    backend = _arm_on(site, cell)
    with pytest.raises(OutOfReachError, match=says) as caught:
        backend.reset(plan, site)
    assert "passCrate" in str(caught.value)
    assert exit_code(caught.value) == EXIT_INPUT  # the plan or the site data is to fix
    backend.close()


def test_the_example_material_rides_where_the_arm_reaches_it() -> None:
    # the planner stops amr1 and amr2 at (55, 104), 1.00 m from the Panda on (57, 104): the deck
    # centre is out of its 0.855 m reach, the deck's near edge (0.65 m) within it
    store = handover_store()
    ensure_ontology(store)
    site = load_site_model(store, SITE)
    plan = handover_plan(store, SITE, EXAMPLE_PLAN)
    backend = PybulletBackend()
    backend.reset(plan, site)
    try:
        (hr,) = backend.handovers
        base = plan.frame.center((57, 104))
        assert hr.arm.base[:2] == pytest.approx((base.x, base.y))  # on its stored cell
        assert not [a for a in backend.alerts if "pedestal" in a or "reach" in a]
        # amr1 carries the material off its deck centre, to the side that will face the arm
        at = plan.frame.center((55, 104))
        pos, _ = p.getBasePositionAndOrientation(hr.material, physicsClientId=backend.client)
        amr1 = backend.robots["amr1"].body.state()
        offset = math.hypot(pos[0] - amr1.x, pos[1] - amr1.y)
        assert 0.05 < offset <= 0.145 + 1e-6
        # at the planned stop, the hand takes it within reach (kg.reach, like the planner)
        arrival = backend.robots["amr1"].geometry
        heading = float(arrival.edge_heading[arrival.vertices.index((55, 104)) - 1])
        along = (pos[0] - amr1.x) * math.cos(amr1.yaw) + (pos[1] - amr1.y) * math.sin(amr1.yaw)
        across = -(pos[0] - amr1.x) * math.sin(amr1.yaw) + (pos[1] - amr1.y) * math.cos(amr1.yaw)
        there = (
            at.x + along * math.cos(heading) - across * math.sin(heading),
            at.y + along * math.sin(heading) + across * math.cos(heading),
        )
        assert math.dist((base.x, base.y), there) < math.dist((base.x, base.y), (at.x, at.y))
        assert grip_point((base.x, base.y), there, hr.edge, 0.855) is not None
        assert reach_point((base.x, base.y), (at.x, at.y), 0.35, 0.855) is not None
        assert reach_point((base.x, base.y), (at.x, at.y), 0.0, 0.855) is None  # centre: no
    finally:
        backend.close()
        store.close()
