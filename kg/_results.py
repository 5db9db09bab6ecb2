"""Streaming writers of query answers: SPARQL 1.1 results (JSON, XML, CSV, TSV) and RDF graphs.

Rows go out as they come, through a small buffer, so memory stays flat on any answer size.
Terms are pyoxigraph's (both backends turn their answers into them). A writer stops after
``max_rows`` rows, closes the document and raises :class:`RowLimitReached`; ``tick`` is called
every few hundred rows (the endpoint backend checks its deadline there).
"""

from __future__ import annotations

__all__ = [
    "RowLimitReached",
    "Sink",
    "check_format",
    "write_boolean",
    "write_graph",
    "write_solutions",
]

import csv
import io
import json
import re
from collections.abc import Callable, Iterable, Iterator, Sequence
from json.encoder import encode_basestring as _q
from typing import BinaryIO, cast
from xml.sax.saxutils import escape, quoteattr

import pyoxigraph as ox

from kg.errors import ResultFormatError
from kg.store import GRAPH_RESULT_FORMATS, SOLUTION_FORMATS, ResultKind

_XSD = "http://www.w3.org/2001/XMLSchema#"
_XSD_STRING = _XSD + "string"
_RDF_LANG_STRING = "http://www.w3.org/1999/02/22-rdf-syntax-ns#langString"
_BARE = {
    _XSD + "integer": re.compile(r"[+-]?[0-9]+"),
    _XSD + "decimal": re.compile(r"[+-]?[0-9]*\.[0-9]+"),
    _XSD + "double": re.compile(r"[+-]?(?:[0-9]+\.[0-9]*|\.?[0-9]+)[eE][+-]?[0-9]+"),
    _XSD + "boolean": re.compile(r"true|false"),
}
_RDF_FORMATS: dict[str, ox.RdfFormat] = {
    "turtle": ox.RdfFormat.TURTLE,
    "ntriples": ox.RdfFormat.N_TRIPLES,
    "nquads": ox.RdfFormat.N_QUADS,
    "trig": ox.RdfFormat.TRIG,
    "jsonld": ox.RdfFormat.JSON_LD,
    "rdfxml": ox.RdfFormat.RDF_XML,
}
_XML_HEAD = '<?xml version="1.0"?>\n<sparql xmlns="http://www.w3.org/2005/sparql-results#">\n'
_TICK_EVERY = 256
_CHUNK = 1 << 16

OxTerm = ox.NamedNode | ox.BlankNode | ox.Literal | ox.Triple


class RowLimitReached(Exception):  # noqa: N818 -- control flow inside kg, never escapes it
    """The writer stopped at ``rows`` rows because the answer has more."""

    def __init__(self, rows: int) -> None:
        self.rows = rows
        super().__init__(rows)


class Sink:
    """A write buffer in front of ``emit`` (a file's ``write``, or a pipe to the parent)."""

    def __init__(self, emit: Callable[[bytes], object], size: int = _CHUNK) -> None:
        self._emit = emit
        self._size = size
        self._parts: list[bytes] = []
        self._held = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        """Buffer bytes (also what :func:`pyoxigraph.serialize` calls)."""
        chunk = bytes(data)
        self._parts.append(chunk)
        self._held += len(chunk)
        if self._held >= self._size:
            self.flush()
        return len(chunk)

    def text(self, data: str) -> None:
        self.write(data.encode("utf-8"))

    def flush(self) -> None:
        if self._parts:
            self._emit(b"".join(self._parts))
            self._parts.clear()
            self._held = 0


def check_format(kind: ResultKind, format: str) -> None:
    """Refuse a ``format`` that cannot hold an answer of ``kind``.

    Raises
    ------
    ResultFormatError
        Naming the formats that fit.
    """
    if kind == "graph":
        if format not in GRAPH_RESULT_FORMATS:
            raise ResultFormatError(
                f"a CONSTRUCT/DESCRIBE answer is RDF: use one of {', '.join(GRAPH_RESULT_FORMATS)}"
                f" (not {format!r})"
            )
    elif format not in SOLUTION_FORMATS:
        form = "a SELECT" if kind == "select" else "an ASK"
        raise ResultFormatError(
            f"{form} answer is written as one of {', '.join(SOLUTION_FORMATS)} (not {format!r})"
        )


# -- term forms -----------------------------------------------------------------------------


def _json_term(term: OxTerm) -> str:
    """One term of SPARQL 1.1 Results JSON, as text (``_q`` escapes, keeping non-ASCII)."""
    if isinstance(term, ox.NamedNode):
        return '{"type": "uri", "value": ' + _q(term.value) + "}"
    if isinstance(term, ox.BlankNode):
        return '{"type": "bnode", "value": ' + _q(term.value) + "}"
    if isinstance(term, ox.Literal):
        value = _q(term.value)
        if term.language:
            lang = _q(term.language)
            return '{"type": "literal", "value": ' + value + ', "xml:lang": ' + lang + "}"
        if term.datatype.value != _XSD_STRING:
            dt = _q(term.datatype.value)
            return '{"type": "literal", "value": ' + value + ', "datatype": ' + dt + "}"
        return '{"type": "literal", "value": ' + value + "}"
    parts = (_json_term(term.subject), _json_term(term.predicate), _json_term(term.object))
    return (
        '{"type": "triple", "value": {"subject": %s, "predicate": %s, "object": %s}}' % parts  # noqa: UP031
    )


def _xml_term(term: OxTerm) -> str:
    if isinstance(term, ox.NamedNode):
        return f"<uri>{escape(term.value)}</uri>"
    if isinstance(term, ox.BlankNode):
        return f"<bnode>{escape(term.value)}</bnode>"
    if isinstance(term, ox.Literal):
        if term.language:
            return f"<literal xml:lang={quoteattr(term.language)}>{escape(term.value)}</literal>"
        if term.datatype.value != _XSD_STRING:
            dt = quoteattr(term.datatype.value)
            return f"<literal datatype={dt}>{escape(term.value)}</literal>"
        return f"<literal>{escape(term.value)}</literal>"
    return (
        f"<triple><subject>{_xml_term(term.subject)}</subject>"
        f"<predicate>{_xml_term(term.predicate)}</predicate>"
        f"<object>{_xml_term(term.object)}</object></triple>"
    )


def _csv_term(term: OxTerm | None) -> str:
    # W3C SPARQL 1.1 CSV: IRIs bare, literals as their lexical form, blank nodes as _:id.
    if term is None:
        return ""
    if isinstance(term, ox.BlankNode):
        return f"_:{term.value}"
    if isinstance(term, ox.NamedNode | ox.Literal):
        return term.value
    return str(term)


def _tsv_term(term: OxTerm | None) -> str:
    # W3C SPARQL 1.1 TSV: terms in Turtle syntax; integers, decimals, doubles, booleans may be bare.
    if term is None:
        return ""
    if isinstance(term, ox.Literal):
        pattern = _BARE.get(term.datatype.value)
        if pattern is not None and pattern.fullmatch(term.value):
            return term.value
    return str(term)


# -- writers --------------------------------------------------------------------------------


def _limited(
    rows: Iterable[Sequence[OxTerm | None]], max_rows: int | None, tick: Callable[[], None]
) -> Iterator[Sequence[OxTerm | None]]:
    """``rows``, raising :class:`RowLimitReached` at a row past ``max_rows``."""
    for n, row in enumerate(rows, start=1):
        if max_rows is not None and n > max_rows:
            raise RowLimitReached(max_rows)
        if n % _TICK_EVERY == 0:
            tick()
        yield row


def _noop() -> None:
    return None


def write_solutions(
    sink: Sink,
    variables: Sequence[str],
    rows: Iterable[Sequence[OxTerm | None]],
    format: str,
    *,
    max_rows: int | None = None,
    tick: Callable[[], None] = _noop,
) -> int:
    """Write a SELECT answer; returns its rows.

    Raises
    ------
    RowLimitReached
        After writing ``max_rows`` rows (and closing the document) when there are more.
    """
    check_format("select", format)
    n = 0
    over: RowLimitReached | None = None
    names = list(variables)
    buf = io.StringIO()  # CSV rows, through the csv module's quoting
    try:
        if format == "json":
            head = json.dumps({"vars": names}, ensure_ascii=False)
            sink.text(f'{{"head": {head}, "results": {{"bindings": [')
            keys = [_q(v) + ": " for v in names]
            for row in _limited(rows, max_rows, tick):
                cells = ", ".join(
                    k + _json_term(t) for k, t in zip(keys, row, strict=True) if t is not None
                )
                sink.text(("\n{" if n == 0 else ",\n{") + cells + "}")
                n += 1
        elif format == "xml":
            sink.text(f"{_XML_HEAD}<head>")
            sink.text("".join(f"<variable name={quoteattr(v)}/>" for v in names))
            sink.text("</head>\n<results>\n")
            for row in _limited(rows, max_rows, tick):
                cells = "".join(
                    f"<binding name={quoteattr(v)}>{_xml_term(t)}</binding>"
                    for v, t in zip(names, row, strict=True)
                    if t is not None
                )
                sink.text(f"<result>{cells}</result>\n")
                n += 1
        elif format == "csv":
            writer = csv.writer(buf, lineterminator="\r\n")
            writer.writerow(names)
            for row in _limited(rows, max_rows, tick):
                writer.writerow([_csv_term(t) for t in row])
                n += 1
                if buf.tell() >= _CHUNK:
                    sink.text(buf.getvalue())
                    buf.seek(0)
                    buf.truncate()
        else:  # tsv
            sink.text("\t".join(f"?{v}" for v in names) + "\n")
            for row in _limited(rows, max_rows, tick):
                sink.text("\t".join(_tsv_term(t) for t in row) + "\n")
                n += 1
    except RowLimitReached as exc:
        over = exc
    if format == "csv":
        sink.text(buf.getvalue())
    elif format == "json":
        sink.text("\n]}}\n")
    elif format == "xml":
        sink.text("</results>\n</sparql>\n")
    sink.flush()
    if over is not None:
        raise over
    return n


def write_boolean(sink: Sink, value: bool, format: str) -> None:
    """Write an ASK answer (CSV/TSV: ``true``/``false`` on one line)."""
    check_format("ask", format)
    word = "true" if value else "false"
    if format == "json":
        sink.text(f'{{"head": {{}}, "boolean": {word}}}\n')
    elif format == "xml":
        sink.text(f"{_XML_HEAD}<head/>\n<boolean>{word}</boolean>\n</sparql>\n")
    else:
        sink.text(f"{word}\n")
    sink.flush()


def write_graph(
    sink: Sink,
    triples: Iterable[ox.Triple],
    format: str,
    *,
    max_rows: int | None = None,
    tick: Callable[[], None] = _noop,
    prefixes: dict[str, str] | None = None,
) -> int:
    """Write a CONSTRUCT/DESCRIBE answer as RDF (quad formats: in the default graph).

    Raises
    ------
    RowLimitReached
        After writing ``max_rows`` triples (in a complete document) when there are more.
    ValueError, OSError
        From the serialiser.
    """
    check_format("graph", format)
    count = [0]
    over = [False]
    quads = format in ("nquads", "trig")

    def items() -> Iterator[ox.Triple | ox.Quad]:
        for t in triples:
            if max_rows is not None and count[0] >= max_rows:
                over[0] = True
                return
            count[0] += 1
            if count[0] % _TICK_EVERY == 0:
                tick()
            yield ox.Quad(t.subject, t.predicate, t.object, ox.DefaultGraph()) if quads else t

    ox.serialize(items(), cast("BinaryIO", sink), _RDF_FORMATS[format], prefixes=prefixes)  # type: ignore[arg-type]
    sink.flush()
    if over[0]:
        raise RowLimitReached(count[0])
    return count[0]
