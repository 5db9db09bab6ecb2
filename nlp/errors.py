"""Errors of rationale extraction."""

from __future__ import annotations

__all__ = ["ExtractionError", "ModelUnavailableError", "RationaleInputError"]

from ontology.errors import InputError, InteroError


class ExtractionError(InteroError):
    """Rationale text could not be turned into facts."""


class RationaleInputError(ExtractionError, InputError):
    """A rationale record is unusable (empty text, too long, bad field): names the field."""


class ModelUnavailableError(ExtractionError):
    """No configured language model is installed; says which were tried and how to install one."""
