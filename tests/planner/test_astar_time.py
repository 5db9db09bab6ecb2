"""The time objective: speed limits shape routes, and the explanation says by how many seconds."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg import OxigraphStore
from kg.compile import compile_site
from kg.gridmap import load_site_map
from planner.astar import GridSearch
from planner.knowledge import plan_path, time_multipliers, traversal_times
from service.cli import main

B = "https://example.org/timetest#"
SITE = B + "site"
START, GOAL = (7, 2), (7, 27)

# A 15 x 30 site at 1 m cells: two material stacks leave a one-row pathway between them (row 7)
# limited to 0.3 m/s; going round the north stack (rows 0-1) is longer but free of limits.
SITE_TTL = f"""
@prefix intero: <https://w3id.org/intero/ns#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix s: <{B}> .
s:map a intero:GridMap ; intero:rows 15 ; intero:cols 30 ; intero:resolution 1.0e0 .
s:site a intero:Site ; intero:hasGridMap s:map .
s:north a intero:MaterialStack ; rdfs:label "north stack" ; intero:hasRegion s:northR .
s:northR a intero:CellRegion ; intero:onMap s:map ; intero:rowMin 2 ; intero:rowMax 6 ;
    intero:colMin 5 ; intero:colMax 24 .
s:south a intero:MaterialStack ; rdfs:label "south stack" ; intero:hasRegion s:southR .
s:southR a intero:CellRegion ; intero:onMap s:map ; intero:rowMin 8 ; intero:rowMax 14 ;
    intero:colMin 5 ; intero:colMax 24 .
s:shortcut a intero:Pathway ; rdfs:label "short cut" ; intero:speedLimit 0.3e0 ;
    intero:hasRegion s:shortcutR .
s:shortcutR a intero:CellRegion ; intero:onMap s:map ; intero:rowMin 7 ; intero:rowMax 7 ;
    intero:colMin 5 ; intero:colMax 24 .
"""


@pytest.fixture
def store() -> OxigraphStore:
    st_ = OxigraphStore()
    st_.load(SITE_TTL, format="turtle")
    return st_


def _plan(store: OxigraphStore, **kw):  # type: ignore[no-untyped-def]
    gm = load_site_map(store, SITE)
    layers = compile_site(store, SITE)
    return plan_path(gm, START, GOAL, layers=layers, store=store, **kw), layers


def test_time_takes_the_fast_detour_and_says_how_many_seconds_the_limit_cost(
    store: OxigraphStore,
) -> None:
    by_distance, _ = _plan(store, objective="distance", max_speed=1.0)
    by_time, _ = _plan(store, max_speed=1.0)  # time: the default with a known speed
    assert by_distance.objective == "distance" and by_time.objective == "time"
    on_shortcut = by_distance.result.path[:, 0] == 7
    assert on_shortcut.sum() >= 20, "by distance the route takes the slow short cut"
    assert (by_time.result.path[:, 0] <= 1).any(), "by time it goes round the north stack"
    assert not (by_time.result.path[:, 0] == 7)[3:-3].any()
    # 20 cells at 0.3 m/s cost more than the detour's extra metres at 1 m/s
    assert by_time.result.length() > by_distance.result.length()
    assert by_time.duration_s is not None and by_distance.duration_s is not None
    assert by_time.duration_s < by_distance.duration_s
    # with unit multipliers the time objective's cost is the driving time
    assert by_time.cost == pytest.approx(by_time.duration_s)
    assert by_time.duration_s == pytest.approx(by_time.result.length(), rel=1e-9)  # all at 1 m/s

    cited = {e.iri: e for e in by_time.explanation}
    item = cited[B + "shortcut"]
    assert item.role == "changed_route" and item.object == "0.3"
    assert item.baseline_cells == 20 and item.route_cells == 0
    # without the limit the robot would take the short cut at 1 m/s: the route is 25 m long
    direct = by_distance.result.length()
    assert item.seconds_cost == pytest.approx(by_time.duration_s - direct, rel=1e-9)
    # going round saves (driving the short cut under the limit) - (the detour)
    assert item.seconds_saved == pytest.approx(by_distance.duration_s - by_time.duration_s)
    assert item.seconds_saved is not None and item.seconds_saved > 30
    assert item.note is not None and "0.3 m/s" in item.note and "short cut" in item.note
    assert f"{item.seconds_saved:.1f} s" in item.note

    doc = by_time.to_json()
    assert doc["objective"] == "time" and doc["duration_s"] == pytest.approx(by_time.duration_s)
    assert len(doc["times"]) == len(doc["path"]) and doc["times"][0] == 0.0
    assert doc["by_distance"]["route_changed"] is True
    assert doc["by_distance"]["duration_s"] == pytest.approx(by_distance.duration_s)
    ex = next(e for e in doc["explanation"] if e["iri"] == B + "shortcut")
    assert ex["seconds_saved"] == pytest.approx(item.seconds_saved)


def test_a_limit_on_the_route_is_costed_in_seconds(store: OxigraphStore) -> None:
    # At 0.25 m/s the robot is slower than the short cut's limit: the limit no longer binds.
    slow, _ = _plan(store, max_speed=0.25)
    assert (slow.result.path[:, 0] == 7).sum() >= 20
    assert B + "shortcut" not in {e.iri for e in slow.explanation}
    # At 0.32 m/s the short cut is still the faster way, and its limit costs a little.
    mid, _ = _plan(store, max_speed=0.32)
    assert (mid.result.path[:, 0] == 7).sum() >= 20
    item = next(e for e in mid.explanation if e.iri == B + "shortcut")
    assert item.role == "speed_limit" and item.seconds_saved is None
    # 20 cells and the two half-cells either side at 0.3 instead of 0.32 m/s
    assert item.seconds_cost == pytest.approx(20 * (1 / 0.3 - 1 / 0.32), rel=1e-6)


def test_distance_without_speed_is_unchanged_and_time_needs_a_speed(
    store: OxigraphStore,
) -> None:
    plain, _ = _plan(store)
    assert plain.objective == "distance" and plain.duration_s is None
    assert plain.to_json()["duration_s"] is None and "times" not in plain.to_json()
    with pytest.raises(ValueError, match="max speed"):
        _plan(store, objective="time")


def test_acceleration_adds_the_stops_and_slows_at_turns() -> None:
    speeds = np.full((5, 20), 1.0)
    straight = np.array([[2, c] for c in range(11)])
    t = traversal_times(straight, speeds, 0.5, acceleration=0.5)
    # 5 m at 1 m/s with 0.5 m/s^2: 2 s up, 2 s down (2 m), 3 m cruise: 7 s
    assert t[-1] == pytest.approx(7.0)
    assert traversal_times(straight, speeds, 0.5)[-1] == pytest.approx(5.0)
    assert (np.diff(t) > 0).all()
    # a right-angle turn is a stop: 5 m east (2 s up, 3 s cruise, 2 s down), then 2 m south
    # from rest to rest (peaks at 1 m/s exactly: 2 s + 2 s)
    turn = np.array([[2, c] for c in range(6)] + [[2 + r, 5] for r in range(1, 3)])
    legs = traversal_times(turn, speeds, 1.0, acceleration=0.5)
    assert legs[5] == pytest.approx(7.0) and legs[-1] == pytest.approx(11.0)
    # a 45-degree bend only slows to cos(45) of the speed: faster than stopping
    bend = np.array([[2, c] for c in range(6)] + [[2 + r, 5 + r] for r in range(1, 3)])
    assert traversal_times(bend, speeds, 1.0, acceleration=0.5)[-1] < 11.0 + 2 * (2**0.5 - 1)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    speed=st.floats(0.2, 3.0),
)
def test_time_cost_is_the_duration_and_optimal(seed: int, speed: float) -> None:
    """On unit multipliers the time search's cost equals the route's duration, and no route of
    the distance search is faster."""
    rng = np.random.default_rng(seed)
    blocked = rng.random((12, 12)) < 0.2
    blocked[0, 0] = blocked[11, 11] = False
    limits = np.where(rng.random((12, 12)) < 0.4, rng.uniform(0.1, 2.0, (12, 12)), math.inf)
    speeds = np.minimum(limits, speed)
    b, m = time_multipliers(blocked, None, speeds)
    try:
        r = GridSearch(b, m).astar((0, 0), (11, 11))
    except Exception:  # noqa: BLE001 - disconnected draws are skipped
        return
    t = traversal_times(r.path, speeds, 1.0)
    assert r.cost == pytest.approx(t[-1], rel=1e-9)
    d = GridSearch(blocked).astar((0, 0), (11, 11))
    assert t[-1] <= traversal_times(d.path, speeds, 1.0)[-1] + 1e-9


def test_cli_objective_speed_and_robot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    store_dir = tmp_path / "store"
    disk = OxigraphStore(store_dir)
    robot = (
        "@prefix intero: <https://w3id.org/intero/ns#> . "
        f'<{B}r1> a intero:DifferentialDriveRobot ; intero:robotId "r1" ; '
        "intero:maxSpeed 1.0e0 ; intero:maxAcceleration 0.5e0 ."
    )
    disk.load(SITE_TTL + robot, format="turtle")
    disk.close()
    base = ["--store", str(store_dir), "plan", "--site", SITE, "--start", "7,2", "--goal", "7,27"]

    def run(*extra: str) -> tuple[int, dict[str, Any], str]:
        code = main([*base, *extra])
        out, err = capsys.readouterr()
        return code, (json.loads(out) if code == 0 else {}), err

    code, plain, _ = run()
    assert code == 0 and plain["search"]["objective"] == "distance"
    code, full, _ = run("--speed", "1")
    fast = full["search"]
    assert code == 0 and fast["objective"] == "time" and fast["max_speed"] == 1.0
    assert fast["by_distance"]["route_changed"] is True
    cited = {e["iri"]: e for e in full["explanation"]}
    assert cited[B + "shortcut"]["role"] == "changed_route"
    assert cited[B + "shortcut"]["seconds_saved"] > 30
    code, by_dist, _ = run("--speed", "1", "--objective", "distance")
    assert by_dist["search"]["objective"] == "distance"
    assert by_dist["search"]["duration_s"] > fast["duration_s"]
    code, named, _ = run("--robot", "r1")  # speed and acceleration from the store
    assert code == 0 and named["search"]["objective"] == "time"
    assert named["search"]["length_m"] == pytest.approx(fast["length_m"])
    # acceleration (the store's 0.5 m/s^2, the default's too) adds starting, stopping, turning
    assert named["search"]["duration_s"] == pytest.approx(fast["duration_s"])
    assert fast["duration_s"] > fast["length_m"] / 1.0 + 1.0
    code, _, err = run("--objective", "time", "--speed", "-1")
    assert code == 2 and "speed" in err
