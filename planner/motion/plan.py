"""Timed paths as the multi-robot planner writes them, read from its plan JSON.

The plan document (``intero plan`` output)::

    {"robots": [{"id": "amr1", "path": [[r, c], ...], "times": [s, ...],
                 "waits": [{"at": [r, c], "from": s, "to": s, "reason": "...",
                            "robot": "amr2", "precondition": IRI, "task": IRI}],
                 "arrival": s}],
     "makespan": s, "sum_of_costs": s}

``robot``, ``precondition`` and ``task`` of a wait are optional: the cause of the wait (see
:class:`Wait`).

Cells are ``[row, col]`` (0-based, row 0 at the top), times are seconds from the start of the plan.
A wait is either listed in ``waits`` or written as the same cell repeated in ``path``; both mean the
robot stands still at that cell.
"""

from __future__ import annotations

__all__ = ["Cell", "TimedPath", "Wait", "parse_plan", "read_plan"]

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from ontology.errors import InputError


class Cell(NamedTuple):
    """A grid cell, rows then columns, 0-based."""

    row: int
    col: int


@dataclass(frozen=True, slots=True)
class Wait:
    """The robot stands at ``at`` from ``start`` to ``end`` (s since the plan's start).

    The optional fields say in machine-readable form why (the multi-robot planner's
    ``planner.tasks.Wait`` carries the same three): ``robot`` the id of the robot it waits for,
    ``precondition`` the IRI of the precondition it waits to hold, ``task`` the IRI of the task it
    waits for (another robot's) or carries out (its own dwell). The simulation releases such a
    wait when its cause holds (:mod:`planner.motion.release`).
    """

    at: Cell
    start: float
    end: float
    reason: str = ""
    robot: str | None = None
    precondition: str | None = None
    task: str | None = None

    @property
    def duration(self) -> float:
        return self.end - self.start


@dataclass(frozen=True, slots=True)
class TimedPath:
    """One robot's path in a plan: cells with their planned times, waits and arrival."""

    robot: str
    cells: tuple[Cell, ...]
    times: tuple[float, ...]
    waits: tuple[Wait, ...] = ()
    arrival: float | None = None

    @property
    def start_time(self) -> float:
        return self.times[0] if self.times else 0.0

    @property
    def planned_arrival(self) -> float:
        if self.arrival is not None:
            return self.arrival
        return self.times[-1] if self.times else 0.0


def _fail(message: str, source: str | None, field: str) -> InputError:
    return InputError(message, source=f"{source}: {field}" if source else field)


def _number(value: Any, source: str | None, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _fail(f"expected a finite number, got {value!r}", source, field)
    return float(value)


def _cell(value: Any, source: str | None, field: str) -> Cell:
    if (
        not isinstance(value, Sequence)
        or isinstance(value, str)
        or len(value) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)
    ):
        raise _fail(f"expected a cell [row, col] of two integers, got {value!r}", source, field)
    if value[0] < 0 or value[1] < 0:
        raise _fail(f"cell indices must be >= 0, got {list(value)}", source, field)
    return Cell(int(value[0]), int(value[1]))


_CAUSE_FIELDS = ("robot", "precondition", "task")


def _opt_id(value: Any, source: str | None, field: str) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise _fail(f"expected a non-empty string or null, got {value!r}", source, field)
    return value.strip()


def _robot(obj: Any, index: int, source: str | None) -> TimedPath:
    where = f"robots[{index}]"
    if not isinstance(obj, Mapping):
        raise _fail("expected an object", source, where)
    rid = obj.get("id")
    if isinstance(rid, int) and not isinstance(rid, bool):
        rid = str(rid)
    if not isinstance(rid, str) or not rid.strip():
        raise _fail("missing or empty robot id", source, f"{where}.id")
    raw_path = obj.get("path")
    if not isinstance(raw_path, Sequence) or isinstance(raw_path, str) or not raw_path:
        raise _fail("expected a non-empty list of cells", source, f"{where}.path")
    cells = tuple(_cell(c, source, f"{where}.path[{i}]") for i, c in enumerate(raw_path))
    for i in range(1, len(cells)):
        dr, dc = abs(cells[i].row - cells[i - 1].row), abs(cells[i].col - cells[i - 1].col)
        if max(dr, dc) > 1:
            raise _fail(
                f"cells {list(cells[i - 1])} and {list(cells[i])} are not neighbours",
                source,
                f"{where}.path[{i}]",
            )
    raw_times = obj.get("times")
    if raw_times is None:
        # Without times the plan is taken as one cell per second (a unit-time MAPF plan).
        times = tuple(float(i) for i in range(len(cells)))
    else:
        if not isinstance(raw_times, Sequence) or len(raw_times) != len(cells):
            raise _fail(
                f"expected {len(cells)} times (one per path cell)", source, f"{where}.times"
            )
        times = tuple(_number(t, source, f"{where}.times[{i}]") for i, t in enumerate(raw_times))
        for i in range(1, len(times)):
            if times[i] < times[i - 1]:
                raise _fail("times must not decrease", source, f"{where}.times[{i}]")
    waits = []
    raw_waits = obj.get("waits") or []
    if not isinstance(raw_waits, Sequence):
        raise _fail("expected a list", source, f"{where}.waits")
    for j, w in enumerate(raw_waits):
        wf = f"{where}.waits[{j}]"
        if not isinstance(w, Mapping):
            raise _fail("expected an object", source, wf)
        at = _cell(w.get("at"), source, f"{wf}.at")
        start = _number(w.get("from"), source, f"{wf}.from")
        end = _number(w.get("to"), source, f"{wf}.to")
        if end < start:
            raise _fail(f"'to' ({end}) is before 'from' ({start})", source, wf)
        if at not in cells:
            raise _fail(f"wait cell {list(at)} is not on the robot's path", source, f"{wf}.at")
        reason = w.get("reason") or ""
        cause = {key: _opt_id(w.get(key), source, f"{wf}.{key}") for key in _CAUSE_FIELDS}
        waits.append(Wait(at, start, end, str(reason), **cause))
    arrival = obj.get("arrival")
    return TimedPath(
        robot=rid,
        cells=cells,
        times=times,
        waits=tuple(waits),
        arrival=None if arrival is None else _number(arrival, source, f"{where}.arrival"),
    )


def parse_plan(doc: Any, *, source: str | None = None) -> list[TimedPath]:
    """The timed paths of a plan document (already parsed JSON).

    Parameters
    ----------
    doc
        The plan object (see the module docstring).
    source
        File name used in error messages.

    Raises
    ------
    InputError
        When a field is missing or malformed; the message names the file and field.
    """
    if not isinstance(doc, Mapping):
        raise _fail("a plan is a JSON object with a 'robots' list", source, "(top level)")
    robots = doc.get("robots")
    if not isinstance(robots, Sequence) or isinstance(robots, str) or not robots:
        raise _fail("expected a non-empty list of robots", source, "robots")
    paths = [_robot(r, i, source) for i, r in enumerate(robots)]
    seen: set[str] = set()
    for i, p in enumerate(paths):
        if p.robot in seen:
            raise _fail(f"robot id {p.robot!r} appears twice", source, f"robots[{i}].id")
        seen.add(p.robot)
    return paths


def read_plan(path: str | Path) -> list[TimedPath]:
    """Read a plan JSON file.

    Raises
    ------
    InputError
        When the file is not JSON (line and column given) or not a plan.
    OSError
        When the file cannot be read.
    """
    p = Path(path)
    text = p.read_text(encoding="utf-8")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"not valid JSON: {exc.msg}", source=str(p), line=exc.lineno, column=exc.colno
        ) from exc
    return parse_plan(doc, source=str(p))
