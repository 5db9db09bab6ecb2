"""The contract every execution backend keeps (:class:`sim.backend.Backend`).

A new backend joins by one entry in ``BACKENDS``, e.g. the pybullet twin's
``pytest.param(PybulletBackend, id="pybullet", marks=pytest.mark.sim)``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pytest

from kg.geometry import PathGeometry
from kg.grid import GridFrame
from kg.trajectory import RobotParams
from planner.plan import Plan
from sim.backend import Backend, RobotCommand, RobotState
from sim.kinematic import KinematicBackend
from sim.pybullet.backend import PybulletBackend
from tests.sim.plandoc import plan_of

BACKENDS: list[object] = [
    pytest.param(KinematicBackend, id="kinematic"),
    pytest.param(PybulletBackend, id="pybullet", marks=pytest.mark.sim),
]

FRAME = GridFrame(rows=8, cols=8, resolution=0.5, origin=(1.0, -2.0))
DT = 0.1


def _plan() -> Plan:
    # a drives east along row 1, then turns south; b drives north along column 6
    a = [[1, c] for c in range(5)] + [[r, 4] for r in range(2, 7)]
    b = [[r, 6] for r in range(7, 1, -1)]
    doc = {
        "robots": [
            {"id": "a", "path": a, "times": [0.5 * i for i in range(len(a))]},
            {"id": "b", "path": b, "times": [0.5 * i for i in range(len(b))]},
        ]
    }
    robots = {rid: RobotParams(rid, max_speed=1.0, footprint_radius=0.2) for rid in ("a", "b")}
    return plan_of(doc, robots=robots, frame=FRAME)


PLAN = _plan()
GEOMETRY = {r.robot: PathGeometry.from_cells(r.cells, FRAME) for r in PLAN.robots}


@pytest.fixture(params=BACKENDS)
def backend(request: pytest.FixtureRequest) -> Iterator[Backend]:
    make: Callable[[], Backend] = request.param
    b = make()
    yield b
    b.close()


def _tol(backend: Backend) -> float:
    return backend.tolerance_m + 1e-9


def _on_path(backend: Backend, rid: str, state: RobotState) -> None:
    """The pose is where the path is at the state's progress (within the backend's tolerance)."""
    (xy,) = GEOMETRY[rid].position(np.array([state.s]))
    assert np.hypot(state.pose.x - xy[0], state.pose.y - xy[1]) <= _tol(backend) + 1e-6


def test_reset_puts_every_robot_at_its_start(backend: Backend) -> None:
    states = backend.reset(PLAN, None)
    assert set(states) == {"a", "b"}
    for r in PLAN.robots:
        st = states[r.robot]
        start = FRAME.center(r.cells[0])
        assert st.s == pytest.approx(0.0, abs=_tol(backend))
        # a physics backend measures where the robot settled: within its tolerance
        assert (st.pose.x, st.pose.y) == pytest.approx((start.x, start.y), abs=_tol(backend))
        assert st.v == pytest.approx(0.0, abs=1e-9 + 0.01 * _tol(backend))
    # a second reset starts over
    backend.step({"a": RobotCommand(1.0)}, DT)
    assert backend.reset(PLAN, None)["a"].s == pytest.approx(0.0, abs=_tol(backend))


def test_step_moves_along_the_path_by_v_dt_and_never_back(backend: Backend) -> None:
    backend.reset(PLAN, None)
    s = {"a": 0.0, "b": 0.0}
    speeds = [0.5, 1.0, 1.0, 0.0, 0.3, 0.8, 0.0, 1.0] * 6
    for v in speeds:
        states = backend.step({"a": RobotCommand(v), "b": RobotCommand(0.5 * v)}, DT)
        assert set(states) == {"a", "b"}
        for rid, commanded in (("a", v), ("b", 0.5 * v)):
            st = states[rid]
            assert st.s >= s[rid] - 1e-12, "progress along the path never decreases"
            assert st.s - s[rid] == pytest.approx(commanded * DT, abs=_tol(backend))
            _on_path(backend, rid, st)
            s[rid] = st.s
    # 6 * 4.6 * 0.1 = 2.76 m: a is past its corner at s = 2.0 m, on the way south
    assert s["a"] == pytest.approx(sum(speeds) * DT, abs=len(speeds) * _tol(backend))
    assert s["a"] > 2.0


def test_no_command_means_standing(backend: Backend) -> None:
    backend.reset(PLAN, None)
    moved = backend.step({"a": RobotCommand(1.0), "b": RobotCommand(1.0)}, DT)
    still = backend.step({"b": RobotCommand(1.0)}, DT)  # nothing for a
    assert still["a"].s == pytest.approx(moved["a"].s, abs=_tol(backend))
    assert (still["a"].pose.x, still["a"].pose.y) == pytest.approx(
        (moved["a"].pose.x, moved["a"].pose.y), abs=_tol(backend) + 1e-6
    )
    assert still["b"].s > moved["b"].s
    idle = backend.step({}, DT)
    assert idle["b"].s == pytest.approx(still["b"].s, abs=_tol(backend))


def test_tasks_contacts_and_close(backend: Backend) -> None:
    backend.reset(PLAN, None)
    backend.step({"a": RobotCommand(1.0)}, DT)
    done = backend.task_done("https://example.org/task/unknown")
    assert done is None or isinstance(done, bool)
    contacts = backend.contacts()
    assert isinstance(contacts, list)
    assert isinstance(backend.name, str) and backend.name
    assert backend.tolerance_m >= 0 and isinstance(backend.ideal, bool)
    backend.close()
    backend.close()  # idempotent (the fixture closes it a third time)
