"""Site planning: the request (robots, options), the site problem compiled from the store, and
the planned result (per-robot timed cells and waits, turned into the plan document)."""

from __future__ import annotations

__all__ = [
    "PlanOptions",
    "RobotPlan",
    "RobotPlanSet",
    "RobotSpec",
    "SiteProblem",
    "load_arm_reach",
    "load_site_problem",
]

import datetime as dt
import itertools
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
import numpy.typing as npt

from kg.grid import Cell as GridCell
from kg.grid import GridFrame
from kg.hypergraph import TaskSpace
from kg.store import Store
from kg.terms import Literal as RdfLiteral
from kg.trajectory import RobotParams
from ontology.errors import InputError
from planner.plan import KnowledgeState, MapRef, Plan, TimedPath, Wait

if TYPE_CHECKING:
    from kg.compile import CompiledLayers

logger = logging.getLogger(__name__)

Cell = tuple[int, int]
BoolGrid = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class RobotSpec:
    """One robot of a request (``robots.json``): a goal cell or a task IRI."""

    id: str
    start: Cell
    goal: Cell | None = None
    task: str | None = None
    speed: float = 1.0
    radius_m: float = 0.0
    acceleration: float | None = None  # m/s^2; None: speed changes take no time


@dataclass(frozen=True)
class PlanOptions:
    """Tunable parameters of site planning."""

    service_s: float = 2.0  # dwell at the goal of a deliver / pick / place task
    handover_s: float = 10.0  # an arm's hand-over
    connectivity: int = 8
    time_limit: float = 30.0
    ticks_per_cell: int = 2  # the fastest robot crosses a cell in this many ticks
    max_orders: int = 24
    seed: int = 0  # draws the priority orders tried beyond the first (more than 7 robots)
    # "sipp": continuous-time safe intervals (the default); "ticks": the space-time grid of
    # planner.spacetime, kept for comparison (bench/mapf.py) and the tick-based tests
    search: Literal["sipp", "ticks"] = "sipp"
    # SIPP only: extra clearance kept between robots (not from arms or walls), so that a robot
    # lagging its plan (physics, a supervisor slowing it) does not run into the next one; with 0
    # robots may pass at exactly their footprints' sum, and the harbour twin deadlocked on it
    robot_margin_m: float = 0.2


@dataclass
class RobotPlan:
    id: str
    cells: list[Cell]
    times_s: list[float]
    waits: list[Wait]
    arrival_s: float
    ticks: list[Cell]  # the cell at every tick from 0 to arrival
    radius_cells: float
    task_windows: dict[str, tuple[float, float]] = field(default_factory=dict)

    def length_m(self, resolution: float) -> float:
        """The length of the path through the cell centres (m)."""
        return resolution * sum(
            math.dist(a, b) for a, b in itertools.pairwise(self.cells) if a != b
        )

    def timed_path(self, params: RobotParams, resolution: float) -> TimedPath:
        """This robot's part of the plan document."""
        return TimedPath(
            robot=self.id,
            params=params,
            cells=tuple(GridCell(*c) for c in self.cells),
            # nanoseconds: continuous-time plans meet their separations exactly (tangent passes)
            times=tuple(round(t, 9) for t in self.times_s),
            waits=tuple(self.waits),
            arrival=round(self.arrival_s, 9),
            length_m=round(self.length_m(resolution), 4),
        )


@dataclass
class RobotPlanSet:
    robots: list[RobotPlan]
    tick_s: float
    order: list[str]
    seconds: float
    task_times: dict[str, tuple[float, float]] = field(default_factory=dict)
    static: list[tuple[str, Cell, float]] = field(default_factory=list)  # arms: id, cell, radius

    @property
    def makespan(self) -> float:
        return max((r.arrival_s for r in self.robots), default=0.0)

    @property
    def sum_of_costs(self) -> float:
        return float(sum(r.arrival_s for r in self.robots))

    def plan(self, robot_id: str) -> RobotPlan:
        return next(r for r in self.robots if r.id == robot_id)

    def to_plan(
        self,
        *,
        frame: GridFrame,
        map_ref: MapRef,
        params: Mapping[str, RobotParams],
        knowledge: KnowledgeState | None = None,
    ) -> Plan:
        """The plan document; ``params`` gives every robot's kinematic limits."""
        return Plan(
            map=map_ref,
            frame=frame,
            knowledge=knowledge or KnowledgeState(),
            robots=tuple(r.timed_path(params[r.id], frame.resolution) for r in self.robots),
            makespan=round(self.makespan, 9),
            sum_of_costs=round(self.sum_of_costs, 9),
        )


@dataclass(frozen=True)
class SiteProblem:
    """What the store says a site is, compiled for planning."""

    passable: BoolGrid
    resolution: float
    speed_limit: npt.NDArray[np.float64]
    task_space: TaskSpace
    map_iri: str
    arm_reach: Mapping[str, float] = field(default_factory=dict)  # arm IRI -> intero:reach (m)


@cache
def _arm_reach_query() -> str:
    return (Path(__file__).parent / "queries" / "arm_reach.rq").read_text(encoding="utf-8")


def load_arm_reach(store: Store) -> dict[str, float]:
    """``intero:reach`` (m) of every arm in the store, by the arm's IRI.

    Raises
    ------
    InputError
        When an arm's reach is not a positive number (names the arm).
    StoreError
        When the store cannot be queried.
    """
    out: dict[str, float] = {}
    for row in store.select(_arm_reach_query()).rows:
        arm, term = str(row["arm"]), row["reach"]
        value = term.to_python() if isinstance(term, RdfLiteral) else None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise InputError(
                f"intero:reach of arm {arm} is not a positive number: {term}", source=arm
            )
        out.setdefault(arm, float(value))
    return out


def load_site_problem(
    store: Store,
    site: str,
    *,
    now: dt.datetime | None = None,
    layers: CompiledLayers | None = None,
) -> SiteProblem:
    """Compile the site's map layers (blocked cells, speed limits) and its task space, with the
    facts current at ``now`` (default: the current UTC time); ``layers`` are the site's already
    compiled ones (:func:`kg.compile.compile_site`), when the caller has them.

    Raises
    ------
    StoreError
        When the store holds no usable grid map for ``site`` or malformed data.
    """
    from kg.compile import compile_site
    from kg.hypergraph import load_task_space

    if layers is None:
        layers = compile_site(store, site, now=now)
    space = load_task_space(store, site=site, regions=layers.regions, now=now)
    return SiteProblem(
        passable=~layers.blocked,
        resolution=layers.resolution,
        speed_limit=layers.speed_limit,
        task_space=space,
        map_iri=layers.map_iri,
        arm_reach=load_arm_reach(store),
    )
