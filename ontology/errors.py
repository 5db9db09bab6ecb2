"""The root of intero's error tree.

Every error intero raises derives from :class:`InteroError`. Packages add their own branches
(``kg.errors``, ``planner.errors``, ...); only ``service`` maps them to exit codes and HTTP
statuses.
"""

from __future__ import annotations

__all__ = ["InputError", "InteroError", "OntologyError", "ValidationError", "Violation"]

from dataclasses import dataclass
from typing import Any


class InteroError(Exception):
    """Base class of every error intero raises on purpose."""


class InputError(InteroError):
    """Bad input from a user: a file, a field or a query that cannot be used as given.

    Parameters
    ----------
    message
        What is wrong, in words a user understands.
    source
        The file name, field name or ``"<query>"`` the problem is in.
    line, column
        1-based position in ``source`` when known.
    """

    def __init__(
        self,
        message: str,
        *,
        source: str | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.message = message
        self.source = source
        self.line = line
        self.column = column
        super().__init__(self.__str__())

    @classmethod
    def from_validation(cls, exc: Any, source: str | None = None) -> InputError:
        """The first error of a ``pydantic.ValidationError`` as an :class:`InputError` naming its
        field path (``robots[1].goal: ...``) in ``source`` (a file name, when known)."""
        errors = exc.errors()
        err = errors[0]
        path = ""
        for part in err["loc"]:
            path += f"[{part}]" if isinstance(part, int) else (f".{part}" if path else str(part))
        message = str(err["msg"]).removeprefix("Value error, ")
        if err.get("type") == "missing":
            message = "missing"
        elif "input" in err and err["type"] not in ("value_error", "assertion_error"):
            message += f", got {err['input']!r}"
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        where = f"{source}: {path}" if source and path else (source or path or None)
        return cls(f"{message}{more}", source=where)

    def location(self) -> str:
        """``file:line:column`` as far as known, or an empty string."""
        parts = [p for p in (self.source, self.line, self.column) if p is not None]
        return ":".join(str(p) for p in parts)

    def __str__(self) -> str:
        where = self.location()
        return f"{where}: {self.message}" if where else self.message


class OntologyError(InteroError):
    """The ontology or shapes files cannot be read or are inconsistent."""


@dataclass(frozen=True, slots=True)
class Violation:
    """One SHACL validation result."""

    focus_node: str
    path: str | None
    message: str
    severity: str = "Violation"
    value: str | None = None
    shape: str | None = None
    source: str | None = None


class ValidationError(InteroError):
    """Data does not conform to ``ontology/shapes.ttl``; ``violations`` lists why."""

    def __init__(self, violations: list[Violation], *, source: str | None = None) -> None:
        self.violations = violations
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{len(violations)} SHACL violation(s)")
