"""The loop closed over episodes (``intero demo``), short, on both backends and on a SPARQL
server: interventions and dissonance drop, every task completes, nothing collides."""

from __future__ import annotations

import json
from pathlib import Path

import httpx
import pytest

from kg.store import Store
from service.cli import main
from service.settings import Settings
from service.usecases.episodes import DEMO_SITES, EpisodeOptions, EpisodeRow, run_episodes
from service.usecases.ingest import Ingestor

ROW_KEYS = {
    "episode",
    "interventions",
    "human_input_energy",
    "dissonance_mean",
    "dissonance_peak",
    "seconds_above",
    "alerts",
    "min_distance_m",
    "collisions",
    "task_completed",
    "task_seconds",
    "facts_learned",
}

FACTS_FROM_SUPERVISOR = """
SELECT (COUNT(DISTINCT ?f) AS ?n) WHERE {
  GRAPH <https://w3id.org/intero/graph/source/supervisor> { ?f a <https://w3id.org/intero/ns#Fact> }
}
"""


def _converged(rows: list[EpisodeRow]) -> None:
    first, last = rows[0], rows[-1]
    assert first.interventions >= 2, "the supervisor had nothing to correct in episode 1"
    assert first.facts_learned >= 2
    assert last.interventions <= 0.3 * first.interventions
    assert last.dissonance_mean <= 0.4 * first.dissonance_mean
    assert first.dissonance_mean > 0
    for r in rows:
        assert r.task_completed, r
        assert r.collisions == [], r


def _ingestor(store: Store) -> Ingestor:
    s = Settings()
    return Ingestor(
        lambda: store,
        spacy_models=s.spacy_models,
        backend=s.nlp_backend,
        embedding_model=s.embedding_model,
        embedding_threshold=s.embedding_threshold,
        note_probability=s.note_probability,
    )


@pytest.mark.slow
def test_intero_demo_on_the_example_site_kinematic(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    store = tmp_path / "store"
    args = ["--store", str(store), "demo", "--out", str(out), "--episodes", "2"]
    assert main([*args, "--backend", "kinematic", "--site", "example"]) == 0
    doc = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert set(doc) == {"episodes"}
    assert [set(r) for r in doc["episodes"]] == [ROW_KEYS, ROW_KEYS]
    rows = [EpisodeRow.model_validate(r) for r in doc["episodes"]]
    _converged(rows)
    page = (out / "index.html").read_text(encoding="utf-8")
    for name in ("dissonance_per_episode", "paths_before_after", "distances_alerts", "tsne"):
        assert (out / f"{name}.png").stat().st_size > 1000
        assert f'src="{name}.png"' in page
    for k in (1, 2):
        assert (out / f"episode_{k}" / "run.json").exists()
        assert (out / f"episode_{k}" / "log.jsonl").exists()
    details = json.loads((out / "details.json").read_text(encoding="utf-8"))
    assert details["rationales"][0], "no rationale was asked for in episode 1"
    # the rationale is in the store, as facts of the supervisor's source (read back by the CLI)
    assert main(["--store", str(store), "query", FACTS_FROM_SUPERVISOR]) == 0
    # the service's GUI serves the report (live uvicorn on 127.0.0.1)
    from kg import OxigraphStore
    from service.app import create_app
    from tests.service.live_server import LiveServer

    app = create_app(Settings(), store=OxigraphStore())
    app.state.reports_dir = out
    with LiveServer(app) as live:
        r = httpx.get(f"{live.url}/reports/demo/")
        assert r.status_code == 200
        assert "dissonance_per_episode.png" in r.text
        png = httpx.get(f"{live.url}/reports/demo/dissonance_per_episode.png")
        assert png.status_code == 200 and png.content[:4] == b"\x89PNG"
        summary = httpx.get(f"{live.url}/reports/demo/summary.json").json()
        assert summary == doc
        assert httpx.get(f"{live.url}/reports/demo/../../etc/passwd").status_code == 404
        assert httpx.get(f"{live.url}/reports/demo/store/x.html").status_code == 404


@pytest.mark.slow
@pytest.mark.sim
def test_episodes_on_the_example_site_in_the_pybullet_twin(tmp_path: Path) -> None:
    from kg import open_store

    store = open_store(store_dir=tmp_path / "store")
    try:
        result = run_episodes(
            lambda: store,
            _ingestor(store),
            DEMO_SITES["example"],
            tmp_path / "out",
            EpisodeOptions(episodes=2, backend="pybullet", plots=False),
        )
        _converged(result.rows)
        assert result.replay_model is not None  # replay learned from episode 1
        rows = store.select(FACTS_FROM_SUPERVISOR).rows
        assert int(str(rows[0]["n"])) == sum(r.facts_learned for r in result.rows)
    finally:
        store.close()


@pytest.mark.slow
@pytest.mark.endpoint
def test_episodes_against_a_sparql_server(virtuoso_store: Store, tmp_path: Path) -> None:
    result = run_episodes(
        lambda: virtuoso_store,
        _ingestor(virtuoso_store),
        DEMO_SITES["harbour"],
        tmp_path / "out",
        EpisodeOptions(episodes=3, backend="kinematic", plots=False),
    )
    _converged(result.rows)
