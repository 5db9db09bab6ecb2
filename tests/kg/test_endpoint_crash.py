"""Virtuoso killed (SIGKILL) while it commits a large load: after a restart on the same database
the target graph holds all of that load or none of it (the endpoint store's atomicity claim)."""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path

import pytest

from kg import RdfParseError, StoreUnavailableError
from kg._sparql_endpoint import SparqlEndpointStore
from kg._virtuoso import VirtuosoServer

G = "http://example.org/graph/big"
N = 100_000


@pytest.mark.slow
@pytest.mark.endpoint
def test_server_killed_during_commit_holds_all_or_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    server = VirtuosoServer(tmp_path / "virtuoso")
    server.start()
    try:
        base = "<http://example.org/base> <http://example.org/p> 1, 2, 3 ."
        big = "".join(
            f'<http://example.org/s{i}> <http://example.org/p> "v{i}" .\n' for i in range(N)
        )
        # The commit's duration depends on the machine's load: kill sooner until one lands in it.
        for delay in (0.2, 0.05, 0.0):
            store = SparqlEndpointStore(server.sparql_url, timeout=120.0)
            store.clear(graph=G)
            assert store.load(base, format="turtle", graph=G) == 3
            killed = threading.Event()
            send = store._update_text

            def commit_then_crash(
                text: str,
                delay: float = delay,
                killed: threading.Event = killed,
                send: Callable[[str], None] = send,
            ) -> None:
                if text.startswith("ADD SILENT"):  # the commit of the staged load
                    threading.Timer(delay, lambda: (server.kill(), killed.set())).start()
                send(text)

            monkeypatch.setattr(store, "_update_text", commit_then_crash)
            try:
                store.load(big, format="ntriples", graph=G)
            except StoreUnavailableError:
                break
            # The commit won the race: let the kill land, restart, and try a quicker kill.
            assert killed.wait(5)
            store.close()
            server.start()
        else:
            pytest.fail("every commit finished before the kill: use more triples")
        assert killed.wait(5)
        store.close()

        server.start()  # same database folder: Virtuoso recovers from its transaction log
        after = SparqlEndpointStore(server.sparql_url, timeout=120.0)
        count = after.count(graph=G)
        assert count in (3, 3 + N), count
        assert after.graphs() == [G]  # a staging graph left behind is never listed
        # and the store still works: clear() also removes staging graphs left by the crash
        with pytest.raises(RdfParseError):
            after.load("<broken", format="turtle", graph=G)
        after.clear()
        assert after.count() == 0
        after.close()
    finally:
        server.stop()
