"""``intero replay train|profile|eval`` end to end on a disk store, and their bad-input errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from replay.log import Trial, write_log
from replay.replay import ProfileDocument
from replay.rosbag import read_twist_bag
from service.cli import main


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_train_profile_eval(
    tmp_path: Path, demo: Trial, capsys: pytest.CaptureFixture[str]
) -> None:
    log = write_log(tmp_path / "train.jsonl", [demo])
    test_log = write_log(tmp_path / "test.csv", [demo])
    store = ["--store", str(tmp_path / "store")]
    model = tmp_path / "m.pt"
    code, out, err = run(
        capsys,
        *store,
        "replay",
        "train",
        "--log",
        str(log),
        "--out",
        str(model),
        "--epochs",
        "8",
        "--seed",
        "1",
        "--stride",
        "4",
        "--tsne",
        str(tmp_path / "tsne.png"),
    )
    assert code == 0, err
    doc = json.loads(out)
    assert doc["trials"]["train"] == ["demo-0"] and doc["windows"] > 50
    assert set(doc["contexts"]) == {"paved", "gravel", "mud", "ramp", "handover"}
    assert model.exists() and Path(doc["vectors"]).exists() and (tmp_path / "tsne.png").exists()

    profile = tmp_path / "p.json"
    code, out, err = run(
        capsys,
        *store,
        "replay",
        "profile",
        "--model",
        str(model),
        "--contexts",
        "paved,Mud,gravel",
        "--duration",
        "3",
        "--out",
        str(profile),
        "--bag",
        str(tmp_path / "bag"),
        "--plot",
        str(tmp_path / "p.png"),
    )
    assert code == 0, err
    summary = json.loads(out)
    assert summary["samples"] == 90 and summary["unknown_contexts"] == []
    prof = ProfileDocument.model_validate_json(profile.read_text(encoding="utf-8"))
    assert prof.context[30] == "mud" and max(prof.v[30:60]) <= 0.3 + 1e-9
    assert prof.v[0] == 0.0 and prof.v[-1] == 0.0
    stamps, linear, _ = read_twist_bag(tmp_path / "bag")
    np.testing.assert_allclose(linear, prof.v, atol=1e-4)
    assert len(stamps) == 90

    code, out, err = run(
        capsys, *store, "replay", "eval", "--model", str(model), "--log", str(test_log)
    )
    assert code == 0, err
    result = json.loads(out)
    assert set(result) == {"rmse", "mae", "samples"} and result["samples"] == len(demo)
    assert 0 < result["mae"] <= result["rmse"] < 0.3

    # a store that never saw the model
    code, _, err = run(
        capsys,
        "--store",
        str(tmp_path / "other"),
        "replay",
        "eval",
        "--model",
        str(model),
        "--log",
        str(test_log),
    )
    assert code == 1 and "intero replay train" in err


def test_bad_log_exit_2_names_file_line_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "bad.jsonl"
    log.write_text(
        '{"trial": "a", "t": 0, "v": 1, "w": 0, "v_robot": 1, "v_human": 0, '
        '"x": 0, "y": 0, "yaw": 0, "context": "mud"}\n{"trial": "a", "t": 0.1}\n',
        encoding="utf-8",
    )
    code, out, err = run(
        capsys,
        "--store",
        str(tmp_path / "s"),
        "replay",
        "train",
        "--log",
        str(log),
        "--out",
        str(tmp_path / "m.pt"),
    )
    assert code == 2 and out == ""
    assert f"{log}:2" in err and "'v'" in err
    assert not (tmp_path / "m.pt").exists()


def test_profile_bad_arguments(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(
        capsys,
        "--store",
        str(tmp_path / "s"),
        "replay",
        "profile",
        "--model",
        str(tmp_path / "none.pt"),
        "--contexts",
        "mud,gravel",
        "--durations",
        "3",
        "--out",
        str(tmp_path / "p.json"),
    )
    assert code == 2 and "--durations" in err
