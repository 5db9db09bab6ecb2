"""Lookups (one triple pattern with an IRI subject) answered in the calling thread
(kg.OxigraphStore.query_lookup): the same bytes as the worker's answer, every other query left to
the workers, a lookup over LOOKUP_ROWS rows too, and this process's writes seen at once."""

from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg import IRI, Literal, OxigraphStore, Quad
from kg._oxigraph import LOOKUP_ROWS
from kg.store import QueryLimits
from ontology.namespaces import XSD

E = "http://example.org/lookup/"


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Iterator[OxigraphStore]:
    s = OxigraphStore(tmp_path_factory.mktemp("lookup") / "store", query_workers=1)
    s.insert(
        [Quad(IRI(f"{E}s{i}"), IRI(f"{E}p{i % 3}"), Literal(str(i), XSD.integer)) for i in range(9)]
        + [Quad(IRI(f"{E}s1"), IRI(f"{E}q"), Literal("in g"), IRI(f"{E}g"))]
        + [Quad(IRI(f"{E}big"), IRI(f"{E}p"), IRI(f"{E}o{i}")) for i in range(LOOKUP_ROWS + 1)]
    )
    yield s
    s.close()


def _worker_answer(store: OxigraphStore, query: str, fmt: str, **dataset: object) -> bytes:
    out = io.BytesIO()
    store.query_to(out, query, format=fmt, limits=QueryLimits(timeout_s=30), **dataset)  # type: ignore[arg-type]
    return out.getvalue()


@settings(max_examples=25, deadline=None)
@given(
    subject=st.integers(0, 10),
    shape=st.sampled_from(
        [
            "SELECT ?p ?o WHERE {{ <{s}> ?p ?o }}",
            "select * where{{<{s}> ?p ?o .}}",
            "SELECT ?o WHERE {{ <{s}> <" + E + "p1> ?o }}",
            "SELECT ?p WHERE {{ <{s}> ?p <" + E + "o3> }}",
        ]
    ),
    fmt=st.sampled_from(["json", "xml", "csv", "tsv"]),
)
def test_a_lookup_is_answered_as_the_worker_answers_it(
    store: OxigraphStore, subject: int, shape: str, fmt: str
) -> None:
    query = shape.format(s=f"{E}s{subject}")
    answer = store.query_lookup(query, format=fmt)
    assert answer is not None
    assert answer == _worker_answer(store, query, fmt)


def test_a_lookup_over_a_dataset_is_answered_as_the_worker_answers_it(
    store: OxigraphStore,
) -> None:
    query = f"SELECT ?p ?o WHERE {{ <{E}s1> ?p ?o }}"
    for graphs in ([f"{E}g"], []):
        answer = store.query_lookup(query, format="json", default_graphs=graphs)
        assert answer == _worker_answer(store, query, "json", default_graphs=graphs)
    assert b"in g" in (store.query_lookup(query, format="json") or b"")


@pytest.mark.parametrize(
    "query",
    [
        f"SELECT ?p ?o WHERE {{ <{E}s1> ?p ?o }} ORDER BY ?o",
        f"SELECT ?p ?o WHERE {{ <{E}s1> ?p ?o }} LIMIT 1",
        f"SELECT (COUNT(*) AS ?n) WHERE {{ <{E}s1> ?p ?o }}",
        "SELECT ?s WHERE { ?s ?p ?o }",
        f"SELECT ?o ?x WHERE {{ <{E}s1> ?p ?o . ?o ?q ?x }}",
        f"PREFIX e: <{E}> SELECT ?p ?o WHERE {{ e:s1 ?p ?o }}",
        f"ASK {{ <{E}s1> ?p ?o }}",
        f"SELECT ?p ?o WHERE {{ <{E}big> ?p ?o }}",  # more rows than LOOKUP_ROWS
        "SELECT ?p ?o WHERE { <relative> ?p ?o }",  # fails here: the worker reports it
    ],
)
def test_other_queries_are_left_to_the_workers(store: OxigraphStore, query: str) -> None:
    assert store.query_lookup(query, format="json") is None


def test_a_lookup_sees_this_processs_write_at_once(tmp_path: Path) -> None:
    s = OxigraphStore(tmp_path / "store", query_workers=1)
    try:
        query = f"SELECT ?o WHERE {{ <{E}new> <{E}p> ?o }}"
        assert b"fresh" not in (s.query_lookup(query, format="csv") or b"x")
        s.insert([Quad(IRI(f"{E}new"), IRI(f"{E}p"), Literal("fresh"))])
        assert s.query_lookup(query, format="csv") == b"o\r\nfresh\r\n"
    finally:
        s.close()
