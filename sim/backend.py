"""The protocol every execution backend implements (kinematic, pybullet twin).

The executive (:mod:`sim.executive`) steps a backend in lockstep at the sampling rate: for every
robot it decides the speed along the robot's planned path (the velocity profile, the supervisor's
input blended in, waits released on events), sends it as a :class:`RobotCommand`, and reads back
where the backend says the robot is (:class:`RobotState`). A backend owns how a commanded speed
becomes motion: :class:`sim.kinematic.KinematicBackend` moves the robot along its path exactly; the
pybullet twin tracks the path with wheels, friction and contacts.
"""

from __future__ import annotations

__all__ = ["Backend", "ContactEvent", "RobotCommand", "RobotState"]

from collections.abc import Mapping
from typing import TYPE_CHECKING, NamedTuple, Protocol

from kg.grid import Pose

if TYPE_CHECKING:
    from planner.plan import Plan
    from sim.site import SiteModel


class RobotCommand(NamedTuple):
    """What the executive asks of one robot for the next step."""

    v: float
    """Speed along the robot's planned path, m/s (>= 0; the path says where it drives backwards)."""


class RobotState(NamedTuple):
    """Where a backend says a robot is after a step."""

    pose: Pose
    s: float
    """Progress along the robot's planned path polyline (m): never decreasing."""
    v: float
    """Executed speed along the path (m/s, negative when reversing)."""
    w: float
    """Yaw rate (rad/s)."""


class ContactEvent(NamedTuple):
    """Two bodies touched (a physics backend's own observation): robot ids, or ``"arm:ID"``,
    ``"obstacle"``; ``t`` in s since the run's start, ``depth_m`` the penetration."""

    t: float
    a: str
    b: str
    depth_m: float


class Backend(Protocol):
    """An execution backend (see the module docstring)."""

    name: str
    tolerance_m: float
    """How close to a stop along the path counts as having reached it (0 for ideal tracking)."""
    ideal: bool
    """Whether poses are the path's own at ``s`` (no tracking error to record)."""

    def reset(self, plan: Plan, site: SiteModel | None) -> dict[str, RobotState]:
        """Place every robot of ``plan`` at its start; the states at ``t = 0``.

        Raises
        ------
        SimulationError
            When the world cannot be built from ``site`` or the plan does not fit it.
        """
        ...

    def step(self, commands: Mapping[str, RobotCommand], dt: float) -> dict[str, RobotState]:
        """Advance the world by ``dt`` seconds with ``commands`` (a robot without one stands)."""
        ...

    def task_done(self, task: str) -> bool | None:
        """Whether the backend has seen ``task`` (IRI) completed; ``None`` when it does not model
        the task (the executive then keeps the plan's timing for it)."""
        ...

    def contacts(self) -> list[ContactEvent]:
        """Contacts since the last call (empty for backends without contact physics)."""
        ...

    def close(self) -> None:
        """Release the backend's resources (a physics client, windows)."""
        ...
