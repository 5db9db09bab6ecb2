"""Shared fixtures: stores on every backend, and one real Virtuoso server per test session.

- ``oxigraph_store``: an in-memory :class:`kg.OxigraphStore`.
- ``disk_store``: an on-disk :class:`kg.OxigraphStore` under ``tmp_path``.
- ``virtuoso``: a session-wide :class:`kg._virtuoso.VirtuosoServer` (Debian's ``virtuoso-t`` on free
  127.0.0.1 ports in a temp folder; SPARQL update granted to the anonymous user). It FAILS, not
  skips, when Virtuoso is missing: ``make test`` installs ``virtuoso-opensource``.
- ``virtuoso_store``: an empty :class:`kg.SparqlEndpointStore` on that server.
- ``any_store``: parametrised over ``["oxigraph", "virtuoso"]``; a fresh, empty store per test.

"Empty" on Virtuoso: before each test every non-system graph is cleared (the server keeps its own
``virtrdf#``, ``ldp#``, service-description and DAV graphs, which the store never lists, counts,
exports or clears; queries over the union do see them, so tests query their own IRIs). Tests run
one after the other on the shared server, so they never see each other's data.
"""

from __future__ import annotations

import socket
from collections.abc import Iterator
from pathlib import Path

import pytest

from kg import OxigraphStore, Store
from kg._sparql_endpoint import SparqlEndpointStore
from kg._virtuoso import VirtuosoError, VirtuosoServer, find_virtuoso

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def oxigraph_store() -> Iterator[OxigraphStore]:
    store = OxigraphStore()
    yield store
    store.close()


@pytest.fixture
def disk_store(tmp_path: Path) -> Iterator[OxigraphStore]:
    store = OxigraphStore(tmp_path / "store")
    yield store
    store.close()


@pytest.fixture(scope="session")
def virtuoso(tmp_path_factory: pytest.TempPathFactory) -> Iterator[VirtuosoServer]:
    try:
        find_virtuoso()
    except VirtuosoError as exc:
        pytest.fail(f"{exc} -- run `make test`, which installs virtuoso-opensource", pytrace=False)
    server = VirtuosoServer(tmp_path_factory.mktemp("virtuoso"))
    server.start()  # stops itself if it fails to come up
    try:
        yield server
    finally:
        server.stop()


def _fresh_endpoint_store(server: VirtuosoServer) -> SparqlEndpointStore:
    store = SparqlEndpointStore(server.sparql_url, timeout=120.0)
    store.clear()
    assert store.count() == 0 and store.graphs() == []
    return store


@pytest.fixture
def virtuoso_store(virtuoso: VirtuosoServer) -> Iterator[SparqlEndpointStore]:
    store = _fresh_endpoint_store(virtuoso)
    yield store
    store.close()


@pytest.fixture(params=["oxigraph", pytest.param("virtuoso", marks=pytest.mark.endpoint)])
def any_store(request: pytest.FixtureRequest) -> Iterator[Store]:
    store: Store
    if request.param == "oxigraph":
        store = OxigraphStore()
    else:
        store = _fresh_endpoint_store(request.getfixturevalue("virtuoso"))
    yield store
    store.close()


@pytest.fixture
def closed_port_url() -> str:
    """A SPARQL URL on 127.0.0.1 where nothing listens."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return f"http://127.0.0.1:{port}/sparql"
