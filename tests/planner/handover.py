"""Test helper: the example hand-over (the riverside site of ``examples/site`` and the two AMRs of
``examples/handover/robots.json``) as the planner's inputs, set up once for every test of it."""

from __future__ import annotations

from pathlib import Path

from kg import OxigraphStore
from planner.site import PlanOptions, RobotPlanSet, RobotSpec, SiteProblem, load_site_problem
from planner.tasks import plan_site_problem
from service.schemas import load_model
from service.schemas.robots import RobotsFile

REPO = Path(__file__).resolve().parents[2]
SITE_DIR = REPO / "examples" / "site"
ROBOTS = REPO / "examples" / "handover" / "robots.json"
S = "https://example.org/site/riverside#"
SITE = S + "riverside"


def handover_store() -> OxigraphStore:
    """A fresh in-memory store with the example site's data."""
    store = OxigraphStore()
    for f in sorted(SITE_DIR.glob("*.ttl")):
        store.load(f)
    return store


def read_robots(path: Path = ROBOTS, *, acceleration: float | None = None) -> list[RobotSpec]:
    """The robots file as the planner's specs (speed and radius as the file gives them)."""
    return [
        RobotSpec(
            id=r.id,
            start=r.start,
            goal=r.goal,
            task=r.task,
            speed=r.speed if r.speed is not None else 1.0,
            radius_m=r.radius_m if r.radius_m is not None else 0.0,
            acceleration=acceleration,
        )
        for r in load_model(RobotsFile, path).robots
    ]


def plan_handover(
    store: OxigraphStore,
    *,
    acceleration: float | None = None,
    options: PlanOptions | None = None,
) -> tuple[RobotPlanSet, SiteProblem]:
    """The example robots planned on what ``store`` now says of the site, and that site."""
    problem = load_site_problem(store, SITE)
    plan = plan_site_problem(problem, read_robots(acceleration=acceleration), options=options)
    return plan, problem
