"""Store.query_to: streamed answers in every format, row limit and timeout, on both backends."""

from __future__ import annotations

import csv
import io
import json
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from kg import (
    IRI,
    Literal,
    OxigraphStore,
    Quad,
    QuerySyntaxError,
    Store,
    parse_rdf,
)
from kg.errors import (
    QueryMemoryError,
    QueryTimeoutError,
    ResultFormatError,
    ResultLimitError,
    StoreError,
)
from kg.store import QueryLimits, QueryOutcome
from ontology.errors import InputError
from ontology.namespaces import XSD

E = "http://example.org/limits/"
G = "http://example.org/limits/graph"
SRX = "{http://www.w3.org/2005/sparql-results#}"


def _fill(store: Store, n: int) -> None:
    store.insert(
        Quad(IRI(f"{E}s{i}"), IRI(f"{E}p"), Literal(str(i), XSD.integer), None) for i in range(n)
    )
    store.insert([Quad(IRI(f"{E}x"), IRI(f"{E}label"), Literal('a "b", c\nd', lang="en"), IRI(G))])


def _run(store: Store, query: str, fmt: str, **kwargs: object) -> tuple[QueryOutcome, bytes]:
    out = io.BytesIO()
    outcome = store.query_to(out, query, format=fmt, **kwargs)  # type: ignore[arg-type]
    return outcome, out.getvalue()


SELECT = f"SELECT ?s ?o WHERE {{ ?s <{E}p> ?o }} ORDER BY ?o"


def test_select_json_xml_csv_tsv(any_store: Store) -> None:
    _fill(any_store, 5)
    outcome, body = _run(any_store, SELECT, "json")
    assert (outcome.kind, outcome.rows) == ("select", 5)
    doc = json.loads(body)
    assert doc["head"]["vars"] == ["s", "o"]
    assert [b["o"]["value"] for b in doc["results"]["bindings"]] == ["0", "1", "2", "3", "4"]
    assert doc["results"]["bindings"][0]["o"]["datatype"] == XSD.integer

    _, body = _run(any_store, SELECT, "xml")
    results = ET.fromstring(body).findall(f"{SRX}results/{SRX}result")
    assert len(results) == 5
    cell = results[0].find(f"{SRX}binding[@name='s']/{SRX}uri")
    assert cell is not None and cell.text == f"{E}s0"

    _, body = _run(any_store, SELECT, "csv")
    rows = list(csv.reader(io.StringIO(body.decode())))
    assert rows[0] == ["s", "o"] and rows[1] == [f"{E}s0", "0"] and len(rows) == 6

    _, body = _run(any_store, SELECT, "tsv")
    lines = body.decode().splitlines()
    assert lines[0] == "?s\t?o" and lines[1] == f"<{E}s0>\t0" and len(lines) == 6


def test_select_escapes_literals(any_store: Store) -> None:
    _fill(any_store, 0)
    query = f"SELECT ?l WHERE {{ <{E}x> <{E}label> ?l }}"
    _, body = _run(any_store, query, "csv")
    assert list(csv.reader(io.StringIO(body.decode(), newline=""))) == [["l"], ['a "b", c\nd']]
    _, body = _run(any_store, query, "tsv")
    assert body.decode().splitlines()[1] == '"a \\"b\\", c\\nd"@en'
    _, body = _run(any_store, query, "json")
    binding = json.loads(body)["results"]["bindings"][0]["l"]
    assert binding == {"type": "literal", "value": 'a "b", c\nd', "xml:lang": "en"}
    _, body = _run(any_store, query, "xml")
    node = ET.fromstring(body).find(f"{SRX}results/{SRX}result/{SRX}binding/{SRX}literal")
    assert node is not None and node.text == 'a "b", c\nd'


def test_ask_and_construct(any_store: Store) -> None:
    _fill(any_store, 3)
    outcome, body = _run(any_store, f"ASK {{ <{E}s1> ?p ?o }}", "json")
    assert outcome.kind == "ask" and json.loads(body)["boolean"] is True
    _, body = _run(any_store, f"ASK {{ <{E}nothing> ?p ?o }}", "xml")
    assert ET.fromstring(body).find(f"{SRX}boolean").text == "false"  # type: ignore[union-attr]
    construct = f"CONSTRUCT {{ ?s <{E}q> ?o }} WHERE {{ ?s <{E}p> ?o }}"
    for fmt in ("turtle", "ntriples", "nquads", "trig", "jsonld", "rdfxml"):
        outcome, body = _run(any_store, construct, fmt)
        assert (outcome.kind, outcome.rows) == ("graph", 3), fmt
        quads = parse_rdf(body, fmt)
        assert {(str(q.subject), str(q.object)) for q in quads} == {
            (f"{E}s{i}", str(i)) for i in range(3)
        }, fmt


def test_named_graph_dataset(any_store: Store) -> None:
    _fill(any_store, 2)
    query = "SELECT ?s WHERE { ?s ?p ?o }"
    outcome, body = _run(any_store, query, "csv", default_graphs=[G])
    assert outcome.rows == 1 and f"{E}x" in body.decode()


def test_row_limit_writes_a_complete_prefix(any_store: Store) -> None:
    _fill(any_store, 10)
    out = io.BytesIO()
    with pytest.raises(ResultLimitError, match="more than 4 rows") as info:
        any_store.query_to(out, SELECT, format="json", limits=QueryLimits(max_rows=4))
    assert isinstance(info.value, InputError) and isinstance(info.value, StoreError)
    assert len(json.loads(out.getvalue())["results"]["bindings"]) == 4
    construct = f"CONSTRUCT WHERE {{ ?s <{E}p> ?o }}"
    out = io.BytesIO()
    with pytest.raises(ResultLimitError):
        any_store.query_to(out, construct, format="ntriples", limits=QueryLimits(max_rows=3))
    assert len(parse_rdf(out.getvalue(), "ntriples")) == 3
    # Exactly at the limit is not over it.
    outcome, _ = _run(any_store, SELECT, "csv", limits=QueryLimits(max_rows=10))
    assert outcome.rows == 10


def test_format_and_syntax_errors_write_nothing(any_store: Store) -> None:
    _fill(any_store, 2)
    out = io.BytesIO()
    with pytest.raises(ResultFormatError, match="json, xml, csv, tsv"):
        any_store.query_to(out, SELECT, format="turtle")
    with pytest.raises(ResultFormatError, match="RDF"):
        any_store.query_to(out, "CONSTRUCT WHERE { ?s ?p ?o }", format="csv")
    with pytest.raises(QuerySyntaxError):
        any_store.query_to(out, "SELECT ?s WHERE { ?s ?p ", format="csv")
    assert out.getvalue() == b""


def test_oxigraph_syntax_error_is_short() -> None:
    store = OxigraphStore()
    with pytest.raises(QuerySyntaxError) as info:
        store.query_to(io.BytesIO(), "SELECT ?s WHERE { ?s foo:bar ?o }", format="csv")
    assert (info.value.line, info.value.column) == (1, 29)
    assert "undeclared prefix 'foo:'" in str(info.value)
    with pytest.raises(QuerySyntaxError) as info:
        store.select("SELECT * WHERE {\n ?s ?p ?o . FILTER(?s = ?) }")
    message = str(info.value)
    assert "\\u{" not in message and "..=" not in message and message.count("1:") <= 1
    assert info.value.line == 1 or info.value.line == 2


def _cross_store(path: Path | None, n: int = 3000) -> OxigraphStore:
    store = OxigraphStore(path)
    _fill(store, n)
    return store


# A filter no row passes over a 27-billion-row cross join: Oxigraph never reaches a first row and
# its memory stays flat, so only the time limit can stop it (whatever the machine's speed).
RUNAWAY = "SELECT ?a ?b ?c WHERE { ?a ?p ?o . ?b ?q ?r . ?c ?x ?y FILTER(?o + ?r + ?y < 0) }"
# A sort over a 9M-row cross join: its memory grows until the cap stops it.
GROWING = "SELECT ?a ?b WHERE { ?a ?p ?o . ?b ?q ?r } ORDER BY DESC(?o) ?r"


@pytest.mark.parametrize("where", ["disk", "memory"])
def test_timeout_stops_a_runaway_query_within_a_second(tmp_path: Path, where: str) -> None:
    store = _cross_store(tmp_path / "store" if where == "disk" else None)
    out = io.BytesIO()
    start = time.monotonic()
    with pytest.raises(QueryTimeoutError, match=r"time limit of 1\.5 s") as info:
        store.query_to(out, RUNAWAY, format="csv", limits=QueryLimits(timeout_s=1.5))
    elapsed = time.monotonic() - start
    assert 1.5 <= elapsed < 2.5, elapsed
    assert isinstance(info.value, InputError)
    # The store is still usable afterwards.
    assert store.count() == 3001
    store.close()


def test_query_sees_unflushed_writes_of_this_process(disk_store: OxigraphStore) -> None:
    _fill(disk_store, 3)
    disk_store.insert([Quad(IRI(f"{E}late"), IRI(f"{E}p"), Literal("9", XSD.integer), None)])
    outcome, body = _run(disk_store, SELECT, "csv")
    assert outcome.rows == 4 and f"{E}late" in body.decode()


def test_limits_validate() -> None:
    with pytest.raises(InputError):
        QueryLimits(timeout_s=0)
    with pytest.raises(InputError):
        QueryLimits(max_rows=-1)
    assert QueryLimits() == QueryLimits(timeout_s=30.0, max_rows=1_000_000)


@pytest.mark.parametrize("where", ["disk", "memory"])
def test_memory_limit_stops_a_growing_query(
    tmp_path: Path, where: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("kg._bounded.QUERY_MEMORY", 256 << 20)
    store = _cross_store(tmp_path / "store" if where == "disk" else None)
    with pytest.raises(QueryMemoryError, match="more than 256 MiB") as info:
        store.query_to(io.BytesIO(), GROWING, format="csv", limits=QueryLimits(timeout_s=120))
    assert isinstance(info.value, InputError)
    outcome, _ = _run(store, SELECT + " LIMIT 3", "csv")  # an ordinary query still runs
    assert outcome.rows == 3
    store.close()
