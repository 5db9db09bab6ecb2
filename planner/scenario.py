"""MovingAI scenario files (``.scen``, version 1): one start/goal pair per line.

Columns: bucket, map name, map width, map height, start x, start y, goal x, goal y, optimal
length. ``x`` is the column and ``y`` the row; cells are returned as ``(row, col)``.
"""

from __future__ import annotations

__all__ = ["ScenarioEntry", "read_scenario"]

from dataclasses import dataclass
from pathlib import Path

from ontology.errors import InputError


@dataclass(frozen=True)
class ScenarioEntry:
    """One line of a scenario: the agent's start and goal, and the optimal single-agent length."""

    line: int
    bucket: int
    map_name: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal: float


def read_scenario(path: str | Path) -> list[ScenarioEntry]:
    """All entries of a ``.scen`` file, in file order.

    Raises
    ------
    InputError
        When the file is missing or a line is malformed (names the file and line).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read scenario file ({exc.strerror})", source=str(p)) from exc
    out: list[ScenarioEntry] = []
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or (number == 1 and line.lower().startswith("version")):
            continue
        fields = line.split()
        if len(fields) != 9:
            raise InputError(
                f"expected 9 fields (bucket map width height sx sy gx gy optimal), got "
                f"{len(fields)}",
                source=str(p),
                line=number,
            )
        try:
            bucket, width, height = int(fields[0]), int(fields[2]), int(fields[3])
            sx, sy, gx, gy = (int(v) for v in fields[4:8])
            optimal = float(fields[8])
        except ValueError as exc:
            raise InputError(f"not a number: {exc}", source=str(p), line=number) from exc
        for name, x, y in (("start", sx, sy), ("goal", gx, gy)):
            if not (0 <= x < width and 0 <= y < height):
                raise InputError(
                    f"{name} ({x}, {y}) outside the {width}x{height} map",
                    source=str(p),
                    line=number,
                )
        out.append(
            ScenarioEntry(number, bucket, fields[1], width, height, (sy, sx), (gy, gx), optimal)
        )
    return out
