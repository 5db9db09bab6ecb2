"""Errors of the knowledge store."""

from __future__ import annotations

__all__ = [
    "MapFormatError",
    "QueryLimitError",
    "QueryMemoryError",
    "QuerySyntaxError",
    "QueryTimeoutError",
    "RdfParseError",
    "ResultFormatError",
    "ResultLimitError",
    "StoreError",
    "StoreLocationError",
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


class QueryLimitError(StoreError, InputError):
    """A query hit one of its :class:`kg.store.QueryLimits`; the user can narrow it or raise it."""


class QueryTimeoutError(QueryLimitError):
    """A query ran longer than its time limit and was stopped; ``limit_s`` is that limit."""

    def __init__(self, message: str, *, limit_s: float) -> None:
        self.limit_s = limit_s
        super().__init__(message)


class ResultLimitError(QueryLimitError):
    """An answer has more rows than its row limit; ``max_rows`` rows were written, no more."""

    def __init__(self, message: str, *, max_rows: int) -> None:
        self.max_rows = max_rows
        super().__init__(message)


class QueryMemoryError(QueryLimitError):
    """A query needed more memory than a query may take (``limit_bytes``) and was stopped."""

    def __init__(self, message: str, *, limit_bytes: int) -> None:
        self.limit_bytes = limit_bytes
        super().__init__(message)


class ResultFormatError(StoreError, InputError):
    """The answer cannot be written in the format asked for (a SELECT answer as Turtle, ...)."""


class StoreLocationError(StoreError, InputError):
    """The store location cannot hold a store: empty, a file, or a folder of other files."""
