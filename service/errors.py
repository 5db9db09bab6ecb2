"""Mapping of domain errors to CLI exit codes and HTTP statuses: the only place that does it."""

from __future__ import annotations

__all__ = [
    "EXIT_ERROR",
    "EXIT_INPUT",
    "EXIT_NO_PLAN",
    "EXIT_OK",
    "EXIT_UNAVAILABLE",
    "exit_code",
    "http_status",
]

from kg.errors import (
    QueryMemoryError,
    QueryTimeoutError,
    ResultLimitError,
    StoreUnavailableError,
)
from ontology.errors import InputError, InteroError, ValidationError

EXIT_OK = 0
EXIT_ERROR = 1  # also: validation found violations
EXIT_INPUT = 2  # anything the user can fix: a malformed file, query, argument, URL; a query limit
EXIT_UNAVAILABLE = 3  # the store cannot be reached: endpoint down or refusing, directory locked
EXIT_NO_PLAN = 4  # no path / unsatisfiable precondition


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
