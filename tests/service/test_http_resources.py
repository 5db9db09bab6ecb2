"""The resource routes against a live uvicorn: tokens, LOAD/SERVICE, uploads, rationale, events."""

from __future__ import annotations

import json
from collections.abc import Iterator

import httpx
import pytest
from pydantic import SecretStr

from kg import OxigraphStore
from ontology.namespaces import GRAPH_EVENTS
from service.app import create_app
from service.settings import HttpSettings, Settings
from tests.service.live_server import LiveServer

TOKEN = "s3cret-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
G = "http://example.org/graph/site"
TTL = b"@prefix e: <http://example.org/> .\ne:a e:p e:b .\ne:a e:q 1 .\n"
BAD_TTL = b"@prefix e: <http://example.org/> .\ne:a e:p e:b .\ne:c e:p e:d e:e .\n"
VIOLATING = b"""@prefix intero: <https://w3id.org/intero/ns#> .
@prefix e: <http://example.org/> .
e:z a intero:Zone .
"""
LIMIT = 4096


@pytest.fixture
def store() -> Iterator[OxigraphStore]:
    s = OxigraphStore()
    yield s
    s.close()


def _serve(store: OxigraphStore, **http: object) -> LiveServer:
    settings = HttpSettings(max_body_bytes=LIMIT, **http)  # type: ignore[arg-type]
    return LiveServer(create_app(Settings(), settings, store=store))


@pytest.fixture
def server(store: OxigraphStore) -> Iterator[LiveServer]:
    with _serve(store, token=SecretStr(TOKEN)) as live:
        yield live


@pytest.fixture
def client(server: LiveServer) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=server.url, timeout=120) as c:
        yield c


def _upload(
    client: httpx.Client,
    body: bytes,
    *,
    headers: dict[str, str] | None = None,
    media: str = "text/turtle",
    **params: str,
) -> httpx.Response:
    return client.post(
        "/ontologies",
        params={"graph": G, **params},
        content=body,
        headers={"Content-Type": media, **(AUTH if headers is None else headers)},
    )


# -- tokens ---------------------------------------------------------------------------------------


def test_writes_without_a_token_are_401(client: httpx.Client, store: OxigraphStore) -> None:
    r = _upload(client, TTL, headers={})
    assert r.status_code == 401
    assert r.headers["www-authenticate"].startswith("Bearer")
    assert "Authorization: Bearer" in r.json()["message"]
    r = client.post(
        "/sparql", content=b"CLEAR ALL", headers={"Content-Type": "application/sparql-update"}
    )
    assert r.status_code == 401
    assert store.count() == 0


def test_writes_with_a_wrong_token_are_403(client: httpx.Client, store: OxigraphStore) -> None:
    store.load(TTL, format="turtle", graph=G)
    bad = {"Authorization": "Bearer not-the-token"}
    assert _upload(client, TTL, headers=bad).status_code == 403
    r = client.post(
        "/sparql",
        content=b"CLEAR ALL",
        headers={"Content-Type": "application/sparql-update", **bad},
    )
    assert r.status_code == 403
    r = client.post("/sparql", data={"update": "CLEAR ALL"}, headers=bad)
    assert r.status_code == 403
    assert store.count() == 2


def test_without_a_configured_token_writes_are_refused_with_how_to_set_one(
    store: OxigraphStore,
) -> None:
    with _serve(store) as live:
        r = httpx.post(
            f"{live.url}/sparql",
            content=b"CLEAR ALL",
            headers={"Content-Type": "application/sparql-update", **AUTH},
        )
        assert r.status_code == 403
        assert "INTERO_TOKEN" in r.json()["message"]
        # reads need no token
        r = httpx.get(f"{live.url}/sparql", params={"query": "ASK {}"})
        assert r.status_code == 200


def test_the_right_token_updates(client: httpx.Client, store: OxigraphStore) -> None:
    r = client.post(
        "/sparql",
        content=b"INSERT DATA { GRAPH <http://example.org/g> { <http://e/s> <http://e/p> 1 } }",
        headers={"Content-Type": "application/sparql-update", **AUTH},
    )
    assert r.status_code == 204, r.text
    assert store.count(graph="http://example.org/g") == 1


# -- LOAD and SERVICE ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "update",
    [
        "LOAD <http://example.org/data.ttl>",
        "load silent <https://example.org/data.ttl> INTO GRAPH <http://example.org/g>",
        "LOAD <file:///etc/passwd>",
        "PREFIX ex: <http://example.org/> LOAD ex:data",
        "INSERT { ?s ?p ?o } WHERE { SERVICE <http://example.org/sparql> { ?s ?p ?o } }",
    ],
)
def test_load_and_service_are_refused(client: httpx.Client, update: str) -> None:
    r = client.post("/sparql", data={"update": update}, headers=AUTH)
    assert r.status_code == 403, r.text
    assert "refused" in r.json()["message"]


def test_service_in_a_query_is_refused(client: httpx.Client) -> None:
    r = client.get(
        "/sparql",
        params={"query": "SELECT * WHERE { SERVICE <http://evil.example/sparql> { ?s ?p ?o } }"},
    )
    assert r.status_code == 403
    assert "INTERO_FETCH_HOSTS" in r.json()["message"]


def test_load_inside_strings_comments_and_names_is_no_load(
    client: httpx.Client, store: OxigraphStore
) -> None:
    update = (
        "PREFIX ex: <http://example.org/>\n"
        "# LOAD <http://example.org/x>\n"
        'INSERT DATA { GRAPH ex:g { ex:LOAD ex:service "LOAD <http://evil/>" } }'
    )
    r = client.post("/sparql", data={"update": update}, headers=AUTH)
    assert r.status_code == 204, r.text
    assert store.count(graph="http://example.org/g") == 1


def test_an_allowed_host_passes_the_check(store: OxigraphStore) -> None:
    """With the host listed the service no longer refuses (the store then fails to fetch)."""
    with _serve(store, token=SecretStr(TOKEN), fetch_hosts=("127.0.0.1",)) as live:
        r = httpx.post(
            f"{live.url}/sparql",
            data={"update": f"LOAD <{live.url}/health> INTO GRAPH <http://example.org/g>"},
            headers=AUTH,
        )
        assert r.status_code != 403, r.text


# -- uploads ---------------------------------------------------------------------------------


def test_upload_returns_201_with_the_triple_count(
    client: httpx.Client, store: OxigraphStore
) -> None:
    r = _upload(client, TTL)
    assert r.status_code == 201, r.text
    assert r.json() == {"graph": G, "format": "turtle", "triples": 2, "validated": False}
    assert store.count(graph=G) == 2
    nt = b'<http://example.org/x> <http://example.org/p> "v" .\n'
    r = _upload(client, nt, media="application/n-triples")
    assert r.status_code == 201
    assert r.json()["triples"] == 1
    assert store.count(graph=G) == 3


def test_malformed_upload_is_400_with_line_and_column_and_stores_nothing(
    client: httpx.Client, store: OxigraphStore
) -> None:
    store.load(TTL, format="turtle", graph=G)
    r = _upload(client, BAD_TTL)
    assert r.status_code == 400
    body = r.json()
    assert body["line"] == 3
    assert isinstance(body["column"], int)
    assert store.count() == 2


def test_upload_over_the_size_limit_is_413(client: httpx.Client, store: OxigraphStore) -> None:
    big = b"@prefix e: <http://example.org/> .\n" + b"".join(
        b"e:s%d e:p %d .\n" % (i, i) for i in range(LIMIT // 10)
    )
    assert len(big) > LIMIT
    r = _upload(client, big)
    assert r.status_code == 413
    assert "INTERO_MAX_BODY_BYTES" in r.json()["message"]
    assert store.count() == 0

    def chunks() -> Iterator[bytes]:  # no Content-Length: counted while it streams in
        for i in range(0, len(big), 512):
            yield big[i : i + 512]

    r = client.post(
        "/ontologies",
        params={"graph": G},
        content=chunks(),
        headers={"Content-Type": "text/turtle", **AUTH},
    )
    assert r.status_code == 413
    assert store.count() == 0


def test_upload_of_an_unknown_media_type_is_415(client: httpx.Client) -> None:
    assert _upload(client, TTL, media="text/plain").status_code == 415


def test_upload_with_validate_refuses_violations_and_stores_nothing(
    client: httpx.Client, store: OxigraphStore
) -> None:
    r = _upload(client, VIOLATING, validate="true")
    assert r.status_code == 422
    assert r.json()["violations"]
    assert store.count() == 0
    r = _upload(client, TTL, validate="true")
    assert r.status_code == 201
    assert r.json()["validated"] is True


def test_upload_needs_an_absolute_graph_iri(client: httpx.Client) -> None:
    r = client.post(
        "/ontologies",
        params={"graph": "not an iri"},
        content=TTL,
        headers={"Content-Type": "text/turtle", **AUTH},
    )
    assert r.status_code == 400


# -- rationale and events ----------------------------------------------------------------------


def test_rationale_is_stored_with_its_facts(client: httpx.Client, store: OxigraphStore) -> None:
    record = {"text": "loose gravel here, go slow", "id": "r-1", "robot": "r1", "author": "ana"}
    body = {"records": [record]}
    preview = client.post("/rationale", json={**body, "dry_run": True})  # no token needed
    assert preview.status_code == 200, preview.text
    assert store.count() == 0
    assert client.post("/rationale", json=body).status_code == 401
    r = client.post("/rationale", json=body, headers=AUTH)
    assert r.status_code == 201, r.text
    out = r.json()["results"][0]
    assert out["record"].endswith("r-1")
    assert out["facts"] == preview.json()["results"][0]["facts"]
    assert any(f["category"] == "terrain" for f in out["facts"]), out
    before = store.count()
    assert before > 0
    assert client.post("/rationale", json=body, headers=AUTH).status_code == 201
    assert store.count() == before  # the same id replaces the record


def test_rationale_errors_name_the_field(client: httpx.Client, store: OxigraphStore) -> None:
    def post(record: dict[str, object]) -> httpx.Response:
        return client.post("/rationale", json={"records": [record]}, headers=AUTH)

    r = post({"text": "slow", "cell": "here"})
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"][:4] == ["body", "records", 0, "cell"]
    assert post({"text": "slow", "colour": "red"}).status_code == 422
    r = post({"text": "slow", "zone": "nowhere"})
    assert r.status_code == 400
    assert "nowhere" in r.json()["message"]
    r = post({"text": "slow", "map": "/etc/passwd", "cell": [1, 1]})
    assert r.status_code == 400
    assert r.json()["source"] == "records[0].map"
    assert store.count() == 0


def test_dissonance_report_is_stored_once(client: httpx.Client, store: OxigraphStore) -> None:
    report = {
        "run_id": "run-7",
        "started_at": "2026-12-15T10:00:00Z",
        "interventions": [
            {
                "key": "i0",
                "robot": "r1",
                "started_at": "2026-12-15T10:00:05Z",
                "duration_s": 3.0,
                "increment_mps": -0.4,
                "text": "gravel, slow down",
            }
        ],
        "dissonance": [
            {
                "robot": "r1",
                "start": "2026-12-15T10:00:05Z",
                "end": "2026-12-15T10:00:08Z",
                "peak": 0.4,
                "mean": 0.3,
                "duration_s": 3.0,
                "region": {"row_min": 1, "row_max": 2, "col_min": 3, "col_max": 4},
                "intervention": "i0",
            }
        ],
    }
    r = client.post("/dissonance", json=report, headers=AUTH)
    assert r.status_code == 201, r.text
    out = r.json()
    assert out["run"].endswith("/run-7")
    assert len(out["dissonance"]) == 1
    assert out["triples"] > 0
    assert store.count(graph=GRAPH_EVENTS) == out["triples"]
    again = client.post("/dissonance", json=report, headers=AUTH)
    assert again.status_code == 201
    assert again.json()["triples"] == 0
    naive = {**report, "started_at": "2026-12-15T10:00:00"}
    assert client.post("/dissonance", json=naive, headers=AUTH).status_code == 422


def test_chunked_json_over_the_limit_is_413(client: httpx.Client, store: OxigraphStore) -> None:
    big = json.dumps({"records": [{"text": "x" * (2 * LIMIT)}]}).encode()

    def chunks() -> Iterator[bytes]:
        for i in range(0, len(big), 1000):
            yield big[i : i + 1000]

    r = client.post(
        "/rationale", content=chunks(), headers={"Content-Type": "application/json", **AUTH}
    )
    assert r.status_code == 413
    assert store.count() == 0
