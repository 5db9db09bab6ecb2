"""Rationale records: what a supervisor typed, and where, when and for which robot.

A record is read from JSON (one object) or JSON Lines (one object per line). Only ``text`` is
required; unknown keys are rejected so that a typo in a field name is not silently ignored.
"""

from __future__ import annotations

__all__ = [
    "MAX_TEXT_CHARS",
    "RECORD_FIELDS",
    "RationaleRecord",
    "parse_record",
    "read_records",
    "records_from_text",
]

import datetime as dt
import hashlib
import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from nlp.errors import RationaleInputError

MAX_TEXT_CHARS = 10_000
"""Longest rationale text accepted (characters); longer text is refused, not truncated."""

RECORD_FIELDS = (
    "id",
    "text",
    "map",
    "map_iri",
    "site",
    "cell",
    "radius_m",
    "zone",
    "pose",
    "robot",
    "author",
    "time",
    "v_robot",
    "v_human",
)


@dataclass(frozen=True, slots=True)
class RationaleRecord:
    """One supervisor intervention with its rationale text.

    Parameters
    ----------
    text
        The rationale as typed (1 to :data:`MAX_TEXT_CHARS` characters, not only whitespace).
    id
        Stable identifier; re-ingesting a record with the same id replaces it. When absent, an id
        is derived from the content (:meth:`record_id`).
    map
        A grid-map file path or a map IRI the cell refers to.
    cell, radius_m, zone, pose
        Where: a ``(row, col)`` cell (with an optional radius in metres), a zone IRI or name, or a
        metric REP-103 pose ``(x, y)``.
    robot, author, time
        Robot id, author name and the moment of the intervention (timezone-aware).
    v_robot, v_human
        The robot's own velocity command and the human's increment (m/s).
    """

    text: str
    id: str | None = None
    map: str | None = None
    map_iri: str | None = None
    site: str | None = None
    cell: tuple[int, int] | None = None
    radius_m: float | None = None
    zone: str | None = None
    pose: tuple[float, float] | None = None
    robot: str | None = None
    author: str | None = None
    time: dt.datetime | None = None
    v_robot: float | None = None
    v_human: float | None = None

    def record_id(self) -> str:
        """``id``, or a content hash of the record when it has none (stable across runs)."""
        if self.id:
            return self.id
        payload = json.dumps(
            [
                self.text,
                self.map,
                self.map_iri,
                self.site,
                self.cell,
                self.radius_m,
                self.zone,
                self.pose,
                self.robot,
                self.author,
                self.time.isoformat() if self.time else None,
                self.v_robot,
                self.v_human,
            ],
            ensure_ascii=False,
        )
        return "h-" + hashlib.sha256(payload.encode("utf-8")).hexdigest()[:24]

    def with_defaults(self, defaults: Mapping[str, Any]) -> RationaleRecord:
        """This record with unset fields taken from ``defaults`` (already-parsed values)."""
        changes = {k: v for k, v in defaults.items() if v is not None and getattr(self, k) is None}
        return replace(self, **changes) if changes else self


def _err(message: str, field: str, line: int | None, source: str | None) -> RationaleInputError:
    if source is None:
        return RationaleInputError(message, source=field, line=line)
    err = RationaleInputError(f"field {field!r}: {message}", source=source, line=line)
    err.field = field  # type: ignore[attr-defined]
    return err


def _text(value: Any, line: int | None, source: str | None) -> str:
    if not isinstance(value, str):
        raise _err("text must be a string", "text", line, source)
    if not value.strip():
        raise _err("text is empty", "text", line, source)
    if len(value) > MAX_TEXT_CHARS:
        raise _err(
            f"text has {len(value)} characters; the limit is {MAX_TEXT_CHARS}", "text", line, source
        )
    return value


def _opt_str(obj: Mapping[str, Any], key: str, line: int | None, source: str | None) -> str | None:
    value = obj.get(key)
    if value is None:
        return None
    if isinstance(value, (int, float)) and not isinstance(value, bool) and key in ("id", "robot"):
        return str(value)
    if not isinstance(value, str) or not value.strip():
        raise _err(f"{key} must be a non-empty string", key, line, source)
    return value.strip()


def _number(obj: Mapping[str, Any], key: str, line: int | None, source: str | None) -> float | None:
    value = obj.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _err(f"{key} must be a finite number", key, line, source)
    return float(value)


def _pair(
    obj: Mapping[str, Any], key: str, line: int | None, source: str | None, *, integer: bool
) -> Any:
    value = obj.get(key)
    if value is None:
        return None
    kind = "integers" if integer else "numbers"
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise _err(f"{key} must be a list of two {kind}", key, line, source)
    out = []
    for v in value:
        ok = isinstance(v, int) if integer else isinstance(v, (int, float))
        if isinstance(v, bool) or not ok or (not integer and not math.isfinite(v)):
            raise _err(f"{key} must be a list of two {kind}", key, line, source)
        out.append(int(v) if integer else float(v))
    if integer and min(out) < 0:
        raise _err(f"{key} must not be negative", key, line, source)
    return tuple(out)


def parse_time(value: str, *, field: str = "time", line: int | None = None) -> dt.datetime:
    """An ISO 8601 timestamp; a naive one is taken as UTC.

    Raises
    ------
    RationaleInputError
        When ``value`` is not ISO 8601.
    """
    try:
        moment = dt.datetime.fromisoformat(value.strip().replace("Z", "+00:00"))
    except ValueError as exc:
        raise _err(f"not an ISO 8601 time: {value!r}", field, line, None) from exc
    return moment if moment.tzinfo else moment.replace(tzinfo=dt.UTC)


def parse_record(
    obj: Any, *, line: int | None = None, source: str | None = None, require_text: bool = True
) -> RationaleRecord:
    """Validate one JSON object as a :class:`RationaleRecord`.

    Raises
    ------
    RationaleInputError
        Naming the field (and ``source``/``line`` when given) that is missing or malformed.
    """
    if not isinstance(obj, Mapping):
        raise _err("a record must be a JSON object", "record", line, source)
    unknown = sorted(set(obj) - set(RECORD_FIELDS))
    if unknown:
        raise _err(
            f"unknown field(s) {unknown}; known: {list(RECORD_FIELDS)}", unknown[0], line, source
        )
    if "text" not in obj and require_text:
        raise _err("text is missing", "text", line, source)
    radius = _number(obj, "radius_m", line, source)
    if radius is not None and radius < 0:
        raise _err("radius_m must not be negative", "radius_m", line, source)
    time_text = _opt_str(obj, "time", line, source)
    moment = None
    if time_text is not None:
        try:
            moment = parse_time(time_text, line=line)
        except RationaleInputError as exc:
            raise _err(f"not an ISO 8601 time: {time_text!r}", "time", line, source) from exc
    return RationaleRecord(
        text=_text(obj["text"], line, source) if "text" in obj else "",
        id=_opt_str(obj, "id", line, source),
        map=_opt_str(obj, "map", line, source),
        map_iri=_opt_str(obj, "map_iri", line, source),
        site=_opt_str(obj, "site", line, source),
        cell=_pair(obj, "cell", line, source, integer=True),
        radius_m=radius,
        zone=_opt_str(obj, "zone", line, source),
        pose=_pair(obj, "pose", line, source, integer=False),
        robot=_opt_str(obj, "robot", line, source),
        author=_opt_str(obj, "author", line, source),
        time=moment,
        v_robot=_number(obj, "v_robot", line, source),
        v_human=_number(obj, "v_human", line, source),
    )


def records_from_text(content: str, *, source: str = "<input>") -> Iterator[RationaleRecord]:
    """Records from JSON (one object or a list) or JSON Lines; blank lines are skipped.

    Raises
    ------
    RationaleInputError
        On the first malformed line, naming ``source`` and the 1-based line number.
    """
    stripped = content.strip()
    if not stripped:
        raise RationaleInputError("no records", source=source)
    if stripped.startswith("["):
        try:
            items = json.loads(stripped)
        except json.JSONDecodeError as exc:
            raise RationaleInputError(
                f"invalid JSON: {exc.msg}", source=source, line=exc.lineno, column=exc.colno
            ) from exc
        for i, item in enumerate(items, start=1):
            yield parse_record(item, source=f"{source}[{i}]")
        return
    lines = content.splitlines()
    if stripped.startswith("{") and len([ln for ln in lines if ln.strip()]) > 1:
        # A pretty-printed single object spans several lines: try it whole first.
        try:
            whole = json.loads(stripped)
        except json.JSONDecodeError:
            whole = None
        if isinstance(whole, dict):
            yield parse_record(whole, source=source)
            return
    for number, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        try:
            obj = json.loads(raw)
        except json.JSONDecodeError as exc:
            raise RationaleInputError(
                f"invalid JSON: {exc.msg}", source=source, line=number, column=exc.colno
            ) from exc
        yield parse_record(obj, line=number, source=source)


def read_records(path: str | Path) -> Iterator[RationaleRecord]:
    """Records from a ``.json`` or ``.jsonl`` file.

    Raises
    ------
    RationaleInputError
        When the file cannot be read or a line is malformed (names the file and line).
    """
    p = Path(path)
    try:
        content = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RationaleInputError(f"cannot read: {exc}", source=str(p)) from exc
    yield from records_from_text(content, source=str(p))
