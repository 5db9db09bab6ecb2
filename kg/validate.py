"""SHACL validation of site data and extracted facts against ``ontology/shapes.ttl`` (pyshacl).

The data is parsed by Oxigraph first (:func:`kg._oxigraph.parse_rdf`), so a malformed file is an
:class:`~kg.errors.RdfParseError` with file, line and column, exactly as when loading it. The
ontology (``ontology/intero.ttl``) is the ontology graph: class targets follow
``rdfs:subClassOf`` and the terrain/hazard individuals the data points at are known. This module is
the only one that uses rdflib and pyshacl.

Every SHACL result becomes an :class:`ontology.errors.Violation`; its ``severity`` is the local
name of ``sh:resultSeverity`` (``Violation``, ``Warning``, ``Info``). :func:`failing` keeps the
ones that make data non-conforming (severity ``Violation``).
"""

from __future__ import annotations

__all__ = ["failing", "validate_data", "validate_file", "validate_files", "validate_store"]

import logging
from collections.abc import Iterable, Sequence
from functools import cache
from pathlib import Path

import pyshacl
from rdflib import Graph, URIRef
from rdflib.namespace import RDF as RDFNS
from rdflib.namespace import SH
from rdflib.term import BNode as RdfBNode
from rdflib.term import Literal as RdfLiteral
from rdflib.term import Node

from kg._oxigraph import parse_rdf, serialize_triples
from kg.errors import RdfParseError
from kg.store import RdfFormat, Store, guess_format
from kg.terms import Quad, Triple
from ontology.errors import OntologyError, Violation
from ontology.loader import ONTOLOGY_PATH, SHAPES_PATH

logger = logging.getLogger(__name__)


def _to_rdflib(quads: Iterable[Quad]) -> Graph:
    """The union of ``quads``' graphs as one rdflib graph (through N-Triples: exact, fast)."""
    triples = list(dict.fromkeys(Triple(q.subject, q.predicate, q.object) for q in quads))
    graph = Graph()
    if triples:
        graph.parse(data=serialize_triples(triples, "ntriples"), format="nt")
    return graph


def _read_graph(path: Path) -> Graph:
    try:
        return _to_rdflib(parse_rdf(path, "turtle", source=str(path)))
    except RdfParseError as exc:
        raise OntologyError(f"cannot use {path}: {exc}") from exc


@cache
def _shapes() -> Graph:
    return _read_graph(SHAPES_PATH)


@cache
def _ontology() -> Graph:
    return _read_graph(ONTOLOGY_PATH)


def _text(node: Node | None) -> str | None:
    if node is None:
        return None
    if isinstance(node, RdfBNode):
        return f"_:{node}"
    return str(node)


def _path_text(results: Graph, path: Node | None) -> str | None:
    """An IRI path as the IRI; a complex path (blank node) in a short SPARQL-like form."""
    if path is None or not isinstance(path, RdfBNode):
        return _text(path)
    inverse = results.value(path, SH.inversePath)
    if inverse is not None:
        return f"^{_path_text(results, inverse)}"
    if results.value(path, RDFNS.first) is not None:
        items = [str(_path_text(results, item)) for item in results.items(path)]
        return "/".join(items)
    for key, mark in ((SH.zeroOrMorePath, "*"), (SH.oneOrMorePath, "+"), (SH.zeroOrOnePath, "?")):
        inner = results.value(path, key)
        if inner is not None:
            return f"({_path_text(results, inner)}){mark}"
    return _text(path)


def _violations(
    results: Graph, data: Graph, source: str | None, sources: Sequence[tuple[str, Graph]] = ()
) -> list[Violation]:
    out: list[Violation] = []
    for result in results.subjects(RDFNS.type, SH.ValidationResult):
        focus = results.value(result, SH.focusNode)
        severity = results.value(result, SH.resultSeverity)
        messages = sorted(str(m) for m in results.objects(result, SH.resultMessage))
        shape = results.value(result, SH.sourceShape)
        constraint = results.value(result, SH.sourceConstraintComponent)
        value = results.value(result, SH.value)
        message = "; ".join(messages) or (
            f"fails {str(constraint).rsplit('#', 1)[-1]}" if constraint else "fails its shape"
        )
        # A focus node the data does not mention comes from the ontology graph.
        in_data = focus is not None and ((focus, None, None) in data or (None, None, focus) in data)
        where = source
        if in_data and sources:
            # Several files validated together: name the first one describing the focus node.
            where = next((name for name, g in sources if (focus, None, None) in g), None) or next(
                (name for name, g in sources if (None, None, focus) in g), source
            )
        out.append(
            Violation(
                focus_node=_text(focus) or "",
                path=_path_text(results, results.value(result, SH.resultPath)),
                message=message,
                severity=str(severity).rsplit("#", 1)[-1] if severity else "Violation",
                value=_text(value) if not isinstance(value, RdfLiteral) else str(value),
                shape=_text(shape) if isinstance(shape, URIRef) else None,
                source=where if in_data else str(ONTOLOGY_PATH),
            )
        )
    out.sort(key=lambda v: (v.source or "", v.focus_node, v.path or "", v.message))
    return out


def _validate_graph(
    data: Graph, source: str | None, sources: Sequence[tuple[str, Graph]] = ()
) -> list[Violation]:
    try:
        conforms, results, _ = pyshacl.validate(
            data,
            shacl_graph=_shapes(),
            ont_graph=_ontology(),
            inference="none",
            advanced=True,
            allow_warnings=True,
            abort_on_first=False,
            meta_shacl=False,
        )
    except Exception as exc:  # pyshacl raises its own and rdflib's errors; wrap them once here
        raise OntologyError(f"SHACL validation could not run: {exc}") from exc
    if not isinstance(results, Graph):
        raise OntologyError("pyshacl returned no results graph")
    found = _violations(results, data, source, sources)
    logger.debug("%s: conforms=%s, %d results", source, conforms, len(found))
    return found


def validate_data(
    data: str | bytes, format: RdfFormat | str | None = "turtle", source: str | None = None
) -> list[Violation]:
    """Validate RDF text against the shapes; returns every SHACL result (empty: conforms).

    Raises
    ------
    RdfParseError
        When ``data`` is malformed (with ``source``, line and column).
    InputError
        For an unknown format.
    OntologyError
        When the ontology or the shapes cannot be read, or pyshacl fails.
    """
    fmt = guess_format(None, format) if format else "turtle"
    quads = parse_rdf(data, fmt, source=source or "<data>")
    return _validate_graph(_to_rdflib(quads), source)


def validate_file(path: str | Path, format: RdfFormat | str | None = None) -> list[Violation]:
    """Validate one file (format from its extension unless given). Raises as :func:`validate_data`.

    Raises
    ------
    RdfParseError
        Also when the file cannot be read.
    """
    p = Path(path)
    fmt = guess_format(p, format)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise RdfParseError(f"cannot read: {exc.strerror or exc}", source=str(p)) from exc
    return validate_data(data, fmt, source=str(p))


def validate_files(
    paths: Sequence[str | Path], format: RdfFormat | str | None = None
) -> list[Violation]:
    """Validate several files as ONE dataset (their union), as they would be once loaded.

    Files that refer to each other (tasks naming the zones of the site file) conform together
    where each alone would not. A result names the file describing its focus node.

    Raises
    ------
    RdfParseError
        Naming the first malformed or unreadable file (with line and column).
    InputError, OntologyError
        As :func:`validate_data`.
    """
    per_file: list[tuple[str, list[Quad]]] = []
    for path in paths:
        p = Path(path)
        fmt = guess_format(p, format)
        try:
            data = p.read_bytes()
        except OSError as exc:
            raise RdfParseError(f"cannot read: {exc.strerror or exc}", source=str(p)) from exc
        per_file.append((str(p), parse_rdf(data, fmt, source=str(p))))
    if len(per_file) == 1:
        name, quads = per_file[0]
        return _validate_graph(_to_rdflib(quads), name)
    union = _to_rdflib(q for _, quads in per_file for q in quads)
    sources = [(name, _to_rdflib(quads)) for name, quads in per_file]
    return _validate_graph(union, ", ".join(name for name, _ in per_file), sources)


def validate_store(store: Store, graph: str | None = None) -> list[Violation]:
    """Validate a store's ``graph`` (``None``: the union of all its graphs).

    Raises
    ------
    StoreError, StoreUnavailableError
        When the store cannot be read.
    OntologyError
        As :func:`validate_data`.
    """
    data = store.export(graph=graph, format="ntriples")
    source = f"{store.location}" + (f" <{graph}>" if graph else "")
    return validate_data(data, "ntriples", source=source)


def failing(violations: Sequence[Violation]) -> list[Violation]:
    """The results that make data non-conforming (severity ``Violation``)."""
    return [v for v in violations if v.severity == "Violation"]
