"""Where the ontology files are, and reading them."""

from __future__ import annotations

__all__ = ["ONTOLOGY_PATH", "SHAPES_PATH", "ontology_turtle", "shapes_turtle"]

from functools import cache
from pathlib import Path

from ontology.errors import OntologyError

_HERE = Path(__file__).resolve().parent
ONTOLOGY_PATH = _HERE / "intero.ttl"
SHAPES_PATH = _HERE / "shapes.ttl"


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise OntologyError(f"cannot read {path}: {exc.strerror}") from exc


@cache
def ontology_turtle() -> str:
    """The text of ``ontology/intero.ttl``.

    Raises
    ------
    OntologyError
        When the file cannot be read.
    """
    return _read(ONTOLOGY_PATH)


@cache
def shapes_turtle() -> str:
    """The text of ``ontology/shapes.ttl``.

    Raises
    ------
    OntologyError
        When the file cannot be read.
    """
    return _read(SHAPES_PATH)
