"""Answers a Virtuoso cuts at ResultSetMaxRows: exports page through them, user queries report them.

The shared fixture's server allows 10M rows, which hides the cut; this module starts its own
Virtuoso with ``ResultSetMaxRows = 1000`` (a stock Debian ini has 10000).
"""

from __future__ import annotations

import logging
from collections.abc import Iterator

import httpx
import pytest

from kg import IRI, OxigraphStore, StoreError
from kg._sparql_endpoint import SparqlEndpointStore
from kg._virtuoso import VirtuosoError, VirtuosoServer, find_virtuoso

pytestmark = pytest.mark.endpoint

E = "http://example.org/"
G = "http://example.org/graph/big"
CAP = 1000
N_GRAPH, N_DEFAULT = 5000, 10_500  # 10_500: pages past OFFSET 10000 (MaxSortedTopRows)


def _data() -> str:
    """N-Quads: 5000 triples in G (varied literals, shared subjects), 10500 in the default graph."""
    objects = [
        lambda i: f'"v{i}"',
        lambda i: f'"{i}"^^<http://www.w3.org/2001/XMLSchema#integer>',
        lambda i: f'"Ünï {i} \\"quoted\\" \\\\ {{ }} ; DROP ALL"@de',
        lambda i: f"<{E}o{i % 50}>",
    ]
    lines = [f"<{E}s{i // 3}> <{E}p{i % 3}> {objects[i % 4](i)} <{G}> ." for i in range(N_GRAPH)]
    lines += [f'<{E}d{i}> <{E}p> "d{i}" .' for i in range(N_DEFAULT)]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def capped() -> Iterator[VirtuosoServer]:
    try:
        find_virtuoso()
    except VirtuosoError as exc:
        pytest.fail(f"{exc} -- run `make test`", pytrace=False)
    with VirtuosoServer(buffers=20000, result_set_max_rows=CAP) as server:
        store = SparqlEndpointStore(server.sparql_url, timeout=120.0)
        assert store.load(_data(), format="nquads") == N_GRAPH + N_DEFAULT
        store.close()
        yield server


@pytest.fixture
def store(capped: VirtuosoServer) -> Iterator[SparqlEndpointStore]:
    s = SparqlEndpointStore(capped.sparql_url, timeout=120.0)
    yield s
    s.close()


def _canonical(data: bytes) -> list[str]:
    return sorted(data.decode().splitlines())


def test_the_server_really_cuts_answers(store: SparqlEndpointStore) -> None:
    # the premise: one plain query cannot read the graph (else this module tests nothing)
    warn = SparqlEndpointStore(store.query_url, on_truncated="warn")
    rows = warn.select("SELECT ?s ?p ?o WHERE { GRAPH $g { ?s ?p ?o } }", {"g": IRI(G)}).rows
    assert len(rows) == CAP
    warn.close()


@pytest.mark.parametrize("page_size", [10_000, 700])
def test_export_pages_past_the_cap(store: SparqlEndpointStore, page_size: int) -> None:
    store.page_size = page_size
    expected = OxigraphStore()
    expected.load(_data(), format="nquads")
    assert store.count(graph=G) == N_GRAPH and store.count() == N_GRAPH + N_DEFAULT
    whole = store.export(format="nquads")
    copy = OxigraphStore()
    copy.load(whole, format="nquads")
    assert copy.count() == N_GRAPH + N_DEFAULT
    assert _canonical(copy.export(format="nquads")) == _canonical(expected.export(format="nquads"))
    one = store.export(graph=G, format="ntriples")
    assert _canonical(one) == _canonical(expected.export(graph=G, format="ntriples"))
    assert len(_canonical(one)) == N_GRAPH


def test_graphs_are_listed_past_the_cap(store: SparqlEndpointStore) -> None:
    names = [f"{E}many/{i:04d}" for i in range(CAP + 150)]

    def each_100(template: str) -> None:  # one request of 1150 graphs is too large for Virtuoso
        for start in range(0, len(names), 100):
            body = " ".join(template.format(g=g) for g in names[start : start + 100])
            response = httpx.post(
                store.query_url,
                content=body.encode(),
                headers={"Content-Type": "application/sparql-update"},
                timeout=60,
            )
            assert response.is_success, response.text[:300]

    each_100(f"INSERT DATA {{{{ GRAPH <{{g}}> {{{{ <{E}x> <{E}in> <{{g}}> }}}} }}}} ;")
    try:
        assert store.graphs() == sorted([G, *names])
    finally:
        each_100("DROP SILENT GRAPH <{g}> ;")
    assert store.graphs() == [G]


def test_a_select_the_server_cuts_is_an_error(store: SparqlEndpointStore) -> None:
    query = "SELECT ?s ?o WHERE { GRAPH $g { ?s ?p ?o } }"
    with pytest.raises(StoreError, match=rf"limit of {CAP} rows"):
        store.select(query, {"g": IRI(G)})
    with pytest.raises(StoreError, match=rf"limit of {CAP} rows"):
        store.construct("CONSTRUCT { ?s ?p ?o } WHERE { GRAPH $g { ?s ?p ?o } }", {"g": IRI(G)})
    # below the cap: answered as usual
    assert len(store.select(query + f" LIMIT {CAP - 1}", {"g": IRI(G)})) == CAP - 1
    triples = store.construct(f"CONSTRUCT {{ ?s <{E}p> ?o }} WHERE {{ ?s <{E}p> ?o }} LIMIT 10")
    assert len(triples) == 10


def test_a_cut_select_can_be_a_warning(
    store: SparqlEndpointStore, caplog: pytest.LogCaptureFixture
) -> None:
    warn = SparqlEndpointStore(store.query_url, on_truncated="warn")
    with caplog.at_level(logging.WARNING, logger="kg._sparql_endpoint"):
        rows = warn.select("SELECT ?s WHERE { GRAPH $g { ?s ?p ?o } }", {"g": IRI(G)}).rows
    assert len(rows) == CAP
    assert any(f"limit of {CAP} rows" in r.getMessage() for r in caplog.records)
    warn.close()
