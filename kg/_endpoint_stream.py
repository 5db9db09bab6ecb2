"""Streaming readers of an endpoint's answers: SPARQL XML results and N-Triples, chunk by chunk.

The endpoint backend asks for these two formats because both can be read incrementally (XML with
a pull parser, N-Triples line by line through Oxigraph's parser), so an answer of any size passes
through in constant memory and can be cut at the row limit.
"""

from __future__ import annotations

__all__ = ["XmlResults", "ntriples"]

import io
from collections.abc import Iterator
from typing import BinaryIO, cast
from xml.etree.ElementTree import Element, ParseError, XMLPullParser

import pyoxigraph as ox

from kg.errors import StoreError

_NS = "{http://www.w3.org/2005/sparql-results#}"
_XML_LANG = "{http://www.w3.org/XML/1998/namespace}lang"

OxTerm = ox.NamedNode | ox.BlankNode | ox.Literal


def ntriples(chunks: Iterator[bytes]) -> Iterator[ox.Triple]:
    """The triples of an N-Triples body, parsed as its chunks arrive (blank node ids kept).

    Raises
    ------
    SyntaxError
        From Oxigraph's parser, on a malformed line.
    """
    reader = cast("BinaryIO", _ChunkReader(chunks))
    for quad in ox.parse(reader, format=ox.RdfFormat.N_TRIPLES, rename_blank_nodes=False):
        yield quad.triple


class _ChunkReader(io.RawIOBase):
    """A readable binary stream over an iterator of byte chunks (an HTTP body)."""

    def __init__(self, chunks: Iterator[bytes]) -> None:
        self._chunks = chunks
        self._pending = b""

    def readable(self) -> bool:
        return True

    def readinto(self, buffer: bytearray | memoryview) -> int:  # type: ignore[override]
        while not self._pending:
            try:
                self._pending = next(self._chunks)
            except StopIteration:
                return 0
        n = min(len(buffer), len(self._pending))
        memoryview(buffer)[:n] = self._pending[:n]
        self._pending = self._pending[n:]
        return n


def _term(node: Element) -> OxTerm:
    tag = node.tag.removeprefix(_NS)
    text = node.text or ""
    if tag == "uri":
        return ox.NamedNode(text)
    if tag == "bnode":
        # Virtuoso writes blank nodes as "nodeID://b10000".
        return ox.BlankNode(text.removeprefix("_:").removeprefix("nodeID://") or None)
    if tag == "literal":
        lang = node.get(_XML_LANG)
        if lang:
            return ox.Literal(text, language=lang.lower())
        datatype = node.get("datatype")
        return ox.Literal(text, datatype=ox.NamedNode(datatype) if datatype else None)
    raise StoreError(f"unsupported term <{tag}> in the results")


class XmlResults:
    """SPARQL 1.1 Query Results XML, parsed as the chunks arrive.

    After construction ``boolean`` is set (an ASK answer) or ``variables`` (a SELECT answer,
    whose rows :meth:`rows` then yields one by one, dropping each parsed element).

    Raises
    ------
    StoreError
        When the body is not SPARQL results XML.
    """

    def __init__(self, chunks: Iterator[bytes], *, source: str) -> None:
        self._chunks = chunks
        self._source = source
        self._parser: XMLPullParser[Element] = XMLPullParser(events=("start", "end"))
        self._events: Iterator[tuple[str, Element]] = iter(())
        self._results: Element | None = None
        self.variables: list[str] = []
        self.boolean: bool | None = None
        for event, node in self._iter_events():
            if event == "end" and node.tag == f"{_NS}head":
                self.variables = [
                    str(v.get("name")) for v in node.iter(f"{_NS}variable") if v.get("name")
                ]
            elif event == "start" and node.tag == f"{_NS}results":
                self._results = node
                return
            elif event == "end" and node.tag == f"{_NS}boolean":
                self.boolean = (node.text or "").strip() == "true"
                return
        raise StoreError(f"{source}: the answer holds neither results nor a boolean")

    def _iter_events(self) -> Iterator[tuple[str, Element]]:
        while True:
            yield from self._events
            try:
                chunk = next(self._chunks)
            except StopIteration:
                return
            try:
                self._parser.feed(chunk)
                self._events = iter(list(self._parser.read_events()))  # type: ignore[arg-type]
            except ParseError as exc:
                raise StoreError(f"{self._source}: malformed results XML: {exc}") from exc

    def rows(self) -> Iterator[list[OxTerm | None]]:
        """The SELECT rows, in ``variables`` order (``None`` where unbound)."""
        index = {v: i for i, v in enumerate(self.variables)}
        for event, node in self._iter_events():
            if event != "end" or node.tag != f"{_NS}result":
                continue
            row: list[OxTerm | None] = [None] * len(self.variables)
            for binding in node:
                i = index.get(str(binding.get("name")))
                if i is not None and len(binding):
                    try:
                        row[i] = _term(binding[0])
                    except ValueError as exc:
                        raise StoreError(f"{self._source}: invalid term: {exc}") from exc
            if self._results is not None:
                self._results.remove(node)  # keep memory flat
            yield row
