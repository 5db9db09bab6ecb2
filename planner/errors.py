"""Errors of planning."""

from __future__ import annotations

__all__ = ["NoPathError", "PlanningError", "UnsatisfiedPreconditionError"]

from ontology.errors import InteroError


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
