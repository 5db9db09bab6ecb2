"""Errors of velocity replay."""

from __future__ import annotations

__all__ = ["ReplayError"]

from ontology.errors import InteroError


class ReplayError(InteroError):
    """Velocity replay could not train, encode or retrieve."""
