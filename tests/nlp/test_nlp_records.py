"""Rationale records: parsing, validation, JSON Lines batches with a clear error per line."""

from __future__ import annotations

import datetime as dt
import json
from pathlib import Path

import pytest

from nlp.errors import RationaleInputError
from nlp.records import MAX_TEXT_CHARS, parse_record, read_records, records_from_text
from ontology.errors import InputError


def test_full_record_parses() -> None:
    rec = parse_record(
        {
            "id": "r1",
            "text": "mud",
            "map": "site.map",
            "cell": [3, 4],
            "radius_m": 1.5,
            "zone": "ramp",
            "pose": [1, 2.5],
            "robot": "amr1",
            "author": "Maria",
            "time": "2026-03-03T07:42:10Z",
            "v_robot": 0.8,
            "v_human": -0.5,
        }
    )
    assert rec.cell == (3, 4) and rec.pose == (1.0, 2.5) and rec.radius_m == 1.5
    assert rec.time == dt.datetime(2026, 3, 3, 7, 42, 10, tzinfo=dt.UTC)
    assert rec.record_id() == "r1"


def test_naive_time_is_utc_and_id_is_derived_from_content() -> None:
    a = parse_record({"text": "mud", "time": "2026-03-03T07:00:00"})
    b = parse_record({"text": "mud", "time": "2026-03-03T07:00:00"})
    c = parse_record({"text": "mud!", "time": "2026-03-03T07:00:00"})
    assert a.time is not None and a.time.tzinfo is dt.UTC
    assert a.record_id() == b.record_id() != c.record_id()
    assert a.record_id().startswith("h-")


@pytest.mark.parametrize(
    ("obj", "field"),
    [
        ({"text": ""}, "text"),
        ({"text": "   \n "}, "text"),
        ({"text": "x" * (MAX_TEXT_CHARS + 1)}, "text"),
        ({"text": 3}, "text"),
        ({}, "text"),
        ({"text": "mud", "cell": [1]}, "cell"),
        ({"text": "mud", "cell": [1, -2]}, "cell"),
        ({"text": "mud", "cell": [1.5, 2]}, "cell"),
        ({"text": "mud", "pose": ["a", 2]}, "pose"),
        ({"text": "mud", "radius_m": -1}, "radius_m"),
        ({"text": "mud", "time": "yesterday"}, "time"),
        ({"text": "mud", "v_human": "fast"}, "v_human"),
        ({"text": "mud", "colour": "red"}, "colour"),
    ],
)
def test_bad_fields_are_named(obj: dict[str, object], field: str) -> None:
    with pytest.raises(RationaleInputError) as info:
        parse_record(obj)
    assert isinstance(info.value, InputError)
    assert field in str(info.value)


def test_text_at_the_limit_is_accepted() -> None:
    assert len(parse_record({"text": "m" * MAX_TEXT_CHARS}).text) == MAX_TEXT_CHARS


def test_over_long_text_error_names_limit() -> None:
    with pytest.raises(RationaleInputError, match=str(MAX_TEXT_CHARS)):
        parse_record({"text": "x" * (MAX_TEXT_CHARS + 5)})


def test_jsonl_batch_with_bad_line_names_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "batch.jsonl"
    path.write_text('{"text": "mud"}\n\n{"text": "gravel"}\n{"text": "ice",\n', encoding="utf-8")
    with pytest.raises(RationaleInputError) as info:
        list(read_records(path))
    assert info.value.line == 4
    assert str(path) in str(info.value)


def test_jsonl_batch_with_bad_field_names_line(tmp_path: Path) -> None:
    path = tmp_path / "batch.jsonl"
    path.write_text('{"text": "mud"}\n{"text": ""}\n', encoding="utf-8")
    with pytest.raises(RationaleInputError) as info:
        list(read_records(path))
    assert info.value.line == 2
    assert "'text'" in str(info.value)


def test_single_object_list_and_pretty_json() -> None:
    assert [r.text for r in records_from_text('{"text": "a"}')] == ["a"]
    assert [r.text for r in records_from_text('[{"text": "a"}, {"text": "b"}]')] == ["a", "b"]
    pretty = json.dumps({"text": "a", "robot": "v1"}, indent=2)
    assert [r.robot for r in records_from_text(pretty)] == ["v1"]


def test_empty_batch_is_an_error() -> None:
    with pytest.raises(RationaleInputError, match="no records"):
        list(records_from_text("\n\n"))
