"""Ingest refuses what it cannot ground, says where, and stores all or (with --skip-bad) the good
records only (issue 10: unknown sites, non-IRIs, batch lines)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kg import OxigraphStore
from service.cli import main

REPO = Path(__file__).resolve().parents[2]
SITE = "https://example.org/site/riverside#riverside"


@pytest.fixture(scope="module")
def store_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("ingest") / "store"
    assert (
        main(["--store", str(d), "load", *map(str, sorted((REPO / "examples/site").glob("*.ttl")))])
        == 0
    )
    return d


def _run(store: Path, *argv: str, capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(["--store", str(store), "ingest", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _count(store: Path) -> int:
    s = OxigraphStore(store)
    try:
        return s.count()
    finally:
        s.close()


@pytest.mark.parametrize(
    ("site", "message"),
    [
        ("not an iri", "is not an IRI"),
        ("https://example.org/nosuch#site", "the store knows no site"),
    ],
)
def test_an_unknown_or_malformed_site_is_refused(
    store_dir: Path, site: str, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    before = _count(store_dir)
    code, out, err = _run(store_dir, "--text", "mud here", "--site", site, capsys=capsys)
    assert code == 2 and out == ""
    assert message in err and "site" in err
    assert _count(store_dir) == before


def _batch(tmp_path: Path) -> Path:
    lines = [
        {"text": "mud on the ramp", "site": SITE, "cell": [70, 50], "id": "b1"},
        {"text": "gravel here", "site": SITE, "cell": [500, 5], "id": "b2"},
        {"text": "ok", "bogus": 1},
        {"text": "sand on the ramp", "site": SITE, "id": "b4"},
    ]
    f = tmp_path / "batch.jsonl"
    f.write_text("\n".join(json.dumps(x) for x in lines) + "\n", encoding="utf-8")
    return f


def test_a_batch_reports_every_bad_line_and_stores_nothing(
    store_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = _batch(tmp_path)
    before = _count(store_dir)
    code, out, err = _run(store_dir, "--file", str(f), capsys=capsys)
    assert code == 2 and out == ""
    assert f"{f}:2: field 'cell'" in err  # a grounding error keeps its line
    assert f"{f}:3: field 'bogus'" in err
    assert "2 bad records, nothing stored" in err
    assert _count(store_dir) == before


def test_skip_bad_stores_the_good_records(
    store_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = _batch(tmp_path)
    code, out, err = _run(store_dir, "--file", str(f), "--skip-bad", capsys=capsys)
    assert code == 0
    stored = [json.loads(line)["record"] for line in out.splitlines()]
    assert [s.rsplit("/", 1)[-1] for s in stored] == ["b1", "b4"]
    assert err.count("intero: skipped:") == 2
