"""``intero plan`` and ``intero export-masks`` end to end (real store, real files)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from kg import OxigraphStore
from kg.compile import compile_site
from kg.gridmap import load_map
from service.cli import main

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / ".." / "shared" / "data" / "movingai"
SITE_TTL = REPO / "examples" / "site" / "site.ttl"
SITE = "https://example.org/site/riverside#riverside"


def _map(tmp_path: Path) -> Path:
    p = tmp_path / "m.map"
    p.write_text("type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n")
    return p


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_plan_on_a_map_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    store = str(tmp_path / "store")
    code, out, _ = _run(
        capsys, "--store", store, "plan", "--map", str(_map(tmp_path)), "--start", "1,0",
        "--goal", "1,3", "--format", "jsonl",
    )  # fmt: skip
    assert code == 0
    doc = json.loads(out)
    # the plan document with one robot; the search's own figures under "search"
    assert doc["schema"] == "intero-plan/1" and doc["frame"]["resolution"] == 1.0
    (robot,) = doc["robots"]
    assert robot["path"][0] == [1, 0] and robot["path"][-1] == [1, 3]
    # no corner cutting past the wall ends: five orthogonal steps over the top row
    assert doc["search"]["cost"] == pytest.approx(5.0)
    assert robot["length_m"] == pytest.approx(doc["search"]["cost"])
    assert robot["arrival"] == doc["makespan"] and robot["times"][-1] <= robot["arrival"]
    assert doc["explanation"] == [] and doc["search"]["expanded"] > 0
    code, out, _ = _run(
        capsys, "--store", store, "plan", "--map", str(_map(tmp_path)), "--start", "1,0",
        "--goal", "1,3", "--resolution", "0.5", "--no-knowledge", "--connectivity", "4",
    )  # fmt: skip
    assert code == 0
    half = json.loads(out)
    assert half["search"]["cost"] == pytest.approx(0.5 * 5)
    assert half["frame"]["resolution"] == 0.5 and half["knowledge"]["used"] is False


def test_unreachable_and_malformed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    store = str(tmp_path / "store")
    m = str(_map(tmp_path))
    code, _, err = _run(
        capsys, "--store", store, "plan", "--map", m, "--start", "1,1", "--goal", "0,0"
    )
    assert code == 2 and "--start" in err and "[1, 1] is an obstacle cell" in err
    walled = tmp_path / "walled.map"
    walled.write_text("type octile\nheight 2\nwidth 3\nmap\n.@.\n.@.\n")
    code, _, err = _run(
        capsys, "--store", store, "plan", "--map", str(walled), "--start", "0,0", "--goal", "0,2"
    )
    assert code == 4 and "(0, 2)" in err
    bad = tmp_path / "bad.map"
    bad.write_text("type octile\nheight 1\nwidth 2\nmap\n.?\n")
    code, _, err = _run(
        capsys, "--store", store, "plan", "--map", str(bad), "--start", "0,0", "--goal", "0,1"
    )
    assert code == 2 and "bad.map:5" in err
    code, _, err = _run(
        capsys, "--store", store, "plan", "--map", m, "--start", "x", "--goal", "0,1"
    )
    assert code == 2 and "--start" in err
    # a start off the map is the user's to fix: exit 2 naming it (was exit 4, "no path")
    code, _, err = _run(
        capsys, "--store", store, "plan", "--map", m, "--start", "9,9", "--goal", "0,1",
        "--no-knowledge",
    )  # fmt: skip
    assert code == 2 and "--start" in err and "off the 3x4 map" in err
    robots = tmp_path / "robots.json"
    robots.write_text(
        json.dumps({"robots": [{"id": "a", "start": [0, 0], "goal": [0, 7]}]}), encoding="utf-8"
    )
    code, _, err = _run(
        capsys, "--store", store, "plan", "--map", m, "--robots", str(robots), "--no-knowledge"
    )
    assert code == 2 and "robots[0].goal" in err
    robots.write_text(
        json.dumps({"robots": [{"id": "a", "start": [0, 0], "goal": [0, 3]}] * 2}),
        encoding="utf-8",
    )
    code, _, err = _run(
        capsys, "--store", store, "plan", "--map", m, "--robots", str(robots), "--no-knowledge"
    )
    assert code == 2 and "robot id 'a' appears twice" in err


@pytest.mark.skipif(not DATA.is_dir(), reason="needs ../shared/data/movingai")
def test_plan_scen_lines(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(
        capsys, "--store", str(tmp_path / "s"), "plan", "--map", str(DATA / "arena.map"),
        "--scen", str(DATA / "arena.map.scen"),
    )  # fmt: skip
    assert code == 0
    lines = [json.loads(x) for x in out.splitlines()]
    assert len(lines) == 130 and lines[0]["index"] == 0
    assert set(lines[0]) >= {"index", "start", "goal", "cost", "expanded", "seconds"}
    assert all(abs(x["cost"] - x["optimal"]) < 1e-6 for x in lines)


def test_site_plan_and_nav2_masks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    store_dir = tmp_path / "store"
    assert _run(capsys, "--store", str(store_dir), "load", str(SITE_TTL))[0] == 0
    code, out, _ = _run(
        capsys, "--store", str(store_dir), "plan", "--site", SITE, "--start", "5,20",
        "--goal", "50,20",
    )  # fmt: skip
    assert code == 0
    doc = json.loads(out)
    assert doc["knowledge"]["used"] is True and doc["explanation"]
    # the facts the route cites are the plan's knowledge
    assert {e["iri"] for e in doc["explanation"]} <= set(doc["knowledge"]["facts"])
    assert {"iri", "label", "category", "source_text"} <= set(doc["explanation"][0])
    out_dir = tmp_path / "masks"
    code, out, _ = _run(
        capsys, "--store", str(store_dir), "export-masks", "--site", SITE, "--out", str(out_dir)
    )
    assert code == 0
    store = OxigraphStore(store_dir)
    layers = compile_site(store, SITE)
    store.close()
    # the keepout mask read back as a map_server map is exactly the compiled blocked layer
    keepout = load_map(out_dir / "keepout_mask.yaml")
    assert np.array_equal(keepout.blocked, layers.blocked)
    assert keepout.resolution == layers.resolution
    # speed mask: raw values, 0 = no limit, else floor(limit / 0.02)
    speed = np.asarray(Image.open(out_dir / "speed_mask.pgm"))
    limited = np.isfinite(layers.speed_limit)
    assert (speed[~limited] == 0).all()
    expected = np.floor(layers.speed_limit[limited] / 0.02 + 1e-9).clip(1, 100)
    assert np.array_equal(speed[limited], expected.astype(np.uint8))
    assert "type: 2" in (out_dir / "speed_filter_info.yaml").read_text()
    assert "mode: raw" in (out_dir / "speed_mask.yaml").read_text()


@pytest.mark.slow
def test_rationale_text_changes_the_route_and_its_negation_restores_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    store = str(tmp_path / "store")
    assert _run(capsys, "--store", store, "load", str(SITE_TTL))[0] == 0
    plan = ("--store", store, "plan", "--site", SITE, "--start", "5,20", "--goal", "50,20")

    def route() -> dict[str, object]:
        code, out, _ = _run(capsys, *plan)
        assert code == 0
        doc = json.loads(out)
        doc["path"] = doc["robots"][0]["path"]
        return doc  # type: ignore[no-any-return]

    before = route()
    text = "The corridor is muddy after the rain."
    ingest = ("--store", store, "ingest", "--site", SITE, "--text")
    code, out, _ = _run(capsys, *ingest, text, "--time", "2026-03-03T08:00:00Z")
    assert code == 0 and json.loads(out)["facts"]
    muddy = route()
    assert muddy["path"] != before["path"]
    cited = [e for e in muddy["explanation"] if e["source_text"] == text]  # type: ignore[attr-defined]
    assert cited and cited[0]["kind"] == "fact" and cited[0]["category"] == "terrain"
    assert cited[0]["role"] == "changed_route"
    dried = "The corridor is no longer muddy, it has dried out."
    assert _run(capsys, *ingest, dried, "--time", "2026-03-03T10:00:00Z")[0] == 0
    after = route()
    assert after["path"] == before["path"]
    assert not [e for e in after["explanation"] if e["source_text"] == text]  # type: ignore[attr-defined]
