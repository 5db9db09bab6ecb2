"""Rationale records: what a supervisor typed, and where, when and for which robot.

A record is read from JSON (one object) or JSON Lines (one object per line). Only ``text`` is
required; unknown keys are rejected so that a typo in a field name is not silently ignored.
"""

from __future__ import annotations

__all__ = [
    "MAX_TEXT_CHARS",
    "RECORD_FIELDS",
    "RationaleRecord",
    "RecordLine",
    "parse_record",
    "read_records",
    "records_from_text",
    "scan_records",
]

import datetime as dt
import hashlib
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, NonNegativeInt, ValidationError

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


def _stripped(value: Any) -> Any:
    # ids written as numbers in hand-made files; surrounding blanks are not part of a name
    if isinstance(value, int | float) and not isinstance(value, bool):
        return str(value)
    return value.strip() if isinstance(value, str) else value


def _as_time(value: Any) -> Any:
    if isinstance(value, str):
        try:
            moment = dt.datetime.fromisoformat(value.strip().replace("Z", "+00:00"))
        except ValueError as exc:
            raise ValueError(f"not an ISO 8601 time: {value!r}") from exc
        return moment if moment.tzinfo else moment.replace(tzinfo=dt.UTC)
    return value


_Name = Annotated[str, BeforeValidator(_stripped), Field(min_length=1)]
_Finite = Annotated[float, Field(allow_inf_nan=False)]


class RationaleRecord(BaseModel):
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

    model_config = ConfigDict(frozen=True, extra="forbid")

    text: Annotated[str, Field(max_length=MAX_TEXT_CHARS)] = ""
    id: _Name | None = None
    map: _Name | None = None
    map_iri: _Name | None = None
    site: _Name | None = None
    cell: tuple[NonNegativeInt, NonNegativeInt] | None = None
    radius_m: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = None
    zone: _Name | None = None
    pose: tuple[_Finite, _Finite] | None = None
    robot: _Name | None = None
    author: _Name | None = None
    time: Annotated[dt.datetime, BeforeValidator(_as_time)] | None = None
    v_robot: _Finite | None = None
    v_human: _Finite | None = None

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
        return self.model_copy(update=changes) if changes else self


def _err(message: str, field: str, line: int | None, source: str | None) -> RationaleInputError:
    if source is None:
        return RationaleInputError(message, source=field, line=line)
    err = RationaleInputError(f"field {field!r}: {message}", source=source, line=line)
    err.field = field  # type: ignore[attr-defined]
    return err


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
    if require_text:
        if "text" not in obj:
            raise _err("text is missing", "text", line, source)
        text = obj["text"]
        if not isinstance(text, str):
            raise _err("text must be a string", "text", line, source)
        if not text.strip():
            raise _err("text is empty", "text", line, source)
        if len(text) > MAX_TEXT_CHARS:
            raise _err(
                f"text has {len(text)} characters; the limit is {MAX_TEXT_CHARS}",
                "text",
                line,
                source,
            )
    try:
        return RationaleRecord.model_validate(obj)
    except ValidationError as exc:
        err = exc.errors()[0]
        field = ".".join(str(p) for p in err["loc"]) or "record"
        if err["type"] == "extra_forbidden":
            unknown = sorted(set(obj) - set(RECORD_FIELDS))
            message = f"unknown field(s) {unknown}; known: {list(RECORD_FIELDS)}"
            raise _err(message, unknown[0], line, source) from exc
        message = str(err["msg"]).removeprefix("Value error, ")
        raise _err(f"{field}: {message}", field.split(".")[0], line, source) from exc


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


@dataclass(frozen=True, slots=True)
class RecordLine:
    """One record of a file and where it is (``line`` is ``None`` for a whole-file JSON), or
    the error that line gave."""

    source: str
    line: int | None
    record: RationaleRecord | None = None
    error: RationaleInputError | None = None


def scan_records(path: str | Path) -> list[RecordLine]:
    """Every record of a ``.json`` / ``.jsonl`` file, each line parsed on its own, so that every
    bad line is reported (not only the first).

    Raises
    ------
    RationaleInputError
        When the file cannot be read or holds no record at all.
    """
    p = Path(path)
    if p.is_dir():
        raise RationaleInputError("is a directory, not a records file", source=str(p))
    try:
        content = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RationaleInputError(f"cannot read: {exc}", source=str(p)) from exc
    stripped = content.strip()
    if not stripped:
        raise RationaleInputError("no records", source=str(p))
    if stripped.startswith("[") or (
        stripped.startswith("{")
        and not all(ln.strip().startswith("{") for ln in content.splitlines() if ln.strip())
    ):
        try:
            return [RecordLine(str(p), None, r) for r in records_from_text(content, source=str(p))]
        except RationaleInputError as exc:
            return [RecordLine(str(p), exc.line, error=exc)]
    out: list[RecordLine] = []
    for number, raw in enumerate(content.splitlines(), start=1):
        if not raw.strip():
            continue
        try:
            obj = json.loads(raw)
            out.append(RecordLine(str(p), number, parse_record(obj, line=number, source=str(p))))
        except json.JSONDecodeError as exc:
            err = RationaleInputError(
                f"invalid JSON: {exc.msg}", source=str(p), line=number, column=exc.colno
            )
            out.append(RecordLine(str(p), number, error=err))
        except RationaleInputError as exc:
            out.append(RecordLine(str(p), number, error=exc))
    return out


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
