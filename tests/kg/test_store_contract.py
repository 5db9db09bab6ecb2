"""The store contract, run on both backends (embedded Oxigraph, a real Virtuoso) via any_store."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kg import (
    IRI,
    BNode,
    Literal,
    OxigraphStore,
    Quad,
    QuerySyntaxError,
    RdfParseError,
    SelectResult,
    Store,
    StoreUnavailableError,
    Triple,
    load_files,
    run_query,
)
from kg._sparql_endpoint import SparqlEndpointStore
from ontology.namespaces import RDF, XSD

E = "http://example.org/"
G = "http://example.org/graph/one"
G2 = "http://example.org/graph/two"


def iri(local: str) -> IRI:
    return IRI(E + local)


# The same three triples in every format: e:a e:name "Ann"@en ; e:age 42 ; e:knows e:b .
EXPECTED = {
    Triple(iri("a"), iri("name"), Literal("Ann", RDF.langString, "en")),
    Triple(iri("a"), iri("age"), Literal("42", XSD.integer)),
    Triple(iri("a"), iri("knows"), iri("b")),
}
TRIPLE_TEXTS: dict[str, str] = {
    "turtle": f'@prefix e: <{E}> .\ne:a e:name "Ann"@en ; e:age 42 ; e:knows e:b .\n',
    "ntriples": (
        f'<{E}a> <{E}name> "Ann"@en .\n'
        f'<{E}a> <{E}age> "42"^^<{XSD.integer}> .\n'
        f"<{E}a> <{E}knows> <{E}b> .\n"
    ),
    "jsonld": json.dumps(
        {
            "@id": f"{E}a",
            f"{E}name": {"@value": "Ann", "@language": "en"},
            f"{E}age": {"@value": "42", "@type": XSD.integer},
            f"{E}knows": {"@id": f"{E}b"},
        }
    ),
    "rdfxml": (
        '<?xml version="1.0"?>\n'
        '<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#"'
        f' xmlns:e="{E}">\n'
        f'  <rdf:Description rdf:about="{E}a">\n'
        '    <e:name xml:lang="en">Ann</e:name>\n'
        f'    <e:age rdf:datatype="{XSD.integer}">42</e:age>\n'
        f'    <e:knows rdf:resource="{E}b"/>\n'
        "  </rdf:Description>\n"
        "</rdf:RDF>\n"
    ),
}
# Quad formats: the same triples, e:knows in graph G, the rest in the default graph.
QUAD_TEXTS: dict[str, str] = {
    "nquads": (
        f'<{E}a> <{E}name> "Ann"@en .\n'
        f'<{E}a> <{E}age> "42"^^<{XSD.integer}> .\n'
        f"<{E}a> <{E}knows> <{E}b> <{G}> .\n"
    ),
    "trig": (
        f'@prefix e: <{E}> .\ne:a e:name "Ann"@en ; e:age 42 .\n<{G}> {{ e:a e:knows e:b . }}\n'
    ),
}
BAD_TEXTS: dict[str, tuple[str, int]] = {  # format -> (malformed text, line of the error)
    "turtle": (f'@prefix e: <{E}> .\ne:a e:p "ok" .\ne:a e:p "broken .\n', 3),
    "ntriples": (f"<{E}a> <{E}p> <{E}b> .\n<{E}a> <{E}p> .\n", 2),
    "nquads": (f"<{E}a> <{E}p> <{E}b> <{G}> .\n<{E}a> <{E}p> <{E}b> <{G}> <x> .\n", 2),
    "trig": (f"@prefix e: <{E}> .\n<{G}> {{ e:a e:p e:b . }}\n<{G}> {{ e:a e:p e:c e:d . }}\n", 3),
    "jsonld": ('{"@id": "http://example.org/a",\n "http://example.org/p": [1,\n', 3),
}
EXTENSIONS = {"turtle": "ttl", "ntriples": "nt", "nquads": "nq", "trig": "trig", "jsonld": "jsonld"}
HOSTILE = [
    '"} ; DROP ALL ; INSERT DATA {',
    '"} ; DROP ALL ; INSERT DATA { <http://example.org/x> <http://example.org/y> "z" } #',
    'it\'s a "quote" and \'\'\'triple\'\'\' and """triple"""',
    'back\\slash \\" \\n \\u0022 end\\',
    "new\nline\r\n\ttab",
    "{braces} } { ?var $var <http://example.org/x> # not a comment",
    "",
    "é 日本語 Ünïcödé ✓",
]


def all_triples(store: Store, subject: IRI) -> set[Triple]:
    rows = store.select("SELECT ?p ?o WHERE { $s ?p ?o }", {"s": subject}).rows
    return {Triple(subject, r["p"], r["o"]) for r in rows}  # type: ignore[arg-type]


def snapshot(store: Store) -> tuple[int, list[str], bytes]:
    """Count, graphs and a canonical (sorted N-Quads) dump of the store."""
    lines = sorted(store.export(format="nquads").decode().splitlines())
    return store.count(), store.graphs(), "\n".join(lines).encode()


# -- load -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", sorted(TRIPLE_TEXTS))
def test_load_triple_formats_default_graph(any_store: Store, fmt: str) -> None:
    assert any_store.load(TRIPLE_TEXTS[fmt], format=fmt) == 3  # type: ignore[arg-type]
    assert any_store.count() == 3
    assert any_store.graphs() == []
    assert all_triples(any_store, iri("a")) == EXPECTED


@pytest.mark.parametrize("fmt", sorted(TRIPLE_TEXTS))
def test_load_triple_formats_named_graph(any_store: Store, fmt: str, tmp_path: Path) -> None:
    ext = {"turtle": ".ttl", "ntriples": ".nt", "jsonld": ".jsonld", "rdfxml": ".rdf"}[fmt]
    path = tmp_path / f"data{ext}"
    path.write_text(TRIPLE_TEXTS[fmt], encoding="utf-8")
    assert any_store.load(path, graph=G) == 3  # format from the extension
    assert any_store.graphs() == [G]
    assert any_store.count(graph=G) == 3
    assert any_store.count() == 3
    # the union: visible without GRAPH
    assert all_triples(any_store, iri("a")) == EXPECTED
    rows = any_store.select(
        "SELECT ?o WHERE { GRAPH $g { $s $p ?o } }", {"g": IRI(G), "s": iri("a"), "p": iri("knows")}
    ).rows
    assert rows == [{"o": iri("b")}]


@pytest.mark.parametrize("fmt", sorted(QUAD_TEXTS))
def test_load_quad_formats(any_store: Store, fmt: str) -> None:
    assert any_store.load(QUAD_TEXTS[fmt], format=fmt) == 3  # type: ignore[arg-type]
    assert any_store.graphs() == [G]
    assert any_store.count(graph=G) == 1
    assert any_store.count() == 3
    assert all_triples(any_store, iri("a")) == EXPECTED
    # default-graph quads go to --graph when one is given; named ones stay in theirs
    any_store.clear()
    assert any_store.load(QUAD_TEXTS[fmt], format=fmt, graph=G2) == 3  # type: ignore[arg-type]
    assert any_store.graphs() == [G, G2]
    assert any_store.count(graph=G2) == 2


def test_load_counts_only_new_triples(any_store: Store) -> None:
    assert any_store.load(TRIPLE_TEXTS["turtle"]) == 3
    assert any_store.load(TRIPLE_TEXTS["turtle"]) == 0
    assert any_store.load(f"<{E}a> <{E}age> 42 . <{E}a> <{E}age> 43 .", format="turtle") == 1
    assert any_store.count() == 4


def test_load_many_counts_per_file_and_blank_nodes(any_store: Store, tmp_path: Path) -> None:
    one = tmp_path / "one.ttl"
    two = tmp_path / "two.nt"
    one.write_text(TRIPLE_TEXTS["turtle"] + 'e:a e:addr [ e:city "Bonn" ] .\n', encoding="utf-8")
    two.write_text(TRIPLE_TEXTS["ntriples"] + f"<{E}c> <{E}p> <{E}d> .\n", encoding="utf-8")
    assert load_files(any_store, [one, two], graph=G) == [5, 1]
    assert any_store.count(graph=G) == 6
    rows = any_store.select(
        "SELECT ?city WHERE { $a $addr ?x . ?x $cityp ?city }",
        {"a": iri("a"), "addr": iri("addr"), "cityp": iri("city")},
    ).rows
    assert rows == [{"city": Literal("Bonn", XSD.string)}]


def test_bulk_load_of_many_triples(any_store: Store) -> None:
    n = 20_000
    text = "".join(f'<{E}s{i}> <{E}p{i % 7}> "v{i}" .\n' for i in range(n))
    assert any_store.load(text.encode(), format="ntriples", graph=G) == n
    assert any_store.count(graph=G) == n
    assert any_store.count() == n
    result = any_store.select("SELECT (COUNT(*) AS ?n) WHERE { ?s $p ?o }", {"p": iri("p3")})
    assert int(str(result.rows[0]["n"])) == len(range(3, n, 7))


# -- bad input leaves the store unchanged --------------------------------------------------------


@pytest.mark.parametrize("fmt", sorted(BAD_TEXTS))
def test_bad_file_leaves_store_unchanged(any_store: Store, fmt: str, tmp_path: Path) -> None:
    any_store.load(TRIPLE_TEXTS["turtle"])
    any_store.load(QUAD_TEXTS["trig"], format="trig", graph=G2)
    before = snapshot(any_store)
    assert before[0] == 6
    text, line = BAD_TEXTS[fmt]
    with pytest.raises(RdfParseError) as err:
        any_store.load(text, format=fmt, source="bad-input")  # type: ignore[arg-type]
    assert err.value.source == "bad-input"
    assert err.value.line == line
    assert f"bad-input:{line}" in str(err.value)
    # as a file among good files: nothing of the good ones is loaded either
    good = tmp_path / "good.nt"
    good.write_text(f"<{E}new> <{E}p> <{E}q> .\n", encoding="utf-8")
    bad = tmp_path / f"bad.{EXTENSIONS[fmt]}"
    bad.write_text(text, encoding="utf-8")
    with pytest.raises(RdfParseError) as err:
        load_files(any_store, [good, bad])
    assert err.value.source == str(bad)
    assert err.value.line == line
    assert snapshot(any_store) == before


def test_rdfxml_error_names_the_source(any_store: Store) -> None:
    with pytest.raises(RdfParseError) as err:
        any_store.load("<rdf:RDF><oops", format="rdfxml", source="x.rdf")
    assert err.value.source == "x.rdf"
    assert any_store.count() == 0


# -- queries --------------------------------------------------------------------------------------


def test_select_ask_construct_describe(any_store: Store) -> None:
    any_store.load(TRIPLE_TEXTS["turtle"], graph=G)
    any_store.load(f'<{E}b> <{E}name> "Bob" . <{E}b> <{E}age> 7 .', format="turtle")
    result = any_store.select(
        "SELECT ?s ?age WHERE { ?s $agep ?age FILTER(?age > 10) } ORDER BY ?s",
        {"agep": iri("age")},
    )
    assert isinstance(result, SelectResult)
    assert result.variables == ["s", "age"]
    assert result.rows == [{"s": iri("a"), "age": Literal("42", XSD.integer)}]
    assert result.python_rows() == [{"s": E + "a", "age": 42}]
    doc = result.to_json()
    assert doc["head"]["vars"] == ["s", "age"]
    assert doc["results"]["bindings"][0]["age"] == {
        "type": "literal",
        "datatype": XSD.integer,
        "value": "42",
    }
    # OPTIONAL leaves unbound variables out of the row
    opt = any_store.select(
        "SELECT ?s ?n WHERE { ?s $age ?a OPTIONAL { ?s $name ?n FILTER(lang(?n) = 'en') } } "
        "ORDER BY ?s",
        {"age": iri("age"), "name": iri("name")},
    )
    assert opt.rows == [
        {"s": iri("a"), "n": Literal("Ann", RDF.langString, "en")},
        {"s": iri("b")},
    ]
    assert any_store.ask("ASK { $s $p $o }", {"s": iri("a"), "p": iri("knows"), "o": iri("b")})
    assert not any_store.ask("ASK { $s $p $s }", {"s": iri("a"), "p": iri("knows")})
    built = any_store.construct(
        "CONSTRUCT { ?o $rev ?s } WHERE { ?s $knows ?o }",
        {"rev": iri("knownBy"), "knows": iri("knows")},
    )
    assert built == [Triple(iri("b"), iri("knownBy"), iri("a"))]
    described = set(any_store.construct("DESCRIBE $b", {"b": iri("b")}))
    assert described == {
        Triple(iri("b"), iri("name"), Literal("Bob", XSD.string)),
        Triple(iri("b"), iri("age"), Literal("7", XSD.integer)),
    }
    # run_query dispatches on the form
    assert run_query(any_store, "ASK { ?s ?p <http://example.org/b> }") is True
    assert isinstance(
        run_query(any_store, "# SELECT in a comment\nDESCRIBE <http://example.org/b>"), list
    )


def test_syntax_error_is_query_syntax_error_with_position(any_store: Store) -> None:
    with pytest.raises(QuerySyntaxError) as err:
        any_store.select("SELECT ?s\nWHERE { ?s ?p }")
    assert err.value.line == 2
    with pytest.raises(QuerySyntaxError) as err:
        any_store.update("INSERT DATA { <http://example.org/a> <http://example.org/b> }")
    assert err.value.line == 1
    assert any_store.count() == 0


# -- updates, inserts, hostile literals -----------------------------------------------------------


def test_update_insert_delete(any_store: Store) -> None:
    any_store.update(
        "INSERT DATA { $a $p 1 . GRAPH $g { $a $p 2 } }",
        {"a": iri("a"), "p": iri("p"), "g": IRI(G)},
    )
    assert any_store.count() == 2
    assert any_store.graphs() == [G]
    values = any_store.select(
        "SELECT ?v WHERE { $a $p ?v } ORDER BY ?v", {"a": iri("a"), "p": iri("p")}
    )
    assert [r["v"] for r in values.rows] == [Literal("1", XSD.integer), Literal("2", XSD.integer)]
    # an update's default graph is the default graph, not the union (as in Oxigraph)
    any_store.update("DELETE WHERE { $a $p ?v }", {"a": iri("a"), "p": iri("p")})
    assert any_store.count() == 1
    assert any_store.count(graph=G) == 1
    any_store.update("DELETE WHERE { GRAPH $g { ?s ?p ?o } }", {"g": IRI(G)})
    assert any_store.count() == 0


def test_failed_update_changes_nothing(any_store: Store, request: pytest.FixtureRequest) -> None:
    from kg import StoreError

    if isinstance(any_store, SparqlEndpointStore):
        request.applymarker(
            pytest.mark.xfail(
                strict=True,
                reason="Virtuoso 7.2 keeps the operations of a request that ran before a "
                "failing one (documented in kg._sparql_endpoint)",
            )
        )
    any_store.load(TRIPLE_TEXTS["turtle"], graph=G)
    before = snapshot(any_store)
    with pytest.raises(StoreError):
        any_store.update(
            "INSERT DATA { GRAPH $g { $a $p 'new' } } ; DROP GRAPH $missing",
            {"g": IRI(G), "a": iri("a"), "p": iri("p"), "missing": iri("no-such-graph")},
        )
    assert snapshot(any_store) == before


def test_insert_and_remove_quads(any_store: Store) -> None:
    quads = [
        Quad(iri("a"), iri("p"), Literal("x")),
        Quad(iri("a"), iri("p"), Literal("y", lang="de"), IRI(G)),
        Quad(iri("a"), iri("p"), Literal("2.5", XSD.double), IRI(G)),
    ]
    assert any_store.insert(quads) == 3
    assert any_store.insert(quads[:1]) == 0
    assert any_store.count() == 3 and any_store.count(graph=G) == 2
    assert any_store.remove(quads[1:2]) == 1
    assert any_store.count(graph=G) == 1
    assert any_store.remove(quads[1:2]) == 0


@pytest.mark.parametrize("text", HOSTILE)
def test_hostile_literal_is_stored_verbatim_and_changes_nothing_else(
    any_store: Store, text: str
) -> None:
    any_store.load(TRIPLE_TEXTS["turtle"], graph=G)
    before = snapshot(any_store)
    any_store.update(
        "INSERT DATA { $s $p $v }", {"s": iri("h"), "p": iri("says"), "v": Literal(text)}
    )
    rows = any_store.select("SELECT ?v WHERE { $s $p ?v }", {"s": iri("h"), "p": iri("says")}).rows
    assert [r["v"].value for r in rows] == [text]  # type: ignore[union-attr]
    # the value also matches as a bound parameter
    assert any_store.ask("ASK { ?s ?p $v }", {"v": Literal(text)})
    # exactly one triple more, everything else as it was
    assert any_store.count() == before[0] + 1
    assert any_store.graphs() == before[1]
    assert all_triples(any_store, iri("a")) == EXPECTED
    # and through insert() / remove(), no SPARQL text involved on Oxigraph
    quad = Quad(iri("h"), iri("quotes"), Literal(text, lang="en"), IRI(G2))
    assert any_store.insert([quad]) == 1
    got = any_store.select("SELECT ?v WHERE { GRAPH $g { ?s ?p ?v } }", {"g": IRI(G2)}).rows
    assert got == [{"v": Literal(text, RDF.langString, "en")}]
    assert any_store.remove([quad]) == 1
    assert any_store.count() == before[0] + 1


def test_binding_rejects_unsafe_iri(any_store: Store) -> None:
    from kg import StoreError

    with pytest.raises(StoreError):
        any_store.select("SELECT * WHERE { $s ?p ?o }", {"s": IRI("http://x> } ; DROP ALL ; <y")})
    assert any_store.count() == 0


# -- export, count, graphs, clear -----------------------------------------------------------------


@pytest.mark.parametrize("fmt", ["turtle", "ntriples", "nquads", "trig", "jsonld"])
def test_export_round_trip(any_store: Store, fmt: str) -> None:
    any_store.load(TRIPLE_TEXTS["turtle"])
    any_store.load(f'<{E}c> <{E}p> "in G" .', format="turtle", graph=G)
    data = any_store.export(format=fmt)  # type: ignore[arg-type]
    copy = OxigraphStore()
    copy.load(data, format=fmt)  # type: ignore[arg-type]
    if fmt in ("nquads", "trig", "jsonld"):
        assert copy.graphs() == [G]
        assert snapshot(copy) == snapshot(any_store)
    else:  # triple formats hold the union
        assert copy.count() == 4 and copy.graphs() == []
    assert all_triples(copy, iri("a")) == EXPECTED
    graph_only = any_store.export(graph=G, format=fmt)  # type: ignore[arg-type]
    one = OxigraphStore()
    one.load(graph_only, format=fmt)  # type: ignore[arg-type]
    assert one.count() == 1


def test_count_graphs_clear(any_store: Store) -> None:
    assert any_store.count() == 0 and any_store.graphs() == []
    any_store.load(TRIPLE_TEXTS["turtle"])
    any_store.load(TRIPLE_TEXTS["turtle"], graph=G)
    any_store.load(TRIPLE_TEXTS["ntriples"], format="ntriples", graph=G2)
    assert any_store.graphs() == [G, G2]
    assert any_store.count() == 9
    assert any_store.count(graph=G2) == 3
    assert any_store.count(graph="http://example.org/none") == 0
    any_store.clear(graph=G)
    assert any_store.graphs() == [G2]
    assert any_store.count() == 6
    assert all_triples(any_store, iri("a")) == EXPECTED
    any_store.clear()
    assert any_store.count() == 0 and any_store.graphs() == []


def test_blank_nodes_survive_a_round_trip(any_store: Store) -> None:
    any_store.load(f'@prefix e: <{E}> . e:a e:addr [ e:city "Bonn" ; e:zip "53111" ] .', graph=G)
    rows = any_store.select(
        "SELECT ?x ?c ?z WHERE { $a $addr ?x . ?x $city ?c . ?x $zip ?z }",
        {"a": iri("a"), "addr": iri("addr"), "city": iri("city"), "zip": iri("zip")},
    ).rows
    assert len(rows) == 1 and isinstance(rows[0]["x"], BNode)
    copy = OxigraphStore()
    copy.load(any_store.export(format="nquads"), format="nquads")
    assert copy.count(graph=G) == 3
    assert copy.ask(
        "ASK { GRAPH ?g { $a $addr ?x . ?x $city 'Bonn' . ?x $zip '53111' } }",
        {"a": iri("a"), "addr": iri("addr"), "city": iri("city"), "zip": iri("zip")},
    )


# -- the endpoint specifically -------------------------------------------------------------------


def test_unreachable_endpoint_names_the_url(closed_port_url: str) -> None:
    store = SparqlEndpointStore(closed_port_url, timeout=2.0)
    for call in (
        store.count,
        store.graphs,
        lambda: store.select("SELECT * WHERE { ?s ?p ?o }"),
        lambda: store.update("INSERT DATA { <http://a> <http://b> <http://c> }"),
        lambda: store.load(TRIPLE_TEXTS["turtle"]),
    ):
        with pytest.raises(StoreUnavailableError) as err:
            call()
        assert closed_port_url in str(err.value)
    store.close()


def test_malformed_file_never_reaches_the_endpoint(closed_port_url: str) -> None:
    # parsing happens locally first: a parse error, not an unavailable endpoint
    store = SparqlEndpointStore(closed_port_url, timeout=2.0)
    with pytest.raises(RdfParseError):
        store.load(BAD_TEXTS["turtle"][0], format="turtle")
    store.close()


@pytest.mark.endpoint
def test_endpoint_auth(virtuoso: object) -> None:
    from kg._virtuoso import VirtuosoServer

    assert isinstance(virtuoso, VirtuosoServer)
    url = f"{virtuoso.base_url}/sparql-auth"
    anonymous = SparqlEndpointStore(url)
    with pytest.raises(StoreUnavailableError) as err:
        anonymous.count()
    assert url in str(err.value) and "401" in str(err.value)
    wrong = SparqlEndpointStore(url, user="dba", password="wrong", auth="digest")
    with pytest.raises(StoreUnavailableError):
        wrong.count()
    dba = SparqlEndpointStore(url, user="dba", password="dba", auth="digest")
    dba.clear()
    assert dba.load(TRIPLE_TEXTS["turtle"], graph=G) == 3
    assert dba.graph_store_url == f"{virtuoso.base_url}/sparql-graph-crud-auth"
    assert dba.count(graph=G) == 3
    dba.clear()
    for s in (anonymous, wrong, dba):
        s.close()


@pytest.mark.endpoint
def test_endpoint_load_without_graph_store(virtuoso_store: SparqlEndpointStore) -> None:
    # The portable path for endpoints without the Graph Store Protocol: INSERT DATA batches.
    store = SparqlEndpointStore(
        virtuoso_store.query_url, batch_size=1000, use_graph_store=False, timeout=120.0
    )
    assert store.graph_store_url is None
    n = 3500
    text = "".join(f'<{E}s{i}> <{E}p> "v{i}" .\n' for i in range(n))
    text += f'<{E}s0> <{E}addr> _:x .\n_:x <{E}city> "Bonn" .\n'
    assert store.load(text, format="ntriples", graph=G) == n + 2
    assert store.count(graph=G) == n + 2
    assert store.ask(
        "ASK { $s $addr ?x . ?x $city 'Bonn' }",
        {"s": iri("s0"), "addr": iri("addr"), "city": iri("city")},
    )
    with pytest.raises(RdfParseError):
        store.load(text + "<broken", format="ntriples", graph=G)
    assert store.count(graph=G) == n + 2
    assert store.load(text.splitlines()[0], format="ntriples", graph=G) == 0
    store.clear()
    store.close()


def test_state_token(any_store: Store) -> None:
    token = any_store.state_token()
    if isinstance(any_store, SparqlEndpointStore):
        assert token is None  # other clients may write
        return
    any_store.load(TRIPLE_TEXTS["turtle"])
    assert any_store.state_token() != token


# -- replace: remove and add as one write --------------------------------------------------------


def test_replace_removes_then_adds_in_one_write(any_store: Store) -> None:
    old, keep, dflt = (
        Quad(iri("a"), iri("p"), Literal("old"), IRI(G)),
        Quad(iri("a"), iri("p"), Literal("keep"), IRI(G)),
        Quad(iri("a"), iri("q"), Literal("d")),
    )
    assert any_store.insert([old, keep, dflt]) == 3
    new = Quad(iri("a"), iri("p"), Literal("new", lang="en"), IRI(G))
    fresh = Quad(iri("a"), iri("r"), Literal("7", XSD.integer), IRI(G2))
    absent = Quad(iri("a"), iri("p"), Literal("absent"), IRI(G))
    # removed: the two that were there; added: the two that were not (keep was already there)
    assert any_store.replace([old, dflt, absent], [new, keep, fresh]) == (2, 2)
    assert any_store.graphs() == [G, G2]
    expected = OxigraphStore()
    expected.insert([keep, new, fresh])
    assert snapshot(any_store) == snapshot(expected)
    # a quad in both stays (removal first, then the addition), and counts in both
    assert any_store.replace([new], [new]) == (1, 1)
    assert snapshot(any_store) == snapshot(expected)
    assert any_store.replace([], []) == (0, 0)
    # blank nodes in `add` are fresh nodes, shared within the call
    addr, city = iri("addr"), iri("city")
    got = any_store.replace(
        [fresh],
        [Quad(iri("a"), addr, BNode("x"), IRI(G)), Quad(BNode("x"), city, Literal("Bonn"), IRI(G))],
    )
    assert got == (1, 2)
    assert any_store.ask(
        "ASK { GRAPH $g { $a $addr ?x . ?x $city 'Bonn' } }",
        {"g": IRI(G), "a": iri("a"), "addr": addr, "city": city},
    )
    assert any_store.count() == 4 and any_store.graphs() == [G]


def test_replace_refuses_blank_nodes_to_remove(any_store: Store) -> None:
    from kg import StoreError

    any_store.load(f'@prefix e: <{E}> . e:a e:addr [ e:city "Bonn" ] .', graph=G)
    before = snapshot(any_store)
    (row,) = any_store.select("SELECT ?x WHERE { $a ?p ?x }", {"a": iri("a")}).rows
    node = row["x"]
    assert isinstance(node, BNode)
    with pytest.raises(StoreError, match="blank node"):
        any_store.replace(
            [Quad(iri("a"), iri("addr"), node, IRI(G))],
            [Quad(iri("a"), iri("p"), Literal("new"), IRI(G))],
        )
    assert snapshot(any_store) == before


@pytest.mark.parametrize(
    "bad",
    [
        Quad(IRI("http://x> } ; DROP ALL ; <y"), iri("p"), Literal("v"), IRI(G)),
        Quad(iri("a"), iri("p"), Literal("v", lang="en } ; DROP ALL"), IRI(G)),
        Quad(iri("a"), iri("p"), Literal("v"), IRI("not an iri")),
    ],
    ids=["subject", "language", "graph"],
)
def test_replace_with_a_failing_add_leaves_the_removed_quads(any_store: Store, bad: Quad) -> None:
    from kg import StoreError

    any_store.load(TRIPLE_TEXTS["turtle"], graph=G)
    any_store.load(TRIPLE_TEXTS["ntriples"], format="ntriples")
    before = snapshot(any_store)
    gone = [Quad(*t, IRI(G)) for t in sorted(EXPECTED)]
    with pytest.raises(StoreError):
        any_store.replace(gone, [Quad(iri("z"), iri("p"), Literal("added")), bad])
    assert snapshot(any_store) == before


@pytest.mark.endpoint
def test_replace_the_server_rejects_leaves_the_removed_quads(
    virtuoso_store: SparqlEndpointStore,
) -> None:
    # The terms pass the local checks; Virtuoso refuses the ill-typed integer, and since DELETE
    # and INSERT are one operation, the deletion does not happen either.
    from kg import StoreError

    virtuoso_store.load(TRIPLE_TEXTS["turtle"], graph=G)
    before = snapshot(virtuoso_store)
    gone = [Quad(*t, IRI(G)) for t in sorted(EXPECTED)]
    ill_typed = Quad(iri("a"), iri("age"), Literal("forty-two", XSD.integer), IRI(G))
    with pytest.raises(StoreError):
        virtuoso_store.replace(
            gone, [Quad(iri("z"), iri("p"), Literal("added"), IRI(G)), ill_typed]
        )
    assert snapshot(virtuoso_store) == before


@pytest.mark.parametrize("text", HOSTILE)
def test_replace_stores_hostile_literals_verbatim(any_store: Store, text: str) -> None:
    any_store.load(TRIPLE_TEXTS["turtle"], graph=G)
    first = Quad(iri("h"), iri("says"), Literal(text), IRI(G2))
    assert any_store.insert([first]) == 1
    second = [
        Quad(iri("h"), iri("quotes"), Literal(text, lang="en"), IRI(G2)),
        Quad(iri("h"), iri("says"), Literal(text + "!")),
    ]
    assert any_store.replace([first], second) == (1, 2)
    rows = any_store.select("SELECT ?p ?v WHERE { $h ?p ?v } ORDER BY ?p", {"h": iri("h")}).rows
    assert rows == [
        {"p": iri("quotes"), "v": Literal(text, RDF.langString, "en")},
        {"p": iri("says"), "v": Literal(text + "!", XSD.string)},
    ]
    assert any_store.count() == 5 and any_store.graphs() == [G, G2]
    assert all_triples(any_store, iri("a")) == EXPECTED
    # and back: the hostile quads can be named for removal as well
    assert any_store.replace(second, [first]) == (2, 1)
    assert any_store.count() == 4


def test_remove_across_graphs_of_non_ascii_language_literals(any_store: Store) -> None:
    # Virtuoso 7.2 skips such literals in a request naming several graphs (worked around)
    quads = [
        Quad(iri("a"), iri("p"), Literal(text, lang="de"), IRI(graph))
        for text in ("Ünï", "é 日本語 ✓", "plain")
        for graph in (G, G2)
    ]
    assert any_store.insert(quads) == 6
    assert any_store.remove(quads[:4]) == 4
    assert any_store.count() == 2
    assert any_store.replace(quads[4:], quads[:2]) == (2, 2)
    assert sorted(any_store.export(format="nquads").decode().splitlines()) == sorted(
        f'<{E}a> <{E}p> "Ünï"@de <{g}> .' for g in (G, G2)
    )
