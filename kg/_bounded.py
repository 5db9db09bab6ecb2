"""Bounded queries on the embedded store: evaluation in a child process, stopped at the deadline.

Oxigraph evaluates a query in Rust without returning to Python (a sort over a cross join can
spend minutes before its first row, with the GIL released), so a check between rows cannot stop
it. Instead the query runs in a child process that streams the serialised answer back through a
pipe; the parent copies it to the caller's stream and kills the child at the deadline
(measured: stopped within a few milliseconds of the limit, tests/kg/test_query_limits.py).

- An on-disk store: the child is a fresh interpreter (``sys.executable``; it imports pyoxigraph
  and this module only, not the ``kg`` package, about 0.1 s) that opens the directory with
  ``pyoxigraph.Store.read_only`` while the parent keeps its read-write handle. (Not
  ``multiprocessing``'s fork server: its children re-import the caller's ``__main__``; not a
  fork of this process: RocksDB's own threads may hold locks the copy would wait for.)
  Oxigraph calls a read-only open next to a *writing* process
  undefined; reads concurrent with writes in this process may then fail (``StoreError``), they
  cannot damage the store (the child writes nothing).
- An in-memory store: the child is a plain ``fork`` of this process and reads the inherited copy.

The row limit is enforced by the child's writer (it stops after ``max_rows`` rows, closes the
document and reports it), so a large answer never crosses the pipe.
"""

from __future__ import annotations

__all__ = ["QueryJob", "child_main", "run_bounded"]

import faulthandler
import json
import logging
import multiprocessing
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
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
# Heap a query's child may take beyond what it starts with; a sort over a cross join grows
# without bound until the deadline otherwise (measured: 4.9 GB in 90 s, issue 10).
QUERY_MEMORY = 2 << 30
_DATA = b"D"
_END = b"E"


@dataclass(frozen=True, slots=True)
class QueryJob:
    """One query for a child: the store directory (``None``: the inherited in-memory store)."""

    path: str | None
    query: str
    format: str
    max_rows: int | None
    default_graphs: tuple[str, ...] | None = None
    named_graphs: tuple[str, ...] | None = None
    prefixes: tuple[tuple[str, str], ...] = ()
    memory_bytes: int | None = None  # None: QUERY_MEMORY
    stderr_path: str | None = None  # where the child's stderr goes (Oxigraph's abort message)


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


def _child(conn: Connection, job: QueryJob, inherited: ox.Store | None) -> None:
    """The child's whole life: evaluate, stream ``D`` chunks, end with one ``E`` status."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C stops the child at once, too
    faulthandler.disable()  # an abort at the memory limit is reported by the parent
    if job.stderr_path is not None:
        with Path(job.stderr_path).open("ab") as err:
            os.dup2(err.fileno(), 2)
    if job.memory_bytes is not None:
        _cap_memory(job.memory_bytes)

    def emit(chunk: bytes) -> None:
        conn.send_bytes(_DATA + chunk)

    status: dict[str, Any]
    sink = Sink(emit)
    try:
        db = inherited if job.path is None else ox.Store.read_only(job.path)
        assert db is not None
        kind, rows = _evaluate(db, job, sink)
        status = {"kind": kind, "rows": rows}
    except RowLimitReached as exc:
        status = {"error": "limit", "rows": exc.rows}
    except ResultFormatError as exc:
        status = {"error": "format", "message": str(exc)}
    except SyntaxError as exc:
        status = {"error": "syntax", "message": str(exc)}
    except MemoryError:
        status = {"error": "memory"}
    except (OSError, RuntimeError, ValueError, TypeError) as exc:
        status = {"error": "store", "message": f"{type(exc).__name__}: {exc}"}
    try:
        conn.send_bytes(_END + json.dumps(status).encode("utf-8"))
    except OSError:
        pass  # the parent is gone or stopped reading
    finally:
        conn.close()


def _cap_memory(extra: int) -> None:
    """Limit this process's data segment to its current size plus ``extra`` bytes.

    Past it, Oxigraph's allocator aborts the process ("memory allocation of N bytes failed"),
    which the parent reports as :class:`QueryMemoryError`.
    """
    try:
        with Path("/proc/self/status").open(encoding="ascii") as status:
            data = next(int(ln.split()[1]) * 1024 for ln in status if ln.startswith("VmData:"))
        _, hard = resource.getrlimit(resource.RLIMIT_DATA)
        soft = data + extra if hard == resource.RLIM_INFINITY else min(hard, data + extra)
        resource.setrlimit(resource.RLIMIT_DATA, (soft, hard))
    except (OSError, ValueError, StopIteration):
        logger.debug("could not limit the query's memory", exc_info=True)


# The child interpreter imports ``kg`` as a bare namespace: kg/__init__ (and what it pulls in) is
# not needed to evaluate a query.
_BOOT = (
    "import sys, types\n"
    "pkg = types.ModuleType('kg'); pkg.__path__ = [sys.argv[1]]; sys.modules['kg'] = pkg\n"
    "from kg._bounded import child_main\n"
    "child_main(int(sys.argv[2]))\n"
)


def child_main(fd: int) -> None:
    """Entry of the child interpreter: the job as JSON on stdin, the answer on pipe ``fd``."""
    spec = json.loads(sys.stdin.buffer.read())
    for key in ("default_graphs", "named_graphs", "prefixes"):
        if spec[key] is not None:
            spec[key] = tuple(tuple(x) if isinstance(x, list) else x for x in spec[key])
    _child(Connection(fd, readable=False), QueryJob(**spec), None)


class _Child:
    """The running child: a subprocess (on-disk store) or a fork (in-memory store)."""

    def __init__(self, job: QueryJob, inherited: ox.Store | None) -> None:
        self._popen: subprocess.Popen[bytes] | None = None
        self._fork: multiprocessing.process.BaseProcess | None = None
        if job.path is None:
            ctx = multiprocessing.get_context("fork")
            self.receiver, sender = ctx.Pipe(duplex=False)
            self._fork = ctx.Process(
                target=_child, args=(sender, job, inherited), daemon=True, name="intero-query"
            )
            self._fork.start()
            sender.close()
            return
        read_fd, write_fd = os.pipe()
        self.receiver = Connection(read_fd, writable=False)
        try:
            self._popen = subprocess.Popen(  # noqa: S603 -- our own interpreter and code
                [sys.executable, "-c", _BOOT, str(_KG_DIR), str(write_fd)],
                stdin=subprocess.PIPE,
                pass_fds=(write_fd,),
            )
        finally:
            os.close(write_fd)
        assert self._popen.stdin is not None
        with self._popen.stdin as stdin:
            stdin.write(json.dumps(asdict(job)).encode("utf-8"))

    @property
    def exitcode(self) -> int | None:
        if self._popen is not None:
            return self._popen.poll()
        return self._fork.exitcode if self._fork is not None else None

    def stop(self) -> None:
        """Kill the child if it still runs, and reap it."""
        if self._popen is not None:
            if self._popen.poll() is None:
                self._popen.kill()
            self._popen.wait()
        elif self._fork is not None:
            if self._fork.is_alive():
                self._fork.kill()
            self._fork.join()
        self.receiver.close()


def run_bounded(
    out: BinaryIO,
    job: QueryJob,
    *,
    limits: QueryLimits,
    inherited: ox.Store | None = None,
    location: str,
) -> QueryOutcome:
    """Run ``job`` in a child process, copy its answer to ``out``, stop it at the deadline.

    Raises
    ------
    QuerySyntaxError, ResultFormatError
        The query is malformed, or ``format`` does not fit it (nothing written).
    QueryTimeoutError
        The deadline passed: the child was killed.
    ResultLimitError
        The answer has more than ``max_rows`` rows (``max_rows`` were written).
    StoreError
        Evaluation failed, or the child died.
    """
    start = time.monotonic()
    deadline = None if limits.timeout_s is None else start + limits.timeout_s
    status: Mapping[str, Any] | None = None
    err_fd, err_path = tempfile.mkstemp(prefix="intero-query-", suffix=".err")
    os.close(err_fd)
    job = replace(job, stderr_path=err_path, memory_bytes=job.memory_bytes or QUERY_MEMORY)
    try:
        child = _Child(job, inherited)
    except BaseException:
        Path(err_path).unlink(missing_ok=True)
        raise
    receiver = child.receiver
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
                child.stop()
                if _ran_out_of_memory(err_path):
                    raise _memory_error(location, job) from None
                raise StoreError(
                    f"{location}: the query process ended without an answer "
                    f"(exit code {child.exitcode}): {_tail(err_path)}"
                ) from None
            if message[:1] == _DATA:
                out.write(memoryview(message)[1:])
            else:
                status = json.loads(message[1:])
    finally:
        child.stop()
        Path(err_path).unlink(missing_ok=True)
    seconds = time.monotonic() - start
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
        data = Path(path).read_bytes()[-size:]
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
