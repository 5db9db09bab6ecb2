"""``POST /plan`` and ``POST /runs`` against a live uvicorn, on the example site in the store."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from pydantic import SecretStr

from kg import OxigraphStore
from ontology.namespaces import GRAPH_EVENTS
from service.app import create_app
from service.settings import HttpSettings, Settings
from tests.service.live_server import LiveServer

REPO = Path(__file__).resolve().parents[2]
SITE_TTL = REPO / "examples" / "site" / "site.ttl"
SITE = "https://example.org/site/riverside#riverside"
TOKEN = "plan-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[httpx.Client, OxigraphStore]]:
    store = OxigraphStore()
    store.load(SITE_TTL)
    http = HttpSettings(token=SecretStr(TOKEN))
    with (
        LiveServer(create_app(Settings(), http, store=store)) as live,
        httpx.Client(base_url=live.url, timeout=300) as client,
    ):
        yield client, store
    store.close()


def test_plan_on_a_site_answers_the_plan_document(
    served: tuple[httpx.Client, OxigraphStore],
) -> None:
    client, _ = served
    r = client.post("/plan", json={"site": SITE, "start": [5, 20], "goal": [50, 20]})
    assert r.status_code == 200, r.text
    doc = r.json()
    assert doc["schema"] == "intero-plan/1"
    assert doc["knowledge"]["used"] is True
    path = doc["robots"][0]["path"]
    assert path[0] == [5, 20] and path[-1] == [50, 20]
    assert len(doc["robots"][0]["times"]) == len(path)
    assert doc["makespan"] > 0


def test_plan_errors(served: tuple[httpx.Client, OxigraphStore]) -> None:
    client, _ = served
    r = client.post("/plan", json={"site": SITE, "start": [5, 20]})
    assert r.status_code == 422  # the request model: start and goal, or robots
    r = client.post("/plan", json={"map": "/etc/passwd", "start": [0, 0], "goal": [1, 1]})
    assert r.status_code == 400
    assert r.json()["source"] == "map"
    r = client.post("/plan", json={"site": SITE, "start": [5, 20], "goal": [5000, 20]})
    assert r.status_code == 400


def test_run_a_plan_stores_its_events_with_the_token(
    served: tuple[httpx.Client, OxigraphStore],
) -> None:
    client, store = served
    plan = client.post("/plan", json={"site": SITE, "start": [5, 20], "goal": [50, 20]}).json()
    request = {"plan": plan, "run_id": "http-run-1"}
    assert client.post("/runs", json=request).status_code == 401
    r = client.post("/runs", json=request, headers=AUTH)
    assert r.status_code == 201, r.text
    summary = r.json()
    assert summary["backend"] == "kinematic"
    assert summary["store"]["run"].endswith("/http-run-1")
    assert store.count(graph=GRAPH_EVENTS) > 0
    dry = client.post("/runs", json={"plan": plan, "store_events": False})
    assert dry.status_code == 201
    assert dry.json()["store"] is None


def test_a_posted_rationale_changes_the_plan_and_is_cited(
    served: tuple[httpx.Client, OxigraphStore],
) -> None:
    client, _ = served
    ask = {"site": SITE, "start": [5, 20], "goal": [50, 20]}
    before = client.post("/plan", json=ask).json()
    text = "The corridor is muddy after the rain."
    r = client.post(
        "/rationale",
        json={"records": [{"text": text, "site": SITE, "time": "2026-03-03T08:00:00Z"}]},
        headers=AUTH,
    )
    assert r.status_code == 201, r.text
    assert r.json()["results"][0]["facts"]
    after = client.post("/plan", json=ask).json()
    assert after["robots"][0]["path"] != before["robots"][0]["path"]
    cited = [e for e in after["explanation"] if e.get("source_text") == text]
    assert cited and cited[0]["category"] == "terrain"


def test_site_layers_and_pending(served: tuple[httpx.Client, OxigraphStore]) -> None:
    client, _ = served
    r = client.get("/sites/layers", params={"site": SITE})
    assert r.status_code == 200, r.text
    layers = r.json()
    assert len(layers["cells"]) == layers["rows"]
    assert all(len(row) == layers["cols"] for row in layers["cells"])
    assert set("".join(layers["cells"])) <= set(".#Xcs")
    assert client.get("/sites/layers", params={"site": "not an iri"}).status_code == 400
    r = client.get("/sites/layers", params={"site": "https://example.org/nowhere"})
    assert r.status_code == 400
    assert "knows no site" in r.json()["message"]
    assert client.get("/sites/pending", params={"site": SITE}).status_code == 200
    assert client.get("/sites/pending", params={"site": "0"}).status_code == 400


def test_plan_refuses_a_site_that_is_no_iri_or_unknown(
    served: tuple[httpx.Client, OxigraphStore],
) -> None:
    client, _ = served
    for site in ("$-", "https://example.org/nowhere"):
        r = client.post("/plan", json={"site": site, "start": [5, 20], "goal": [50, 20]})
        assert r.status_code == 400, r.text
        assert r.json()["source"] == "site"
