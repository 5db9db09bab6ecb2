"""Bounded queries on the embedded store: evaluation in another process, stopped at the deadline.

Oxigraph evaluates a query in Rust without returning to Python (a sort over a cross join can
spend minutes before its first row, with the GIL released), and pyoxigraph offers no way to
cancel it, so a check between rows cannot stop it. Instead the query runs in another process that
streams the serialised answer back through a pipe; the parent copies it to the caller's stream and
kills that process at the deadline (measured: stopped within a few milliseconds of the limit,
tests/kg/test_query_limits.py).

- An on-disk store: a :class:`QueryPool` of warm worker processes. Each is a fresh interpreter
  (``sys.executable``; it imports pyoxigraph and this module only, not the ``kg`` package) that
  keeps the directory open with ``pyoxigraph.Store.read_only`` while the parent keeps its
  read-write handle, and takes one query at a time. Every query carries the store's version
  (:meth:`kg.OxigraphStore.state_token`, bumped by each write); a worker whose open snapshot is
  older reopens first (10-25 ms), while the parent holds the store's write lock, so a write of
  this process is visible to every query that starts after it returned and no reopen overlaps one
  of our writes. A worker past its deadline is killed and replaced in the background; one whose
  memory grew (a large sort) retires after its answer. (Not ``multiprocessing``'s fork server:
  its children re-import the caller's ``__main__``; not a fork of this process: RocksDB's own
  threads may hold locks the copy would wait for.) Oxigraph calls a read-only open next to a
  writing process undefined; what remains of that (RocksDB's background flush or compaction
  during a reopen) makes a read fail, never the store: a worker that fails to read reopens and
  evaluates once more before it reports ``StoreError``; it writes nothing.
- An in-memory store: a plain ``fork`` of this process per query, reading the inherited copy.

The row limit is enforced by the worker's writer (it stops after ``max_rows`` rows, closes the
document and reports it), so a large answer never crosses the pipe. The memory cap
(:data:`QUERY_MEMORY`) is set before each query as the worker's size then plus the cap.
"""

from __future__ import annotations

__all__ = ["QUERY_MEMORY", "QueryJob", "QueryPool", "run_bounded", "worker_main"]

import asyncio
import collections
import contextlib
import faulthandler
import gc
import json
import logging
import multiprocessing
import os
import queue
import resource
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Awaitable, Callable, Mapping
from dataclasses import dataclass, fields, replace
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, BinaryIO, cast

import pyoxigraph as ox

from kg._forms import syntax_error
from kg._results import RowLimitReached, Sink, write_boolean, write_graph, write_solutions
from kg.errors import (
    QueryMemoryError,
    QueryTimeoutError,
    ResultFormatError,
    ResultLimitError,
    StoreError,
)
from kg.store import QueryLimits, QueryOutcome, ResultKind

logger = logging.getLogger(__name__)

_KG_DIR = Path(__file__).resolve().parent
# Heap a query may take beyond what its process holds when it starts; a sort over a cross join
# grows without bound until the deadline otherwise (measured: 4.9 GB in 90 s, issue 10).
QUERY_MEMORY = 2 << 30
# A worker whose resident memory grew by more than this over its life retires after its answer
# (the allocator keeps what a large sort freed; a fresh worker starts small).
RETIRE_GROWTH = 256 << 20
_DATA = b"D"
_END = b"E"
_OPENED = b"O"
_OPEN_ATTEMPTS = 5


@dataclass(frozen=True, slots=True)
class QueryJob:
    """One query: the store directory (``None``: the inherited in-memory store) and its bounds."""

    path: str | None
    query: str
    format: str
    max_rows: int | None
    default_graphs: tuple[str, ...] | None = None
    named_graphs: tuple[str, ...] | None = None
    prefixes: tuple[tuple[str, str], ...] = ()
    memory_bytes: int | None = None  # None: QUERY_MEMORY
    version: str | None = None  # the store's state when the query was asked


def _evaluate(db: ox.Store, job: QueryJob, sink: Sink) -> tuple[ResultKind, int]:
    kwargs: dict[str, Any] = {}
    if job.default_graphs is None:
        kwargs["use_default_graph_as_union"] = True
    else:
        kwargs["default_graph"] = [ox.NamedNode(g) for g in job.default_graphs]
    if job.named_graphs is not None:
        kwargs["named_graphs"] = [ox.NamedNode(g) for g in job.named_graphs]
    result = db.query(job.query, **kwargs)
    if isinstance(result, ox.QueryBoolean):
        write_boolean(sink, bool(result), job.format)
        return "ask", 1
    if isinstance(result, ox.QuerySolutions):
        names = [v.value for v in result.variables]
        return "select", write_solutions(
            sink,
            names,
            cast("Any", result),
            job.format,
            max_rows=job.max_rows,
        )
    return "graph", write_graph(
        sink,
        cast("Any", result),
        job.format,
        max_rows=job.max_rows,
        prefixes=dict(job.prefixes) or None,
    )


class _ReadFailed(Exception):  # noqa: N818 -- a store read failed before any byte went out
    pass


def _answer(
    db_of: Callable[[bool], ox.Store], job: QueryJob, emit: Callable[[bytes], None]
) -> dict[str, Any]:
    """Evaluate ``job`` on ``db_of(reopen)``, stream its answer to ``emit``; the status."""
    if job.memory_bytes is not None:
        _cap_memory(job.memory_bytes)
    sent = False

    def send(chunk: bytes) -> None:
        nonlocal sent
        sent = True
        emit(chunk)

    for attempt in (0, 1):
        try:
            kind, rows = _evaluate(db_of(attempt == 1), job, Sink(send))
            return {"kind": kind, "rows": rows}
        except RowLimitReached as exc:
            return {"error": "limit", "rows": exc.rows}
        except ResultFormatError as exc:
            return {"error": "format", "message": str(exc)}
        except SyntaxError as exc:
            return {"error": "syntax", "message": str(exc)}
        except MemoryError:
            return {"error": "memory"}
        except (OSError, RuntimeError) as exc:
            # A read-only snapshot may lose a file to the writer's compaction ("IO error: No
            # such file"): read once more on a fresh snapshot (nothing was sent yet), then report.
            if attempt == 0 and not sent and job.path is not None:
                continue
            return {"error": "store", "message": f"{type(exc).__name__}: {exc}"}
        except (ValueError, TypeError) as exc:
            return {"error": "store", "message": f"{type(exc).__name__}: {exc}"}
    raise AssertionError("unreachable")


def _cap_memory(extra: int) -> None:
    """Limit this process's data segment to its current size plus ``extra`` bytes.

    Past it, Oxigraph's allocator aborts the process ("memory allocation of N bytes failed"),
    which the parent reports as :class:`QueryMemoryError`.
    """
    try:
        data = _status_kib("VmData:") * 1024
        _, hard = resource.getrlimit(resource.RLIMIT_DATA)
        soft = data + extra if hard == resource.RLIM_INFINITY else min(hard, data + extra)
        resource.setrlimit(resource.RLIMIT_DATA, (soft, hard))
    except (OSError, ValueError, StopIteration):
        logger.debug("could not limit the query's memory", exc_info=True)


def _status_kib(field: str) -> int:
    with Path("/proc/self/status").open(encoding="ascii") as status:
        return next(int(ln.split()[1]) for ln in status if ln.startswith(field))


def _child_setup() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C stops the child at once, too
    faulthandler.disable()  # an abort at the memory limit is reported by the parent


def _send_status(conn: Connection, status: Mapping[str, Any]) -> bool:
    try:
        conn.send_bytes(_END + json.dumps(status).encode("utf-8"))
    except OSError:
        return False  # the parent is gone or stopped reading
    return True


# -- in-memory store: a fork per query ----------------------------------------------------------


def _fork_child(conn: Connection, job: QueryJob, inherited: ox.Store) -> None:
    """A forked child's whole life: evaluate, stream ``D`` chunks, end with one ``E`` status."""
    _child_setup()
    try:
        status = _answer(lambda _reopen: inherited, job, lambda c: conn.send_bytes(_DATA + c))
    except OSError:
        return  # the parent stopped reading
    _send_status(conn, status)
    conn.close()


# -- on-disk store: warm workers ----------------------------------------------------------------

# The worker interpreter imports ``kg`` as a bare namespace: kg/__init__ (and what it pulls in) is
# not needed to evaluate a query.
_BOOT = (
    "import sys, types\n"
    "pkg = types.ModuleType('kg'); pkg.__path__ = [sys.argv[1]]; sys.modules['kg'] = pkg\n"
    "from kg._bounded import worker_main\n"
    "worker_main(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))\n"
)


_JOB_FIELDS = tuple(f.name for f in fields(QueryJob))


def _payload(job: QueryJob) -> bytes:
    # Shallow: dataclasses.asdict deep-copies every tuple (measured: a third of the service's
    # time per point query).
    return json.dumps({name: getattr(job, name) for name in _JOB_FIELDS}).encode("utf-8")


def _job_from_json(data: bytes) -> QueryJob:
    spec = json.loads(data)
    for key in ("default_graphs", "named_graphs", "prefixes"):
        if spec[key] is not None:
            spec[key] = tuple(tuple(x) if isinstance(x, list) else x for x in spec[key])
    return QueryJob(**spec)


def worker_main(path: str, jobs_fd: int, answers_fd: int) -> None:
    """Entry of a worker interpreter: jobs (JSON) from ``jobs_fd``, answers on ``answers_fd``.

    Per job: reopen the store when its version changed (then send ``O``), stream ``D`` chunks,
    end with one ``E`` status (``"retire": true`` when this worker stops after it).
    """
    _child_setup()
    jobs = Connection(jobs_fd, writable=False)
    answers = Connection(answers_fd, readable=False)
    db: ox.Store | None = None
    version: str | None = None
    start_rss: int | None = None  # after the first open: the size of a worker at rest

    def open_db(reopen: bool) -> ox.Store:
        nonlocal db
        if db is None or reopen:
            db = None
            gc.collect()
            for attempt in range(_OPEN_ATTEMPTS):
                try:
                    db = ox.Store.read_only(path)
                    break
                except (OSError, RuntimeError):
                    # The writer's compaction removed a file the snapshot lists: read it again.
                    if attempt == _OPEN_ATTEMPTS - 1:
                        raise
                    time.sleep(0.01 * (attempt + 1))
        assert db is not None
        return db

    while True:
        try:
            job = _job_from_json(jobs.recv_bytes())
        except (EOFError, OSError):
            return  # the parent closed the pool, or is gone
        try:
            if db is None or job.version != version:
                try:
                    open_db(True)
                    version = job.version
                    if start_rss is None:
                        start_rss = _status_kib("VmRSS:") << 10
                    answers.send_bytes(_OPENED)
                except (OSError, RuntimeError) as exc:
                    db, version = None, None
                    answers.send_bytes(_OPENED)
                    _send_status(answers, {"error": "store", "message": f"cannot open: {exc}"})
                    continue
            status = _answer(open_db, job, lambda c: answers.send_bytes(_DATA + c))
        except OSError:
            return  # the parent stopped reading this answer: it kills us, or will
        grown = (_status_kib("VmRSS:") << 10) - (start_rss or 0)
        retire = status.get("error") == "memory" or grown > RETIRE_GROWTH
        if retire:
            status = {**status, "retire": True}
        if not _send_status(answers, status) or retire:
            return


class _Worker:
    """One warm worker process and its two pipes (jobs in, answers out)."""

    def __init__(self, path: str) -> None:
        err_fd, self.err_path = tempfile.mkstemp(prefix="intero-query-", suffix=".err")
        jobs_read, jobs_write = os.pipe()
        answers_read, answers_write = os.pipe()
        try:
            self.popen = subprocess.Popen(  # noqa: S603 -- our own interpreter and code
                [
                    sys.executable,
                    "-c",
                    _BOOT,
                    str(_KG_DIR),
                    path,
                    str(jobs_read),
                    str(answers_write),
                ],
                stdin=subprocess.DEVNULL,
                stderr=err_fd,
                pass_fds=(jobs_read, answers_write),
            )
        except BaseException:
            for fd in (jobs_write, answers_read):
                os.close(fd)
            Path(self.err_path).unlink(missing_ok=True)
            raise
        finally:
            for fd in (err_fd, jobs_read, answers_write):
                os.close(fd)
        self.jobs = Connection(jobs_write, readable=False)
        self.answers = Connection(answers_read, writable=False)
        self.version: str | None = None

    @property
    def exitcode(self) -> int | None:
        return self.popen.poll()

    def stop(self) -> None:
        """Kill the worker (it writes nothing: killing it mid-query is safe), and reap it."""
        with contextlib.suppress(OSError):
            self.jobs.close()
        if self.popen.poll() is None:
            self.popen.kill()
        self.popen.wait()
        with contextlib.suppress(OSError):
            self.answers.close()
        Path(self.err_path).unlink(missing_ok=True)


_Seat = list[_Worker | None]  # one place for a worker; [None]: start one when needed


class _Seats:
    """The pool's seats, handed out first come, first served.

    (A ``queue.Queue`` is not fair: a thread that puts a seat back and asks again at once gets it
    again before the waiting threads wake, and can starve them past their deadline.)
    """

    def __init__(self, seats: list[_Seat]) -> None:
        self._free = seats
        # (wake, box): put() drops the seat into box and calls wake (a thread's or a task's).
        self._waiters: collections.deque[tuple[Callable[[], None], list[_Seat]]] = (
            collections.deque()
        )
        self._lock = threading.Lock()

    def get(self, timeout: float | None) -> _Seat:
        """A free seat (the most recently used first: its worker is warm).

        Raises ``queue.Empty`` when none came free within ``timeout`` seconds.
        """
        with self._lock:
            if self._free and not self._waiters:
                return self._free.pop()
            event = threading.Event()
            waiter: tuple[Callable[[], None], list[_Seat]] = (event.set, [])
            self._waiters.append(waiter)
        event.wait(timeout)
        with self._lock:
            if waiter[1]:
                return waiter[1][0]
            self._waiters.remove(waiter)
        raise queue.Empty

    async def get_async(self, timeout: float | None) -> _Seat:
        """:meth:`get` for a task of the running event loop (no thread waits)."""
        loop = asyncio.get_running_loop()
        with self._lock:
            if self._free and not self._waiters:
                return self._free.pop()
            ready: asyncio.Future[None] = loop.create_future()

            def resolve() -> None:
                if not ready.done():
                    ready.set_result(None)

            def wake() -> None:
                loop.call_soon_threadsafe(resolve)

            waiter: tuple[Callable[[], None], list[_Seat]] = (wake, [])
            self._waiters.append(waiter)
        cancelled: BaseException | None = None
        try:
            await asyncio.wait({ready}, timeout=timeout)
        except asyncio.CancelledError as exc:
            cancelled = exc
        with self._lock:
            got = waiter[1][0] if waiter[1] else None
            if got is None:
                self._waiters.remove(waiter)
        if cancelled is not None:
            if got is not None:
                self.put(got)  # handed to us as we were cancelled: pass it on
            raise cancelled
        if got is None:
            raise queue.Empty
        return got

    def put(self, seat: _Seat) -> None:
        """Give ``seat`` to the longest waiting thread, or back to the free ones."""
        with self._lock:
            if self._waiters:
                wake, box = self._waiters.popleft()
                box.append(seat)
                wake()
            else:
                self._free.append(seat)


class QueryPool:
    """Up to ``size`` warm query workers for the on-disk store at ``path``.

    ``guard`` is the store's write lock: held while a worker reopens, so no write of this process
    runs during a reopen. Thread-safe; :meth:`close` ends every worker.
    """

    def __init__(self, path: str, size: int, guard: threading.Lock) -> None:
        if size < 1:
            raise ValueError(f"a query pool needs at least one worker, not {size}")
        self.path = path
        self.size = size
        self._guard = guard
        self._seats = _Seats([[None] for _ in range(size)])
        self._lock = threading.Lock()
        self._live: set[_Worker] = set()
        self._closed = False

    def _spawn(self) -> _Worker:
        worker = _Worker(self.path)
        with self._lock:
            if self._closed:
                worker.stop()
                raise StoreError(f"{self.path}: the store is closed")
            self._live.add(worker)
        return worker

    def _discard(self, worker: _Worker) -> None:
        with self._lock:
            self._live.discard(worker)
        worker.stop()

    def _refill(self, seat: _Seat) -> None:
        """Start a replacement for a discarded worker in the background, then free the seat."""

        def run() -> None:
            try:
                seat[0] = self._spawn()
            except (OSError, StoreError):
                seat[0] = None  # the next query starts one, and reports the failure
            self._seats.put(seat)

        threading.Thread(target=run, name="intero-query-refill", daemon=True).start()

    def run(
        self, out: BinaryIO, job: QueryJob, *, limits: QueryLimits, location: str
    ) -> QueryOutcome:
        """As :func:`run_bounded`, on a warm worker."""
        start = time.monotonic()
        deadline = None if limits.timeout_s is None else start + limits.timeout_s
        job = replace(job, memory_bytes=job.memory_bytes or QUERY_MEMORY)

        def remaining() -> float | None:
            return None if deadline is None else max(0.0, deadline - time.monotonic())

        def timed_out(what: str) -> QueryTimeoutError:
            return QueryTimeoutError(
                f"{location}: the query was stopped at its time limit of "
                f"{limits.timeout_s:g} s{what}",
                limit_s=cast("float", limits.timeout_s),
            )

        try:
            seat = self._seats.get(timeout=remaining())
        except queue.Empty:
            raise timed_out(f" (all {self.size} query workers were busy)") from None
        worker = seat[0]
        clean = False
        interrupted = False
        status: Mapping[str, Any] = {}
        try:
            if worker is None or worker.exitcode is not None:
                if worker is not None:
                    self._discard(worker)
                seat[0] = worker = self._spawn()
            status = self._exchange(worker, out, job, remaining, timed_out, location)
            clean = True
        except (KeyboardInterrupt, SystemExit):
            interrupted = True
            raise
        finally:
            if clean and not status.get("retire"):
                self._seats.put(seat)
            else:
                if worker is not None:
                    self._discard(worker)
                seat[0] = None
                if interrupted:
                    # Ctrl-C or exit: no replacement is started while the process ends (its
                    # start could outlive the interpreter); the next query starts one if any
                    self._seats.put(seat)
                else:
                    self._refill(seat)
        return _outcome(status, job, location, time.monotonic() - start)

    def _exchange(
        self,
        worker: _Worker,
        out: BinaryIO,
        job: QueryJob,
        remaining: Callable[[], float | None],
        timed_out: Callable[[str], QueryTimeoutError],
        location: str,
    ) -> Mapping[str, Any]:
        """Send ``job`` to ``worker`` and copy its answer to ``out``; the final status."""
        receiver = worker.answers

        def receive() -> bytes:
            left = remaining()
            if left is not None and (left <= 0 or not receiver.poll(left)):
                raise timed_out("")
            try:
                return receiver.recv_bytes()
            except EOFError:
                worker.popen.wait()
                if worker.exitcode == -signal.SIGABRT or _ran_out_of_memory(worker.err_path):
                    raise _memory_error(location, job) from None
                raise StoreError(
                    f"{location}: the query process ended without an answer "
                    f"(exit code {worker.exitcode}): {_tail(worker.err_path)}"
                ) from None

        payload = _payload(job)

        def send() -> None:
            try:
                worker.jobs.send_bytes(payload)
            except OSError as exc:
                raise StoreError(f"{location}: the query process is gone: {exc}") from exc

        if worker.version != job.version:
            # The worker reopens before it evaluates: no write of ours may run meanwhile.
            left = remaining()
            if not self._guard.acquire(timeout=-1 if left is None else left):
                raise timed_out(" (waiting for a write to end)")
            try:
                send()
                message = receive()
            finally:
                self._guard.release()
            if message != _OPENED:
                raise StoreError(f"{location}: the query process answered out of turn")
            worker.version = job.version
        else:
            send()
        while True:
            message = receive()
            if message[:1] == _DATA:
                out.write(memoryview(message)[1:])
            elif message[:1] == _END:
                status: Mapping[str, Any] = json.loads(message[1:])
                if status.get("error") == "store":
                    worker.version = None  # reopen before the next query
                return status

    async def run_async(
        self,
        write: Callable[[bytes], Awaitable[None]],
        job: QueryJob,
        *,
        limits: QueryLimits,
        location: str,
    ) -> QueryOutcome:
        """As :meth:`run`, awaited on the event loop: the answer goes to ``await write(chunk)``.

        No thread is involved while a worker is free: the job is written to the worker's pipe and
        its answer read as the pipe becomes readable. Cancelling the task kills the worker.
        """
        loop = asyncio.get_running_loop()
        start = time.monotonic()
        deadline = None if limits.timeout_s is None else start + limits.timeout_s
        job = replace(job, memory_bytes=job.memory_bytes or QUERY_MEMORY)

        def remaining() -> float | None:
            return None if deadline is None else max(0.0, deadline - time.monotonic())

        def timed_out(what: str) -> QueryTimeoutError:
            return QueryTimeoutError(
                f"{location}: the query was stopped at its time limit of "
                f"{limits.timeout_s:g} s{what}",
                limit_s=cast("float", limits.timeout_s),
            )

        try:
            seat = await self._seats.get_async(remaining())
        except queue.Empty:
            raise timed_out(f" (all {self.size} query workers were busy)") from None
        worker = seat[0]
        clean = False
        status: Mapping[str, Any] = {}
        try:
            if worker is None or worker.exitcode is not None:
                if worker is not None:
                    self._discard(worker)
                seat[0] = worker = await loop.run_in_executor(None, self._spawn)
            try:
                status = await asyncio.wait_for(
                    self._exchange_async(worker, write, job, location), remaining()
                )
            except TimeoutError:
                raise timed_out("") from None
            clean = True
        finally:
            if clean and not status.get("retire"):
                self._seats.put(seat)
            else:
                if worker is not None:
                    self._discard(worker)
                seat[0] = None
                self._refill(seat)
        return _outcome(status, job, location, time.monotonic() - start)

    async def _exchange_async(
        self,
        worker: _Worker,
        write: Callable[[bytes], Awaitable[None]],
        job: QueryJob,
        location: str,
    ) -> Mapping[str, Any]:
        frames = _Frames(worker.answers.fileno())
        payload = _payload(job)

        async def receive() -> bytes:
            message = await frames.recv()
            if message is not None:
                return message
            await asyncio.get_running_loop().run_in_executor(None, worker.popen.wait)
            if worker.exitcode == -signal.SIGABRT or _ran_out_of_memory(worker.err_path):
                raise _memory_error(location, job)
            raise StoreError(
                f"{location}: the query process ended without an answer "
                f"(exit code {worker.exitcode}): {_tail(worker.err_path)}"
            )

        def send() -> None:
            try:
                worker.jobs.send_bytes(payload)
            except OSError as exc:
                raise StoreError(f"{location}: the query process is gone: {exc}") from exc

        try:
            if worker.version != job.version:
                # The worker reopens before it evaluates: no write of ours may run meanwhile.
                while not self._guard.acquire(blocking=False):
                    await asyncio.sleep(0.002)  # writes are short; polling keeps this cancellable
                try:
                    send()
                    message = await receive()
                finally:
                    self._guard.release()
                if message != _OPENED:
                    raise StoreError(f"{location}: the query process answered out of turn")
                worker.version = job.version
            else:
                send()
            while True:
                message = await receive()
                if message[:1] == _DATA:
                    await write(message[1:])
                elif message[:1] == _END:
                    status: Mapping[str, Any] = json.loads(message[1:])
                    if status.get("error") == "store":
                        worker.version = None  # reopen before the next query
                    return status
        finally:
            frames.close()

    def close(self) -> None:
        """End every worker (those answering a query are killed); idempotent."""
        with self._lock:
            self._closed = True
            live = list(self._live)
            self._live.clear()
        for worker in live:
            worker.stop()


class _Frames:
    """Messages of a :class:`multiprocessing.connection.Connection` pipe, read on the event loop.

    The framing is the one ``Connection.send_bytes`` writes: a 4-byte big-endian length (-1 then
    an 8-byte length for huge messages), then the bytes. The descriptor is non-blocking while
    this reads it, and blocking again afterwards (for :meth:`QueryPool.run`).
    """

    def __init__(self, fd: int) -> None:
        self._fd = fd
        self._buffer = bytearray()
        self._eof = False
        os.set_blocking(fd, False)

    def _frame(self) -> bytes | None:
        buf = self._buffer
        if len(buf) < 4:
            return None
        (size,) = struct.unpack_from("!i", buf)
        head = 4
        if size == -1:
            if len(buf) < 12:
                return None
            (size,) = struct.unpack_from("!Q", buf, 4)
            head = 12
        if len(buf) < head + size:
            return None
        message = bytes(buf[head : head + size])
        del buf[: head + size]
        return message

    async def recv(self) -> bytes | None:
        """The next message; ``None`` at the end of the pipe."""
        loop = asyncio.get_running_loop()
        while True:
            message = self._frame()
            if message is not None:
                return message
            if self._eof:
                return None
            try:
                data = os.read(self._fd, 1 << 16)
            except BlockingIOError:
                ready: asyncio.Future[None] = loop.create_future()

                def wake(fut: asyncio.Future[None] = ready) -> None:
                    if not fut.done():
                        fut.set_result(None)

                loop.add_reader(self._fd, wake)
                try:
                    await ready
                finally:
                    loop.remove_reader(self._fd)
                continue
            if data:
                self._buffer += data
            else:
                self._eof = True

    def close(self) -> None:
        with contextlib.suppress(OSError):
            os.set_blocking(self._fd, True)


def run_bounded(
    out: BinaryIO,
    job: QueryJob,
    *,
    limits: QueryLimits,
    inherited: ox.Store,
    location: str,
) -> QueryOutcome:
    """Run ``job`` on ``inherited`` (an in-memory store) in a forked child, copy its answer to
    ``out``, kill the child at the deadline.

    Raises
    ------
    QuerySyntaxError, ResultFormatError
        The query is malformed, or ``format`` does not fit it (nothing written).
    QueryTimeoutError
        The deadline passed: the child was killed.
    QueryMemoryError
        The query needed more than the memory cap: the child was stopped.
    ResultLimitError
        The answer has more than ``max_rows`` rows (``max_rows`` were written).
    StoreError
        Evaluation failed, or the child died.
    """
    start = time.monotonic()
    deadline = None if limits.timeout_s is None else start + limits.timeout_s
    job = replace(job, memory_bytes=job.memory_bytes or QUERY_MEMORY)
    ctx = multiprocessing.get_context("fork")
    receiver, sender = ctx.Pipe(duplex=False)
    child = ctx.Process(
        target=_fork_child, args=(sender, job, inherited), daemon=True, name="intero-query"
    )
    child.start()
    sender.close()
    status: Mapping[str, Any] | None = None
    try:
        while status is None:
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and (remaining <= 0 or not receiver.poll(remaining)):
                raise QueryTimeoutError(
                    f"{location}: the query was stopped at its time limit of "
                    f"{limits.timeout_s:g} s",
                    limit_s=cast("float", limits.timeout_s),
                )
            try:
                message = receiver.recv_bytes()
            except EOFError:
                child.join()
                if child.exitcode == -signal.SIGABRT:  # how an allocation failure ends it
                    raise _memory_error(location, job) from None
                raise StoreError(
                    f"{location}: the query process ended without an answer "
                    f"(exit code {child.exitcode})"
                ) from None
            if message[:1] == _DATA:
                out.write(memoryview(message)[1:])
            else:
                status = json.loads(message[1:])
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        receiver.close()
    return _outcome(status, job, location, time.monotonic() - start)


def _outcome(
    status: Mapping[str, Any], job: QueryJob, location: str, seconds: float
) -> QueryOutcome:
    error = status.get("error")
    if error is None:
        return QueryOutcome(kind=status["kind"], rows=int(status["rows"]), seconds=seconds)
    if error == "limit":
        raise ResultLimitError(
            f"{location}: the answer has more than {job.max_rows} rows, the row limit; "
            f"the first {status['rows']} were written",
            max_rows=int(status["rows"]),
        )
    if error == "memory":
        raise _memory_error(location, job)
    if error == "syntax":
        raise syntax_error(str(status["message"]), job.query, source="<query>")
    if error == "format":
        raise ResultFormatError(str(status["message"]))
    raise StoreError(f"{location}: query failed: {status['message']}")


def _tail(path: str, size: int = 400) -> str:
    try:
        with Path(path).open("rb") as f:
            f.seek(max(0, f.seek(0, os.SEEK_END) - size))
            data = f.read()
    except OSError:
        return ""
    return " ".join(data.decode("utf-8", "replace").split())


def _ran_out_of_memory(path: str) -> bool:
    text = _tail(path, 4000)
    return "memory allocation of" in text or "bad_alloc" in text or "MemoryError" in text


def _memory_error(location: str, job: QueryJob) -> QueryMemoryError:
    mib = (job.memory_bytes or 0) >> 20
    return QueryMemoryError(
        f"{location}: the query needed more than {mib} MiB of memory and was stopped "
        "(a sort, grouping or DISTINCT over a very large intermediate result?)",
        limit_bytes=job.memory_bytes or 0,
    )
