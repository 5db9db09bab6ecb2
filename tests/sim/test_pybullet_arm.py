"""The Panda's pick and place (constraint grasp) between two standing robots."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from sim.pybullet.arm import ArmParams, Handover, PandaArm, material_body
from sim.pybullet.robots import DiffDriveRobot, DriveParams
from sim.pybullet.world import build_world
from sim.site import TwinSite

pytestmark = pytest.mark.sim


@pytest.fixture
def client() -> Iterator[int]:
    cid = p.connect(p.DIRECT)
    p.setTimeStep(1.0 / 240.0, physicsClientId=cid)
    p.setPhysicsEngineParameter(numSolverIterations=15, physicsClientId=cid)
    yield cid
    p.disconnect(physicsClientId=cid)


def _world(client: int) -> int:
    site = TwinSite(
        map_iri="",
        shape=(20, 20),
        resolution=0.5,
        origin=(0.0, 0.0),
        obstacles=np.zeros((20, 20), dtype=np.bool_),
        terrain=np.full((20, 20), -1, dtype=np.int64),
        surfaces=(),
    )
    return build_world(client, site).floor


def _robot(client: int, tmp: Path, name: str, x: float, y: float) -> DiffDriveRobot:
    return DiffDriveRobot(
        client,
        name=name,
        footprint_radius=0.35,
        wheel_base=0.55,
        wheel_radius=0.165,
        max_speed=1.0,
        x=x,
        y=y,
        yaw=0.0,
        urdf_dir=tmp,
        drive=DriveParams(mass_kg=100.0),
    )


def _on(client: int, cube: int, robot: DiffDriveRobot) -> bool:
    return any(
        pt[7][2] > 0.5
        for pt in p.getContactPoints(bodyA=cube, bodyB=robot.body, physicsClientId=client)
    )


@pytest.mark.parametrize("mass", [2.0, 180.0])
def test_pick_from_one_robot_and_place_on_the_other(
    client: int, tmp_path: Path, mass: float
) -> None:
    floor = _world(client)
    # side by side in front of the arm, each 0.7 m from its base
    giver = _robot(client, tmp_path, "giver", 4.9, 5.0)
    taker = _robot(client, tmp_path, "taker", 5.65, 5.0)
    arm = PandaArm(client, x=5.275, y=5.6, yaw=-math.pi / 2, params=ArmParams(payload_kg=3.0))
    cube = material_body(client, x=4.9, y=5.0, z=giver.deck_height + 0.002, edge=0.2, mass=mass)

    def still(r: DiffDriveRobot) -> tuple[float, float, float] | None:
        s = r.state()
        return (s.x, s.y, r.deck_height) if abs(s.v) < 0.02 else None

    h = Handover(
        arm,
        material=cube,
        mass=mass,
        edge=0.2,
        deliverer_still=lambda: still(giver),
        recipient_still=lambda: still(taker),
        placement=(5.65, 5.0, taker.deck_height),
    )
    t = 0.0
    for _ in range(int(15 / 0.025)):
        h.step(t, 0.025)
        for _ in range(6):
            giver.apply_drive(floor)
            taker.apply_drive(floor)
            p.stepSimulation(physicsClientId=client)
        t += 0.025
        if h.phase == "done":
            break
    assert [name for name, _ in h.events] == ["grasped", "picked", "released", "placed"]
    assert h.payload_exceeded == (mass > 3.0)
    for _ in range(240):  # let it settle
        p.stepSimulation(physicsClientId=client)
    pos, _orn = p.getBasePositionAndOrientation(cube, physicsClientId=client)
    assert _on(client, cube, taker) and not _on(client, cube, giver)
    assert math.hypot(pos[0] - 5.65, pos[1] - 5.0) < 0.05
    assert pos[2] == pytest.approx(taker.deck_height + 0.1, abs=0.01)
    # the material kept its own mass once released
    assert p.getDynamicsInfo(cube, -1, physicsClientId=client)[0] == pytest.approx(mass)
