"""World building from the store: obstacle boxes, terrain surfaces, both sites."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as p
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from kg import OxigraphStore, ensure_ontology
from ontology.namespaces import INTERO
from sim.pybullet.world import build_world, merge_boxes
from sim.site import TwinSite, load_site_model, load_twin_site, surfaces_of

pytestmark = pytest.mark.sim

REPO = Path(__file__).resolve().parents[2]
RIVERSIDE = "https://example.org/site/riverside#riverside"
YARD = "https://example.org/site/harbour-yard#yard"


@pytest.fixture
def client() -> Iterator[int]:
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(physicsClientId=cid)


@pytest.fixture(scope="module")
def store() -> Iterator[OxigraphStore]:
    s = OxigraphStore()
    ensure_ontology(s)
    for path in sorted((REPO / "examples" / "site").glob("*.ttl")):
        s.load(path)
    s.load(REPO / "tests" / "data" / "harbour_yard.ttl")
    yield s
    s.close()


@settings(max_examples=60, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 12), st.integers(1, 12))))
def test_merged_boxes_cover_the_blocked_cells_exactly_once(mask: np.ndarray) -> None:
    cover = np.zeros(mask.shape, dtype=np.int64)
    for r0, r1, c0, c1 in merge_boxes(mask):
        assert r0 < r1 and c0 < c1
        cover[r0:r1, c0:c1] += 1
    assert np.array_equal(cover, mask.astype(np.int64))


def test_terrain_physics_come_from_the_ontology(store: OxigraphStore) -> None:
    surfaces = surfaces_of(store)
    mud, paved = surfaces[INTERO.Mud], surfaces[INTERO.PavedGround]
    assert (mud.rolling_resistance, mud.lateral_friction) == (0.32, 0.35)
    assert paved.rolling_resistance < surfaces[INTERO.Gravel].rolling_resistance
    assert surfaces[INTERO.Gravel].rolling_resistance < mud.rolling_resistance


def test_a_fact_changes_the_ground(store: OxigraphStore) -> None:
    """Terrain comes from current knowledge, site data and facts alike (here: site data only)."""
    twin = load_twin_site(store, RIVERSIDE)
    assert twin.surface_at_cell(30, 5).iri == INTERO.Mud  # the muddy area on the west pathway
    assert twin.surface_at_cell(56, 100).iri == INTERO.PavedGround  # the workspace
    assert twin.surface_at_cell(65, 55).iri == INTERO.LooseGravel


def _ray_hits(client: int, x: float, y: float) -> int:
    hit = p.rayTest((x, y, 3.0), (x, y, 0.5), physicsClientId=client)[0]
    return int(hit[0])


@pytest.mark.parametrize("site", [RIVERSIDE, YARD])
def test_both_sites_build(client: int, store: OxigraphStore, site: str) -> None:
    model = load_site_model(store, site)
    twin = model.twin
    assert twin is not None and twin.shape == model.frame.shape
    world = build_world(client, twin)
    blocked = int(twin.obstacles.sum())
    assert blocked > 0
    assert len(world.boxes) < blocked / 5  # merged, not one box per cell
    # every obstacle cell is under a box, a free cell is not
    rows, cols = np.nonzero(twin.obstacles)
    for r, c in list(zip(rows.tolist(), cols.tolist(), strict=True))[:: max(1, blocked // 40)]:
        centre = model.frame.center((r, c))
        assert _ray_hits(client, centre.x, centre.y) in world.obstacle_bodies
    free = np.argwhere(~twin.obstacles)[len(np.argwhere(~twin.obstacles)) // 2]
    centre = model.frame.center((int(free[0]), int(free[1])))
    assert _ray_hits(client, centre.x, centre.y) == -1
    assert twin.arms and twin.handovers and twin.materials


def test_harbour_yard_frame_and_mud(store: OxigraphStore, client: int) -> None:
    twin = load_twin_site(store, YARD)
    assert twin.origin == (2.0, -3.0) and twin.shape == (30, 40)
    world = build_world(client, twin)
    # the mud flat's centre cell (12, 13) in metres
    x = 2.0 + 13.5 * 0.5
    y = -3.0 + (30 - 1 - 12 + 0.5) * 0.5
    assert world.surface_at(x, y).iri == INTERO.Mud
    assert math.isclose(world.surface_at(-50.0, -50.0).rolling_resistance, 0.015)


def test_a_grid_of_the_wrong_shape_is_refused(client: int) -> None:
    from sim.errors import SimulationError

    bad = TwinSite(
        map_iri="",
        shape=(4, 4),
        resolution=0.5,
        origin=(0.0, 0.0),
        obstacles=np.zeros((3, 4), dtype=np.bool_),
        terrain=np.full((4, 4), -1, dtype=np.int64),
        surfaces=(),
    )
    with pytest.raises(SimulationError, match="obstacle grid"):
        build_world(client, bad)
