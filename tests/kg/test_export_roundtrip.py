"""Export, then load into a fresh store: the same quads (count and content), on both backends.

The formats that keep named graphs (N-Quads, TriG, JSON-LD) round-trip a whole dataset; the
graph-less ones (Turtle, N-Triples, RDF/XML) round-trip one graph.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kg import IRI, Literal, OxigraphStore, Quad, Store, parse_rdf
from kg.errors import ResultFormatError
from ontology.namespaces import RDF, XSD

E = "http://example.org/rt/"
GRAPHS = [f"{E}graph/{n}" for n in ("one", "two", "three")]

_text = st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")), max_size=12)
_iri = st.sampled_from(["a", "b", "c", "d", "e-f", "g_h", "%C3%A9"]).map(lambda s: IRI(E + s))
_predicate = st.sampled_from(["p", "q", "name", "speed"]).map(lambda s: IRI(E + s))
_literal = st.one_of(
    _text.map(lambda s: Literal(s, XSD.string)),
    st.tuples(_text, st.sampled_from(["en", "de", "fr-be"])).map(
        lambda t: Literal(t[0], RDF.langString, t[1])
    ),
    st.integers(-(10**9), 10**9).map(lambda i: Literal(str(i), XSD.integer)),
)
_quad = st.builds(
    Quad,
    _iri,
    _predicate,
    st.one_of(_iri, _literal),
    st.one_of(st.none(), st.sampled_from(GRAPHS).map(IRI)),
)


def _quads(data: bytes, fmt: str) -> set[Quad]:
    return set(parse_rdf(data, fmt))  # type: ignore[arg-type]


@settings(
    max_examples=20,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(quads=st.lists(_quad, max_size=25), fmt=st.sampled_from(["nquads", "trig", "jsonld"]))
def test_dataset_export_round_trips(any_store: Store, quads: list[Quad], fmt: str) -> None:
    any_store.clear()
    expected = set(quads)
    any_store.insert(expected)
    assert any_store.count() == len(expected)
    data = any_store.export(format=fmt)  # type: ignore[arg-type]
    assert _quads(data, fmt) == expected

    fresh = OxigraphStore()
    fresh.load(data, format=fmt)  # type: ignore[arg-type]
    assert fresh.count() == len(expected)
    assert _quads(fresh.export(format="nquads"), "nquads") == expected
    assert fresh.graphs() == sorted({q.graph for q in expected if q.graph is not None})

    # And back into the same backend, emptied: what it holds is what it held.
    any_store.clear()
    any_store.load(data, format=fmt)  # type: ignore[arg-type]
    assert any_store.count() == len(expected)
    assert _quads(any_store.export(format="nquads"), "nquads") == expected


@settings(
    max_examples=15,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    quads=st.lists(_quad, max_size=20),
    graph=st.sampled_from(GRAPHS),
    fmt=st.sampled_from(["turtle", "ntriples", "rdfxml"]),
)
def test_one_graph_export_round_trips(
    any_store: Store, quads: list[Quad], graph: str, fmt: str
) -> None:
    any_store.clear()
    any_store.insert(quads)
    expected = {Quad(q.subject, q.predicate, q.object, None) for q in quads if q.graph == graph}
    data = any_store.export(graph=graph, format=fmt)  # type: ignore[arg-type]
    fresh = OxigraphStore()
    fresh.load(data, format=fmt)  # type: ignore[arg-type]
    assert fresh.count() == len(expected)
    assert _quads(fresh.export(format="nquads"), "nquads") == expected


def test_rdfxml_refuses_a_predicate_it_cannot_write(any_store: Store) -> None:
    any_store.insert([Quad(IRI(f"{E}a"), IRI(f"{E}p/"), Literal("x", XSD.string), None)])
    with pytest.raises(ResultFormatError, match="RDF/XML cannot write the predicate"):
        any_store.export(format="rdfxml")
    assert any_store.export(format="ntriples")  # the other formats still can
