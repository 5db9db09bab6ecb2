"""Velocity logs: one sample per line (JSON Lines) or per row (CSV), grouped into trials.

A sample (extra fields are allowed and ignored)::

    {"trial": "t07", "t": 3.2, "v": 0.41, "w": 0.0, "v_robot": 1.0, "v_human": -1.2,
     "x": 4.25, "y": 0.25, "yaw": 0.0, "context": "mud"}

``t`` in seconds from the trial's start, ``v`` the executed linear velocity (m/s), ``w`` the
angular velocity (rad/s), ``v_robot`` the robot's own command, ``v_human`` the human increment
(m/s), ``x``/``y``/``yaw`` the pose (m, rad), ``context`` the terrain or zone label. CSV files
have the same column names in a header row.

Errors name the file, the line and the field (:class:`ontology.errors.InputError`).
"""

from __future__ import annotations

__all__ = [
    "LOG_FIELDS",
    "LogSample",
    "Trial",
    "TrialSplit",
    "read_log",
    "read_logs",
    "split_trials",
    "write_log",
]

import csv
import json
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from kg.arrays import FloatArray
from ontology.errors import InputError

LOG_FIELDS: tuple[str, ...] = (
    "trial",
    "t",
    "v",
    "w",
    "v_robot",
    "v_human",
    "x",
    "y",
    "yaw",
    "context",
)
_NUMERIC = ("t", "v", "w", "v_robot", "v_human", "x", "y", "yaw")


class LogSample(BaseModel):
    """One logged sample (see the module docstring)."""

    model_config = ConfigDict(extra="ignore", frozen=True)

    trial: str = Field(min_length=1)
    t: float = Field(ge=0.0)
    v: float
    w: float
    v_robot: float
    v_human: float
    x: float
    y: float
    yaw: float
    context: str = Field(min_length=1)

    @field_validator(*_NUMERIC)
    @classmethod
    def _finite(cls, value: float) -> float:
        if not math.isfinite(value):
            raise ValueError("must be a finite number")
        return value

    @field_validator("trial", "context", mode="before")
    @classmethod
    def _label(cls, value: object) -> object:
        # Trial ids are often written as numbers; labels are compared lower-case and trimmed.
        if isinstance(value, int) and not isinstance(value, bool):
            return str(value)
        if isinstance(value, str):
            return value.strip().lower() if value.strip() else value.strip()
        return value


@dataclass(frozen=True)
class Trial:
    """One demonstration: the samples of one trial id, in time order, as arrays."""

    id: str
    t: FloatArray
    v: FloatArray
    w: FloatArray
    v_robot: FloatArray
    v_human: FloatArray
    x: FloatArray
    y: FloatArray
    yaw: FloatArray
    context: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.t)

    @property
    def dt(self) -> float:
        """The median sampling interval (s)."""
        return float(np.median(np.diff(self.t))) if len(self.t) > 1 else 0.1

    def segments(self) -> list[tuple[str, int, int]]:
        """Runs of equal context: ``(context, first sample, end sample exclusive)``."""
        out: list[tuple[str, int, int]] = []
        start = 0
        for k in range(1, len(self.context) + 1):
            if k == len(self.context) or self.context[k] != self.context[start]:
                out.append((self.context[start], start, k))
                start = k
        return out

    def context_durations(self) -> list[tuple[str, float]]:
        """The trial's context sequence with durations (s): what a replay is asked for."""
        dt = self.dt
        return [(c, (b - a) * dt) for c, a, b in self.segments()]

    def samples(self) -> Iterator[LogSample]:
        for k in range(len(self.t)):
            yield LogSample(
                trial=self.id,
                t=float(self.t[k]),
                v=float(self.v[k]),
                w=float(self.w[k]),
                v_robot=float(self.v_robot[k]),
                v_human=float(self.v_human[k]),
                x=float(self.x[k]),
                y=float(self.y[k]),
                yaw=float(self.yaw[k]),
                context=self.context[k],
            )

    @classmethod
    def from_samples(cls, trial: str, samples: Sequence[LogSample]) -> Trial:
        ordered = sorted(samples, key=lambda s: s.t)

        def col(name: str) -> FloatArray:
            return np.array([getattr(s, name) for s in ordered], dtype=np.float64)

        return cls(
            id=trial,
            t=col("t"),
            v=col("v"),
            w=col("w"),
            v_robot=col("v_robot"),
            v_human=col("v_human"),
            x=col("x"),
            y=col("y"),
            yaw=col("yaw"),
            context=tuple(s.context for s in ordered),
        )


def _invalid(exc: ValidationError, source: str, line: int) -> InputError:
    err = exc.errors()[0]
    where = ".".join(str(p) for p in err["loc"]) or "sample"
    return InputError(f"field {where!r}: {err['msg']}", source=source, line=line)


def _jsonl(path: Path) -> Iterator[tuple[int, LogSample]]:
    with path.open(encoding="utf-8") as fh:
        for lineno, text in enumerate(fh, start=1):
            if not text.strip():
                continue
            try:
                obj = json.loads(text)
            except json.JSONDecodeError as exc:
                raise InputError(
                    f"not valid JSON: {exc.msg}", source=str(path), line=lineno, column=exc.colno
                ) from exc
            if not isinstance(obj, dict):
                raise InputError("expected a JSON object per line", source=str(path), line=lineno)
            try:
                yield lineno, LogSample.model_validate(obj)
            except ValidationError as exc:
                raise _invalid(exc, str(path), lineno) from exc


def _csv(path: Path) -> Iterator[tuple[int, LogSample]]:
    with path.open(encoding="utf-8", newline="") as fh:
        reader = csv.DictReader(fh)
        missing = [f for f in LOG_FIELDS if f not in (reader.fieldnames or ())]
        if missing:
            raise InputError(f"CSV header lacks column(s) {missing}", source=str(path), line=1)
        for row in reader:
            lineno = reader.line_num
            values = {k: v for k, v in row.items() if k is not None}
            try:
                yield lineno, LogSample.model_validate(values)
            except ValidationError as exc:
                raise _invalid(exc, str(path), lineno) from exc


def read_log(path: str | Path) -> list[Trial]:
    """The trials of one log file (``.csv`` as CSV, anything else as JSON Lines).

    Raises
    ------
    InputError
        For a line that is not JSON, a missing or malformed field (file, line and field named),
        a missing CSV column, a repeated time within a trial or an empty file.
    OSError
        When the file cannot be read.
    """
    p = Path(path)
    rows = _csv(p) if p.suffix.lower() == ".csv" else _jsonl(p)
    by_trial: dict[str, list[LogSample]] = {}
    seen: dict[tuple[str, float], int] = {}
    for lineno, sample in rows:
        key = (sample.trial, sample.t)
        if key in seen:
            raise InputError(
                f"field 't': trial {sample.trial!r} already has a sample at t={sample.t} "
                f"(line {seen[key]})",
                source=str(p),
                line=lineno,
            )
        seen[key] = lineno
        by_trial.setdefault(sample.trial, []).append(sample)
    if not by_trial:
        raise InputError("the log holds no samples", source=str(p))
    return [Trial.from_samples(tid, s) for tid, s in by_trial.items()]


def read_logs(paths: Iterable[str | Path]) -> list[Trial]:
    """The trials of several log files; a trial id must not appear in two files.

    Raises
    ------
    InputError
        As :func:`read_log`, or for a trial id repeated across files.
    """
    out: dict[str, Trial] = {}
    for path in paths:
        for trial in read_log(path):
            if trial.id in out:
                raise InputError(f"trial {trial.id!r} is also in another log", source=str(path))
            out[trial.id] = trial
    return list(out.values())


def write_log(path: str | Path, trials: Iterable[Trial]) -> Path:
    """Write trials as JSON Lines (``.csv``: as CSV with a header row)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", encoding="utf-8", newline="") as fh:
        if p.suffix.lower() == ".csv":
            writer = csv.DictWriter(fh, fieldnames=list(LOG_FIELDS))
            writer.writeheader()
            for trial in trials:
                for s in trial.samples():
                    writer.writerow(s.model_dump())
        else:
            for trial in trials:
                for s in trial.samples():
                    fh.write(s.model_dump_json() + "\n")
    return p


@dataclass(frozen=True)
class TrialSplit:
    """Trials split by trial (never a trial's samples across two parts)."""

    train: tuple[Trial, ...]
    val: tuple[Trial, ...]
    test: tuple[Trial, ...]


def split_trials(
    trials: Sequence[Trial], *, val: float = 0.2, test: float = 0.2, seed: int = 0
) -> TrialSplit:
    """Shuffle trials with ``seed`` and split them into train, validation and test.

    Each non-empty fraction gets at least one trial while at least one is left for training.

    Raises
    ------
    InputError
        For fractions outside ``[0, 1)`` or summing to 1 or more, or no trials.
    """
    if not trials:
        raise InputError("no trials to split", source="log")
    if not (0 <= val < 1 and 0 <= test < 1 and val + test < 1):
        raise InputError(f"bad split fractions val={val}, test={test}", source="split")
    order = np.random.default_rng(seed).permutation(len(trials))
    shuffled = [trials[i] for i in order]
    n = len(shuffled)
    n_test = max(1, round(test * n)) if test > 0 and n > 1 else 0
    n_val = max(1, round(val * n)) if val > 0 and n - n_test > 1 else 0
    n_test = min(n_test, n - 1)
    n_val = min(n_val, n - 1 - n_test)
    return TrialSplit(
        train=tuple(shuffled[n_test + n_val :]),
        val=tuple(shuffled[n_test : n_test + n_val]),
        test=tuple(shuffled[:n_test]),
    )
