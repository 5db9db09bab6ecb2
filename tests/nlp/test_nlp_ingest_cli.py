"""``intero ingest``: JSON output, dry run, batches, maps registered by content, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kg import IRI, OxigraphStore
from kg.gridmap import load_map
from service.cli import main

REPO = Path(__file__).resolve().parents[2]
ARENA = REPO / ".." / "shared" / "data" / "movingai" / "arena.map"


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def store_dir(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    d = tmp_path / "store"
    files = [str(p) for p in sorted((REPO / "examples" / "site").glob("*.ttl"))]
    assert main(["--store", str(d), "load", *files]) == 0
    capsys.readouterr()
    return d


def test_text_is_ingested_and_printed(store_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    c1 = [
        "--store", str(store_dir), "ingest", "--text", "mud on the ramp, 0.3 m/s max",
        "--robot", "amr1", "--author", "Maria", "--time", "2026-03-03T07:00:00Z", "--id", "c1",
    ]  # fmt: skip
    code, out, _ = run(
        c1,
        capsys,
    )
    assert code == 0
    doc = json.loads(out)
    assert doc["record"] == "https://w3id.org/intero/intervention/c1"
    assert {f["category"] for f in doc["facts"]} == {"terrain", "speed_limit"}
    keys = {
        "category",
        "subject",
        "predicate",
        "object",
        "value",
        "unit",
        "polarity",
        "confidence",
        "span",
    }
    assert all(keys <= set(f) for f in doc["facts"])
    store = OxigraphStore(store_dir)
    try:
        before = store.count()
        assert store.ask("ASK { $r ?p ?o }", {"r": IRI(doc["record"])})
    finally:
        store.close()
    # the same id again: nothing is added
    run(
        c1,
        capsys,
    )
    store = OxigraphStore(store_dir)
    try:
        assert store.count() == before
    finally:
        store.close()


def test_dry_run_stores_nothing(store_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    store = OxigraphStore(store_dir)
    n = store.count()
    store.close()
    code, out, _ = run(
        ["--store", str(store_dir), "ingest", "--text", "potholes", "--dry-run"], capsys
    )
    assert code == 0 and json.loads(out)["facts"][0]["object"].endswith("#Pothole")
    store = OxigraphStore(store_dir)
    assert store.count() == n
    store.close()


def test_turtle_output(store_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(
        [
            "--store",
            str(store_dir),
            "ingest",
            "--text",
            "ice on the ramp",
            "--format",
            "turtle",
            "--dry-run",
        ],
        capsys,
    )
    assert code == 0 and "intero:TerrainFact" in out and "intero:Ice" in out


def test_cell_of_a_map_file_registers_the_map(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    if not ARENA.exists():
        pytest.skip(f"shared data folder {ARENA.parent} is absent")
    d = tmp_path / "s"
    code, out, _ = run(
        [
            "--store",
            str(d),
            "ingest",
            "--text",
            "mud here",
            "--map",
            str(ARENA),
            "--cell",
            "3,4",
            "--radius",
            "2",
        ],
        capsys,
    )
    assert code == 0
    (fact,) = json.loads(out)["facts"]
    iri = load_map(ARENA).iri
    assert fact["subject"].startswith(iri + "/region/")
    store = OxigraphStore(d)
    try:
        assert store.ask(
            "PREFIX intero: <https://w3id.org/intero/ns#> "
            "ASK { $m a intero:GridMap . $r intero:onMap $m }",
            {"m": IRI(iri), "r": IRI(fact["subject"])},
        )
    finally:
        store.close()


def test_batch_with_defaults_and_reason(
    store_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    batch = tmp_path / "b.jsonl"
    batch.write_text(
        '{"id": "b1", "text": "mud", "zone": "ramp"}\n{"id": "b2", "text": "asdf qwer"}\n',
        encoding="utf-8",
    )
    code, out, _ = run(
        ["--store", str(store_dir), "ingest", "--file", str(batch), "--robot", "amr1"], capsys
    )
    assert code == 0
    lines = [json.loads(x) for x in out.splitlines()]
    assert lines[0]["facts"][0]["subject"] == "https://example.org/site/riverside#ramp"
    assert lines[1]["facts"] == [] and lines[1]["reason"]


def test_bad_line_names_the_line_and_stores_nothing(
    store_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    store = OxigraphStore(store_dir)
    n = store.count()
    store.close()
    batch = tmp_path / "bad.jsonl"
    batch.write_text('{"text": "mud"}\n{"text": "ice", "cell": [1]}\n', encoding="utf-8")
    code, _, err = run(["--store", str(store_dir), "ingest", "--file", str(batch)], capsys)
    assert code == 2 and f"{batch}:2" in err and "cell" in err
    store = OxigraphStore(store_dir)
    assert store.count() == n
    store.close()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--text", ""], "text"),
        (["--text", "x" * 10_001], "10000"),
        (["--text", "mud", "--zone", "atlantis"], "zone"),
        (["--text", "mud", "--cell", "1,2"], "map"),
        (["--text", "mud", "--time", "noon"], "time"),
    ],
)
def test_bad_input_is_a_clear_error(
    store_dir: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    code, _, err = run(["--store", str(store_dir), "ingest", *args], capsys)
    assert code == 2 and needle in err


def test_missing_model_exit_code(
    store_dir: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("INTERO_SPACY_MODEL", "no_such_model_abc")
    code, _, err = run(["--store", str(store_dir), "ingest", "--text", "mud"], capsys)
    assert code == 1 and "no_such_model_abc" in err


def test_pose_on_a_map_gives_its_cell(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    if not ARENA.exists():
        pytest.skip(f"shared data folder {ARENA.parent} is absent")
    gm = load_map(ARENA)
    # REP-103: x = col + 0.5, y = rows - 1 - row + 0.5 on a 1 m grid with origin (0, 0)
    x, y = 4.5, gm.rows - 1 - 3 + 0.5
    code, out, _ = run(
        [
            "--store",
            str(tmp_path / "s"),
            "ingest",
            "--text",
            "potholes",
            "--map",
            str(ARENA),
            "--pose",
            f"{x},{y}",
            "--dry-run",
        ],
        capsys,
    )
    assert code == 0
    assert json.loads(out)["facts"][0]["subject"] == f"{gm.iri}/region/cell-3-4"


def test_site_option_leaves_out_other_sites_zones(
    store_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    harbour = REPO / "tests" / "data" / "harbour_site.ttl"
    assert main(["--store", str(store_dir), "load", str(harbour)]) == 0
    capsys.readouterr()
    code, out, _ = run(
        [
            "--store",
            str(store_dir),
            "ingest",
            "--text",
            "mud on the ramp",
            "--dry-run",
            "--site",
            "https://example.org/site/harbour#harbour",
        ],
        capsys,
    )
    assert code == 0
    got = json.loads(out)["facts"]
    assert any(f["object"].endswith("#Mud") for f in got)
    # the ramp zone belongs to Riverside: here "the ramp" is at most a place harbour does not know
    riverside = "https://example.org/site/riverside#"
    assert not any((f["subject"] or "").startswith(riverside) for f in got)
