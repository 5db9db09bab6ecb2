"""Mapping of domain errors to CLI exit codes and HTTP statuses: the only place that does it."""

from __future__ import annotations

__all__ = [
    "EXIT_ERROR",
    "EXIT_INPUT",
    "EXIT_NO_PLAN",
    "EXIT_OK",
    "EXIT_UNAVAILABLE",
    "FetchRefusedError",
    "NotAcceptableError",
    "NotAuthenticatedError",
    "PayloadTooLargeError",
    "ProtocolError",
    "UnsupportedMediaTypeError",
    "WriteForbiddenError",
    "error_body",
    "exit_code",
    "http_status",
]

from typing import Any

from kg.errors import (
    QueryMemoryError,
    QueryTimeoutError,
    ResultFormatError,
    ResultLimitError,
    StoreUnavailableError,
)
from ontology.errors import InputError, InteroError, ValidationError

EXIT_OK = 0
EXIT_ERROR = 1  # also: validation found violations
EXIT_INPUT = 2  # anything the user can fix: a malformed file, query, argument, URL; a query limit
EXIT_UNAVAILABLE = 3  # the store cannot be reached: endpoint down or refusing, directory locked
EXIT_NO_PLAN = 4  # no path / unsatisfiable precondition


# -- errors of the HTTP service (raised by service.api, mapped below) ------------------------------


class ProtocolError(InputError):
    """A request the SPARQL 1.1 Protocol (or a route) does not allow: a repeated or missing
    parameter, a dataset given twice, an update by GET."""


class UnsupportedMediaTypeError(InputError):
    """The body's media type or character encoding is not one the route reads."""


class NotAcceptableError(InputError):
    """None of the media types the client accepts can hold the result."""


class PayloadTooLargeError(InputError):
    """The request body is larger than ``INTERO_MAX_BODY_BYTES``."""


class FetchRefusedError(InputError):
    """SPARQL ``LOAD`` or ``SERVICE`` names a host the service may not fetch from."""


class NotAuthenticatedError(InteroError):
    """A write without ``Authorization: Bearer TOKEN``."""


class WriteForbiddenError(InteroError):
    """A write with a wrong token, or while the service has no token configured."""


def _planning_error_types() -> tuple[type[BaseException], ...]:
    try:
        from planner.errors import PlanningError
    except ImportError:  # planner not built yet
        return ()
    return (PlanningError,)


def exit_code(exc: InteroError) -> int:
    """The exit code for a domain error."""
    if isinstance(exc, StoreUnavailableError):
        return EXIT_UNAVAILABLE
    if isinstance(exc, InputError):
        return EXIT_INPUT
    if isinstance(exc, _planning_error_types()):
        return EXIT_NO_PLAN
    if isinstance(exc, ValidationError):
        return EXIT_ERROR
    return EXIT_ERROR


def http_status(exc: InteroError) -> int:
    """The HTTP status for a domain error."""
    for kind, status in _HTTP_STATUSES:
        if isinstance(exc, kind):
            return status
    if isinstance(exc, StoreUnavailableError):
        return 503
    if isinstance(exc, ResultLimitError | QueryMemoryError):
        return 413  # the answer (or its evaluation) is larger than allowed: narrow the query
    if isinstance(exc, QueryTimeoutError):
        return 422  # not 408: clients retry 408 on their own, and the query would run again
    if isinstance(exc, InputError):
        return 400
    if isinstance(exc, ValidationError):
        return 422
    if isinstance(exc, _planning_error_types()):
        return 422
    return 500


# Checked in order, before the general cases of http_status: the first matching class wins.
_HTTP_STATUSES: tuple[tuple[type[InteroError], int], ...] = (
    (ResultFormatError, 406),
    (NotAuthenticatedError, 401),
    (WriteForbiddenError, 403),
    (FetchRefusedError, 403),
    (NotAcceptableError, 406),
    (PayloadTooLargeError, 413),
    (UnsupportedMediaTypeError, 415),
    (ProtocolError, 400),
)


def error_body(exc: InteroError) -> dict[str, Any]:
    """The JSON body of an error response: what went wrong and where (field, line, column)."""
    body: dict[str, Any] = {"error": type(exc).__name__, "message": str(exc)}
    if isinstance(exc, InputError):
        body["message"] = exc.message
        for key in ("source", "line", "column"):
            value = getattr(exc, key)
            if value is not None:
                body[key] = value
    if isinstance(exc, QueryTimeoutError):
        body["limit_s"] = exc.limit_s
        body["hint"] = "narrow the query, or raise INTERO_QUERY_TIMEOUT"
    if isinstance(exc, ResultLimitError):
        body["max_rows"] = exc.max_rows
        body["hint"] = "add LIMIT (and OFFSET to page), or raise INTERO_MAX_ROWS"
    if isinstance(exc, ValidationError):
        body["violations"] = [
            {
                "focus_node": v.focus_node,
                "path": v.path,
                "message": v.message,
                "severity": v.severity,
                "source": v.source,
            }
            for v in exc.violations[:100]
        ]
    return body
