"""Progress bars for long CLI work, on stderr and only when a person is watching (a terminal)."""

from __future__ import annotations

__all__ = ["progress"]

from collections.abc import Iterable, Iterator
from typing import TextIO, TypeVar

from tqdm import tqdm

T = TypeVar("T")


def progress(
    items: Iterable[T], *, total: int | None, desc: str, stream: TextIO, minimum: int = 20
) -> Iterator[T]:
    """``items`` with a bar on ``stream`` when it is a terminal and there are ``minimum`` or more.

    Pipes, files and tests see no bar, so machine-read output stays clean.
    """
    show = total is not None and total >= minimum and stream.isatty()
    yield from tqdm(items, total=total, desc=desc, file=stream, disable=not show, unit="item")
