"""The service under pressure: 1,000 concurrent rationale posts, a restart on the same store,
and schemathesis against the OpenAPI spec (no 500s)."""

from __future__ import annotations

import asyncio
from pathlib import Path

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from pydantic import SecretStr

from kg import OxigraphStore
from ontology.namespaces import INTERO
from service.app import create_app
from service.settings import HttpSettings, Settings
from tests.service.live_server import LiveServer

TOKEN = "reliable-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
HTTP = HttpSettings(token=SecretStr(TOKEN))
TTL = b'@prefix e: <http://example.org/> .\ne:zone1 e:label "Zone 1" ; e:speed 0.5 .\n'
G = "http://example.org/graph/site"
RECORDS = f"""PREFIX intero: <{INTERO}>
SELECT ?id (COUNT(DISTINCT ?rec) AS ?n) WHERE {{
  GRAPH ?g {{ ?rec a intero:Intervention ; intero:recordId ?id }}
}} GROUP BY ?id"""


def _records(store: OxigraphStore) -> dict[str, int]:
    return {str(r["id"]): int(r["n"].value) for r in store.select(RECORDS).rows}  # type: ignore[union-attr]


@pytest.mark.slow
def test_a_thousand_concurrent_rationale_posts_are_each_stored_once() -> None:
    store = OxigraphStore()
    n = 1000
    texts = ["loose gravel, go slow", "mud on the ramp, 0.3 m/s max", "wet floor here"]

    async def post_all(url: str) -> list[int]:
        limits = httpx.Limits(max_connections=n, max_keepalive_connections=n)
        async with httpx.AsyncClient(base_url=url, limits=limits, timeout=600) as client:

            async def one(i: int) -> int:
                record = {"text": texts[i % 3], "id": f"c-{i}", "robot": f"r{i % 7}"}
                body = {"records": [record]}
                r = await client.post("/rationale", json=body, headers=AUTH)
                return r.status_code

            return await asyncio.gather(*(one(i) for i in range(n)))

    with LiveServer(create_app(Settings(), HTTP, store=store)) as live:
        statuses = asyncio.run(post_all(live.url))
    assert statuses == [201] * n
    stored = _records(store)
    assert stored == {f"c-{i}": 1 for i in range(n)}
    store.close()


def test_restart_on_the_same_store_keeps_everything(tmp_path: Path) -> None:
    settings = Settings(store_dir=tmp_path / "store")
    query = {"query": "SELECT * WHERE { GRAPH ?g { ?s ?p ?o } } ORDER BY ?g ?s ?p ?o"}
    with (
        LiveServer(create_app(settings, HTTP)) as live,
        httpx.Client(base_url=live.url, timeout=120) as c,
    ):
        r = c.post(
            "/ontologies",
            params={"graph": G},
            content=TTL,
            headers={"Content-Type": "text/turtle", **AUTH},
        )
        assert r.status_code == 201
        body = {"records": [{"text": "loose gravel, go slow", "id": "kept", "robot": "r1"}]}
        assert c.post("/rationale", json=body, headers=AUTH).status_code == 201
        before = c.get("/sparql", params=query).json()
        graphs = c.get("/graphs").json()
    assert len(before["results"]["bindings"]) > 2
    with (
        LiveServer(create_app(settings, HTTP)) as live,
        httpx.Client(base_url=live.url, timeout=120) as c,
    ):
        assert c.get("/sparql", params=query).json() == before
        assert c.get("/graphs").json() == graphs
        assert c.get("/health").json()["store"] == str(tmp_path / "store")


@pytest.mark.slow
def test_schemathesis_finds_no_500() -> None:
    """Every operation of the OpenAPI spec, 30 generated requests each, with the token."""
    store = OxigraphStore()
    store.load(TTL, format="turtle", graph=G)
    http = HttpSettings(token=SecretStr(TOKEN), max_body_bytes=1 << 20)
    failures: list[str] = []
    calls = 0
    with LiveServer(create_app(Settings(query_timeout=5.0), http, store=store)) as live:
        schema = schemathesis.openapi.from_url(f"{live.url}/openapi.json")
        operations = [result.ok() for result in schema.get_all_operations()]
        assert len(operations) >= 9
        for operation in operations:

            @settings(
                max_examples=30,
                deadline=None,
                suppress_health_check=list(HealthCheck),
                derandomize=True,
                database=None,
            )
            @given(case=operation.as_strategy())
            def check(case: schemathesis.Case) -> None:
                nonlocal calls
                calls += 1
                response = case.call(headers=AUTH, timeout=60)
                if response.status_code >= 500 and response.status_code != 503:
                    failures.append(
                        f"{case.method} {case.path} {case.query} -> {response.status_code}: "
                        f"{response.text[:300]}"
                    )

            check()
    store.close()
    assert calls >= 100
    assert not failures, "\n".join(failures[:20])
