"""intero's vocabulary: the OWL ontology, its SHACL shapes and the IRIs of both."""

from __future__ import annotations

from ontology.errors import InputError, InteroError, OntologyError, ValidationError, Violation
from ontology.loader import ONTOLOGY_PATH, SHAPES_PATH, ontology_turtle, shapes_turtle
from ontology.namespaces import INTERO, PREFIXES, sparql_prefixes

__all__ = [
    "INTERO",
    "ONTOLOGY_PATH",
    "PREFIXES",
    "SHAPES_PATH",
    "InputError",
    "InteroError",
    "OntologyError",
    "ValidationError",
    "Violation",
    "ontology_turtle",
    "shapes_turtle",
    "sparql_prefixes",
]
