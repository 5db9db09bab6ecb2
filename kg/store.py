"""The store protocol every backend implements, and the value types it returns."""

from __future__ import annotations

__all__ = [
    "DATASET_FORMATS",
    "FORMAT_EXTENSIONS",
    "GRAPH_RESULT_FORMATS",
    "RDF_FORMATS",
    "SOLUTION_FORMATS",
    "QueryLimits",
    "QueryOutcome",
    "RdfFormat",
    "ResultKind",
    "SelectResult",
    "Store",
    "guess_format",
]

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO, Literal, Protocol, runtime_checkable

from kg.terms import BNode, Quad, Term, Triple
from kg.terms import Literal as RdfLiteral
from ontology.errors import InputError

RdfFormat = Literal["turtle", "ntriples", "nquads", "trig", "jsonld", "rdfxml"]
RDF_FORMATS: tuple[RdfFormat, ...] = ("turtle", "ntriples", "nquads", "trig", "jsonld", "rdfxml")
# The formats that keep named graphs; the others hold one graph.
DATASET_FORMATS: tuple[RdfFormat, ...] = ("nquads", "trig", "jsonld")

FORMAT_EXTENSIONS: dict[str, RdfFormat] = {
    ".ttl": "turtle",
    ".turtle": "turtle",
    ".nt": "ntriples",
    ".ntriples": "ntriples",
    ".nq": "nquads",
    ".nquads": "nquads",
    ".trig": "trig",
    ".jsonld": "jsonld",
    ".json": "jsonld",
    ".rdf": "rdfxml",
    ".owl": "rdfxml",
    ".xml": "rdfxml",
}

_FORMAT_ALIASES: dict[str, RdfFormat] = {
    "ttl": "turtle",
    "nt": "ntriples",
    "n-triples": "ntriples",
    "nq": "nquads",
    "n-quads": "nquads",
    "json-ld": "jsonld",
    "xml": "rdfxml",
    "rdf/xml": "rdfxml",
    "rdf-xml": "rdfxml",
}


# What ``Store.query_to`` writes: SPARQL results formats for SELECT/ASK, RDF for CONSTRUCT/DESCRIBE.
SOLUTION_FORMATS: tuple[str, ...] = ("json", "xml", "csv", "tsv")
GRAPH_RESULT_FORMATS: tuple[RdfFormat, ...] = RDF_FORMATS
ResultKind = Literal["select", "ask", "graph"]


@dataclass(frozen=True, slots=True)
class QueryLimits:
    """The bounds of one query: wall-clock seconds and answer rows (``None``: unbounded).

    ``timeout_s`` counts from the call to the last byte written, evaluation included; the
    embedded store enforces it by stopping the process that evaluates the query, so a query stuck
    inside Oxigraph (a sort over a cross join) stops too. ``max_rows`` counts solutions of a
    SELECT, triples of a CONSTRUCT/DESCRIBE (an ASK is one row).
    """

    timeout_s: float | None = 30.0
    max_rows: int | None = 1_000_000

    def __post_init__(self) -> None:
        if self.timeout_s is not None and not self.timeout_s > 0:
            raise InputError(f"a query timeout must be positive, not {self.timeout_s}")
        if self.max_rows is not None and self.max_rows < 0:
            raise InputError(f"a row limit cannot be negative ({self.max_rows})")


@dataclass(frozen=True, slots=True)
class QueryOutcome:
    """What :meth:`Store.query_to` wrote: the answer's kind, its rows and the seconds it took."""

    kind: ResultKind
    rows: int
    seconds: float


def guess_format(path: str | Path | None, given: str | None = None) -> RdfFormat:
    """The RDF format named by ``given`` (aliases allowed) or by the file extension of ``path``.

    Raises
    ------
    InputError
        When neither names a known format.
    """
    if given:
        name = given.lower()
        for known in RDF_FORMATS:
            if name == known:
                return known
        if name in _FORMAT_ALIASES:
            return _FORMAT_ALIASES[name]
        raise InputError(
            f"unknown RDF format {given!r} (known: {', '.join(RDF_FORMATS)})", source="--format"
        )
    if path is not None:
        ext = Path(path).suffix.lower()
        if ext in FORMAT_EXTENSIONS:
            return FORMAT_EXTENSIONS[ext]
        raise InputError(
            f"cannot tell the RDF format from the extension {ext or '(none)'!r}; give --format",
            source=str(path),
        )
    return "turtle"


def _term_json(term: Term) -> dict[str, str]:
    if isinstance(term, RdfLiteral):
        out = {"type": "literal", "value": term.value}
        if term.lang:
            out["xml:lang"] = term.lang
        elif term.datatype and term.datatype != "http://www.w3.org/2001/XMLSchema#string":
            out["datatype"] = term.datatype
        return out
    if isinstance(term, BNode):
        return {"type": "bnode", "value": str(term)}
    return {"type": "uri", "value": str(term)}


@dataclass(slots=True)
class SelectResult:
    """A SELECT result: ordered variables and one dict per row (unbound = absent)."""

    variables: list[str]
    rows: list[dict[str, Term]] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.rows)

    def to_json(self) -> dict[str, Any]:
        """The W3C SPARQL 1.1 Query Results JSON document."""
        return {
            "head": {"vars": list(self.variables)},
            "results": {
                "bindings": [{k: _term_json(v) for k, v in row.items()} for row in self.rows]
            },
        }

    def to_json_text(self) -> str:
        return json.dumps(self.to_json(), ensure_ascii=False, indent=2)

    def column(self, name: str) -> list[Term | None]:
        """The values of one variable, ``None`` where unbound."""
        return [row.get(name) for row in self.rows]

    def python_rows(self) -> list[dict[str, Any]]:
        """Rows with literals converted to Python values and IRIs as ``str``."""
        return [
            {k: (v.to_python() if isinstance(v, RdfLiteral) else str(v)) for k, v in row.items()}
            for row in self.rows
        ]


@runtime_checkable
class Store(Protocol):
    """A SPARQL 1.1 dataset: what intero needs from any backend.

    Queries without ``FROM`` or ``GRAPH`` see the union of all graphs. Writes are atomic: a failed
    load or update leaves the store as it was.
    """

    @property
    def location(self) -> str:
        """A directory, ``memory:`` or the query URL: used in messages."""
        ...

    def load(
        self,
        data: bytes | str | Path,
        *,
        format: RdfFormat | None = None,
        graph: str | None = None,
        base_iri: str | None = None,
        source: str | None = None,
    ) -> int:
        """Parse ``data`` (bytes/str content, or a file path) and add it; returns triples added.

        Raises ``RdfParseError`` (store unchanged) and ``StoreUnavailableError``.
        """
        ...

    def select(self, query: str, bindings: Mapping[str, Term] | None = None) -> SelectResult:
        """Run a SELECT query over the union of all graphs, ``bindings`` bound as terms.

        Raises
        ------
        QuerySyntaxError
            The query is malformed (with the parser's or the server's message and position).
        StoreError
            It is not a SELECT query, or evaluation fails.
        StoreUnavailableError
            The store cannot be reached.
        """
        ...

    def ask(self, query: str, bindings: Mapping[str, Term] | None = None) -> bool:
        """Run an ASK query (raises like :meth:`select`)."""
        ...

    def query_to(
        self,
        out: BinaryIO,
        query: str,
        *,
        format: str,
        bindings: Mapping[str, Term] | None = None,
        limits: QueryLimits | None = None,
        default_graphs: Sequence[str] | None = None,
        named_graphs: Sequence[str] | None = None,
    ) -> QueryOutcome:
        """Run ``query`` and stream its serialised answer to ``out``, within ``limits``.

        ``format``: ``json``, ``xml``, ``csv`` or ``tsv`` (W3C SPARQL 1.1 results) for SELECT and
        ASK; one of :data:`RDF_FORMATS` for CONSTRUCT and DESCRIBE. ``limits=None`` means
        ``QueryLimits()`` (30 s, a million rows). ``default_graphs``/``named_graphs`` set the
        query's dataset (IRIs); without them the default graph is the union of all graphs.
        Memory stays flat however large the answer: rows are written as they come.

        When a limit is hit, what was written stays written: up to ``max_rows`` rows in a
        complete document (row limit), or a cut document (timeout). Callers that must not send
        a partial answer write to a spool file first.

        Raises
        ------
        QuerySyntaxError
            The query is malformed (nothing written).
        ResultFormatError
            ``format`` does not fit the query's form (nothing written).
        QueryTimeoutError
            The query ran past ``limits.timeout_s`` and was stopped.
        ResultLimitError
            The answer has more than ``limits.max_rows`` rows.
        StoreError, StoreUnavailableError
            Evaluation failed or the store cannot be reached.
        """
        ...

    def construct(self, query: str, bindings: Mapping[str, Term] | None = None) -> list[Triple]:
        """Run a CONSTRUCT or DESCRIBE query (raises like :meth:`select`)."""
        ...

    def update(self, update: str, bindings: Mapping[str, Term] | None = None) -> None:
        """Run a SPARQL 1.1 update as one write, ``bindings`` bound as terms.

        Raises
        ------
        QuerySyntaxError
            The update is malformed (store unchanged).
        StoreError
            A bad binding, or the write failed.
        StoreUnavailableError
            The store cannot be reached.
        """
        ...

    def insert(self, quads: Iterable[Quad]) -> int:
        """Add quads without going through SPARQL text; returns how many were new."""
        ...

    def remove(self, quads: Iterable[Quad]) -> int:
        """Remove quads; returns how many were there."""
        ...

    def replace(self, remove: Iterable[Quad], add: Iterable[Quad]) -> tuple[int, int]:
        """Remove ``remove``, then add ``add``, as ONE write; returns ``(removed, added)``.

        All or nothing: when it raises, ``remove`` is still there and nothing of ``add`` is.
        A quad in both stays. Blank nodes in ``add`` become fresh nodes; a blank node in
        ``remove`` is refused (``StoreError``, nothing changed): it cannot be named.
        """
        ...

    def export(self, *, graph: str | None = None, format: RdfFormat = "turtle") -> bytes:
        """Serialise ``graph``, or the whole dataset.

        Whole dataset: with its named graphs in :data:`DATASET_FORMATS` (N-Quads, TriG,
        JSON-LD); as the union of all graphs in the others (Turtle, N-Triples, RDF/XML), which
        cannot keep graphs: callers that must round-trip check ``graphs()`` first (the CLI does).

        Raises ``ResultFormatError`` (RDF/XML cannot write a predicate not ending in an XML
        name), ``StoreError``, ``StoreUnavailableError``.
        """
        ...

    def count(self, *, graph: str | None = None) -> int:
        """Quads in ``graph`` (``None``: in the whole dataset)."""
        ...

    def graphs(self) -> list[str]:
        """The named graphs holding at least one triple."""
        ...

    def clear(self, *, graph: str | None = None) -> None:
        """Remove ``graph``'s triples (``None``: everything)."""
        ...

    def state_token(self) -> str | None:
        """A value that changes whenever this process changes the data; ``None`` if unknowable."""
        ...

    def close(self) -> None: ...
