"""Errors of the knowledge store."""

from __future__ import annotations

__all__ = [
    "MapFormatError",
    "QuerySyntaxError",
    "RdfParseError",
    "StoreError",
    "StoreUnavailableError",
]

from ontology.errors import InputError, InteroError


class StoreError(InteroError):
    """A store operation failed."""


class StoreUnavailableError(StoreError):
    """The store cannot be reached or refuses to serve: names the URL or directory."""

    def __init__(self, message: str, *, location: str) -> None:
        self.location = location
        super().__init__(f"{location}: {message}")


class RdfParseError(StoreError, InputError):
    """RDF data could not be parsed; carries file, line and column where known."""


class QuerySyntaxError(StoreError, InputError):
    """A SPARQL query or update is malformed; carries the parser's message and position."""


class MapFormatError(InputError):
    """A grid-map file is malformed; carries file and line."""
