"""The pybullet digital twin as an execution backend (:class:`sim.backend.Backend`).

The executive (:mod:`sim.executive`) decides each robot's speed along its planned path; the twin
makes it physical: a pure-pursuit tracker turns the speed into ``(v, w)`` for the robot's pose, the
wheels are driven through motors with a torque-speed limit over ground whose rolling resistance
and grip come from the terrain of each cell, the material is a cube of its stored mass, and the
arm of each stored hand-over picks it from the delivering robot and places it on the recipient.

Every executive step of ``dt`` runs ``dt * physics_hz`` physics substeps (240 Hz by default); the
tracker and the arm update at ``control_hz``; contacts are sampled at ``contact_hz`` and reported
as :class:`sim.backend.ContactEvent` (robot ids, ``arm:ID`` -- the arm, its pedestal or the
material while the arm holds it --, ``obstacle``, ``material``). :meth:`PybulletBackend.task_done`
answers for the tasks the twin carries out: the delivery (the arm has lifted the material off the
delivering robot), the hand-over (the material rests on the recipient and the arm has let go) and
the transport (the recipient has arrived with the material on board).

The arm's pedestal stands on the arm's stored cell. The arm reaches a robot as the planner says
(:mod:`kg.reach`: the nearest point of the robot's footprint within the stored ``intero:reach``):
the material rides on the delivering robot's deck where, at the planned hand-over pose, the arm
reaches it, and goes onto the recipient's deck at the point nearest its centre that the arm
reaches (inside the deck's rim). A plan that puts a robot of a hand-over out of reach, or leaves
no room within reach for the material, is refused with :class:`sim.errors.OutOfReachError` when
the twin is set up. A material heavier than the arm's payload is carried with its mass capped
(see :mod:`sim.pybullet.arm`) and said so in :attr:`PybulletBackend.alerts`.

``synchronised=False`` is the paper's failure: the arm does not wait for the recipient but lowers
the material to the planned placement pose as soon as it holds it, and the arriving recipient
drives into it.
"""

from __future__ import annotations

__all__ = ["PybulletBackend", "TwinParams"]

import logging
import math
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pybullet as p

from kg.geometry import PathGeometry
from kg.grid import GridFrame, Pose
from kg.reach import reach_point
from sim.backend import ContactEvent, RobotCommand, RobotState
from sim.errors import OutOfReachError, SimulationError
from sim.pybullet.arm import ArmParams, Handover, PandaArm, grip_point, material_body
from sim.pybullet.robots import DiffDriveRobot, DriveParams, PurePursuit, TrackerParams
from sim.pybullet.world import World, build_world
from sim.site import HandoverSpec, TwinSite

if TYPE_CHECKING:
    from planner.plan import Plan, TimedPath
    from sim.site import SiteModel

logger = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class TwinParams:
    """How the twin runs.

    ``material_edge`` is the cube's edge (m; capped to fit the recipient's deck); ``robot_mass``
    maps robot ids to their own mass (default: the rated payload, between 30 and 300 kg);
    ``realtime`` paces a GUI run to the wall clock.
    """

    gui: bool = False
    physics_hz: float = 240.0
    control_hz: float = 40.0
    contact_hz: float = 40.0
    solver_iterations: int = 15
    synchronised: bool = True
    unsynchronised_lead_s: float = 15.0
    material_edge: float = 0.3
    reversal_angle_deg: float = 135.0
    tolerance_m: float = 0.1  # tracking error at a right-angle corner stays within it
    robot_mass: Mapping[str, float] = field(default_factory=dict)
    tracker: TrackerParams = field(default_factory=TrackerParams)
    arm: ArmParams = field(default_factory=ArmParams)
    realtime: bool = False
    keyboard_step: float = 0.2  # m/s per arrow key press (GUI)

    def __post_init__(self) -> None:
        for name in ("physics_hz", "control_hz", "contact_hz", "material_edge"):
            if not getattr(self, name) > 0:
                raise SimulationError(f"twin parameter {name} must be positive")


@dataclass(eq=False)
class _Robot:
    id: str
    body: DiffDriveRobot
    tracker: PurePursuit
    geometry: PathGeometry
    command: float = 0.0
    increment: float = 0.0  # keyboard (GUI)
    v: float = 0.0
    w: float = 0.0


@dataclass(eq=False)
class _HandoverRun:
    spec: HandoverSpec
    arm: PandaArm
    material: int
    mass: float
    edge: float
    handover: Handover
    recipient: str
    deliverer: str | None


class _DeckPose(NamedTuple):
    """A robot standing for a hand-over: its cell, centre (m), heading and footprint radius."""

    robot: str
    cell: tuple[int, int]
    x: float
    y: float
    heading: float
    footprint: float


def _deck_offset(
    base: tuple[float, float],
    reach: float,
    pose: tuple[float, float, float],
    footprint: float,
    deck_size: tuple[float, float],
    edge: float,
) -> tuple[float, float] | None:
    """Where the material's centre goes on a robot at ``pose`` (x, y, yaw), in the robot's frame
    (along, across): the deck's reach point (:func:`kg.reach.reach_point`), moved towards the
    deck's centre as far as the material needs to stay inside the rim. ``None`` when the arm
    does not reach the robot."""
    x, y, yaw = pose
    point = reach_point(base, (x, y), footprint, reach)
    if point is None:
        return None
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = point[0] - x, point[1] - y
    room = [max(side / 2 - edge / 2 - 0.005, 0.0) for side in deck_size]
    along = min(max(c * dx + s * dy, -room[0]), room[0])
    across = min(max(-s * dx + c * dy, -room[1]), room[1])
    return (along, across)


def _on_robot(pose: tuple[float, float, float], offset: tuple[float, float]) -> tuple[float, float]:
    """The world point ``offset`` (along, across) from a robot at ``pose`` (x, y, yaw)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    return (x + c * offset[0] - s * offset[1], y + s * offset[0] + c * offset[1])


def _rest_cell(path: TimedPath, task: str | None) -> tuple[int, int] | None:
    for w in path.waits:
        if task is not None and w.task == task:
            return (int(w.at[0]), int(w.at[1]))
    return None


class PybulletBackend:
    """The physics twin (see the module docstring). DIRECT unless ``params.gui``."""

    name = "pybullet"
    ideal = False

    def __init__(self, params: TwinParams | None = None, *, twin: TwinSite | None = None) -> None:
        self.params = params or TwinParams()
        self.tolerance_m = self.params.tolerance_m
        self._twin_override = twin
        self.client: int | None = None
        self.world: World | None = None
        self.robots: dict[str, _Robot] = {}
        self.handovers: list[_HandoverRun] = []
        self.t = 0.0
        self.alerts: list[str] = []
        self.events: list[dict[str, Any]] = []
        self.samples: list[dict[str, Any]] = []
        self.keyboard_inputs: list[dict[str, Any]] = []
        self._contacts: list[ContactEvent] = []
        self._touching: set[tuple[str, str]] = set()
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        self._body_names: dict[int, str] = {}
        self._selected = 0
        self.physics_steps = 0
        self.wall_s = 0.0
        self.cpu_s = 0.0
        self._outcome: list[dict[str, Any]] = []

    # -- set-up ----------------------------------------------------------------------------------

    def reset(self, plan: Plan, site: SiteModel | None) -> dict[str, RobotState]:
        self.close()
        self.alerts, self.events, self.samples, self.keyboard_inputs = [], [], [], []
        self._contacts, self._touching = [], set()
        self.physics_steps, self.wall_s, self.cpu_s = 0, 0.0, 0.0
        self._outcome = []
        twin = self._twin_override
        if twin is None and site is not None:
            twin = getattr(site, "twin", None)
        frame = plan.frame
        if twin is None:
            twin = TwinSite(
                map_iri=plan.map.iri or "",
                shape=frame.shape,
                resolution=frame.resolution,
                origin=frame.origin,
                obstacles=np.zeros(frame.shape, dtype=np.bool_),
                terrain=np.full(frame.shape, -1, dtype=np.int64),
                surfaces=(),
            )
        if twin.shape != frame.shape or not math.isclose(twin.resolution, frame.resolution):
            raise SimulationError(
                f"the plan's frame {frame.shape} at {frame.resolution} m is not the site map's "
                f"{twin.shape} at {twin.resolution} m"
            )
        prm = self.params
        try:
            self.client = p.connect(p.GUI if prm.gui else p.DIRECT)
        except p.error as exc:
            raise SimulationError(f"cannot start pybullet: {exc}") from exc
        c = self.client
        p.setTimeStep(1.0 / prm.physics_hz, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=prm.solver_iterations, physicsClientId=c)
        if prm.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 0, physicsClientId=c)
        self.world = build_world(c, twin, gui=prm.gui)
        for body in self.world.obstacle_bodies:
            self._body_names[body] = "obstacle"
        self._tmp = tempfile.TemporaryDirectory(prefix="intero-twin-")
        for tp in plan.robots:
            self._add_robot(tp, frame, twin, Path(self._tmp.name))
        for spec in twin.handovers:
            self._add_handover(spec, plan, frame, twin)
        if prm.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 1, physicsClientId=c)
            first = next(iter(self.robots.values()), None)
            if first is not None:
                st = first.body.state()
                p.resetDebugVisualizerCamera(8.0, -60, -45, (st.x, st.y, 0), physicsClientId=c)
        # let the bodies settle on the floor before the clock starts
        for _ in range(int(0.25 * prm.physics_hz)):
            for r in self.robots.values():
                r.body.apply_drive(self.world.floor)
            p.stepSimulation(physicsClientId=c)
        self.t = 0.0
        return {rid: self._state(r) for rid, r in self.robots.items()}

    def _add_robot(self, tp: TimedPath, frame: GridFrame, twin: TwinSite, urdf_dir: Path) -> None:
        assert self.client is not None
        geometry = PathGeometry.from_cells(
            tp.cells, frame, reversal_angle_deg=self.params.reversal_angle_deg
        )
        entries = geometry.entry_vertex
        waits = {entries[j] for j in range(1, len(entries)) if entries[j] == entries[j - 1]}
        waits |= {i for i, v in enumerate(geometry.vertices) if any(w.cell == v for w in tp.waits)}
        tracker = PurePursuit(
            geometry.xy,
            geometry.s,
            geometry.edge_direction,
            params=self.params.tracker,
            rests=[float(geometry.s[i]) for i in sorted(waits)],
        )
        x, y = float(geometry.xy[0, 0]), float(geometry.xy[0, 1])
        yaw = float(geometry.heading(np.zeros(1))[0])
        prm = tp.params
        mass = self.params.robot_mass.get(tp.robot)
        if mass is None:
            mass = min(max(twin.payloads.get(tp.robot, 100.0), 30.0), 300.0)
        body = DiffDriveRobot(
            self.client,
            name=tp.robot,
            footprint_radius=max(prm.footprint_radius, 0.15),
            wheel_base=prm.wheel_base,
            wheel_radius=prm.wheel_radius,
            max_speed=prm.max_speed,
            x=x,
            y=y,
            yaw=yaw,
            urdf_dir=urdf_dir,
            drive=DriveParams(mass_kg=mass),
        )
        self._body_names[body.body] = tp.robot
        self.robots[tp.robot] = _Robot(tp.robot, body, tracker, geometry)

    def _handover_poses(
        self, plan: Plan, spec: HandoverSpec, frame: GridFrame
    ) -> tuple[_DeckPose | None, _DeckPose] | None:
        """The planned hand-over poses of the delivering robot (``None``: not in the plan) and
        of the recipient (``None`` overall when the recipient is not in the plan)."""
        ids = plan.ids
        if spec.recipient not in ids:
            return None
        rec = self._planned_pose(plan.robot(spec.recipient), spec.task, frame)
        deliverer = None
        if spec.deliverer is not None and spec.deliverer in ids:
            deliverer = self._planned_pose(plan.robot(spec.deliverer), spec.deliver, frame)
        rec = rec or deliverer
        if rec is None:
            return None
        return deliverer, rec

    def _planned_pose(
        self, path: TimedPath, task: str | None, frame: GridFrame
    ) -> _DeckPose | None:
        """Where and how ``path``'s robot stands for ``task`` (its heading as it drove in)."""
        cell = _rest_cell(path, task)
        if cell is None:
            return None
        g = self.robots[path.robot].geometry
        k = next((i for i, v in enumerate(g.vertices) if tuple(v) == cell), 0)
        heading = float(g.edge_heading[max(k - 1, 0)]) if len(g.edge_heading) else 0.0
        c = frame.center(cell)
        return _DeckPose(path.robot, cell, c.x, c.y, heading, path.params.footprint_radius)

    @staticmethod
    def _planned_window(plan: Plan, spec: HandoverSpec) -> tuple[float, float]:
        """The recipient's planned arrival at the hand-over and the planned end of it."""
        if spec.recipient in plan.ids:
            for w in plan.robot(spec.recipient).waits:
                if w.task == spec.task:
                    return (w.start, w.end)
        return (0.0, 0.0)

    def _add_handover(
        self, spec: HandoverSpec, plan: Plan, frame: GridFrame, twin: TwinSite
    ) -> None:
        assert self.client is not None
        c = self.client
        poses = self._handover_poses(plan, spec, frame)
        if poses is None:
            logger.info("hand-over %s: its robots are not in the plan", spec.task)
            return
        giver, taker = poses
        arm_spec = twin.arm(spec.arm)
        if arm_spec is None or arm_spec.cell is None:
            raise SimulationError(
                f"hand-over {spec.task}: the store gives arm {spec.arm} no cell to stand on"
            )
        reach, payload = arm_spec.reach, arm_spec.payload
        centre = frame.center(arm_spec.cell)
        base = (centre.x, centre.y)
        rec = self.robots[spec.recipient].body
        carrier = self.robots.get(spec.deliverer or "")
        edge = min(self.params.material_edge, 0.9 * min(rec.deck_size))
        if carrier is not None:
            edge = min(edge, 0.9 * min(carrier.body.deck_size))

        def material_at(
            who: _DeckPose, deck: tuple[float, float], pose: tuple[float, float, float]
        ) -> tuple[float, float]:
            """Where the material's centre is on ``who``'s deck with the robot at ``pose``,
            checked at its planned hand-over pose."""
            planned = (who.x, who.y, who.heading)
            offset = _deck_offset(base, reach, planned, who.footprint, deck, edge)
            far = math.dist(base, (who.x, who.y)) - who.footprint
            if offset is None:
                raise OutOfReachError(
                    f"robot {who.robot} stands at {list(who.cell)} with its deck {far:.2f} m "
                    f"from arm {spec.arm}, beyond the arm's {reach:g} m reach (plan again with "
                    "the store's arms)",
                    source=f"hand-over {spec.task}",
                )
            if grip_point(base, _on_robot(planned, offset), edge, reach) is None:
                raise OutOfReachError(
                    f"arm {spec.arm} reaches robot {who.robot}'s deck at {list(who.cell)} only "
                    f"{reach - far:.2f} m deep, too little for the {edge:.2f} m material inside "
                    "the deck's rim",
                    source=f"hand-over {spec.task}",
                )
            return _on_robot(pose, offset)

        place = material_at(taker, rec.deck_size, (taker.x, taker.y, taker.heading))
        yaw = math.atan2(place[1] - base[1], place[0] - base[0])
        arm = PandaArm(
            c,
            x=base[0],
            y=base[1],
            yaw=yaw,
            params=ArmParams(
                pedestal_height=self.params.arm.pedestal_height,
                ee_speed=self.params.arm.ee_speed,
                joint_force=self.params.arm.joint_force,
                hover=self.params.arm.hover,
                tolerance=self.params.arm.tolerance,
                payload_kg=payload,
                reach=reach,
            ),
        )
        self._body_names[arm.body] = f"arm:{spec.arm}"
        self._body_names[arm.pedestal] = f"arm:{spec.arm}"
        material = twin.material(spec.material)
        mass = material.mass if material is not None else 5.0
        if carrier is not None and giver is not None:
            # loaded where the arm will reach it when the robot stands for the hand-over
            st = carrier.body.state()
            start = (st.x, st.y, st.yaw)
            x, y = material_at(giver, carrier.body.deck_size, start)
            z, yaw0 = carrier.body.deck_height, st.yaw
        else:  # no delivering robot in the plan: the material waits on the floor within reach
            floor = reach_point(base, (taker.x, taker.y), math.inf, reach - edge / 2)
            assert floor is not None  # an infinite footprint is always reached
            x, y, z, yaw0 = floor[0], floor[1], 0.0, yaw
        cube = material_body(c, x=x, y=y, z=z + 0.002, edge=edge, mass=mass, yaw=yaw0)
        self._body_names[cube] = "material"
        if mass > payload:
            self.alerts.append(
                f"material {spec.material} weighs {mass:g} kg, more than arm {spec.arm}'s "
                f"{payload:g} kg payload: the twin carries it with its mass capped"
            )
        rec_z = rec.deck_height
        rec_fp = taker.footprint

        def deck_point(seen: tuple[float, float, float]) -> tuple[float, float] | None:
            """Where the material goes on the recipient standing still as it stands now."""
            st = self.robots[spec.recipient].body.state()
            pose = (seen[0], seen[1], st.yaw)
            offset = _deck_offset(base, reach, pose, rec_fp, rec.deck_size, edge)
            return None if offset is None else _on_robot(pose, offset)

        def still(rid: str | None) -> tuple[float, float, float] | None:
            r = self.robots.get(rid or "")
            if r is None:
                return None
            st = r.body.state()
            if r.command > 1e-3 or abs(st.v) > 0.03 or abs(st.w) > 0.05:
                return None
            return (st.x, st.y, r.body.deck_height)

        def deliverer_still() -> tuple[float, float, float] | None:
            if carrier is None:
                return (x, y, 0.0)
            return still(spec.deliverer)

        handover = Handover(
            arm,
            material=cube,
            mass=mass,
            edge=edge,
            deliverer_still=deliverer_still,
            recipient_still=lambda: still(spec.recipient),
            placement=(place[0], place[1], rec_z),
            synchronised=self.params.synchronised,
            planned=self._planned_window(plan, spec),
            lead_s=self.params.unsynchronised_lead_s,
            placement_clear=lambda: self._clear_of(spec.deliverer, (taker.x, taker.y), 0.6),
            deck_point=deck_point,
        )
        self.handovers.append(
            _HandoverRun(spec, arm, cube, mass, edge, handover, spec.recipient, spec.deliverer)
        )

    def _clear_of(self, rid: str | None, point: tuple[float, float], radius: float) -> bool:
        r = self.robots.get(rid or "")
        if r is None:
            return True
        st = r.body.state()
        return math.hypot(st.x - point[0], st.y - point[1]) > radius

    # -- stepping --------------------------------------------------------------------------------

    def step(self, commands: Mapping[str, RobotCommand], dt: float) -> dict[str, RobotState]:
        if self.client is None or self.world is None:
            raise SimulationError("step() before reset()")
        wall0 = time.perf_counter()
        cpu0 = time.process_time()
        c = self.client
        prm = self.params
        h = 1.0 / prm.physics_hz
        n = max(1, round(dt / h))
        ctrl_every = max(1, round(prm.physics_hz / prm.control_hz))
        contact_every = max(1, round(prm.physics_hz / prm.contact_hz))
        for rid, r in self.robots.items():
            cmd = commands.get(rid)
            r.command = max(0.0, cmd.v if cmd is not None else 0.0)
        if prm.gui:
            self._keyboard()
        floor = self.world.floor
        for k in range(n):
            if k % ctrl_every == 0:
                for r in self.robots.values():
                    self._control(r)
                for hr in self.handovers:
                    hr.handover.step(self.t, ctrl_every * h)
            for r in self.robots.values():
                r.body.apply_drive(floor)
            p.stepSimulation(physicsClientId=c)
            self.physics_steps += 1
            self.t += h
            if k % contact_every == contact_every - 1:
                self._sample_contacts()
        out = {rid: self._state(r) for rid, r in self.robots.items()}
        self._record()
        self.wall_s += time.perf_counter() - wall0
        self.cpu_s += time.process_time() - cpu0
        if prm.gui and prm.realtime:
            time.sleep(max(0.0, n * h - (time.perf_counter() - wall0)))
        return out

    def _control(self, r: _Robot) -> None:
        assert self.world is not None
        st = r.body.state()
        surface = self.world.surface_at(st.x, st.y)
        r.body.set_surface(surface.lateral_friction, surface.rolling_resistance)
        speed = r.command
        if r.increment:
            from sim.shared_control import SharedControlParams, blend

            speed = float(blend(speed, r.increment, SharedControlParams(), v_max=r.body.max_speed))
        v, w = r.tracker.control(st.x, st.y, st.yaw, speed)
        r.body.command(v, w)

    def _state(self, r: _Robot) -> RobotState:
        st = r.body.state()
        s = r.tracker.update(st.x, st.y)
        r.v, r.w = st.v, st.w
        return RobotState(Pose(st.x, st.y, st.yaw), s, st.v, st.w)

    def _carrier_of(self, cube: int) -> str | None:
        """The robot the material rests on, if any."""
        assert self.client is not None
        for pt in p.getContactPoints(bodyA=cube, physicsClientId=self.client):
            name = self._body_names.get(pt[2])
            if name in self.robots and pt[7][2] > 0.5:  # the normal on the robot points up
                return name
        return None

    def _sample_contacts(self) -> None:
        assert self.client is not None and self.world is not None
        c = self.client
        held = {hr.material: hr.spec.arm for hr in self.handovers if hr.arm.held is not None}
        # standing by order (a pick or a placement on its deck), not merely stopped: a robot that
        # is told to drive but held up by a material in the arm's hand is colliding with it
        still = {rid for rid, r in self.robots.items() if r.command <= 1e-3}
        touching: set[tuple[str, str]] = set()
        depth: dict[tuple[str, str], float] = {}
        for rid, r in self.robots.items():
            for pt in p.getContactPoints(bodyA=r.body.body, physicsClientId=c):
                other = pt[2]
                if other == self.world.floor:
                    continue
                name = self._body_names.get(other, "unknown")
                if name == "material":
                    if abs(pt[7][2]) > 0.5:
                        continue  # resting on this robot's deck (or being lifted off it)
                    if other in held:
                        if rid in still:
                            continue  # lifted off or set down on a standing robot's deck
                        name = f"arm:{held[other]}"
                    elif self._carrier_of(other) == rid:
                        continue  # sliding against the rim of the deck it rests on
                if name == rid:
                    continue
                key = (rid, name) if name not in self.robots else tuple(sorted((rid, name)))
                pair = (key[0], key[1])
                touching.add(pair)
                depth[pair] = max(depth.get(pair, 0.0), -float(pt[8]))
        for pair in sorted(touching):
            self._contacts.append(ContactEvent(self.t, pair[0], pair[1], max(depth[pair], 0.0)))
            if pair not in self._touching:
                logger.info("contact at %.2f s: %s - %s", self.t, *pair)
                self.events.append(
                    {"t": round(self.t, 3), "event": "contact", "a": pair[0], "b": pair[1]}
                )
        self._touching = touching

    def _record(self) -> None:
        assert self.client is not None
        c = self.client
        sample: dict[str, Any] = {"t": round(self.t, 4), "robots": {}, "arms": {}, "materials": {}}
        for rid, r in self.robots.items():
            st = r.body.state()
            sample["robots"][rid] = {
                "x": st.x,
                "y": st.y,
                "yaw": st.yaw,
                "v": st.v,
                "w": st.w,
                "tilt": st.tilt,
                "wheels": list(r.body.wheel_positions()),
                "command": r.command,
                "surface": self.world.surface_at(st.x, st.y).label if self.world else "",
            }
        for hr in self.handovers:
            sample["arms"][hr.spec.arm] = {
                "joints": hr.arm.joint_positions(),
                "phase": hr.handover.phase,
            }
            pos, _ = p.getBasePositionAndOrientation(hr.material, physicsClientId=c)
            sample["materials"][hr.spec.material] = list(pos)
            for name, t in hr.handover.events:
                if not any(
                    e.get("event") == name and e.get("task") == hr.spec.task for e in self.events
                ):
                    self.events.append({"t": round(t, 3), "event": name, "task": hr.spec.task})
        self.samples.append(sample)

    def _keyboard(self) -> None:
        """Arrow keys: up/down change the selected robot's increment; left/right select."""
        assert self.client is not None
        keys = p.getKeyboardEvents(physicsClientId=self.client)
        ids = list(self.robots)
        if not ids:
            return
        pressed = p.KEY_WAS_TRIGGERED
        if keys.get(p.B3G_RIGHT_ARROW, 0) & pressed:
            self._selected = (self._selected + 1) % len(ids)
        if keys.get(p.B3G_LEFT_ARROW, 0) & pressed:
            self._selected = (self._selected - 1) % len(ids)
        r = self.robots[ids[self._selected % len(ids)]]
        change = 0.0
        if keys.get(p.B3G_UP_ARROW, 0) & pressed:
            change += self.params.keyboard_step
        if keys.get(p.B3G_DOWN_ARROW, 0) & pressed:
            change -= self.params.keyboard_step
        if keys.get(ord(" "), 0) & pressed:
            change = -r.increment
        if change:
            r.increment += change
            self.keyboard_inputs.append(
                {"t": round(self.t, 3), "robot": r.id, "increment": round(r.increment, 3)}
            )

    # -- observations ----------------------------------------------------------------------------

    def task_done(self, task: str) -> bool | None:
        for hr in self.handovers:
            h = hr.handover
            if task == hr.spec.deliver:
                return h.picked
            if task == hr.spec.task:
                # the arm's part is over once it has let go and moved clear (whether the material
                # landed on the recipient is the run's success, see ``material_on``)
                return h.placed
            if task == hr.spec.transport:
                r = self.robots.get(hr.recipient)
                if r is None:
                    return None
                arrived = r.tracker.s >= r.tracker.length - self.tolerance_m
                return arrived and h.placed and self._carrier_of(hr.material) == hr.recipient
        return None

    def contacts(self) -> list[ContactEvent]:
        out, self._contacts = self._contacts, []
        return out

    def material_on(self, task: str) -> str | None:
        """The robot carrying the material of hand-over ``task`` now (None: none)."""
        for hr in self.handovers:
            if hr.spec.task == task:
                return self._carrier_of(hr.material)
        return None

    @property
    def real_time_factor(self) -> float:
        return self.t / self.wall_s if self.wall_s > 0 else math.inf

    def outcome(self) -> list[dict[str, Any]]:
        """Per hand-over: whether the arm picked and placed the material, who carries it now and
        whether it left with the recipient (the recipient reached the end of its path with it)."""
        if self.client is None:
            return self._outcome
        out = []
        for hr in self.handovers:
            carrier = self._carrier_of(hr.material)
            rec = self.robots.get(hr.recipient)
            arrived = rec is not None and rec.tracker.s >= rec.tracker.length - self.tolerance_m
            pos, _ = p.getBasePositionAndOrientation(hr.material, physicsClientId=self.client)
            out.append(
                {
                    "task": hr.spec.task,
                    "arm": hr.spec.arm,
                    "material": hr.spec.material,
                    "mass_kg": hr.mass,
                    "picked": hr.handover.picked,
                    "placed": hr.handover.placed,
                    "carrier": carrier,
                    "recipient": hr.recipient,
                    "recipient_arrived": arrived,
                    "delivered": bool(hr.handover.placed and carrier == hr.recipient and arrived),
                    "material_xyz": [round(float(v), 3) for v in pos],
                }
            )
        return out

    def close(self) -> None:
        if self.client is not None:
            self._outcome = self.outcome()
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                logger.debug("pybullet client %s was already gone", self.client)
        self.client = None
        self.world = None
        self.robots = {}
        self.handovers = []
        self._body_names = {}
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None
