"""Properties of kg.terms: literals survive serialisation and a real store; bind is lexical-safe."""

from __future__ import annotations

import datetime as dt

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kg import IRI, Literal, OxigraphStore, literal, n3
from kg._forms import query_form
from kg.terms import bind
from ontology.namespaces import RDF, XSD

# Any Unicode scalar value (surrogates cannot be encoded in UTF-8, so RDF cannot hold them).
TEXT = st.text(st.characters(exclude_categories=("Cs",)), max_size=60)
LANG = st.from_regex(r"[a-z]{2,3}(-[A-Z]{2})?", fullmatch=True)

_STORE = OxigraphStore()  # one store for all examples: each example cleans up after itself
S = IRI("http://example.org/s")
P = IRI("http://example.org/p")


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(TEXT)
def test_any_string_round_trips_through_n3_and_oxigraph(text: str) -> None:
    term = literal(text)
    assert term == Literal(text)
    rendered = n3(term)
    # the rendering is one line: no raw line breaks that could end a comment or a string early
    assert "\n" not in rendered and "\r" not in rendered
    _STORE.update(f"INSERT DATA {{ {n3(S)} {n3(P)} {rendered} }}")
    try:
        rows = _STORE.select("SELECT ?o WHERE { $s $p ?o }", {"s": S, "p": P}).rows
        assert rows == [{"o": Literal(text, XSD.string)}]
        assert _STORE.ask("ASK { $s $p $o }", {"s": S, "p": P, "o": term})
    finally:
        _STORE.clear()


@settings(max_examples=150, deadline=None)
@given(TEXT, LANG)
def test_language_tagged_strings_round_trip(text: str, lang: str) -> None:
    _STORE.update("INSERT DATA { $s $p $o }", {"s": S, "p": P, "o": Literal(text, lang=lang)})
    try:
        [row] = _STORE.select("SELECT ?o WHERE { $s $p ?o }", {"s": S, "p": P}).rows
        assert row["o"] == Literal(text, RDF.langString, lang.lower())
    finally:
        _STORE.clear()


@settings(max_examples=150, deadline=None)
@given(st.one_of(st.integers(), st.floats(allow_nan=False, allow_infinity=False), st.booleans()))
def test_python_values_round_trip(value: int | float | bool) -> None:
    term = literal(value)
    _STORE.update("INSERT DATA { $s $p $o }", {"s": S, "p": P, "o": term})
    try:
        [row] = _STORE.select("SELECT ?o WHERE { $s $p ?o }", {"s": S, "p": P}).rows
        got = row["o"]
        assert isinstance(got, Literal)
        assert got.to_python() == value
        assert type(got.to_python()) is type(value)
    finally:
        _STORE.clear()


def test_literal_of_dates_and_rejections() -> None:
    when = dt.datetime(2026, 3, 1, 8, 30, tzinfo=dt.UTC)
    assert literal(when) == Literal("2026-03-01T08:30:00+00:00", XSD.dateTime)
    assert literal(when).to_python() == when
    assert literal(dt.date(2026, 3, 1)) == Literal("2026-03-01", XSD.date)
    with pytest.raises(ValueError):
        literal(dt.datetime(2026, 3, 1))  # naive
    with pytest.raises(ValueError):
        literal(float("nan"))
    with pytest.raises(ValueError):
        n3(IRI("http://x> . <y"))
    with pytest.raises(ValueError):
        n3(IRI("no-scheme"))
    with pytest.raises(ValueError):
        n3(Literal("x", lang="en; DROP"))


# Text that can appear inside a SPARQL string, IRI or comment (no delimiter of each).
INNER = st.text(
    st.characters(codec="ascii", exclude_characters="\"\\\n\r<>{}|^`' "),
    min_size=0,
    max_size=20,
)


IRI_PART = st.from_regex(r"[A-Za-z0-9_.~/-]{0,20}", fullmatch=True)


@settings(max_examples=300, deadline=None)
@given(IRI_PART, INNER, INNER, TEXT)
def test_bind_never_substitutes_inside_strings_iris_or_comments(
    a: str, b: str, c: str, value: str
) -> None:
    template = (
        f'SELECT ?o WHERE {{ ?s <http://example.org/{a}$x?x> "{b} $x ?x" . '
        f"# $x ?x {c}\n"
        f"?s ?p $x . ?s ?p '{c}$x' }}"
    )
    out = bind(template, {"x": Literal(value)})
    rendered = n3(Literal(value))
    # the untouched parts are still there verbatim, and the one real variable was replaced
    assert f"<http://example.org/{a}$x?x>" in out
    assert f'"{b} $x ?x"' in out
    assert f"# $x ?x {c}\n" in out
    assert f"'{c}$x'" in out
    assert out.endswith(f"?s ?p {rendered} . ?s ?p '{c}$x' }}")
    # and the result is still one well-formed query whose string constants are unchanged
    result = _STORE.select(out)
    assert result.variables == ["o"]


def test_bind_rejects_unknown_names_and_unsafe_terms() -> None:
    with pytest.raises(ValueError, match="name no variable"):
        bind("SELECT * WHERE { ?s ?p ?o }", {"nope": Literal("x")})
    with pytest.raises(ValueError):
        bind("SELECT * WHERE { ?s ?p $o }", {"o": IRI("http://x> } DROP ALL { <y")})
    assert bind("ASK { $a ?b ?c }", None) == "ASK { $a ?b ?c }"


@pytest.mark.parametrize(
    ("query", "form"),
    [
        ("SELECT * WHERE { ?s ?p ?o }", "select"),
        ("PREFIX ask: <http://example.org/ask#>\nselect ?ask WHERE { ?ask ask:x 1 }", "select"),
        ("# CONSTRUCT this\nASK { ?s ?p 'SELECT' }", "ask"),
        ("BASE <http://example.org/describe/> CONSTRUCT WHERE { ?s ?p ?o }", "construct"),
        ("PREFIX e: <http://e/> DESCRIBE e:x", "describe"),
        ("INSERT DATA { <http://a> <http://b> 'c' }", None),
    ],
)
def test_query_form(query: str, form: str | None) -> None:
    assert query_form(query) == form
