"""The embedded backend: Oxigraph (pyoxigraph), on disk or in memory.

All translation between pyoxigraph's types and :mod:`kg.terms` happens in this module.
"""

from __future__ import annotations

__all__ = ["OxigraphStore"]

import logging
import re
import uuid
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path

import pyoxigraph as ox

from kg.errors import QuerySyntaxError, RdfParseError, StoreError, StoreUnavailableError
from kg.store import RdfFormat, SelectResult, guess_format
from kg.terms import IRI, BNode, Literal, Quad, Term, Triple, bind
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
_QUAD_FORMATS = frozenset({"nquads", "trig"})
_POSITION = re.compile(r"(?:at |line )(\d+)(?::(\d+)| between columns (\d+))?")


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
    """A pyoxigraph term as ours."""
    if isinstance(term, ox.NamedNode):
        return IRI(term.value)
    if isinstance(term, ox.BlankNode):
        return BNode(term.value)
    if isinstance(term, ox.Literal):
        return Literal(term.value, term.datatype.value, term.language)
    raise StoreError(f"unsupported RDF term {term!r}")


def _graph_node(graph: str | None) -> ox.NamedNode | ox.DefaultGraph:
    return ox.DefaultGraph() if graph is None else ox.NamedNode(graph)


def _syntax_position(exc: SyntaxError) -> tuple[int | None, int | None]:
    line = getattr(exc, "lineno", None)
    col = getattr(exc, "offset", None)
    if line is None:
        match = _POSITION.search(str(exc))
        if match:
            line = int(match.group(1))
            col_text = match.group(2) or match.group(3)
            col = int(col_text) if col_text else None
    return line, col


class OxigraphStore:
    """An Oxigraph dataset on disk (``path``) or in memory (``path=None``).

    Parameters
    ----------
    path
        Directory of the store; created when missing. Only one process may write it.

    Raises
    ------
    StoreUnavailableError
        When the directory cannot be opened (for example, another process holds its lock).
    """

    def __init__(self, path: str | Path | None = None) -> None:
        self._path = Path(path) if path is not None else None
        try:
            self._store = ox.Store(str(self._path)) if self._path is not None else ox.Store()
        except OSError as exc:
            raise StoreUnavailableError(
                f"cannot open the store ({exc}); is another intero process writing it?",
                location=str(self._path),
            ) from exc
        self._session = uuid.uuid4().hex
        self._writes = 0

    @property
    def location(self) -> str:
        return str(self._path) if self._path is not None else "memory:"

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
        is_path = isinstance(data, Path)
        name = source or (str(data) if is_path else "<data>")
        fmt = guess_format(data if is_path else None, format) if format or is_path else "turtle"
        if fmt in _QUAD_FORMATS and graph is not None:
            logger.info("loading %s into %s: quads without a graph go there", name, graph)
        before = len(self._store)
        kwargs: dict[str, object] = {"format": _FORMATS[fmt], "base_iri": base_iri}
        if graph is not None:
            kwargs["to_graph"] = ox.NamedNode(graph)
        try:
            # Store.load is one transaction: a parse error anywhere leaves the store as it was.
            if is_path:
                self._store.load(path=str(data), **kwargs)  # type: ignore[arg-type]
            else:
                self._store.load(data, **kwargs)  # type: ignore[arg-type]
        except SyntaxError as exc:
            line, col = _syntax_position(exc)
            raise RdfParseError(
                getattr(exc, "msg", None) or str(exc), source=name, line=line, column=col
            ) from exc
        except ValueError as exc:
            raise RdfParseError(str(exc), source=name) from exc
        except OSError as exc:
            raise StoreError(f"{name}: {exc}") from exc
        self._changed()
        added = len(self._store) - before
        logger.debug("loaded %d new quads from %s", added, name)
        return added

    def insert(self, quads: Iterable[Quad]) -> int:
        batch = [self._quad(q) for q in quads]
        new = sum(1 for q in batch if q not in self._store)
        self._store.extend(batch)  # one transaction
        if batch:
            self._changed()
        return new

    def remove(self, quads: Iterable[Quad]) -> int:
        batch = [self._quad(q) for q in quads]
        present = [q for q in batch if q in self._store]
        if present:
            # Express removal as one update so it is a single transaction.
            body = " ".join(
                f"GRAPH {_n(q.graph_name)} {{ {q.triple} }}"
                if not isinstance(q.graph_name, ox.DefaultGraph)
                else f"{q.triple}"
                for q in present
            )
            self._store.update(f"DELETE DATA {{ {body} }}")
            self._changed()
        return len(present)

    @staticmethod
    def _quad(q: Quad) -> ox.Quad:
        try:
            subject = to_ox(q.subject)
            obj = to_ox(q.object)
            return ox.Quad(subject, ox.NamedNode(q.predicate), obj, _graph_node(q.graph))  # type: ignore[arg-type]
        except ValueError as exc:
            raise StoreError(f"invalid term in {q!r}: {exc}") from exc

    def update(self, update: str, bindings: Mapping[str, Term] | None = None) -> None:
        text = self._bind(update, bindings)
        try:
            self._store.update(text)
        except SyntaxError as exc:
            line, col = _syntax_position(exc)
            raise QuerySyntaxError(str(exc), source="<update>", line=line, column=col) from exc
        except (OSError, RuntimeError, ValueError) as exc:
            raise StoreError(f"update failed: {exc}") from exc
        self._changed()

    def clear(self, *, graph: str | None = None) -> None:
        if graph is None:
            self._store.clear()
        else:
            self._store.remove_graph(ox.NamedNode(graph))
        self._changed()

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
            return self._store.query(text, use_default_graph_as_union=True)
        except SyntaxError as exc:
            line, col = _syntax_position(exc)
            raise QuerySyntaxError(str(exc), source="<query>", line=line, column=col) from exc
        except (OSError, RuntimeError, ValueError) as exc:
            raise StoreError(f"query failed: {exc}") from exc

    def select(self, query: str, bindings: Mapping[str, Term] | None = None) -> SelectResult:
        result = self._query(query, bindings)
        if not isinstance(result, ox.QuerySolutions):
            raise StoreError("not a SELECT query")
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
        except (OSError, RuntimeError, ValueError) as exc:
            raise StoreError(f"query failed: {exc}") from exc
        return SelectResult(variables, rows)

    def ask(self, query: str, bindings: Mapping[str, Term] | None = None) -> bool:
        result = self._query(query, bindings)
        if not isinstance(result, bool):
            raise StoreError("not an ASK query")
        return result

    def construct(self, query: str, bindings: Mapping[str, Term] | None = None) -> list[Triple]:
        result = self._query(query, bindings)
        if not isinstance(result, ox.QueryTriples):
            raise StoreError("not a CONSTRUCT or DESCRIBE query")
        try:
            return [
                Triple(from_ox(t.subject), from_ox(t.predicate), from_ox(t.object))  # type: ignore[arg-type]
                for t in result
            ]
        except (OSError, RuntimeError, ValueError) as exc:
            raise StoreError(f"query failed: {exc}") from exc

    def raw_query(self, query: str, bindings: Mapping[str, Term] | None = None) -> object:
        """Run any query form; returns ``SelectResult``, ``bool`` or ``list[Triple]``."""
        result = self._query(query, bindings)
        if isinstance(result, bool):
            return result
        if isinstance(result, ox.QueryTriples):
            return [
                Triple(from_ox(t.subject), from_ox(t.predicate), from_ox(t.object))  # type: ignore[arg-type]
                for t in result
            ]
        assert isinstance(result, ox.QuerySolutions)
        variables = [v.value for v in result.variables]
        rows = [{v: from_ox(s[v]) for v in variables if s[v] is not None} for s in result]
        return SelectResult(variables, rows)

    def export(self, *, graph: str | None = None, format: RdfFormat = "turtle") -> bytes:
        fmt = _FORMATS[format]
        try:
            if graph is not None:
                out = self._store.dump(
                    format=fmt, from_graph=ox.NamedNode(graph), prefixes=dict(PREFIXES)
                )
            elif format in _QUAD_FORMATS:
                out = self._store.dump(format=fmt, prefixes=dict(PREFIXES))
            else:
                # A triple format for the whole dataset: the union of all graphs.
                triples = self._iter_union_triples()
                out = ox.serialize(triples, format=fmt, prefixes=dict(PREFIXES))
        except (OSError, ValueError) as exc:
            raise StoreError(f"export failed: {exc}") from exc
        assert out is not None
        return out

    def _iter_union_triples(self) -> Iterator[ox.Triple]:
        seen: set[ox.Triple] = set()
        for quad in self._store.quads_for_pattern(None, None, None, None):
            triple = quad.triple
            if triple not in seen:
                seen.add(triple)
                yield triple

    def count(self, *, graph: str | None = None) -> int:
        if graph is None:
            return len(self._store)
        return sum(1 for _ in self._store.quads_for_pattern(None, None, None, ox.NamedNode(graph)))

    def graphs(self) -> list[str]:
        return sorted(
            g.value
            for g in self._store.named_graphs()
            if isinstance(g, ox.NamedNode)
            and next(iter(self._store.quads_for_pattern(None, None, None, g)), None) is not None
        )

    def state_token(self) -> str | None:
        return f"{self._session}:{self._writes}"

    def flush(self) -> None:
        """Force the on-disk files to be written (Oxigraph commits each write already)."""
        if self._path is not None:
            self._store.flush()

    def close(self) -> None:
        if self._path is not None:
            self._store.flush()
        # pyoxigraph closes the database when the object is collected.
        del self._store


def _n(node: object) -> str:
    if isinstance(node, ox.NamedNode):
        return f"<{node.value}>"
    raise StoreError(f"unsupported graph name {node!r}")
