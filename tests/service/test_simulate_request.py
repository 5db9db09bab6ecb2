"""The run request's flat knobs are the domain's run parameters, defaults included."""

from __future__ import annotations

import pytest

from planner.velocity import ProfileParams
from service.schemas.simulate import SimulateRequest
from sim.monitor.dissonance import DissonanceParams
from sim.run import ControlParams
from sim.shared_control import SharedControlParams
from tests.sim.plandoc import plan_of

PLAN = plan_of({"robots": [{"id": "amr1", "path": [[0, 0], [0, 1]], "times": [0.0, 1.0]}]})


def test_a_bare_request_runs_with_the_domain_defaults() -> None:
    assert SimulateRequest(plan=PLAN).control_params() == ControlParams()


def test_every_knob_reaches_its_domain_field() -> None:
    req = SimulateRequest(
        plan=PLAN,
        rate_hz=20.0,
        robot_weight=1.0,
        human_weight=3.0,
        gain=2.0,
        threshold_m=1.5,
        hysteresis_m=0.1,
        dissonance_threshold=0.2,
        min_event_s=0.7,
        monte_carlo=5,
        speed_sigma=0.3,
        seed=7,
    )
    assert req.control_params() == ControlParams(
        profile=ProfileParams(rate_hz=20.0),
        control=SharedControlParams(robot_weight=1.0, human_weight=3.0, gain=2.0),
        dissonance=DissonanceParams(threshold=0.2, min_duration_s=0.7),
        threshold_m=1.5,
        hysteresis_m=0.1,
        monte_carlo_samples=5,
        speed_sigma=0.3,
        seed=7,
    )


@pytest.mark.parametrize("field", ["rate_hz", "gain", "threshold_m"])
def test_non_positive_knobs_are_refused_by_name(field: str) -> None:
    with pytest.raises(ValueError, match=field):
        SimulateRequest.model_validate({"plan": PLAN, field: 0})
