"""``/sparql`` with real clients (SPARQLWrapper, rdflib's SPARQLStore and SPARQLUpdateStore),
every answer format, limits as HTTP errors, and answers larger than what is held."""

from __future__ import annotations

import csv
import io
import json
import xml.etree.ElementTree as ET
from collections.abc import Iterator

import httpx
import pytest
import rdflib
from pydantic import SecretStr
from rdflib.plugins.stores.sparqlstore import SPARQLStore, SPARQLUpdateStore
from SPARQLWrapper import JSON, POST, SPARQLWrapper

from kg import OxigraphStore
from service.api.sparql_results import HOLD_BYTES
from service.app import create_app
from service.settings import HttpSettings, Settings
from tests.service.live_server import LiveServer

TOKEN = "client-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
E = "http://example.org/"
G = "http://example.org/g"
DATA = f"""@prefix e: <{E}> .
e:a e:name "Ana" ; e:age 31 ; e:knows e:b .
e:b e:name "Bo, \\"the\\" builder"@en ; e:age 27 .
"""
SELECT = f"SELECT ?s ?name WHERE {{ ?s <{E}name> ?name }} ORDER BY ?s"
CONSTRUCT = f"CONSTRUCT {{ ?s <{E}knows> ?o }} WHERE {{ ?s <{E}knows> ?o }}"


@pytest.fixture(scope="module", params=["process", "thread"])
def live(request: pytest.FixtureRequest) -> Iterator[tuple[LiveServer, OxigraphStore]]:
    """The service in each query isolation mode (INTERO_QUERY_ISOLATION)."""
    store = OxigraphStore()
    store.load(DATA, format="turtle", graph=G)
    http = HttpSettings(token=SecretStr(TOKEN), query_isolation=request.param)
    settings = Settings(max_rows=50, query_timeout=2.0)
    with LiveServer(create_app(settings, http, store=store)) as server:
        yield server, store
    store.close()


@pytest.fixture
def url(live: tuple[LiveServer, OxigraphStore]) -> str:
    return f"{live[0].url}/sparql"


def _get(url: str, query: str, accept: str | None = None) -> httpx.Response:
    headers = {"Accept": accept} if accept else {}
    return httpx.get(url, params={"query": query}, headers=headers, timeout=30)


# -- formats ------------------------------------------------------------------------------------


def test_select_in_every_results_format(url: str) -> None:
    r = _get(url, SELECT)
    assert r.headers["content-type"].startswith("application/sparql-results+json")
    rows = r.json()["results"]["bindings"]
    assert [b["name"]["value"] for b in rows] == ["Ana", 'Bo, "the" builder']
    assert rows[1]["name"]["xml:lang"] == "en"

    r = _get(url, SELECT, "application/sparql-results+xml")
    assert r.headers["content-type"].startswith("application/sparql-results+xml")
    ns = "{http://www.w3.org/2005/sparql-results#}"
    literals = [e.text for e in ET.fromstring(r.content).iter(f"{ns}literal")]
    assert literals == ["Ana", 'Bo, "the" builder']

    r = _get(url, SELECT, "text/csv")
    assert r.headers["content-type"].startswith("text/csv")
    assert list(csv.reader(io.StringIO(r.text))) == [
        ["s", "name"],
        [f"{E}a", "Ana"],
        [f"{E}b", 'Bo, "the" builder'],
    ]
    r = _get(url, SELECT, "text/tab-separated-values")
    lines = r.text.splitlines()
    assert lines[0] == "?s\t?name"
    assert lines[1] == f'<{E}a>\t"Ana"'


def test_ask_and_graph_formats(url: str) -> None:
    assert _get(url, f"ASK {{ <{E}a> ?p ?o }}").json()["boolean"] is True
    xml_ask = _get(url, "ASK { }", "application/sparql-results+xml")
    assert b"<boolean>true</boolean>" in xml_ask.content
    for media, fmt in [
        ("text/turtle", "turtle"),
        ("application/n-triples", "nt"),
        ("application/ld+json", "json-ld"),
        ("application/rdf+xml", "xml"),
    ]:
        r = _get(url, CONSTRUCT, media)
        assert r.status_code == 200
        assert r.headers["content-type"].startswith(media)
        g = rdflib.Graph().parse(data=r.content, format=fmt)
        assert set(g) == {
            (rdflib.URIRef(f"{E}a"), rdflib.URIRef(f"{E}knows"), rdflib.URIRef(f"{E}b"))
        }


def test_accept_is_negotiated_by_quality(url: str) -> None:
    r = _get(url, SELECT, "text/csv;q=0.5, application/sparql-results+xml;q=0.9")
    assert r.headers["content-type"].startswith("application/sparql-results+xml")
    r = _get(url, SELECT, "text/html, */*;q=0.1")  # a browser
    assert r.headers["content-type"].startswith("application/sparql-results+json")
    r = _get(url, SELECT, "image/png")
    assert r.status_code == 406
    assert "offered" in r.json()["message"]
    assert _get(url, "ASK {}", "text/turtle").status_code == 406


def test_malformed_query_is_400_with_line_and_column(url: str) -> None:
    r = _get(url, "SELECT * WHERE {\n  ?s ?p \n}")
    assert r.status_code == 400
    body = r.json()
    assert body["error"] == "QuerySyntaxError"
    assert body["line"] == 3


# -- limits ----------------------------------------------------------------------------------------


def test_row_limit_is_a_clear_413(url: str) -> None:
    query = "SELECT ?i WHERE { VALUES ?i { " + " ".join(str(i) for i in range(60)) + " } }"
    r = _get(url, query)
    assert r.status_code == 413
    body = r.json()
    assert body["error"] == "ResultLimitError"
    assert body["max_rows"] == 50
    assert "LIMIT" in body["hint"]
    assert _get(url, query + " LIMIT 50").status_code == 200


def test_timeout_is_a_clear_422(url: str) -> None:
    # 50^5 rows to count: past the 2 s limit (about 40 s here), yet short enough that the
    # thread mode's query, which runs on to its end after the 422, does not hold up the suite
    # (40^6 ran for 9 minutes in the background and kept pytest from exiting)
    slow = (
        "SELECT (COUNT(*) AS ?n) WHERE { "
        + " ".join(f"VALUES ?v{i} {{ {' '.join(str(j) for j in range(50))} }}" for i in range(5))
        + " }"
    )
    r = _get(url, slow)
    assert r.status_code == 422, r.text[:200]
    body = r.json()
    assert body["error"] == "QueryTimeoutError"
    assert body["limit_s"] == 2.0


def test_an_answer_larger_than_held_streams_whole(
    live: tuple[LiveServer, OxigraphStore],
) -> None:
    server, _ = live
    n = 40
    # 40 rows x ~10 kB strings: more than HOLD_BYTES, under the row limit.
    query = (
        "SELECT ?i ?pad WHERE { VALUES ?i { "
        + " ".join(str(i) for i in range(n))
        + f' }} BIND(CONCAT(STR(?i), "{"x" * 10_000}") AS ?pad) }}'
    )
    with httpx.stream(
        "POST",
        f"{server.url}/sparql",
        content=query.encode(),
        headers={"Content-Type": "application/sparql-query"},
        timeout=30,
    ) as r:
        assert r.status_code == 200
        assert "content-length" not in r.headers  # streamed, not held
        body = r.read()
    assert len(body) > HOLD_BYTES
    rows = json.loads(body)["results"]["bindings"]
    assert len(rows) == n


# -- real clients ----------------------------------------------------------------------------------


def test_sparqlwrapper_queries_and_updates(
    url: str, live: tuple[LiveServer, OxigraphStore]
) -> None:
    _, store = live
    sw = SPARQLWrapper(url)
    sw.setQuery(SELECT)
    sw.setReturnFormat(JSON)
    result = sw.query().convert()
    assert [b["name"]["value"] for b in result["results"]["bindings"]] == [
        "Ana",
        'Bo, "the" builder',
    ]
    up = SPARQLWrapper(url)
    up.setMethod(POST)
    up.addCustomHttpHeader("Authorization", f"Bearer {TOKEN}")
    up.setQuery(f'INSERT DATA {{ GRAPH <{E}sw> {{ <{E}c> <{E}name> "Cy" }} }}')
    assert up.query().response.status == 204
    assert store.count(graph=f"{E}sw") == 1


def test_rdflib_sparqlstore_and_update_store(
    url: str, live: tuple[LiveServer, OxigraphStore]
) -> None:
    _, store = live
    graph = rdflib.Graph(SPARQLStore(url))
    names = sorted(str(row[0]) for row in graph.query(f"SELECT ?n WHERE {{ ?s <{E}name> ?n }}"))
    assert names[:2] == ["Ana", 'Bo, "the" builder']
    assert graph.query("ASK { }").askAnswer is True
    triples = list(graph.query(CONSTRUCT))
    assert len(triples) == 1

    update_store = SPARQLUpdateStore(url, url, auth=None, headers=AUTH)
    g = rdflib.Graph(update_store, identifier=rdflib.URIRef(f"{E}rdflib"))
    g.add((rdflib.URIRef(f"{E}d"), rdflib.URIRef(f"{E}name"), rdflib.Literal("Di")))
    assert store.count(graph=f"{E}rdflib") == 1
    assert len(g) == 1
