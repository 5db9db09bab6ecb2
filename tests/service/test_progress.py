"""Progress bars appear on a terminal and never in piped or captured output."""

from __future__ import annotations

import io
import os
import pty

from service.progress import progress


def test_no_bar_when_not_a_terminal() -> None:
    err = io.StringIO()
    assert list(progress(range(50), total=50, desc="x", stream=err)) == list(range(50))
    assert err.getvalue() == ""


def _drain(leader: int) -> str:
    """Everything written to the terminal so far (the writer has closed its end)."""
    chunks = []
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # EIO: the other end is closed and all is read
            break
        if not chunk:
            break
        chunks.append(chunk)
    return b"".join(chunks).decode("utf-8", "replace")


def test_bar_on_a_terminal() -> None:
    leader, follower = pty.openpty()
    try:
        with os.fdopen(follower, "w", closefd=True) as tty:
            assert list(progress(range(30), total=30, desc="scenarios", stream=tty)) == list(
                range(30)
            )
            tty.flush()
        shown = _drain(leader)
        assert "scenarios" in shown and "30/30" in shown
    finally:
        os.close(leader)


def test_short_work_has_no_bar() -> None:
    leader, follower = pty.openpty()
    try:
        with os.fdopen(follower, "w", closefd=True) as tty:
            assert list(progress(range(3), total=3, desc="x", stream=tty)) == [0, 1, 2]
            tty.flush()
            os.set_blocking(leader, False)
            try:
                shown = os.read(leader, 4096)
            except BlockingIOError:
                shown = b""
        assert shown == b""
    finally:
        os.close(leader)
