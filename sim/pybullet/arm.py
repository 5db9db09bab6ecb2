"""The Franka Panda (pybullet_data) on a pedestal: inverse kinematics, a grasp, pick and place.

The grasp is **constraint-based**: when the hand is on the top of the material, a fixed
constraint ties the material to the hand (like a suction gripper; the fingers close for show). The
Panda's 8 cm finger gap cannot hold a pallet-sized cube, and friction grasps of heavy boxes are
unreliable in pybullet. A material heavier than the arm's rated payload (store: ``intero:payload``)
is carried with its mass capped at the payload while it is in the hand and an alert is raised.

:class:`Handover` is the paper's hand-over as a state machine stepped with the simulation: wait
until the delivering robot stands still with the material within reach, pick it from its deck and
hold it up, wait until the recipient stands still where the arm reaches its deck (synchronised),
lower the material onto the deck, release and retreat. Within reach is :mod:`kg.reach`, the
planner's definition: the hand takes the material at the point of its top nearest the top's centre
that the arm reaches, and sets it down where the recipient's deck says (``deck_point``). In the
unsynchronised variant the arm keeps the plan's clock instead: it lowers the material into the
planned placement pose ``lead_s`` before the recipient's planned arrival (as a timing-only program
pre-positions to save time), holds it there until the plan's hand-over ends and releases it,
whether the recipient is under it or still driving in.
"""

from __future__ import annotations

__all__ = ["ArmParams", "Handover", "PandaArm", "grip_point", "material_body"]

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pybullet as p
import pybullet_data

from kg.reach import reach_point
from sim.errors import SimulationError

logger = logging.getLogger(__name__)

Vec3 = tuple[float, float, float]

_ARM_JOINTS = (0, 1, 2, 3, 4, 5, 6)
_FINGERS = (9, 10)
_EE_LINK = 11  # panda_grasptarget: between the fingertips
_HOME = (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785)


@dataclass(frozen=True, slots=True)
class ArmParams:
    """Tunable parameters of the arm's motion (SI units)."""

    pedestal_height: float = 0.3
    ee_speed: float = 0.6  # Cartesian speed of the hand's target, m/s
    joint_force: float = 500.0  # N m: position motors (the payload cap keeps loads small)
    hover: float = 0.15  # approach height above a grasp or placement pose
    tolerance: float = 0.015  # m: a waypoint is reached within this distance
    settle_s: float = 1.5  # ... or once the hand has stood at its target this long
    payload_kg: float = 3.0
    reach: float = 0.855  # m from the base, horizontally (store: intero:reach; kg.reach)


class PandaArm:
    """One Panda in ``client`` at ``(x, y)`` on a pedestal, its base turned by ``yaw``."""

    def __init__(
        self, client: int, *, x: float, y: float, yaw: float = 0.0, params: ArmParams | None = None
    ) -> None:
        self.client = client
        self.params = params or ArmParams()
        c = client
        h = self.params.pedestal_height
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.12, height=h, physicsClientId=c)
        vis = p.createVisualShape(
            p.GEOM_CYLINDER, radius=0.12, length=h, rgbaColor=(0.3, 0.3, 0.35, 1), physicsClientId=c
        )
        self.pedestal = p.createMultiBody(0, col, vis, (x, y, h / 2), physicsClientId=c)
        urdf = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
        orn = p.getQuaternionFromEuler((0, 0, yaw), physicsClientId=c)
        try:
            self.body = p.loadURDF(str(urdf), (x, y, h), orn, useFixedBase=True, physicsClientId=c)
        except p.error as exc:
            raise SimulationError(f"cannot load the Panda URDF {urdf}: {exc}") from exc
        for link in (-1, 0, 1):  # the arm's base sits on the pedestal: no contact to resolve
            p.setCollisionFilterPair(self.pedestal, self.body, -1, link, 0, physicsClientId=c)
        self.base = (x, y, h)
        self.yaw = yaw
        for j, q in zip(_ARM_JOINTS, _HOME, strict=True):
            p.resetJointState(self.body, j, q, physicsClientId=c)
        self.target_q = list(_HOME)
        self._down = p.getQuaternionFromEuler((math.pi, 0.0, yaw), physicsClientId=c)
        info = [p.getJointInfo(self.body, j, physicsClientId=c) for j in _ARM_JOINTS]
        self._lower = [i[8] for i in info]
        self._upper = [i[9] for i in info]
        self.grasp_constraint: int | None = None
        self.held: int | None = None
        self._held_mass = 0.0
        self.hold_position(_HOME)
        self.open_fingers()

    @property
    def links(self) -> int:
        return int(p.getNumJoints(self.body, physicsClientId=self.client))

    def ee_position(self) -> Vec3:
        st = p.getLinkState(self.body, _EE_LINK, physicsClientId=self.client)
        return (float(st[4][0]), float(st[4][1]), float(st[4][2]))

    def joint_positions(self) -> list[float]:
        return [
            float(s[0])
            for s in p.getJointStates(
                self.body, _ARM_JOINTS + _FINGERS, physicsClientId=self.client
            )
        ]

    def hold_position(self, q: tuple[float, ...] | list[float]) -> None:
        self.target_q = list(q)
        n = len(_ARM_JOINTS)
        p.setJointMotorControlArray(
            self.body,
            _ARM_JOINTS,
            p.POSITION_CONTROL,
            targetPositions=self.target_q,
            forces=[self.params.joint_force] * n,
            positionGains=[0.3] * n,
            physicsClientId=self.client,
        )

    def reach_for(self, target: Vec3) -> None:
        """Drive the joints to the IK solution putting the hand at ``target``, facing down."""
        q = p.calculateInverseKinematics(
            self.body,
            _EE_LINK,
            target,
            self._down,
            lowerLimits=self._lower,
            upperLimits=self._upper,
            jointRanges=[u - lo for lo, u in zip(self._lower, self._upper, strict=True)],
            restPoses=list(_HOME),
            maxNumIterations=50,
            residualThreshold=1e-4,
            physicsClientId=self.client,
        )
        self.hold_position(list(q[: len(_ARM_JOINTS)]))

    def open_fingers(self) -> None:
        p.setJointMotorControlArray(
            self.body,
            _FINGERS,
            p.POSITION_CONTROL,
            targetPositions=[0.04, 0.04],
            forces=[20.0, 20.0],
            physicsClientId=self.client,
        )

    def close_fingers(self) -> None:
        p.setJointMotorControlArray(
            self.body,
            _FINGERS,
            p.POSITION_CONTROL,
            targetPositions=[0.0, 0.0],
            forces=[20.0, 20.0],
            physicsClientId=self.client,
        )

    def grasp(self, body: int, mass: float) -> bool:
        """Tie ``body`` to the hand where it is now; True when the mass exceeded the payload."""
        c = self.client
        hand = p.getLinkState(self.body, _EE_LINK, physicsClientId=c)
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=c)
        inv_p, inv_o = p.invertTransform(hand[4], hand[5], physicsClientId=c)
        rel_p, rel_o = p.multiplyTransforms(inv_p, inv_o, pos, orn, physicsClientId=c)
        self.grasp_constraint = p.createConstraint(
            self.body,
            _EE_LINK,
            body,
            -1,
            p.JOINT_FIXED,
            (0, 0, 0),
            rel_p,
            (0, 0, 0),
            rel_o,
            physicsClientId=c,
        )
        p.changeConstraint(self.grasp_constraint, maxForce=5000.0, physicsClientId=c)
        self.held = body
        self._held_mass = mass
        over = mass > self.params.payload_kg
        p.changeDynamics(body, -1, mass=min(mass, self.params.payload_kg), physicsClientId=c)
        self.close_fingers()
        return over

    def release(self) -> None:
        c = self.client
        if self.grasp_constraint is not None:
            p.removeConstraint(self.grasp_constraint, physicsClientId=c)
        if self.held is not None:
            p.changeDynamics(self.held, -1, mass=self._held_mass, physicsClientId=c)
        self.grasp_constraint = None
        self.held = None
        self.open_fingers()

    def distance_to(self, x: float, y: float) -> float:
        return math.hypot(x - self.base[0], y - self.base[1])


def grip_point(
    base: tuple[float, float], centre: tuple[float, float], edge: float, reach: float
) -> tuple[float, float] | None:
    """Where the hand of an arm at ``base`` takes a material of ``edge`` whose top is centred at
    ``centre``: the reach point (:func:`kg.reach.reach_point`) of the top, 2 cm inside its edge;
    ``None`` when the arm does not reach it."""
    return reach_point(base, centre, max(edge / 2 - 0.02, 0.0), reach)


def _dist(a: Vec3, b: Vec3) -> float:
    return math.dist(a, b)


class Handover:
    """The pick-and-place of one material from a delivering robot onto a recipient robot.

    Parameters
    ----------
    arm
        The arm doing it.
    material, edge
        The material's body id and its edge length (a cube).
    deliverer_still, recipient_still
        Callables returning the robot's (x, y, deck height) when it stands still, else None.
    placement
        The planned placement point (x, y, deck height) of the material's centre on the recipient
        (at its planned hand-over pose): used by the unsynchronised variant.
    deck_point
        Where the material's centre goes on the recipient standing still at ``(x, y, deck
        height)``, or ``None`` when the arm does not reach its deck (default: the deck's centre
        when the arm reaches it).
    synchronised
        Wait for the recipient to stand under the placement pose (True) or keep the plan's clock.
    planned
        ``(arrival, end)``: the recipient's planned arrival at the hand-over and the plan's end of
        it (s), for the unsynchronised variant.
    lead_s
        How long before the planned arrival the unsynchronised arm is in the placement pose.
    placement_clear
        Whether the delivering robot has left the placement point (the unsynchronised arm does
        not lower the material back onto it).
    """

    def __init__(
        self,
        arm: PandaArm,
        *,
        material: int,
        mass: float,
        edge: float,
        deliverer_still: Callable[[], tuple[float, float, float] | None],
        recipient_still: Callable[[], tuple[float, float, float] | None],
        placement: tuple[float, float, float],
        synchronised: bool = True,
        planned: tuple[float, float] = (0.0, 0.0),
        lead_s: float = 3.0,
        placement_clear: Callable[[], bool] = lambda: True,
        deck_point: Callable[[tuple[float, float, float]], tuple[float, float] | None]
        | None = None,
    ) -> None:
        self.arm = arm
        self.material = material
        self.mass = mass
        self.edge = edge
        self.deliverer_still = deliverer_still
        self.recipient_still = recipient_still
        self.placement = placement
        self.synchronised = synchronised
        self.planned = planned
        self.lead_s = lead_s
        self.placement_clear = placement_clear
        self.deck_point = deck_point or self._deck_centre
        self._hand_offset = (0.0, 0.0)  # hand minus material centre (x, y) while held
        self.phase = "await_delivery"
        self.waypoints: list[Vec3] = []
        self._target: Vec3 | None = None
        self.events: list[tuple[str, float]] = []
        self.payload_exceeded = False
        self.picked = False
        self.placed = False
        self._settle = 0.0
        self._at_goal = 0.0

    def _deck_centre(self, seen: tuple[float, float, float]) -> tuple[float, float] | None:
        return (seen[0], seen[1]) if self._reaches((seen[0], seen[1])) else None

    def _reaches(self, xy: tuple[float, float]) -> bool:
        return self.arm.distance_to(*xy) <= self.arm.params.reach + 1e-6

    def _material_top(self) -> Vec3:
        pos, _ = p.getBasePositionAndOrientation(self.material, physicsClientId=self.arm.client)
        return (pos[0], pos[1], pos[2] + self.edge / 2)

    def _plan(self, *points: Vec3) -> None:
        self.waypoints = list(points)
        self._target = self.arm.ee_position()

    def _advance(self, dt: float) -> bool:
        """Move the hand's target along the waypoints; True when the last one is reached."""
        if not self.waypoints or self._target is None:
            return True
        goal = self.waypoints[0]
        cur = self._target
        d = _dist(cur, goal)
        step = self.arm.params.ee_speed * dt
        if d <= step:
            self._target = goal
        else:
            f = step / d
            self._target = (
                cur[0] + (goal[0] - cur[0]) * f,
                cur[1] + (goal[1] - cur[1]) * f,
                cur[2] + (goal[2] - cur[2]) * f,
            )
        self.arm.reach_for(self._target)
        if self._target == goal:
            self._at_goal += dt
            err = _dist(self.arm.ee_position(), goal)
            if err < self.arm.params.tolerance or self._at_goal > self.arm.params.settle_s:
                if err >= self.arm.params.tolerance:
                    logger.debug("arm waypoint %s reached within %.3f m only", goal, err)
                self.waypoints.pop(0)
                self._at_goal = 0.0
        return not self.waypoints

    def step(self, t: float, dt: float) -> None:
        """Advance by ``dt`` seconds of simulated time (call once per control step)."""
        hover = self.arm.params.hover
        if self.phase == "await_delivery":
            if self.deliverer_still() is None:
                return
            top = self._material_top()
            base = (self.arm.base[0], self.arm.base[1])
            grip = grip_point(base, (top[0], top[1]), self.edge, self.arm.params.reach)
            if grip is None:
                return
            x, y = grip
            self._plan((x, y, top[2] + hover), (x, y, top[2] + 0.005))
            self.phase = "pick"
        elif self.phase == "pick":
            if self._advance(dt):
                self.payload_exceeded = self.arm.grasp(self.material, self.mass)
                hand, top = self.arm.ee_position(), self._material_top()
                self._hand_offset = (hand[0] - top[0], hand[1] - top[1])
                self.events.append(("grasped", t))
                up = self.arm.ee_position()
                self._plan((up[0], up[1], up[2] + hover))
                self.phase = "lift"
        elif self.phase == "lift":
            if self._advance(dt):
                self.picked = True
                self.events.append(("picked", t))
                self.phase = "hold"
        elif self.phase == "hold":
            self._advance(dt)
            if self.synchronised:
                seen = self.recipient_still()
                centre = self.deck_point(seen) if seen is not None else None
                if seen is None or centre is None:
                    return
                (x, y), deck = centre, seen[2]
            else:
                if t < self.planned[0] - self.lead_s or not self.placement_clear():
                    return
                x, y, deck = self.placement
            # the hand holds the material where it took it: it goes that far off the centre
            x, y = x + self._hand_offset[0], y + self._hand_offset[1]
            z = deck + self.edge + 0.01
            self._plan((x, y, z + hover), (x, y, z))
            self.phase = "place"
        elif self.phase == "place":
            if self._advance(dt) and (self.synchronised or t >= self.planned[1]):
                self.arm.release()
                self.events.append(("released", t))
                self._settle = 0.0
                up = self.arm.ee_position()
                self._plan((up[0], up[1], up[2] + hover))
                self.phase = "retreat"
        elif self.phase == "retreat":
            self._settle += dt
            if self._advance(dt) and self._settle > 0.3:
                self.placed = True
                self.events.append(("placed", t))
                self.phase = "done"
        else:
            self._advance(dt)


def material_body(
    client: int, *, x: float, y: float, z: float, edge: float, mass: float, yaw: float = 0.0
) -> int:
    """A cube of the material's mass resting with its bottom at height ``z``, turned by ``yaw``."""
    half = edge / 2
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[half] * 3, physicsClientId=client)
    vis = p.createVisualShape(
        p.GEOM_BOX, halfExtents=[half] * 3, rgbaColor=(0.8, 0.2, 0.15, 1), physicsClientId=client
    )
    orn = p.getQuaternionFromEuler((0.0, 0.0, yaw), physicsClientId=client)
    body = p.createMultiBody(mass, col, vis, (x, y, z + half), orn, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=0.8, physicsClientId=client)
    return int(body)
