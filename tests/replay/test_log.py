"""Velocity logs: JSONL and CSV read back what was written; bad input names file, line, field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ontology.errors import InputError
from replay.log import LOG_FIELDS, read_log, read_logs, split_trials, write_log
from tests.replay.conftest import make_trial


@pytest.mark.parametrize("suffix", [".jsonl", ".csv"])
def test_round_trip(tmp_path: Path, suffix: str) -> None:
    trials = [make_trial([("paved", 5), ("mud", 7)], trial=f"t{i}", seed=i) for i in range(2)]
    path = write_log(tmp_path / f"log{suffix}", trials)
    back = {t.id: t for t in read_log(path)}
    assert set(back) == {"t0", "t1"}
    for t in trials:
        b = back[t.id]
        assert b.context == t.context
        np.testing.assert_allclose(b.v, t.v)
        np.testing.assert_allclose(b.t, t.t)
    assert back["t0"].context_durations() == [
        ("paved", pytest.approx(0.5)),
        ("mud", pytest.approx(0.7)),
    ]


def _sample(**changes: object) -> dict[str, object]:
    base: dict[str, object] = {
        "trial": "a",
        "t": 0.0,
        "v": 0.5,
        "w": 0.0,
        "v_robot": 1.0,
        "v_human": -0.5,
        "x": 0.0,
        "y": 0.0,
        "yaw": 0.0,
        "context": "Mud ",
        "robot": "extra fields are fine",
    }
    base.update(changes)
    return base


def _jsonl(path: Path, rows: list[dict[str, object]]) -> Path:
    path.write_text("".join(json.dumps(r) + "\n" for r in rows), encoding="utf-8")
    return path


def test_labels_are_normalised_and_extras_ignored(tmp_path: Path) -> None:
    (trial,) = read_log(_jsonl(tmp_path / "a.jsonl", [_sample(), _sample(t=0.1, trial="a")]))
    assert trial.context == ("mud", "mud")


@pytest.mark.parametrize(
    ("row", "field"),
    [
        (_sample(v="fast"), "'v'"),
        (_sample(t=-1.0), "'t'"),
        (_sample(context=""), "'context'"),
        ({k: v for k, v in _sample().items() if k != "yaw"}, "'yaw'"),
    ],
)
def test_bad_jsonl_field_names_file_line_and_field(
    tmp_path: Path, row: dict[str, object], field: str
) -> None:
    path = _jsonl(tmp_path / "bad.jsonl", [_sample(), row])
    with pytest.raises(InputError) as info:
        read_log(path)
    assert info.value.source == str(path)
    assert info.value.line == 2
    assert field in info.value.message
    assert f"{path}:2" in str(info.value)


def test_bad_json_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.jsonl"
    path.write_text(json.dumps(_sample()) + "\n\n{not json\n", encoding="utf-8")
    with pytest.raises(InputError) as info:
        read_log(path)
    assert (info.value.line, info.value.column) == (3, 2)


def test_non_finite_number_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "nan.jsonl"
    path.write_text(
        '{"trial": "a", "t": 0, "v": NaN, "w": 0, "v_robot": 0, "v_human": 0, '
        '"x": 0, "y": 0, "yaw": 0, "context": "mud"}\n',
        encoding="utf-8",
    )
    with pytest.raises(InputError, match="'v'"):
        read_log(path)


def test_repeated_time_in_a_trial(tmp_path: Path) -> None:
    path = _jsonl(tmp_path / "dup.jsonl", [_sample(), _sample()])
    with pytest.raises(InputError, match="line 1") as info:
        read_log(path)
    assert info.value.line == 2


def test_csv_missing_column_and_bad_cell(tmp_path: Path) -> None:
    missing = tmp_path / "missing.csv"
    missing.write_text("trial,t,v\na,0,1\n", encoding="utf-8")
    with pytest.raises(InputError, match="lacks column") as info:
        read_log(missing)
    assert info.value.line == 1
    bad = tmp_path / "bad.csv"
    header = ",".join(LOG_FIELDS)
    bad.write_text(
        f"{header}\na,0,0.5,0,1,0,0,0,0,mud\na,0.1,oops,0,1,0,0,0,0,mud\n", encoding="utf-8"
    )
    with pytest.raises(InputError, match="'v'") as info:
        read_log(bad)
    assert (info.value.source, info.value.line) == (str(bad), 3)


def test_empty_log_and_trial_in_two_files(tmp_path: Path) -> None:
    empty = tmp_path / "empty.jsonl"
    empty.write_text("\n", encoding="utf-8")
    with pytest.raises(InputError, match="no samples"):
        read_log(empty)
    a = write_log(tmp_path / "a.jsonl", [make_trial([("mud", 3)], trial="x")])
    b = write_log(tmp_path / "b.csv", [make_trial([("mud", 3)], trial="x")])
    with pytest.raises(InputError, match="another log"):
        read_logs([a, b])


def test_split_by_trial_is_seeded_and_disjoint() -> None:
    trials = [make_trial([("mud", 3)], trial=f"t{i}") for i in range(10)]
    s1 = split_trials(trials, val=0.2, test=0.2, seed=3)
    s2 = split_trials(trials, val=0.2, test=0.2, seed=3)
    ids = [[t.id for t in part] for part in (s1.train, s1.val, s1.test)]
    assert ids == [[t.id for t in part] for part in (s2.train, s2.val, s2.test)]
    assert [len(p) for p in ids] == [6, 2, 2]
    assert len({i for p in ids for i in p}) == 10
    other = split_trials(trials, val=0.2, test=0.2, seed=4)
    assert [t.id for t in other.test] != ids[2]
    one = split_trials(trials[:1], val=0.2, test=0.2)
    assert (len(one.train), len(one.val), len(one.test)) == (1, 0, 0)
    with pytest.raises(InputError):
        split_trials(trials, val=0.6, test=0.5)
