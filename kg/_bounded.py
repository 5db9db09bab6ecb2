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
(:data:`QUERY_MEMORY`) is the worker's size when it was set plus the cap, set again after a reopen
and whenever the worker grew (:func:`worker_main`).
"""

from __future__ import annotations

__all__ = ["QUERY_MEMORY", "QueryJob", "QueryPool", "run_bounded", "worker_main"]

import asyncio
import collections
import contextlib
import faulthandler
import functools
import gc
import json
import logging
import marshal
import math
import multiprocessing
import os
import queue
import resource
import select
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Awaitable, Callable, Mapping
from dataclasses import dataclass, replace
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
_SIZE = struct.Struct("!I")  # of the status in an ``E`` message
# A worker sets its memory cap again when its peak size grew by this much since it last did.
_RECAP_GROWTH = 16 << 20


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


def _answer(
    db_of: Callable[[bool], ox.Store], job: QueryJob, emit: Callable[[bytes], None]
) -> dict[str, Any]:
    """Evaluate ``job`` on ``db_of(reopen)``, stream its answer to ``emit``; the status."""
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


def _peak_rss() -> int:
    """This process's peak resident size in bytes (a system call; /proc/self/status costs a
    file read, measured at a third of a worker's time per point query)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss << 10


def _child_setup() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C stops the child at once, too
    faulthandler.disable()  # an abort at the memory limit is reported by the parent


class _Answer:
    """A child's side of one answer: ``D`` chunks, then one ``E`` message with the status.

    The last chunk is held back and travels in the ``E`` message, so a small answer is one
    write and one wake-up of the parent.
    """

    def __init__(self, conn: Connection) -> None:
        self._conn = conn
        self._last = b""

    def emit(self, chunk: bytes) -> None:
        if self._last:
            self._conn.send_bytes(_DATA + self._last)
        self._last = chunk

    def end(self, status: Mapping[str, Any]) -> bool:
        """Send the status and the held chunk; ``False`` when the parent is gone."""
        text = json.dumps(status).encode("utf-8")
        try:
            self._conn.send_bytes(b"".join((_END, _SIZE.pack(len(text)), text, self._last)))
        except OSError:
            return False  # the parent is gone or stopped reading
        return True


def _ending(message: bytes) -> tuple[Mapping[str, Any], memoryview]:
    """The status of an ``E`` message and the last chunk of the answer it carries."""
    (size,) = _SIZE.unpack_from(message, 1)
    head = 1 + _SIZE.size
    return json.loads(message[head : head + size]), memoryview(message)[head + size :]


def _take(
    message: bytes, write: Callable[[memoryview], object], location: str
) -> Mapping[str, Any] | None:
    """Pass a ``D`` or ``E`` message's bytes to ``write``; the status once the answer ended."""
    if message[:1] == _DATA:
        write(memoryview(message)[1:])
        return None
    if message[:1] != _END:
        raise StoreError(f"{location}: the query process answered out of turn")
    status, last = _ending(message)
    if last:
        write(last)
    return status


# -- in-memory store: a fork per query ----------------------------------------------------------


def _fork_child(conn: Connection, job: QueryJob, inherited: ox.Store) -> None:
    """A forked child's whole life: evaluate, stream ``D`` chunks, end with one ``E`` status."""
    _child_setup()
    if job.memory_bytes is not None:
        _cap_memory(job.memory_bytes)
    answer = _Answer(conn)
    try:
        status = _answer(lambda _reopen: inherited, job, answer.emit)
    except OSError:
        return  # the parent stopped reading
    answer.end(status)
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


def _payload(job: QueryJob) -> bytes:
    # marshal: the fields are strings, numbers and tuples of them, and it keeps tuples (JSON's
    # lists had to be turned back, a tenth of a worker's time per point query). It takes no str
    # subclass (an IRI), hence the str() of each.
    def strs(items: tuple[str, ...] | None) -> tuple[str, ...] | None:
        return None if items is None else tuple(map(str, items))

    return marshal.dumps(
        (
            None if job.path is None else str(job.path),
            str(job.query),
            str(job.format),
            job.max_rows,
            strs(job.default_graphs),
            strs(job.named_graphs),
            _plain_pairs(job.prefixes),
            job.memory_bytes,
            None if job.version is None else str(job.version),
        )
    )


@functools.lru_cache(maxsize=8)
def _plain_pairs(pairs: tuple[tuple[str, str], ...]) -> tuple[tuple[str, str], ...]:
    return tuple((str(k), str(v)) for k, v in pairs)  # the same few prefix tables every time


def _job_from_payload(data: bytes) -> QueryJob:
    return QueryJob(*marshal.loads(data))  # noqa: S302 -- from our own parent, over a private pipe


def worker_main(path: str, jobs_fd: int, answers_fd: int) -> None:
    """Entry of a worker interpreter: jobs from ``jobs_fd``, answers on ``answers_fd``.

    Per job: reopen the store when its version changed (then send ``O``), stream ``D`` chunks,
    end with one ``E`` status (``"retire": true`` when this worker stops after it).

    The memory cap (the size then plus ``memory_bytes``) is set again after a reopen, for a new
    ``memory_bytes``, and when the worker's peak size grew by :data:`_RECAP_GROWTH` since it was
    last set; a worker whose peak grew by :data:`RETIRE_GROWTH` over its life retires.
    """
    _child_setup()
    jobs = Connection(jobs_fd, writable=False)
    answers = Connection(answers_fd, readable=False)
    db: ox.Store | None = None
    version: str | None = None
    start_peak: int | None = None  # after the first open: the size of a worker at rest
    capped: tuple[int, int] | None = None  # (peak size, memory_bytes) when the cap was set

    def open_db(reopen: bool) -> ox.Store:
        nonlocal db, capped
        if db is None or reopen:
            db, capped = None, None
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
            job = _job_from_payload(jobs.recv_bytes())
        except (EOFError, OSError):
            return  # the parent closed the pool, or is gone
        answer = _Answer(answers)
        try:
            if db is None or job.version != version:
                try:
                    open_db(True)
                    version = job.version
                    if start_peak is None:
                        start_peak = _peak_rss()
                    answers.send_bytes(_OPENED)
                except (OSError, RuntimeError) as exc:
                    db, version = None, None
                    answers.send_bytes(_OPENED)
                    answer.end({"error": "store", "message": f"cannot open: {exc}"})
                    continue
            if job.memory_bytes is not None:
                peak = _peak_rss()
                if (
                    capped is None
                    or capped[1] != job.memory_bytes
                    or peak > capped[0] + _RECAP_GROWTH
                ):
                    _cap_memory(job.memory_bytes)
                    capped = (peak, job.memory_bytes)
            status = _answer(open_db, job, answer.emit)
        except OSError:
            return  # the parent stopped reading this answer: it kills us, or will
        retire = status.get("error") == "memory" or _peak_rss() - (start_peak or 0) > RETIRE_GROWTH
        if retire:
            status = {**status, "retire": True}
        if not answer.end(status) or retire:
            return


class _Frames:
    """The messages of a :class:`multiprocessing.connection.Connection` pipe, read with a
    deadline, blocking (:meth:`recv`) or on the event loop (:meth:`recv_async`).

    The framing is the one ``Connection.send_bytes`` writes: a 4-byte big-endian length (-1 then
    an 8-byte length for huge messages), then the bytes. The descriptor stays non-blocking.
    """

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self._buffer = bytearray()
        self._eof = False
        os.set_blocking(fd, False)
        self._poll = select.poll()
        self._poll.register(fd, select.POLLIN)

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

    def _read(self) -> bool:
        """Read what the pipe holds; ``False`` when it holds nothing yet."""
        try:
            data = os.read(self.fd, 1 << 16)
        except BlockingIOError:
            return False
        if data:
            self._buffer += data
        else:
            self._eof = True
        return True

    def _next(self, deadline: float | None) -> tuple[bool, bytes | None, float | None]:
        """What :meth:`recv` can tell without waiting: ``(True, message, None)`` with the next
        message (``None`` at the end of the pipe), else ``(False, None, wait)``: the seconds left
        to wait for the pipe (``None``: no deadline). Raises ``TimeoutError`` past ``deadline``."""
        while True:
            message = self._frame()
            if message is not None or self._eof:
                return True, message, None
            if self._read():
                continue
            wait = None if deadline is None else deadline - time.monotonic()
            if wait is not None and wait <= 0:
                raise TimeoutError
            return False, None, wait

    def recv(self, deadline: float | None) -> bytes | None:
        """The next message; ``None`` at the end of the pipe.

        Raises ``TimeoutError`` when none came by ``deadline`` (``time.monotonic()``).
        """
        while True:
            done, message, wait = self._next(deadline)
            if done:
                return message
            self._poll.poll(None if wait is None else max(1, math.ceil(wait * 1000)))

    async def recv_async(self, deadline: float | None) -> bytes | None:
        """:meth:`recv` on the running event loop (no thread waits)."""
        loop = asyncio.get_running_loop()
        while True:
            done, message, wait = self._next(deadline)
            if done:
                return message
            ready: asyncio.Future[bool] = loop.create_future()
            loop.add_reader(self.fd, _settle, ready, True)
            timer = None if wait is None else loop.call_later(wait, _settle, ready, False)
            try:
                readable = await ready
            finally:
                loop.remove_reader(self.fd)
                if timer is not None:
                    timer.cancel()
            if not readable:
                raise TimeoutError


def _settle(future: asyncio.Future[bool], value: bool) -> None:
    if not future.done():
        future.set_result(value)


class _Worker:
    """One warm worker process, its job pipe and the frames of its answers."""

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
        self.frames = _Frames(answers_read)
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
            os.close(self.frames.fd)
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


class _Call:
    """One query on a :class:`QueryPool`: everything :meth:`QueryPool.run` and
    :meth:`QueryPool.run_async` share (the deadline, the seat and its worker, the answer's
    messages, what becomes of the worker), so the two differ only in how they wait."""

    def __init__(self, pool: QueryPool, job: QueryJob, limits: QueryLimits, location: str) -> None:
        self.pool = pool
        self.start = time.monotonic()
        self.limit = limits.timeout_s
        self.deadline = None if self.limit is None else self.start + self.limit
        self.job = job if job.memory_bytes else replace(job, memory_bytes=QUERY_MEMORY)
        self.location = location
        self.seat: _Seat = [None]
        self.status: Mapping[str, Any] = {}

    def remaining(self) -> float | None:
        return None if self.deadline is None else max(0.0, self.deadline - time.monotonic())

    def timed_out(self, what: str = "") -> QueryTimeoutError:
        return QueryTimeoutError(
            f"{self.location}: the query was stopped at its time limit of {self.limit:g} s{what}",
            limit_s=cast("float", self.limit),
        )

    def busy(self) -> QueryTimeoutError:
        return self.timed_out(f" (all {self.pool.size} query workers were busy)")

    def seated(self, seat: _Seat) -> _Worker | None:
        """Take ``seat``; its live worker, or ``None`` when one must be started (``spawned``)."""
        self.seat = seat
        worker = seat[0]
        if worker is not None and worker.exitcode is not None:
            self.pool._discard(worker)
            seat[0] = worker = None
        return worker

    def spawned(self, worker: _Worker) -> _Worker:
        self.seat[0] = worker
        return worker

    @property
    def worker(self) -> _Worker:
        worker = self.seat[0]
        assert worker is not None
        return worker

    def reopens(self) -> bool:
        """Whether the worker reopens the store first (no write of ours may run meanwhile)."""
        return self.worker.version != self.job.version

    def send(self) -> None:
        try:
            self.worker.jobs.send_bytes(_payload(self.job))
        except OSError as exc:
            raise StoreError(f"{self.location}: the query process is gone: {exc}") from exc

    def opened(self, message: bytes | None) -> None:
        """The worker's first message after a reopen."""
        if message is None:
            raise self.lost()
        if message != _OPENED:
            raise StoreError(f"{self.location}: the query process answered out of turn")
        self.worker.version = self.job.version

    def take(self, message: bytes | None, write: Callable[[memoryview], object]) -> bool:
        """Hand ``message``'s bytes to ``write``; whether the answer ended (then ``status``)."""
        if message is None:
            raise self.lost()
        status = _take(message, write, self.location)
        if status is None:
            return False
        if status.get("error") == "store":
            self.worker.version = None  # reopen before the next query
        self.status = status
        return True

    def lost(self) -> QueryMemoryError | StoreError:
        """Why the worker's pipe ended without an answer (call once it is reaped)."""
        worker = self.worker
        worker.popen.wait()
        if worker.exitcode == -signal.SIGABRT or _ran_out_of_memory(worker.err_path):
            return _memory_error(self.location, self.job)
        return StoreError(
            f"{self.location}: the query process ended without an answer "
            f"(exit code {worker.exitcode}): {_tail(worker.err_path)}"
        )

    def release(self, *, clean: bool, interrupted: bool) -> None:
        """Give the seat back: its worker if the answer ended well, else a replacement."""
        seat = self.seat
        if clean and not self.status.get("retire"):
            self.pool._seats.put(seat)
            return
        if seat[0] is not None:
            self.pool._discard(seat[0])
        seat[0] = None
        if interrupted:
            # Ctrl-C or exit: no replacement is started while the process ends (its start
            # could outlive the interpreter); the next query starts one if any
            self.pool._seats.put(seat)
        else:
            self.pool._refill(seat)

    def outcome(self) -> QueryOutcome:
        return _outcome(self.status, self.job, self.location, time.monotonic() - self.start)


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
        call = _Call(self, job, limits, location)
        try:
            seat = self._seats.get(timeout=call.remaining())
        except queue.Empty:
            raise call.busy() from None
        clean = interrupted = False
        try:
            worker = call.seated(seat) or call.spawned(self._spawn())
            try:
                if call.reopens():
                    left = call.remaining()
                    if not self._guard.acquire(timeout=-1 if left is None else left):
                        raise call.timed_out(" (waiting for a write to end)")
                    try:
                        call.send()
                        call.opened(worker.frames.recv(call.deadline))
                    finally:
                        self._guard.release()
                else:
                    call.send()
                while not call.take(worker.frames.recv(call.deadline), out.write):
                    pass
            except TimeoutError:
                raise call.timed_out() from None
            clean = True
        except (KeyboardInterrupt, SystemExit):
            interrupted = True
            raise
        finally:
            call.release(clean=clean, interrupted=interrupted)
        return call.outcome()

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
        call = _Call(self, job, limits, location)
        try:
            seat = await self._seats.get_async(call.remaining())
        except queue.Empty:
            raise call.busy() from None
        chunks: list[bytes] = []
        clean = False
        try:
            worker = call.seated(seat)
            if worker is None:
                loop = asyncio.get_running_loop()
                worker = call.spawned(await loop.run_in_executor(None, self._spawn))
            try:
                if call.reopens():
                    while not self._guard.acquire(blocking=False):
                        if call.remaining() == 0:
                            raise call.timed_out(" (waiting for a write to end)")
                        await asyncio.sleep(
                            0.002
                        )  # writes are short; polling keeps this cancellable
                    try:
                        call.send()
                        call.opened(await self._received(worker, call))
                    finally:
                        self._guard.release()
                else:
                    call.send()
                while True:
                    message = await self._received(worker, call)
                    done = call.take(message, lambda view: chunks.append(bytes(view)))
                    for chunk in chunks:
                        await write(chunk)
                    chunks.clear()
                    if done:
                        break
            except TimeoutError:
                raise call.timed_out() from None
            clean = True
        finally:
            call.release(clean=clean, interrupted=False)
        return call.outcome()

    @staticmethod
    async def _received(worker: _Worker, call: _Call) -> bytes | None:
        message = await worker.frames.recv_async(call.deadline)
        if message is None:  # reap it off the loop: lost() then reads its exit code
            await asyncio.get_running_loop().run_in_executor(None, worker.popen.wait)
        return message

    def close(self) -> None:
        """End every worker (those answering a query are killed); idempotent."""
        with self._lock:
            self._closed = True
            live = list(self._live)
            self._live.clear()
        for worker in live:
            worker.stop()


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
    frames = _Frames(receiver.fileno())
    status: Mapping[str, Any] | None = None
    try:
        while status is None:
            try:
                message = frames.recv(deadline)
            except TimeoutError:
                raise QueryTimeoutError(
                    f"{location}: the query was stopped at its time limit of "
                    f"{limits.timeout_s:g} s",
                    limit_s=cast("float", limits.timeout_s),
                ) from None
            if message is None:
                child.join()
                if child.exitcode == -signal.SIGABRT:  # how an allocation failure ends it
                    raise _memory_error(location, job)
                raise StoreError(
                    f"{location}: the query process ended without an answer "
                    f"(exit code {child.exitcode})"
                )
            status = _take(message, out.write, location)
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
