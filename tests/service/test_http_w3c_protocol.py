"""All 34 tests of the W3C SPARQL 1.1 Protocol suite against the live service at ``/sparql``.

The manifest (``protocol/manifest.ttl``) is read as RDF: every request of every test, in order,
with its method, path, headers and body (in its declared encoding), and every expected status,
result format and boolean. Before each test the store holds the suite's ``data*.nt`` under the
graph IRIs the manifest gives them.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest
import rdflib
from pydantic import SecretStr
from rdflib import RDF, Namespace
from rdflib.collection import Collection

from kg import OxigraphStore
from service.app import create_app
from service.settings import HttpSettings, Settings
from tests.service.live_server import LiveServer

SUITE = Path("/work/shared/data/w3c-rdf-tests/sparql/sparql11/protocol")
MF = Namespace("http://www.w3.org/2001/sw/DataAccess/tests/test-manifest#")
HT = Namespace("http://www.w3.org/2011/http#")
CNT = Namespace("http://www.w3.org/2011/content#")
HTS = Namespace("http://www.w3.org/2011/http-statusCodes#")
UT = Namespace("http://www.w3.org/2009/sparql/tests/test-update#")
RDFS = Namespace("http://www.w3.org/2000/01/rdf-schema#")
TOKEN = "w3c-suite-token"

TABULAR = {
    "application/sparql-results+xml",
    "application/sparql-results+json",
    "text/csv",
    "text/tab-separated-values",
}
BOOLEAN = {"application/sparql-results+xml", "application/sparql-results+json"}
RDF_TYPES = {"application/rdf+xml", "text/turtle", "application/n-triples"}


@dataclass(frozen=True)
class Expected:
    statuses: frozenset[str]  # "2xx", "3xx", "4xx"
    format: str | None
    boolean: bool | None


@dataclass(frozen=True)
class ProtocolRequest:
    method: str
    path: str
    headers: dict[str, str]
    body: bytes | None
    expected: Expected


@dataclass(frozen=True)
class ProtocolTest:
    name: str
    title: str
    requests: tuple[ProtocolRequest, ...]


def _manifest() -> tuple[list[ProtocolTest], dict[str, Path]]:
    g = rdflib.Graph()
    g.parse(SUITE / "manifest.ttl", format="turtle", publicID=(SUITE / "manifest.ttl").as_uri())
    manifest = next(g.subjects(RDF.type, MF.Manifest))
    entries = Collection(g, g.value(manifest, MF.entries))
    graphs: dict[str, Path] = {}
    tests = []
    for entry in entries:
        for data in g.objects(entry, UT.graphData):
            file = Path(str(g.value(data, UT.graph)).removeprefix("file://"))
            graphs[str(g.value(data, RDFS.label))] = file
        action = g.value(entry, MF.action)
        requests = []
        for req in Collection(g, g.value(action, HT.requests)):
            headers = {}
            hlist = g.value(req, HT.headers)
            if hlist is not None:
                for h in Collection(g, hlist):
                    headers[str(g.value(h, HT.fieldName))] = str(g.value(h, HT.fieldValue))
            body = None
            content = g.value(req, HT.body)
            if content is not None:
                encoding = str(g.value(content, CNT.characterEncoding) or "UTF-8")
                body = str(g.value(content, CNT.chars)).encode(encoding)
            resp = g.value(req, HT.resp)
            statuses = frozenset(
                str(s).rsplit("StatusCode", 1)[-1] for s in g.objects(resp, MF.expectedStatus)
            )
            fmt = g.value(resp, MF.expectedFormat)
            boolean = g.value(resp, MF.expectedBoolean)
            requests.append(
                ProtocolRequest(
                    method=str(g.value(req, HT.methodName)),
                    path=str(g.value(req, HT.absolutePath)),
                    headers=headers,
                    body=body,
                    expected=Expected(
                        statuses,
                        str(fmt) if fmt is not None else None,
                        boolean.toPython() if boolean is not None else None,
                    ),
                )
            )
        name = str(entry).rsplit("#", 1)[-1]
        tests.append(ProtocolTest(name, str(g.value(entry, MF.name)), tuple(requests)))
    return tests, graphs


TESTS, GRAPHS = _manifest()


def test_the_manifest_has_34_tests_and_3_data_graphs() -> None:
    assert len(TESTS) == 34
    assert len({t.name for t in TESTS}) == 34
    assert sorted(p.name for p in GRAPHS.values()) == ["data1.nt", "data2.nt", "data3.nt"]


@pytest.fixture(scope="module", params=["process", "thread"])
def service(request: pytest.FixtureRequest) -> Iterator[tuple[LiveServer, OxigraphStore]]:
    """The service in each query isolation mode (INTERO_QUERY_ISOLATION)."""
    store = OxigraphStore()
    http = HttpSettings(token=SecretStr(TOKEN), query_isolation=request.param)
    with LiveServer(create_app(Settings(), http, store=store)) as live:
        yield live, store
    store.close()


def _media(response: httpx.Response) -> str:
    return response.headers.get("content-type", "").split(";")[0].strip().lower()


def _boolean(response: httpx.Response) -> bool:
    media = _media(response)
    if media == "application/sparql-results+json":
        value = json.loads(response.content)["boolean"]
        assert isinstance(value, bool)
        return value
    assert media == "application/sparql-results+xml", media
    root = ET.fromstring(response.content)
    node = root.find("{http://www.w3.org/2005/sparql-results#}boolean")
    assert node is not None and node.text in ("true", "false")
    return node.text == "true"


def _check(response: httpx.Response, expected: Expected) -> None:
    family = f"{response.status_code // 100}xx"
    assert family in expected.statuses, (response.status_code, response.text[:300])
    if expected.format == "boolean":
        assert _media(response) in BOOLEAN
    elif expected.format == "tabular":
        assert _media(response) in TABULAR
    elif expected.format == "RDF":
        media = _media(response)
        assert media in RDF_TYPES
        fmt = {"application/rdf+xml": "xml", "text/turtle": "turtle"}.get(media, "nt")
        rdflib.Graph().parse(data=response.content, format=fmt)
    if expected.boolean is not None:
        assert _boolean(response) is expected.boolean


@pytest.mark.parametrize("test", TESTS, ids=[t.name for t in TESTS])
def test_w3c_protocol(service: tuple[LiveServer, OxigraphStore], test: ProtocolTest) -> None:
    live, store = service
    store.clear()
    for iri, file in GRAPHS.items():
        store.load(file, format="ntriples", graph=iri)
    with httpx.Client(base_url=live.url, follow_redirects=False, timeout=60) as client:
        for req in test.requests:
            assert req.path.startswith("/sparql/")
            path = "/sparql" + req.path.removeprefix("/sparql/")
            if path.startswith("/sparql") and not path.startswith("/sparql?") and path != "/sparql":
                path = "/sparql?" + path.removeprefix("/sparql")
            headers = {**req.headers, "Authorization": f"Bearer {TOKEN}"}
            response = client.request(req.method, path, headers=headers, content=req.body)
            _check(response, req.expected)
