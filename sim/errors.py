"""Errors of the digital twin."""

from __future__ import annotations

__all__ = ["SimulationError"]

from ontology.errors import InteroError


class SimulationError(InteroError):
    """The simulation could not be set up or run."""
