"""The embedded backend: Oxigraph (pyoxigraph), on disk or in memory.

All translation between pyoxigraph's types and :mod:`kg.terms` happens in this module; it is the
only module that imports pyoxigraph. Besides :class:`OxigraphStore` it offers the RDF parsing and
serialisation the other backends need (:func:`parse_rdf`, :func:`serialize_triples`,
:func:`serialize_quads`), so that a malformed file is rejected locally, with file, line and
column, before any backend sees it.

Atomicity: :meth:`OxigraphStore.load`, :meth:`~OxigraphStore.load_many`,
:meth:`~OxigraphStore.insert`, :meth:`~OxigraphStore.update` and :meth:`~OxigraphStore.replace`
are single Oxigraph transactions (all or nothing, also across a crash of the process).
:meth:`~OxigraphStore.remove` is one transaction unless the quads hold
blank nodes (SPARQL's ``DELETE DATA`` cannot name them; those are removed one by one).
"""

from __future__ import annotations

__all__ = [
    "OxigraphStore",
    "UploadGraph",
    "data_block",
    "from_ox",
    "parse_for_upload",
    "parse_rdf",
    "serialize_quads",
    "serialize_triples",
    "to_ox",
]

import io
import logging
import os
import re
import threading
import uuid
from collections.abc import Awaitable, Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import pyoxigraph as ox

from kg import _bounded
from kg._bounded import QueryJob, QueryPool, run_bounded
from kg._forms import query_form, syntax_error
from kg._inline import query_inline
from kg._results import check_format
from kg.errors import (
    RdfParseError,
    ResultFormatError,
    StoreError,
    StoreLocationError,
    StoreUnavailableError,
)
from kg.store import (
    DATASET_FORMATS,
    QueryLimits,
    QueryOutcome,
    RdfFormat,
    SelectResult,
    guess_format,
)
from kg.terms import IRI, BNode, Literal, Quad, Term, Triple, bind, n3
from ontology.namespaces import PREFIXES

logger = logging.getLogger(__name__)

_FORMATS: dict[str, ox.RdfFormat] = {
    "turtle": ox.RdfFormat.TURTLE,
    "ntriples": ox.RdfFormat.N_TRIPLES,
    "nquads": ox.RdfFormat.N_QUADS,
    "trig": ox.RdfFormat.TRIG,
    "jsonld": ox.RdfFormat.JSON_LD,
    "rdfxml": ox.RdfFormat.RDF_XML,
}
_QUAD_FORMATS = frozenset(DATASET_FORMATS)
_PREFIX_ITEMS = tuple(PREFIXES.items())
# A lookup (OxigraphStore.query_lookup): SELECT over one triple pattern with an IRI subject.
_IRI = r'<[^<>"{}|^`\\\x00-\x20]*>'
_VAR = r"[?$][A-Za-z_][A-Za-z0-9_]*"
_LOOKUP = re.compile(
    rf"\s*SELECT\s+(?:\*|(?:{_VAR}\s*)+?)\s*WHERE\s*\{{\s*{_IRI}\s*(?:{_IRI}|{_VAR})\s*"
    rf"(?:{_IRI}|{_VAR})\s*\.?\s*\}}\s*",
    re.IGNORECASE,
)
LOOKUP_ROWS = 1024
"""Rows a lookup may have to be answered in the calling thread."""
# Oxigraph's messages: "at line 3 between columns 9 and 13", "line 1 column 36", "error at 1:25".
_POSITION = re.compile(r"(?:at |line )(\d+)(?::(\d+)| between columns (\d+)| column (\d+))?")


def to_ox(term: Term) -> ox.NamedNode | ox.BlankNode | ox.Literal:
    """Our term as a pyoxigraph term (raises ``ValueError`` on a malformed IRI)."""
    if isinstance(term, Literal):
        if term.lang:
            return ox.Literal(term.value, language=term.lang)
        if term.datatype:
            return ox.Literal(term.value, datatype=ox.NamedNode(term.datatype))
        return ox.Literal(term.value)
    if isinstance(term, BNode):
        return ox.BlankNode(str(term))
    return ox.NamedNode(str(term))


def from_ox(term: object) -> Term:
    """A pyoxigraph term as ours (literals always carry their datatype IRI)."""
    if isinstance(term, ox.NamedNode):
        return IRI(term.value)
    if isinstance(term, ox.BlankNode):
        return BNode(term.value)
    if isinstance(term, ox.Literal):
        return Literal(term.value, term.datatype.value, term.language)
    raise StoreError(f"unsupported RDF term {term!r}")


def data_block(quads: Iterable[Quad]) -> str:
    """The body of ``INSERT DATA``/``DELETE DATA``, every term serialised by :func:`kg.terms.n3`.

    Raises
    ------
    ValueError
        For a term :func:`kg.terms.n3` refuses (an unsafe IRI, language tag or blank-node id).
    """
    by_graph: dict[str | None, list[str]] = {}
    for q in quads:
        line = f"{n3(q.subject)} {n3(q.predicate)} {n3(q.object)} ."
        by_graph.setdefault(q.graph, []).append(line)
    parts = []
    for graph, lines in by_graph.items():
        body = "\n".join(lines)
        parts.append(body if graph is None else f"GRAPH {n3(IRI(graph))} {{\n{body}\n}}")
    return "\n".join(parts)


def _graph_node(graph: str | None) -> ox.NamedNode | ox.DefaultGraph:
    return ox.DefaultGraph() if graph is None else ox.NamedNode(graph)


def _syntax_position(exc: SyntaxError) -> tuple[int | None, int | None]:
    line = getattr(exc, "lineno", None)
    col = getattr(exc, "offset", None)
    if line is None:
        match = _POSITION.search(str(exc))
        if match:
            line = int(match.group(1))
            col_text = match.group(2) or match.group(3) or match.group(4)
            col = int(col_text) if col_text else None
    return line, col


def _parse_error(exc: SyntaxError, source: str) -> RdfParseError:
    line, col = _syntax_position(exc)
    message = getattr(exc, "msg", None) or str(exc)
    return RdfParseError(message, source=source, line=line, column=col)


def _resolve(
    data: bytes | str | Path, format: RdfFormat | None, source: str | None
) -> tuple[RdfFormat, str]:
    path = data if isinstance(data, Path) else None
    name = source or (str(path) if path is not None else "<data>")
    fmt = guess_format(path, format) if format or path is not None else "turtle"
    return fmt, name


def _parse_ox(
    data: bytes | str | Path,
    fmt: RdfFormat,
    *,
    graph: str | None,
    base_iri: str | None,
    name: str,
    rename_blank_nodes: bool = True,
) -> list[ox.Quad]:
    """All quads of ``data``; triples (and default-graph quads) go to ``graph``."""
    target = _graph_node(graph)
    kwargs: dict[str, object] = {
        "format": _FORMATS[fmt],
        "base_iri": base_iri,
        "rename_blank_nodes": rename_blank_nodes,
    }
    try:
        if isinstance(data, Path):
            parser = ox.parse(path=str(data), **kwargs)  # type: ignore[arg-type]
        else:
            parser = ox.parse(data, **kwargs)  # type: ignore[arg-type]
        quads = list(parser)
    except SyntaxError as exc:
        raise _parse_error(exc, name) from exc
    except ValueError as exc:
        raise RdfParseError(str(exc), source=name) from exc
    except OSError as exc:
        raise RdfParseError(f"cannot read: {exc.strerror or exc}", source=name) from exc
    if graph is None:
        return quads
    return [
        ox.Quad(q.subject, q.predicate, q.object, target)
        if isinstance(q.graph_name, ox.DefaultGraph)
        else q
        for q in quads
    ]


def parse_rdf(
    data: bytes | str | Path,
    format: RdfFormat | None = None,
    base_iri: str | None = None,
    source: str | None = None,
    *,
    graph: str | None = None,
    rename_blank_nodes: bool = True,
) -> list[Quad]:
    """Parse RDF into quads without touching any store.

    Parameters
    ----------
    data
        The content (``bytes``/``str``) or a file ``Path``.
    format
        The RDF format; from the file extension when ``None`` and ``data`` is a path, else Turtle.
    base_iri
        Base for relative IRIs.
    source
        The name used in error messages (default: the path, or ``<data>``).
    graph
        Where triples and default-graph quads go (``None``: the default graph).
    rename_blank_nodes
        Give blank nodes fresh random ids (the default: two parses never share a blank node).

    Raises
    ------
    RdfParseError
        With source, line and column (as far as the parser reports them).
    InputError
        When the format cannot be determined.
    """
    fmt, name = _resolve(data, format, source)
    quads = _parse_ox(
        data, fmt, graph=graph, base_iri=base_iri, name=name, rename_blank_nodes=rename_blank_nodes
    )
    return [_from_ox_quad(q) for q in quads]


@dataclass(frozen=True, slots=True)
class UploadGraph:
    """One graph's share of a parsed source, as N-Triples ready to send to another store.

    ``graph`` is ``None`` for the default graph. Triples holding blank nodes are kept apart: they
    must travel in one request to stay the same nodes.
    """

    graph: str | None
    ground: bytes
    with_bnodes: bytes
    size: int


def parse_for_upload(
    items: Sequence[tuple[bytes | str | Path, RdfFormat | None, str | None]],
    *,
    graph: str | None = None,
    base_iri: str | None = None,
) -> list[list[UploadGraph]]:
    """Parse sources (``(data, format, source name)``) and group each by graph, as N-Triples.

    A ground quad that an earlier source already holds is left out of the later one, so the
    sources' sizes add up to the distinct quads. Everything is parsed before anything is
    returned: the first malformed source raises.

    Raises
    ------
    RdfParseError
        Naming the malformed source, line and column.
    InputError
        When a format cannot be determined.
    """
    parsed: list[list[ox.Quad]] = []
    for data, fmt_given, source in items:
        fmt, name = _resolve(data, fmt_given, source)
        parsed.append(_parse_ox(data, fmt, graph=graph, base_iri=base_iri, name=name))
    seen: set[ox.Quad] = set()
    out: list[list[UploadGraph]] = []
    for quads in parsed:
        groups: dict[str | None, tuple[list[ox.Triple], list[ox.Triple]]] = {}
        for q in quads:
            bnode = _has_bnode(q)
            if not bnode:
                if q in seen:
                    continue
                seen.add(q)
            g = q.graph_name
            key = g.value if isinstance(g, ox.NamedNode) else None
            ground, with_bnodes = groups.setdefault(key, ([], []))
            (with_bnodes if bnode else ground).append(q.triple)
        out.append(
            [
                UploadGraph(
                    key,
                    _ntriples(ground),
                    _ntriples(with_bnodes),
                    len(ground) + len(with_bnodes),
                )
                for key, (ground, with_bnodes) in groups.items()
            ]
        )
    return out


def _ntriples(triples: list[ox.Triple]) -> bytes:
    if not triples:
        return b""
    return ox.serialize(triples, format=ox.RdfFormat.N_TRIPLES) or b""


def _from_ox_quad(q: ox.Quad) -> Quad:
    g = q.graph_name
    graph = IRI(g.value) if isinstance(g, ox.NamedNode) else None
    return Quad(from_ox(q.subject), from_ox(q.predicate), from_ox(q.object), graph)  # type: ignore[arg-type]


def _to_ox_triple(t: Triple) -> ox.Triple:
    try:
        return ox.Triple(to_ox(t.subject), ox.NamedNode(t.predicate), to_ox(t.object))  # type: ignore[arg-type]
    except ValueError as exc:
        raise StoreError(f"invalid term in {t!r}: {exc}") from exc


# RDF/XML writes a predicate as an XML element name: namespace + a local part that is an NCName.
_XML_LOCAL_NAME = re.compile(r"[^\W\d][\w.-]*$")


def _check_rdfxml(predicates: Iterable[str]) -> None:
    """Refuse predicates RDF/XML cannot write (Oxigraph would write a broken element)."""
    for p in predicates:
        if not _XML_LOCAL_NAME.search(p):
            raise ResultFormatError(
                f"RDF/XML cannot write the predicate <{p}> (it does not end in an XML name); "
                "export as turtle, nt, trig or nquads"
            )


def serialize_triples(triples: Iterable[Triple], format: RdfFormat = "turtle") -> bytes:
    """``triples`` as RDF text (intero's prefixes declared where the format has prefixes).

    Raises
    ------
    StoreError
        On an invalid term or a format that cannot hold triples.
    """
    batch = [_to_ox_triple(t) for t in triples]
    if format == "rdfxml":
        _check_rdfxml({t.predicate.value for t in batch})
    try:
        out = ox.serialize(batch, format=_FORMATS[format], prefixes=_used_prefixes(batch))
    except (ValueError, OSError) as exc:
        raise StoreError(f"cannot serialise as {format}: {exc}") from exc
    return out or b""


def _used_prefixes(triples: Iterable[ox.Triple | ox.Quad]) -> dict[str, str]:
    """The intero prefixes whose namespace some IRI in ``triples`` starts with."""
    iris: set[str] = set()
    for t in triples:
        for term in (t.subject, t.predicate, t.object):
            if isinstance(term, ox.NamedNode):
                iris.add(term.value)
            elif isinstance(term, ox.Literal):
                iris.add(term.datatype.value)
    return {p: ns for p, ns in PREFIXES.items() if any(i.startswith(ns) for i in iris)}


def serialize_quads(quads: Iterable[Quad], format: RdfFormat = "nquads") -> bytes:
    """``quads`` as N-Quads, TriG or JSON-LD.

    Raises
    ------
    StoreError
        On an invalid term or a triple-only format.
    """
    batch = [OxigraphStore._quad(q) for q in quads]
    try:
        out = ox.serialize(batch, format=_FORMATS[format], prefixes=_used_prefixes(batch))
    except (ValueError, OSError) as exc:
        raise StoreError(f"cannot serialise as {format}: {exc}") from exc
    return out or b""


class OxigraphStore:
    """An Oxigraph dataset on disk (``path``) or in memory (``path=None``).

    Parameters
    ----------
    path
        Directory of the store; created when missing. Only one process may open it at a time.
    query_workers
        How many warm processes answer :meth:`query_to` on an on-disk store at once (each keeps
        the store open read-only; started on first use). Default: the number of CPUs, 2 to 4.

    Raises
    ------
    StoreLocationError
        When ``path`` is empty, a file, or a folder holding other files than a store's.
    StoreUnavailableError
        When the directory cannot be opened: another process holds its lock (said so only
        when that is the cause), no permission, a damaged store.
    """

    def __init__(self, path: str | Path | None = None, *, query_workers: int | None = None) -> None:
        if path is not None and not str(path).strip():
            raise StoreLocationError(
                "the store path is empty (that would put the store's files in the current "
                "directory); give a directory"
            )
        self._path = Path(path) if path is not None else None
        if self._path is not None:
            _check_store_dir(self._path)
        try:
            self._store: ox.Store | None = (
                ox.Store(str(self._path)) if self._path is not None else ox.Store()
            )
        except OSError as exc:
            raise StoreUnavailableError(_open_failure(exc), location=str(self._path)) from exc
        self._session = uuid.uuid4().hex
        self._writes = 0
        # Held by every write, and by a query worker while it reopens (kg._bounded).
        self._writing = threading.Lock()
        workers = query_workers or min(4, max(2, os.cpu_count() or 1))
        self._pool = QueryPool(str(self._path), workers, self._writing) if self._path else None

    @property
    def location(self) -> str:
        return str(self._path) if self._path is not None else "memory:"

    @property
    def _db(self) -> ox.Store:
        if self._store is None:
            raise StoreError(f"{self.location}: the store is closed")
        return self._store

    def __repr__(self) -> str:
        return f"OxigraphStore({self.location!r})"

    # -- writes ---------------------------------------------------------------------------------

    def _changed(self) -> None:
        self._writes += 1

    def load(
        self,
        data: bytes | str | Path,
        *,
        format: RdfFormat | None = None,
        graph: str | None = None,
        base_iri: str | None = None,
        source: str | None = None,
    ) -> int:
        """Parse ``data`` and add it in one transaction; returns the number of new quads.

        ``graph`` receives the triples (for N-Quads/TriG: the default-graph quads; quads of named
        graphs stay in theirs).

        Raises
        ------
        RdfParseError
            The data is malformed (store unchanged).
        InputError
            The format cannot be determined.
        StoreError
            The write failed (store unchanged).
        """
        fmt, name = _resolve(data, format, source)
        db = self._db
        before = len(db)
        kwargs: dict[str, object] = {"format": _FORMATS[fmt], "base_iri": base_iri}
        if graph is not None:
            kwargs["to_graph"] = ox.NamedNode(graph)
        try:
            # Store.load is one transaction: a parse error anywhere leaves the store as it was.
            with self._writing:
                if isinstance(data, Path):
                    db.load(path=str(data), **kwargs)  # type: ignore[arg-type]
                else:
                    db.load(data, **kwargs)  # type: ignore[arg-type]
                self._changed()
        except SyntaxError as exc:
            raise _parse_error(exc, name) from exc
        except ValueError as exc:
            raise RdfParseError(str(exc), source=name) from exc
        except OSError as exc:
            if isinstance(data, Path) and not data.exists():
                raise RdfParseError("no such file", source=name) from exc
            raise StoreError(f"{name}: {exc}") from exc
        added = len(db) - before
        logger.debug("loaded %d new quads from %s", added, name)
        return added

    def load_many(
        self,
        items: Sequence[tuple[bytes | str | Path, RdfFormat | None, str | None]],
        *,
        graph: str | None = None,
        base_iri: str | None = None,
    ) -> list[int]:
        """Load several sources (``(data, format, source name)``) in ONE transaction.

        Everything is parsed first; nothing is written unless all parse. Returns the number of
        new quads per source (a quad already added by an earlier source counts for that one).

        Raises
        ------
        RdfParseError
            Naming the first malformed source (store unchanged).
        StoreError
            The write failed (store unchanged).
        """
        if len(items) == 1:
            data, fmt, source = items[0]
            return [self.load(data, format=fmt, graph=graph, base_iri=base_iri, source=source)]
        db = self._db
        parsed: list[list[ox.Quad]] = []
        for data, fmt_given, source in items:
            fmt, name = _resolve(data, fmt_given, source)
            parsed.append(_parse_ox(data, fmt, graph=graph, base_iri=base_iri, name=name))
        seen: set[ox.Quad] = set()
        counts: list[int] = []
        for quads in parsed:
            new = 0
            for q in quads:
                if q not in seen:
                    seen.add(q)
                    if q not in db:
                        new += 1
            counts.append(new)
        try:
            with self._writing:
                db.extend(q for quads in parsed for q in quads)  # one transaction
                self._changed()
        except OSError as exc:
            raise StoreError(f"{self.location}: load failed: {exc}") from exc
        return counts

    def insert(self, quads: Iterable[Quad]) -> int:
        """Add ``quads`` in one transaction; returns how many were not there yet.

        Raises
        ------
        StoreError
            On an invalid term or a failed write (store unchanged).
        """
        db = self._db
        batch = list(dict.fromkeys(self._quad(q) for q in quads))
        new = sum(1 for q in batch if q not in db)
        if batch:
            try:
                with self._writing:
                    db.extend(batch)
                    self._changed()
            except OSError as exc:
                raise StoreError(f"{self.location}: insert failed: {exc}") from exc
        return new

    def remove(self, quads: Iterable[Quad]) -> int:
        """Remove ``quads``; returns how many were there.

        Raises
        ------
        StoreError
            On an invalid term or a failed write.
        """
        db = self._db
        batch = list(dict.fromkeys(self._quad(q) for q in quads))
        present = [q for q in batch if q in db]
        ground = [q for q in present if not _has_bnode(q)]
        if ground:
            # One DELETE DATA = one transaction.
            body = " ".join(
                f"GRAPH {q.graph_name} {{ {q.triple} }}"
                if isinstance(q.graph_name, ox.NamedNode)
                else f"{q.triple} ."
                for q in ground
            )
            try:
                with self._writing:
                    db.update(f"DELETE DATA {{ {body} }}")
                    self._changed()
            except (SyntaxError, OSError) as exc:
                raise StoreError(f"{self.location}: remove failed: {exc}") from exc
        for q in present:
            if _has_bnode(q):
                with self._writing:
                    db.remove(q)
                    self._changed()
        return len(present)

    def replace(self, remove: Iterable[Quad], add: Iterable[Quad]) -> tuple[int, int]:
        """Remove ``remove``, then add ``add``, in ONE transaction; returns ``(removed, added)``.

        One SPARQL update ``DELETE DATA {...} ; INSERT DATA {...}`` built only from
        :func:`kg.terms.n3`: if any part fails, nothing changes. ``removed`` counts the quads of
        ``remove`` that were there; ``added`` those of ``add`` not there afterwards otherwise (a
        quad in both stays and counts in both). Blank nodes in ``add`` become fresh blank nodes
        (one per label and call), as in SPARQL's ``INSERT DATA``.

        Raises
        ------
        StoreError
            On an invalid term, a blank node in ``remove`` (``DELETE DATA`` cannot name one) or a
            failed write; the store is unchanged.
        """
        db = self._db
        gone = list(dict.fromkeys(remove))
        new = list(dict.fromkeys(add))
        bnodes = [q for q in gone if isinstance(q.subject, BNode) or isinstance(q.object, BNode)]
        if bnodes:
            raise StoreError(
                f"replace() cannot remove quads holding blank nodes (e.g. {bnodes[0]!r}); "
                "remove them with an update whose WHERE finds them"
            )
        gone_ox = [self._quad(q) for q in gone]
        new_ox = [self._quad(q) for q in new]
        try:
            operations = []
            if gone:
                operations.append(f"DELETE DATA {{\n{data_block(gone)}\n}}")
            if new:
                operations.append(f"INSERT DATA {{\n{data_block(new)}\n}}")
        except ValueError as exc:
            raise StoreError(f"invalid term: {exc}") from exc
        if not operations:
            return 0, 0
        present = {q for q in gone_ox if q in db}
        added = sum(1 for q in new_ox if _has_bnode(q) or q in present or q not in db)
        try:
            with self._writing:
                db.update(" ;\n".join(operations))  # one update = one transaction
                self._changed()
        except (SyntaxError, OSError, RuntimeError, ValueError) as exc:
            raise StoreError(f"{self.location}: replace failed: {exc}") from exc
        return len(present), added

    @staticmethod
    def _quad(q: Quad) -> ox.Quad:
        try:
            return ox.Quad(
                to_ox(q.subject),  # type: ignore[arg-type]
                ox.NamedNode(q.predicate),
                to_ox(q.object),
                _graph_node(q.graph),
            )
        except ValueError as exc:
            raise StoreError(f"invalid term in {q!r}: {exc}") from exc

    def update(self, update: str, bindings: Mapping[str, Term] | None = None) -> None:
        """:meth:`kg.Store.update` in one transaction; a syntax error carries the parser's
        message and position."""
        text = self._bind(update, bindings)
        try:
            with self._writing:
                self._db.update(text)
                self._changed()
        except SyntaxError as exc:
            raise syntax_error(str(exc), text, source="<update>") from exc
        except (OSError, RuntimeError, ValueError) as exc:
            raise StoreError(f"update failed: {exc}") from exc

    def clear(self, *, graph: str | None = None) -> None:
        """Remove everything, or the named ``graph``.

        Raises
        ------
        StoreError
            When the write fails.
        """
        try:
            with self._writing:
                if graph is None:
                    self._db.clear()
                else:
                    self._db.remove_graph(ox.NamedNode(graph))
                self._changed()
        except (OSError, ValueError) as exc:
            raise StoreError(f"{self.location}: clear failed: {exc}") from exc

    # -- reads ----------------------------------------------------------------------------------

    @staticmethod
    def _bind(text: str, bindings: Mapping[str, Term] | None) -> str:
        try:
            return bind(text, bindings)
        except ValueError as exc:
            raise StoreError(str(exc)) from exc

    def _query(self, query: str, bindings: Mapping[str, Term] | None) -> object:
        text = self._bind(query, bindings)
        try:
            return self._db.query(text, use_default_graph_as_union=True)
        except SyntaxError as exc:
            raise syntax_error(str(exc), text, source="<query>") from exc
        except (OSError, RuntimeError, ValueError) as exc:
            raise StoreError(f"query failed: {exc}") from exc

    @staticmethod
    def _solutions(result: ox.QuerySolutions) -> SelectResult:
        variables = [v.value for v in result.variables]
        rows: list[dict[str, Term]] = []
        try:
            for solution in result:
                row: dict[str, Term] = {}
                for var in variables:
                    value = solution[var]
                    if value is not None:
                        row[var] = from_ox(value)
                rows.append(row)
        except (OSError, RuntimeError, ValueError, SyntaxError) as exc:
            raise StoreError(f"query failed: {exc}") from exc
        return SelectResult(variables, rows)

    @staticmethod
    def _triples(result: ox.QueryTriples) -> list[Triple]:
        try:
            return [
                Triple(from_ox(t.subject), from_ox(t.predicate), from_ox(t.object))  # type: ignore[arg-type]
                for t in result
            ]
        except (OSError, RuntimeError, ValueError, SyntaxError) as exc:
            raise StoreError(f"query failed: {exc}") from exc

    def select(self, query: str, bindings: Mapping[str, Term] | None = None) -> SelectResult:
        """:meth:`kg.Store.select`; a syntax error carries the parser's message and position."""
        result = self._query(query, bindings)
        if not isinstance(result, ox.QuerySolutions):
            raise StoreError("not a SELECT query")
        return self._solutions(result)

    def ask(self, query: str, bindings: Mapping[str, Term] | None = None) -> bool:
        """:meth:`kg.Store.ask`."""
        result = self._query(query, bindings)
        if not isinstance(result, ox.QueryBoolean):
            raise StoreError("not an ASK query")
        return bool(result)

    def construct(self, query: str, bindings: Mapping[str, Term] | None = None) -> list[Triple]:
        """:meth:`kg.Store.construct`."""
        result = self._query(query, bindings)
        if not isinstance(result, ox.QueryTriples):
            raise StoreError("not a CONSTRUCT or DESCRIBE query")
        return self._triples(result)

    def raw_query(
        self, query: str, bindings: Mapping[str, Term] | None = None
    ) -> SelectResult | bool | list[Triple]:
        """Run any query form; returns ``SelectResult``, ``bool`` or ``list[Triple]``."""
        result = self._query(query, bindings)
        if isinstance(result, ox.QueryBoolean):
            return bool(result)
        if isinstance(result, ox.QueryTriples):
            return self._triples(result)
        if isinstance(result, ox.QuerySolutions):
            return self._solutions(result)
        raise StoreError(f"unexpected query result {type(result).__name__}")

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
        """:meth:`kg.Store.query_to`, run in another process killed at the deadline
        (:mod:`kg._bounded`): one of the store's warm query workers (on disk), a fork of this
        process (in memory)."""
        job = self._job(query, format, bindings, limits, default_graphs, named_graphs)
        if self._pool is not None:
            return self._pool.run(out, job, limits=limits or QueryLimits(), location=self.location)
        return run_bounded(
            out, job, limits=limits or QueryLimits(), inherited=self._db, location=self.location
        )

    @property
    def queries_async(self) -> bool:
        """Whether :meth:`query_to_async` can run here (an on-disk store: its query workers)."""
        return self._pool is not None

    async def query_to_async(
        self,
        write: Callable[[bytes], Awaitable[None]],
        query: str,
        *,
        format: str,
        bindings: Mapping[str, Term] | None = None,
        limits: QueryLimits | None = None,
        default_graphs: Sequence[str] | None = None,
        named_graphs: Sequence[str] | None = None,
    ) -> QueryOutcome:
        """:meth:`query_to` awaited on the running event loop; the answer to ``await write(b)``.

        Only for an on-disk store (:attr:`queries_async`); cancelling the call kills the worker.
        Raises what :meth:`kg.Store.query_to` raises, and ``StoreError`` on an in-memory store.
        """
        if self._pool is None:
            raise StoreError(f"{self.location}: an in-memory store answers by query_to only")
        job = self._job(query, format, bindings, limits, default_graphs, named_graphs)
        return await self._pool.run_async(
            write, job, limits=limits or QueryLimits(), location=self.location
        )

    def query_lookup(
        self,
        query: str,
        *,
        format: str,
        default_graphs: Sequence[str] | None = None,
        named_graphs: Sequence[str] | None = None,
    ) -> bytes | None:
        """The answer of a lookup, evaluated here in this thread; ``None`` for any other query.

        A lookup is ``SELECT vars WHERE { <s> ?p ?o }`` (or ``<s> <p> ?o``, or ``<s> ?p <o>``):
        one triple pattern with an IRI subject, no modifier, absolute IRIs. Its evaluation is one
        scan of the subject's triples, stopped here after :data:`LOOKUP_ROWS` rows, so it needs
        no worker process to bound its time or memory (the round trip to one costs more than
        the lookup). ``None`` too when its answer has more rows than that, or anything fails:
        the caller then asks :meth:`query_to_async`, which reports errors.
        """
        if not _LOOKUP.fullmatch(query):
            return None
        answer = io.BytesIO()
        try:
            query_inline(
                self,
                answer,
                query,
                format=format,
                max_rows=LOOKUP_ROWS,
                default_graphs=default_graphs,
                named_graphs=named_graphs,
            )
        except StoreError:  # the worker's path answers it, and reports its errors
            return None
        return answer.getvalue()

    def _job(
        self,
        query: str,
        format: str,
        bindings: Mapping[str, Term] | None,
        limits: QueryLimits | None,
        default_graphs: Sequence[str] | None,
        named_graphs: Sequence[str] | None,
    ) -> QueryJob:
        text = self._bind(query, bindings)
        form = query_form(text)
        if form is not None:
            check_format("graph" if form in ("construct", "describe") else form, format)  # type: ignore[arg-type]
        self._db  # noqa: B018 -- raises when the store is closed
        return QueryJob(
            path=str(self._path) if self._path is not None else None,
            query=text,
            format=format,
            max_rows=(limits or QueryLimits()).max_rows,
            default_graphs=tuple(default_graphs) if default_graphs is not None else None,
            named_graphs=tuple(named_graphs) if named_graphs is not None else None,
            prefixes=_PREFIX_ITEMS,
            memory_bytes=_bounded.QUERY_MEMORY,  # read now: tests lower it
            version=self.state_token(),
        )

    def export(self, *, graph: str | None = None, format: RdfFormat = "turtle") -> bytes:
        """Serialise ``graph``, or everything (see :meth:`kg.Store.export`).

        Raises
        ------
        ResultFormatError
            RDF/XML and a predicate it cannot write.
        StoreError
            When serialisation fails.
        """
        fmt = _FORMATS[format]
        db = self._db
        if format == "rdfxml":
            g = None if graph is None else ox.NamedNode(graph)
            _check_rdfxml({q.predicate.value for q in db.quads_for_pattern(None, None, None, g)})
        try:
            if graph is not None:
                out = db.dump(format=fmt, from_graph=ox.NamedNode(graph), prefixes=dict(PREFIXES))
            elif format in _QUAD_FORMATS:
                out = db.dump(format=fmt, prefixes=dict(PREFIXES))
            else:
                # A triple format for the whole dataset: the union of all graphs.
                out = ox.serialize(self._iter_union_triples(), format=fmt, prefixes=dict(PREFIXES))
        except (OSError, ValueError, SyntaxError) as exc:
            raise StoreError(f"export failed: {exc}") from exc
        return out or b""

    def _iter_union_triples(self) -> Iterator[ox.Triple]:
        seen: set[ox.Triple] = set()
        for quad in self._db.quads_for_pattern(None, None, None, None):
            triple = quad.triple
            if triple not in seen:
                seen.add(triple)
                yield triple

    def count(self, *, graph: str | None = None) -> int:
        """Quads in ``graph`` (``None``: in the whole dataset)."""
        db = self._db
        if graph is None:
            return len(db)
        return sum(1 for _ in db.quads_for_pattern(None, None, None, ox.NamedNode(graph)))

    def graphs(self) -> list[str]:
        """The named graphs holding at least one quad, sorted."""
        db = self._db
        return sorted(
            g.value
            for g in db.named_graphs()
            if isinstance(g, ox.NamedNode)
            and next(iter(db.quads_for_pattern(None, None, None, g)), None) is not None
        )

    def state_token(self) -> str | None:
        """Changes with every write through this object (other processes cannot write)."""
        return f"{self._session}:{self._writes}"

    def flush(self) -> None:
        """Force the on-disk files to be written (Oxigraph commits each write already)."""
        if self._path is not None and self._store is not None:
            self._store.flush()

    def close(self) -> None:
        """Flush and release the store (and its directory lock); idempotent."""
        if self._store is None:
            return
        if self._pool is not None:
            self._pool.close()
        try:
            if self._path is not None:
                self._store.flush()
        except OSError as exc:
            raise StoreError(f"{self.location}: flush failed: {exc}") from exc
        finally:
            # pyoxigraph releases the database (and its lock) when the object is collected.
            self._store = None


def _is_store_dir(path: Path) -> bool:
    # What RocksDB (Oxigraph's storage) writes on creating a store.
    return (path / "CURRENT").is_file() and any(path.glob("MANIFEST-*"))


def _check_store_dir(path: Path) -> None:
    """Refuse a location that is not a store and would get a store's files mixed into it."""
    if not path.exists():
        return
    if not path.is_dir():
        raise StoreLocationError(
            "is a file, not a store directory; give a new or empty directory", source=str(path)
        )
    if _is_store_dir(path):
        return
    others = sorted(p.name for p in path.iterdir())
    if others:
        shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
        raise StoreLocationError(
            f"is not an intero store: the folder holds other files ({shown}); give a new or "
            "empty directory, or the directory of an existing store",
            source=str(path),
        )


def _open_failure(exc: OSError) -> str:
    """Why a store could not be opened, with the lock hint only when the lock is the cause."""
    text = str(exc)
    low = text.lower()
    if "lock hold by current process" in low:
        return "cannot open the store: this process has it open already"
    if "lock" in low and "unavailable" in low:
        return (
            "cannot open the store: another process holds its lock "
            "(an intero command or service using this store?)"
        )
    if isinstance(exc, PermissionError) or "permission denied" in low:
        return f"cannot open the store: permission denied ({text})"
    return f"cannot open the store: {text}"


def _has_bnode(q: ox.Quad) -> bool:
    return isinstance(q.subject, ox.BlankNode) or isinstance(q.object, ox.BlankNode)
