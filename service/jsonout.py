"""JSON for people: indented objects, but lists of plain values (cells, times, spans) on one line.

``json.dumps(indent=2)`` puts every number of a path on its own line, so a 100-cell path takes 400
lines; this keeps ``[[70, 10], [71, 11], ...]`` readable while staying valid JSON.
"""

from __future__ import annotations

__all__ = ["dumps"]

import json
from typing import Any


def _scalar(value: Any) -> bool:
    return value is None or isinstance(value, (str, int, float, bool))


def _flat(value: Any) -> bool:
    """A list of scalars, or a list of such lists (a path of cells)."""
    return isinstance(value, list) and all(
        _scalar(v) or (isinstance(v, list) and all(_scalar(x) for x in v)) for v in value
    )


def dumps(doc: Any, *, indent: int = 2) -> str:
    """``doc`` as indented JSON with flat lists inline.

    Raises
    ------
    ValueError
        For NaN or infinity (not JSON).
    """

    def render(value: Any, level: int) -> str:
        pad, inner = " " * (indent * level), " " * (indent * (level + 1))
        if isinstance(value, dict) and value:
            items = [
                f"{inner}{json.dumps(str(k), ensure_ascii=False)}: {render(v, level + 1)}"
                for k, v in value.items()
            ]
            return "{\n" + ",\n".join(items) + "\n" + pad + "}"
        if isinstance(value, list) and value and not _flat(value):
            items = [f"{inner}{render(v, level + 1)}" for v in value]
            return "[\n" + ",\n".join(items) + "\n" + pad + "]"
        return json.dumps(value, ensure_ascii=False, allow_nan=False)

    return render(doc, 0)
