"""The warm query workers of an on-disk store (kg._bounded.QueryPool), through Store.query_to.

Real processes on a real store directory: writes of this process are visible to the next query,
a query past its deadline is killed and its worker replaced, limits still hold, close ends every
worker.
"""

from __future__ import annotations

import io
import json
import os
import threading
import time
from pathlib import Path

import pytest

from kg import IRI, Literal, OxigraphStore, Quad
from kg.errors import QueryTimeoutError, ResultLimitError, StoreError
from kg.store import QueryLimits
from ontology.namespaces import XSD

E = "http://example.org/pool/"
COUNT = f"SELECT (COUNT(*) AS ?n) WHERE {{ ?s <{E}p> ?o }}"
RUNAWAY = "SELECT ?a ?b ?c WHERE { ?a ?p ?o . ?b ?q ?r . ?c ?x ?y FILTER(?o + ?r + ?y < 0) }"


def _quad(i: int, graph: str | None = None) -> Quad:
    return Quad(IRI(f"{E}s{i}"), IRI(f"{E}p"), Literal(str(i), XSD.integer), graph)


def _count(store: OxigraphStore, query: str = COUNT) -> int:
    out = io.BytesIO()
    store.query_to(out, query, format="json", limits=QueryLimits(timeout_s=30))
    return int(json.loads(out.getvalue())["results"]["bindings"][0]["n"]["value"])


def _workers(store: OxigraphStore) -> list[int]:
    pool = store._pool
    assert pool is not None
    with pool._lock:
        return [w.popen.pid for w in pool._live]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie still answers kill(0): it is reaped by its parent, so look at its state.
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.fixture
def store(tmp_path: Path) -> OxigraphStore:
    s = OxigraphStore(tmp_path / "store", query_workers=2)
    yield s  # type: ignore[misc]
    s.close()


def test_every_kind_of_write_is_visible_to_the_next_query(store: OxigraphStore) -> None:
    assert _count(store) == 0
    store.insert([_quad(1)])
    assert _count(store) == 1
    store.load(f'<{E}s2> <{E}p> "2" .'.encode(), format="ntriples", graph=f"{E}g")
    assert _count(store) == 2
    store.update(f"INSERT DATA {{ <{E}s3> <{E}p> 3 }}")
    assert _count(store) == 3
    store.remove([_quad(1)])
    assert _count(store) == 2
    store.replace([_quad(3)], [_quad(4), _quad(5)])
    assert _count(store) == 3
    store.clear(graph=f"{E}g")
    assert _count(store) == 2
    store.load_many(
        [(f'<{E}s6> <{E}p> "6" .', "ntriples", "a"), (f"<{E}s7> <{E}p> 7 .", None, "b")]
    )
    assert _count(store) == 4
    store.clear()
    assert _count(store) == 0


def test_writes_interleaved_with_concurrent_queries(store: OxigraphStore) -> None:
    """Counts seen by queries never go back, and the last query sees every write."""
    errors: list[BaseException] = []
    stop = threading.Event()
    seen: dict[int, list[int]] = {}

    def reader(k: int) -> None:
        try:
            while not stop.is_set():
                seen.setdefault(k, []).append(_count(store))
        except (StoreError, OSError) as exc:  # handed to the test thread
            errors.append(exc)

    threads = [threading.Thread(target=reader, args=(k,)) for k in range(3)]
    for t in threads:
        t.start()
    for i in range(40):
        store.insert([_quad(i)])
        assert _count(store) == i + 1  # this thread's own write, at once
    stop.set()
    for t in threads:
        t.join()
    assert not errors, errors
    for counts in seen.values():
        assert counts == sorted(counts)
    assert _count(store) == 40
    assert len(_workers(store)) <= 2


def test_workers_stay_warm_between_queries(store: OxigraphStore) -> None:
    store.insert(_quad(i) for i in range(100))
    _count(store)
    before = set(_workers(store))
    start = time.monotonic()
    for _ in range(50):
        _count(store)
    per_query = (time.monotonic() - start) / 50
    # A fresh interpreter costs 0.1 s and more; a warm worker answers in about a millisecond.
    assert per_query < 0.05, per_query
    assert set(_workers(store)) <= before or len(before) < 2


def test_a_timed_out_worker_is_killed_and_replaced(store: OxigraphStore) -> None:
    store.insert(_quad(i) for i in range(3000))
    _count(store)
    with pytest.raises(QueryTimeoutError):
        store.query_to(io.BytesIO(), RUNAWAY, format="csv", limits=QueryLimits(timeout_s=1.0))
    # The killed worker is gone (reaped), the next query is answered, the pool keeps its size.
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and len(_workers(store)) > 2:
        time.sleep(0.05)
    assert _count(store) == 3000
    assert len(_workers(store)) <= 2
    assert all(_alive(pid) for pid in _workers(store))


def test_all_workers_busy_is_a_timeout_that_says_so(tmp_path: Path) -> None:
    store = OxigraphStore(tmp_path / "store", query_workers=1)
    try:
        store.insert(_quad(i) for i in range(3000))
        _count(store)
        outcome: list[BaseException] = []

        def run_away() -> None:
            try:
                store.query_to(
                    io.BytesIO(), RUNAWAY, format="csv", limits=QueryLimits(timeout_s=3.0)
                )
            except QueryTimeoutError as exc:
                outcome.append(exc)

        runaway = threading.Thread(target=run_away)
        runaway.start()
        time.sleep(0.5)
        with pytest.raises(QueryTimeoutError, match="all 1 query workers were busy"):
            store.query_to(io.BytesIO(), COUNT, format="json", limits=QueryLimits(timeout_s=0.5))
        runaway.join()
        assert len(outcome) == 1  # the runaway query itself was stopped at its limit
        assert _count(store) == 3000
    finally:
        store.close()


def test_row_limit_in_a_worker_leaves_it_usable(store: OxigraphStore) -> None:
    store.insert(_quad(i) for i in range(50))
    out = io.BytesIO()
    with pytest.raises(ResultLimitError):
        store.query_to(
            out,
            f"SELECT ?s WHERE {{ ?s <{E}p> ?o }}",
            format="csv",
            limits=QueryLimits(max_rows=10),
        )
    assert len(out.getvalue().decode().splitlines()) == 11  # the header and 10 rows
    assert _count(store) == 50


def test_close_ends_every_worker(tmp_path: Path) -> None:
    store = OxigraphStore(tmp_path / "store", query_workers=2)
    store.insert([_quad(1)])
    threads = [threading.Thread(target=_count, args=(store,)) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    pids = _workers(store)
    assert pids
    store.close()
    assert not any(_alive(pid) for pid in pids)
    # The directory opens again at once, with its data (the workers held no lock).
    again = OxigraphStore(tmp_path / "store")
    assert _count(again) == 1
    again.close()
