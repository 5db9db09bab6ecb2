"""intero's knowledge store: one protocol, an embedded Oxigraph and any SPARQL 1.1 endpoint."""

from __future__ import annotations

from pathlib import Path

from kg._oxigraph import OxigraphStore
from kg.errors import (
    MapFormatError,
    QuerySyntaxError,
    RdfParseError,
    StoreError,
    StoreUnavailableError,
)
from kg.store import RDF_FORMATS, RdfFormat, SelectResult, Store, guess_format
from kg.terms import IRI, BNode, Literal, Quad, Term, Triple, literal, n3

__all__ = [
    "IRI",
    "RDF_FORMATS",
    "BNode",
    "Literal",
    "MapFormatError",
    "OxigraphStore",
    "Quad",
    "QuerySyntaxError",
    "RdfFormat",
    "RdfParseError",
    "SelectResult",
    "Store",
    "StoreError",
    "StoreUnavailableError",
    "Term",
    "Triple",
    "guess_format",
    "literal",
    "n3",
    "open_store",
]


def open_store(
    *,
    store_dir: str | Path | None = None,
    endpoint: str | None = None,
    update_endpoint: str | None = None,
    user: str | None = None,
    password: str | None = None,
    auth: str = "basic",
    timeout: float = 30.0,
) -> Store:
    """Open the store a caller asked for: an endpoint when ``endpoint`` is given, else Oxigraph.

    ``store_dir=None`` and no endpoint gives an in-memory Oxigraph store.

    Raises
    ------
    StoreUnavailableError
        When the directory is locked or unreadable (the endpoint is only contacted on first use).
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
    return OxigraphStore(store_dir)
