"""Shared control: the pooling law on hand-computed cases, intensity, input files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kg.grid import Cell, GridFrame
from kg.trajectory import RobotParams
from ontology.errors import InputError
from planner.velocity import time_parametrise
from service.schemas import load_model, parse_model
from sim.shared_control import (
    HumanInput,
    HumanInputs,
    SharedController,
    SharedControlParams,
    blend,
    input_intensity,
)
from tests.sim.plandoc import timed

EQUAL = SharedControlParams()


def HI(robot: str, t: float, duration: float, increment: float) -> HumanInput:
    return HumanInput(robot=robot, t=t, duration=duration, increment=increment)


@pytest.mark.parametrize(
    ("v_robot", "increment", "params", "v_max", "expected"),
    [
        # (0.5 * 0.8 + 0.5 * (0.8 - 0.4)) / 1 = 0.6
        (0.8, -0.4, EQUAL, 1.0, 0.6),
        # weights 1:3 -> 0.8 + 3/4 * (-0.4) = 0.5
        (0.8, -0.4, SharedControlParams(robot_weight=1.0, human_weight=3.0), 1.0, 0.5),
        # human only: the increment is applied in full: 0.8 - 0.4
        (0.8, -0.4, SharedControlParams(robot_weight=0.0, human_weight=1.0), 1.0, 0.4),
        # robot only: the human is ignored
        (0.8, -0.4, SharedControlParams(robot_weight=1.0, human_weight=0.0), 1.0, 0.8),
        # gain 0.1 m/s per unit: 4 keyboard steps down = -0.4 m/s
        (0.8, -4.0, SharedControlParams(gain=0.1), 1.0, 0.6),
        # clipped at standstill (no reversing by a slow-down) ...
        (0.2, -1.0, EQUAL, 1.0, 0.0),
        # ... and at the robot's top speed
        (0.9, 0.6, EQUAL, 1.0, 1.0),
        # speed-up within the limit: 0.5 + 0.5 * 0.4
        (0.5, 0.4, EQUAL, 1.0, 0.7),
    ],
)
def test_blend_matches_the_documented_law(
    v_robot: float, increment: float, params: SharedControlParams, v_max: float, expected: float
) -> None:
    assert blend(v_robot, increment, params, v_max=v_max) == pytest.approx(expected)


def test_blend_works_on_arrays() -> None:
    out = blend(np.array([0.8, 0.2, 0.9]), np.array([-0.4, -1.0, 0.6]), EQUAL, v_max=1.0)
    np.testing.assert_allclose(out, [0.6, 0.0, 1.0])


def test_intensity_is_normalised() -> None:
    assert input_intensity(-0.4, EQUAL, v_max=0.8) == pytest.approx(0.5)
    assert input_intensity(2.0, EQUAL, v_max=0.8) == 1.0
    assert input_intensity(0.0, EQUAL, v_max=0.8) == 0.0
    sat = SharedControlParams(intensity_saturation=0.5)
    assert input_intensity(-0.25, sat, v_max=2.0) == pytest.approx(0.5)


@given(
    v=st.floats(0.0, 2.0),
    u=st.floats(-3.0, 3.0),
    w_r=st.floats(0.0, 5.0),
    w_h=st.floats(0.01, 5.0),
    v_max=st.floats(0.1, 2.0),
)
def test_blend_is_a_clipped_convex_combination(
    v: float, u: float, w_r: float, w_h: float, v_max: float
) -> None:
    params = SharedControlParams(robot_weight=w_r, human_weight=w_h)
    out = blend(v, u, params, v_max=v_max)
    assert 0.0 <= out <= v_max
    lo, hi = sorted((v, v + u))
    assert min(max(lo, 0.0), v_max) - 1e-9 <= out <= min(max(hi, 0.0), v_max) + 1e-9
    assert blend(v, 0.0, params, v_max=v_max) == pytest.approx(min(v, v_max))
    assert 0.0 <= input_intensity(u, params, v_max=v_max) <= 1.0


def test_controller_adds_overlapping_inputs_inside_their_windows() -> None:
    ctl = SharedController([HI("r", 1.0, 2.0, -0.2), HI("r", 2.0, 2.0, -0.2)], EQUAL, v_max=1.0)
    assert ctl(0.5, 0.8) == (0.8, 0.0, 0.0)
    assert ctl(1.5, 0.8).velocity == pytest.approx(0.7)
    c = ctl(2.5, 0.8)
    assert c.velocity == pytest.approx(0.6)
    assert c.increment == pytest.approx(-0.4)
    assert c.intensity == pytest.approx(0.4)
    assert ctl(4.0, 0.8).increment == 0.0  # windows are half-open


def test_executed_profile_follows_the_law_where_the_acceleration_limit_allows() -> None:
    robot = RobotParams("r", max_speed=1.0, max_acceleration=0.5)
    cells = tuple(Cell(0, c) for c in range(40))
    path = timed("r", cells, params=robot)
    frame = GridFrame(rows=1, cols=40, resolution=0.5)
    ctl = SharedController([HI("r", 4.0, 6.0, -0.6)], EQUAL, v_max=1.0)
    tr = time_parametrise(path, robot, frame, command=ctl)
    nominal = time_parametrise(path, robot, frame)
    assert tr.arrival_time > nominal.arrival_time
    window = (tr.t >= 4.0) & (tr.t < 10.0)
    law = blend(tr.v_planned, tr.increment, EQUAL, v_max=1.0)
    settled = window & (tr.t > 6.0)  # after the deceleration at 0.5 m/s^2
    np.testing.assert_allclose(tr.v[settled], law[settled], atol=1e-9)
    np.testing.assert_allclose(tr.v[settled], 0.7, atol=1e-9)  # 1.0 - 0.5 * 0.6
    assert np.all(tr.intensity[window] == pytest.approx(0.6))
    assert np.all(tr.intensity[~window] == 0.0)
    assert np.all(np.abs(np.diff(tr.v)) <= 0.5 * tr.dt + 1e-9)


def test_parse_human_inputs(tmp_path: Path) -> None:
    doc = {"inputs": [{"robot": "amr2", "t": 1, "duration": 2, "increment": -0.4, "text": "mud"}]}
    parsed = parse_model(HumanInputs, doc)
    parsed.check_robots(["amr1", "amr2"])
    (h,) = parsed.inputs
    assert h == HumanInput(robot="amr2", t=1.0, duration=2.0, increment=-0.4, text="mud")
    bad = [
        ({"inputs": [{"robot": "amr2", "t": 1, "duration": 2, "incr": -0.4}]}, r"inputs\[0\]"),
        ({"inputs": [{"robot": "amr2", "t": 1, "duration": 0, "increment": 1}]}, "duration"),
        (
            {"inputs": [{"robot": "amr2", "t": -1, "duration": 1, "increment": 1}]},
            r"inputs\[0\]\.t",
        ),
        ({"inputs": [{"robot": "amr2", "t": 1, "duration": 1, "increment": "x"}]}, "increment"),
        ({"nope": []}, "nope"),
    ]
    for obj, match in bad:
        with pytest.raises(InputError, match=match):
            parse_model(HumanInputs, obj, source="h.json")
    unknown = parse_model(
        HumanInputs, {"inputs": [{"robot": "amr9", "t": 1, "duration": 2, "increment": 1}]}
    )
    with pytest.raises(InputError, match=r"not in the plan") as where:
        unknown.check_robots(["amr1", "amr2"], source="h.json")
    assert "inputs[0].robot" in str(where.value)
    f = tmp_path / "h.json"
    f.write_text('{"inputs": [\n  {"robot": "amr2",}\n]}', encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_model(HumanInputs, f)
    assert info.value.line == 2 and str(f) in str(info.value)
    f.write_text(json.dumps(doc), encoding="utf-8")
    assert load_model(HumanInputs, f).inputs[0].text == "mud"


def test_params_are_validated() -> None:
    with pytest.raises(InputError):
        SharedControlParams(robot_weight=-1)
    with pytest.raises(InputError):
        SharedControlParams(robot_weight=0, human_weight=0)
    with pytest.raises(InputError):
        SharedControlParams(gain=0)
