"""Pydantic models of the JSON that crosses intero's boundary: files users write (robots, human
inputs), requests and responses of the use cases shared by the CLI and the HTTP API.

The plan document is :class:`planner.plan.Plan` (next to the domain type it is);
:func:`load_model` reads any of them from a file with errors that name file, line and field.
"""

from __future__ import annotations

__all__ = ["load_model", "parse_model"]

import json
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from ontology.errors import InputError

M = TypeVar("M", bound=BaseModel)


def parse_model(model: type[M], data: Any, *, source: str | None = None) -> M:
    """Validate parsed JSON ``data`` as ``model``.

    Raises
    ------
    InputError
        Naming the first bad field's path (``robots[1].goal: ...``) and ``source``.
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise InputError.from_validation(exc, source) from exc


def load_model(model: type[M], path: str | Path) -> M:
    """Read a JSON file as ``model``.

    Raises
    ------
    InputError
        When the file cannot be read, is not JSON (line and column given) or does not fit the
        model (field path given).
    """
    p = Path(path)
    if p.is_dir():
        raise InputError("is a directory, not a JSON file", source=str(p))
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise InputError("no such file", source=str(p)) from exc
    except OSError as exc:
        raise InputError(f"cannot read it ({exc.strerror})", source=str(p)) from exc
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text ({exc.reason})", source=str(p)) from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"not valid JSON: {exc.msg}", source=str(p), line=exc.lineno, column=exc.colno
        ) from exc
    return parse_model(model, data, source=str(p))
