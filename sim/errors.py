"""Errors of the digital twin."""

from __future__ import annotations

__all__ = ["OutOfReachError", "SimulationError"]

from ontology.errors import InputError, InteroError


class SimulationError(InteroError):
    """The simulation could not be set up or run."""


class OutOfReachError(SimulationError, InputError):
    """A hand-over the arm cannot do where the plan has it: a robot's deck out of the arm's reach
    (:mod:`kg.reach`), or no place on it for the material within reach. The plan was made for
    another arm position or reach, or without the store's: the user plans again or fixes the
    site data."""
