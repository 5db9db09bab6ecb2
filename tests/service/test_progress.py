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


def test_bar_on_a_terminal() -> None:
    leader, follower = pty.openpty()
    try:
        with os.fdopen(follower, "w", closefd=True) as tty:
            assert list(progress(range(30), total=30, desc="scenarios", stream=tty)) == list(
                range(30)
            )
            tty.flush()
            shown = os.read(leader, 4096).decode("utf-8", "replace")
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
