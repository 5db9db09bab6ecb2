"""intero's knowledge store: one protocol, an embedded Oxigraph and any SPARQL 1.1 endpoint."""

from __future__ import annotations

import hashlib
import logging
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

from kg._forms import QueryForm, query_form, wiping_operations
from kg._oxigraph import OxigraphStore, parse_rdf, serialize_quads, serialize_triples
from kg.errors import (
    MapFormatError,
    QueryLimitError,
    QueryMemoryError,
    QuerySyntaxError,
    QueryTimeoutError,
    RdfParseError,
    ResultFormatError,
    ResultLimitError,
    StoreError,
    StoreLocationError,
    StoreUnavailableError,
)
from kg.store import (
    DATASET_FORMATS,
    FORMAT_EXTENSIONS,
    GRAPH_RESULT_FORMATS,
    RDF_FORMATS,
    SOLUTION_FORMATS,
    QueryLimits,
    QueryOutcome,
    RdfFormat,
    SelectResult,
    Store,
    guess_format,
)
from kg.terms import IRI, BNode, Literal, Quad, Term, Triple, literal, n3
from ontology.loader import ONTOLOGY_PATH
from ontology.namespaces import GRAPH_ONTOLOGY, OWL

if TYPE_CHECKING:
    from kg._sparql_endpoint import SparqlEndpointStore

__all__ = [
    "DATASET_FORMATS",
    "FORMAT_EXTENSIONS",
    "GRAPH_RESULT_FORMATS",
    "IRI",
    "RDF_FORMATS",
    "SOLUTION_FORMATS",
    "BNode",
    "Literal",
    "MapFormatError",
    "OxigraphStore",
    "Quad",
    "QueryForm",
    "QueryLimitError",
    "QueryLimits",
    "QueryMemoryError",
    "QueryOutcome",
    "QuerySyntaxError",
    "QueryTimeoutError",
    "RdfFormat",
    "RdfParseError",
    "ResultFormatError",
    "ResultLimitError",
    "SelectResult",
    "SparqlEndpointStore",
    "Store",
    "StoreError",
    "StoreLocationError",
    "StoreUnavailableError",
    "Term",
    "Triple",
    "ensure_ontology",
    "guess_format",
    "literal",
    "load_files",
    "n3",
    "open_store",
    "parse_rdf",
    "query_form",
    "run_query",
    "serialize_quads",
    "serialize_triples",
    "wiping_operations",
]

logger = logging.getLogger(__name__)
_QUERIES = Path(__file__).resolve().parent / "queries"


def __getattr__(name: str) -> Any:
    # The endpoint backend pulls in httpx: import it only when someone asks for it.
    if name == "SparqlEndpointStore":
        from kg._sparql_endpoint import SparqlEndpointStore

        return SparqlEndpointStore
    raise AttributeError(f"module 'kg' has no attribute {name!r}")


def open_store(
    *,
    store_dir: str | Path | None = None,
    endpoint: str | None = None,
    update_endpoint: str | None = None,
    user: str | None = None,
    password: str | None = None,
    auth: str = "basic",
    timeout: float = 30.0,
    query_workers: int | None = None,
) -> Store:
    """Open the store a caller asked for: an endpoint when ``endpoint`` is given, else Oxigraph.

    ``store_dir=None`` and no endpoint gives an in-memory Oxigraph store; ``query_workers``: the
    warm query processes of an on-disk one (:class:`OxigraphStore`).

    Raises
    ------
    StoreUnavailableError
        When the directory is locked or unreadable (the endpoint is only contacted on first use).
    StoreError
        For an unknown ``auth`` scheme.
    """
    if endpoint:
        from kg._sparql_endpoint import SparqlEndpointStore

        return SparqlEndpointStore(
            endpoint,
            update_url=update_endpoint,
            user=user,
            password=password,
            auth=auth,
            timeout=timeout,
        )
    return OxigraphStore(store_dir, query_workers=query_workers)


def load_files(
    store: Store,
    files: Sequence[Path | tuple[str, bytes]],
    *,
    format: RdfFormat | str | None = None,
    graph: str | None = None,
    base_iri: str | None = None,
) -> list[int]:
    """Load ``files`` all or nothing (as far as the backend allows); new triples per file.

    An item is a path, or ``(name, content)`` for data read elsewhere (standard input): its
    format must then be given. Backends with ``load_many`` (both of intero's) parse every file
    before writing anything, so a malformed file anywhere leaves the store unchanged.

    Raises
    ------
    RdfParseError
        Naming the malformed file, line and column (store unchanged).
    InputError
        For an unknown format.
    StoreError, StoreUnavailableError
        When the write fails.
    """
    items: list[tuple[bytes | str | Path, RdfFormat | None, str | None]] = []
    for f in files:
        if isinstance(f, tuple):
            name, content = f
            items.append((content, guess_format(None, format), name))
        else:
            items.append((Path(f), guess_format(f, format), str(f)))
    load_many = getattr(store, "load_many", None)
    if load_many is not None:
        counts: list[int] = load_many(items, graph=graph, base_iri=base_iri)
        return counts
    return [
        store.load(data, format=fmt, graph=graph, base_iri=base_iri, source=name)
        for data, fmt, name in items
    ]


def run_query(
    store: Store, query: str, bindings: Mapping[str, Term] | None = None
) -> SelectResult | bool | list[Triple]:
    """Run a query of any form: a ``SelectResult``, a ``bool`` (ASK) or triples.

    Raises
    ------
    QuerySyntaxError
        With the parser's message and position.
    StoreError, StoreUnavailableError
        When evaluation fails or the store cannot be reached.
    """
    raw = getattr(store, "raw_query", None)
    if raw is not None:
        result: SelectResult | bool | list[Triple] = raw(query, bindings)
        return result
    form = query_form(query)
    if form == "ask":
        return store.ask(query, bindings)
    if form in ("construct", "describe"):
        return store.construct(query, bindings)
    return store.select(query, bindings)


@cache
def _query_text(name: str) -> str:
    return (_QUERIES / name).read_text(encoding="utf-8")


def ensure_ontology(store: Store) -> int:
    """Load ``ontology/intero.ttl`` into the ontology graph unless that exact file is there.

    The graph carries ``<graph> owl:versionInfo "sha256:<hex of the file>"``; when the hash
    differs (or the graph is absent) the graph is replaced. Returns the triples loaded (0 when it
    was up to date). Replacing is a clear followed by a load: not one transaction.

    Raises
    ------
    OntologyError
        When the ontology file cannot be read.
    RdfParseError
        When it is malformed.
    StoreError, StoreUnavailableError
        When the store fails.
    """
    from ontology.loader import ontology_turtle

    text = ontology_turtle()
    version = Literal("sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest())
    graph = IRI(GRAPH_ONTOLOGY)
    if store.ask(_query_text("ontology_version.rq"), {"graph": graph, "version": version}):
        return 0
    # Parse before clearing, so a malformed ontology leaves the old one in place.
    parse_rdf(text, "turtle", source=str(ONTOLOGY_PATH))
    store.clear(graph=graph)
    added = store.load(text, format="turtle", graph=graph, source=str(ONTOLOGY_PATH))
    store.insert([Quad(graph, IRI(OWL.versionInfo), version, graph)])
    logger.info("loaded the ontology (%d triples) into %s", added, graph)
    return added
