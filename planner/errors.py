"""Errors of planning."""

from __future__ import annotations

__all__ = [
    "MapfUnsolvedError",
    "NoPathError",
    "PlanInputError",
    "PlanningError",
    "UnsatisfiedPreconditionError",
]

from ontology.errors import InputError, InteroError


class PlanningError(InteroError):
    """No plan could be made within the limits given."""


class NoPathError(PlanningError):
    """The goal cannot be reached: ``reason`` says why (start/goal blocked, disconnected, fact)."""

    def __init__(
        self, message: str, *, reason: str = "disconnected", facts: list[str] | None = None
    ) -> None:
        self.reason = reason
        self.facts = facts or []
        super().__init__(message)


class UnsatisfiedPreconditionError(PlanningError):
    """A task-space precondition can never hold: names it (IRI) and the robots involved."""

    def __init__(
        self, message: str, *, precondition: str | None = None, robots: list[str] | None = None
    ) -> None:
        self.precondition = precondition
        self.robots = robots or []
        super().__init__(message)


class PlanInputError(PlanningError, InputError):
    """The planning problem itself is malformed (a start off the map or on a blocked cell,
    repeated robot ids, two robots on one cell): something the user fixes, not a problem
    without a solution."""


class MapfUnsolvedError(PlanningError):
    """No conflict-free plan within the limits; ``robots`` names the agents that could not be
    planned (in the last order tried) and ``blocking`` the agents whose reservations stopped them.
    """

    def __init__(
        self, message: str, *, robots: list[str] | None = None, blocking: list[str] | None = None
    ) -> None:
        self.robots = robots or []
        self.blocking = blocking or []
        super().__init__(message)
