"""``/sparql`` in the default configuration: an on-disk store, queries on warm worker processes.

Writes through the service are visible to the very next query; a runaway query is stopped at its
limit (422) and the next query is answered at once by a replacement worker; queries and updates
sent together all succeed.
"""

from __future__ import annotations

import concurrent.futures
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from pydantic import SecretStr

from service.app import create_app
from service.settings import HttpSettings, Settings
from tests.service.live_server import LiveServer

TOKEN = "workers-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
E = "http://example.org/workers/"
COUNT = f"SELECT (COUNT(*) AS ?n) WHERE {{ ?s <{E}p> ?o }}"
RUNAWAY = "SELECT ?a ?b ?c WHERE { ?a ?p ?o . ?b ?q ?r . ?c ?x ?y FILTER(?o + ?r + ?y < 0) }"


@pytest.fixture
def server(tmp_path: Path) -> Iterator[LiveServer]:
    settings = Settings(store_dir=tmp_path / "store", store_from_user=True, query_timeout=2.0)
    http = HttpSettings(token=SecretStr(TOKEN))
    assert http.query_isolation == "process"  # the default under test
    with LiveServer(create_app(settings, http)) as live:
        yield live


def _count(client: httpx.Client) -> int:
    r = client.get("/sparql", params={"query": COUNT})
    assert r.status_code == 200, r.text[:300]
    return int(r.json()["results"]["bindings"][0]["n"]["value"])


def _update(client: httpx.Client, text: str) -> None:
    r = client.post(
        "/sparql",
        content=text,
        headers={"Content-Type": "application/sparql-update", **AUTH},
    )
    assert r.status_code == 204, r.text[:300]


def test_each_write_is_visible_to_the_next_query(server: LiveServer) -> None:
    with httpx.Client(base_url=server.url, timeout=30) as client:
        assert _count(client) == 0
        for i in range(1, 16):
            _update(client, f"INSERT DATA {{ <{E}s{i}> <{E}p> {i} }}")
            assert _count(client) == i
        r = client.post(
            "/ontologies",
            params={"graph": f"{E}g"},
            content=f"<{E}t> <{E}p> 99 .".encode(),
            headers={"Content-Type": "text/turtle", **AUTH},
        )
        assert r.status_code == 201, r.text[:300]
        assert _count(client) == 16
        _update(client, f"DELETE WHERE {{ <{E}s1> ?p ?o }}")
        assert _count(client) == 15


def test_a_runaway_query_is_stopped_and_the_next_answered(server: LiveServer) -> None:
    with httpx.Client(base_url=server.url, timeout=30) as client:
        values = " ".join(f"<{E}s{i}> <{E}p> {i} ." for i in range(3000))
        _update(client, f"INSERT DATA {{ {values} }}")
        start = time.monotonic()
        r = client.get("/sparql", params={"query": RUNAWAY})
        assert r.status_code == 422, r.text[:300]
        assert r.json()["error"] == "QueryTimeoutError"
        assert time.monotonic() - start < 4.0
        start = time.monotonic()
        assert _count(client) == 3000
        assert time.monotonic() - start < 2.0


def test_concurrent_queries_and_updates_all_succeed(server: LiveServer) -> None:
    def query(_: int) -> int:
        with httpx.Client(base_url=server.url, timeout=30) as client:
            return _count(client)

    def write(i: int) -> None:
        with httpx.Client(base_url=server.url, timeout=30) as client:
            _update(client, f"INSERT DATA {{ <{E}w{i}> <{E}p> {i} }}")

    with concurrent.futures.ThreadPoolExecutor(8) as pool:
        writes = [pool.submit(write, i) for i in range(30)]
        reads = [pool.submit(query, i) for i in range(120)]
        for f in writes:
            f.result()
        counts = [f.result() for f in reads]
    assert all(0 <= n <= 30 for n in counts)
    with httpx.Client(base_url=server.url, timeout=30) as client:
        assert _count(client) == 30
