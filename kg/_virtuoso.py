"""Start and stop a private Virtuoso server (Debian ``virtuoso-opensource``) for tests and benches.

The server lives in its own folder with its own ``virtuoso.ini``, listens on free 127.0.0.1 ports
only, and is stopped (killed if it does not stop) when the context manager exits.
"""

from __future__ import annotations

__all__ = ["VirtuosoError", "VirtuosoServer", "find_virtuoso"]

import contextlib
import logging
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path
from types import TracebackType

from kg.errors import StoreError

logger = logging.getLogger(__name__)

_INI = """\
[Database]
DatabaseFile       = {d}/virtuoso.db
ErrorLogFile       = {d}/virtuoso.log
LockFile           = {d}/virtuoso.lck
TransactionFile    = {d}/virtuoso.trx
xa_persistent_file = {d}/virtuoso.pxa
ErrorLogLevel      = 7
FileExtend         = 200
MaxCheckpointRemap = 2000
Striping           = 0
TempStorage        = TempDatabase

[TempDatabase]
DatabaseFile       = {d}/virtuoso-temp.db
TransactionFile    = {d}/virtuoso-temp.trx
MaxCheckpointRemap = 2000
Striping           = 0

[Parameters]
ServerPort               = 127.0.0.1:{sql_port}
LiteMode                 = 0
DisableUnixSocket        = 1
DisableTcpSocket         = 0
MaxClientConnections     = 10
CheckpointInterval       = 60
O_DIRECT                 = 0
CaseMode                 = 2
MaxStaticCursorRows      = 5000
CheckpointAuditTrail     = 0
AllowOSCalls             = 0
SchedulerInterval        = 10
DirsAllowed              = ., {d}
ThreadCleanupInterval    = 0
ThreadThreshold          = 10
ResourcesCleanupInterval = 0
FreeTextBatchSize        = 100000
SingleCPU                = 0
PrefixResultNames        = 0
RdfFreeTextRulesSize     = 100
IndexTreeMaps            = 64
MaxQueryMem              = 1G
VectorSize               = 1000
MaxVectorSize            = 1000000
AdjustVectorSize         = 0
ThreadsPerQuery          = 2
AsyncQueueMaxThreads     = 10
NumberOfBuffers          = {buffers}
MaxDirtyBuffers          = {dirty}

[HTTPServer]
ServerPort                  = 127.0.0.1:{http_port}
ServerRoot                  = {d}/vsp
MaxClientConnections        = 10
DavRoot                     = DAV
EnabledDavVSP               = 0
HTTPProxyEnabled            = 0
TempASPXDir                 = 0
ServerThreads               = 10
MaxKeepAlives               = 10
KeepAliveTimeout            = 10
MaxCachedProxyConnections   = 10
ProxyConnectionCacheTimeout = 15
HTTPThreadSize              = 280000
HttpPrintWarningsInOutput   = 0
Charset                     = UTF-8
EnabledGzipContent          = 0

[Client]
SQL_PREFETCH_ROWS  = 100
SQL_PREFETCH_BYTES = 16000
SQL_QUERY_TIMEOUT  = 0
SQL_TXN_TIMEOUT    = 0

[URIQA]
DynamicLocal = 0
DefaultHost  = 127.0.0.1:{http_port}

[SPARQL]
ResultSetMaxRows           = {max_rows}
MaxQueryCostEstimationTime = 0
MaxQueryExecutionTime      = 0
DeferInferenceRulesInit    = 1
"""

# What the test user may do: SPARQL updates through /sparql (the anonymous "SPARQL" user), and
# write access for "nobody" so /sparql-graph-crud (the Graph Store Protocol) accepts POST/PUT.
_SETUP_SQL = (
    'GRANT SPARQL_UPDATE TO "SPARQL";',
    "DB.DBA.RDF_DEFAULT_USER_PERMS_SET ('nobody', 7);",
)


class VirtuosoError(StoreError):
    """Virtuoso is not installed, did not start, or a setup command failed."""


def find_virtuoso() -> tuple[str, str]:
    """Paths of ``virtuoso-t`` and ``isql-vt``.

    Raises
    ------
    VirtuosoError
        When either is missing (``make test`` installs ``virtuoso-opensource``).
    """
    server = shutil.which("virtuoso-t")
    isql = shutil.which("isql-vt") or shutil.which("isql")
    if server is None or isql is None:
        raise VirtuosoError(
            "virtuoso-t / isql-vt not found: install Debian's virtuoso-opensource "
            "(`make test` does it when run as root: apt-get install virtuoso-opensource)"
        )
    return server, isql


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class VirtuosoServer:
    """A Virtuoso server in ``folder`` (a fresh temporary one by default), on 127.0.0.1 only.

    Use as a context manager; ``sparql_url`` and ``crud_url`` are ready inside it.

    Parameters
    ----------
    folder
        Where the database files go; removed on exit when the server created it.
    startup_timeout
        Seconds to wait for the HTTP listener.
    buffers
        Virtuoso ``NumberOfBuffers`` (8 KiB pages kept in memory).
    result_set_max_rows
        Virtuoso ``[SPARQL] ResultSetMaxRows``: the most rows (or triples) one query answer holds;
        larger answers are cut to it. Default 10M; a stock Debian ``virtuoso.ini`` has 10000.

    Raises
    ------
    VirtuosoError
        On entry, when Virtuoso is missing or does not answer within ``startup_timeout``.
    """

    def __init__(
        self,
        folder: str | Path | None = None,
        *,
        startup_timeout: float = 90.0,
        buffers: int = 170000,
        result_set_max_rows: int = 10_000_000,
    ) -> None:
        self._given = Path(folder) if folder is not None else None
        self._folder: Path | None = None
        self._startup_timeout = startup_timeout
        self._buffers = buffers
        self._max_rows = result_set_max_rows
        self._proc: subprocess.Popen[bytes] | None = None
        self.sql_port = 0
        self.http_port = 0

    # -- addresses ------------------------------------------------------------------------------

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.http_port}"

    @property
    def sparql_url(self) -> str:
        return f"{self.base_url}/sparql"

    @property
    def crud_url(self) -> str:
        return f"{self.base_url}/sparql-graph-crud"

    @property
    def folder(self) -> Path:
        assert self._folder is not None, "server not started"
        return self._folder

    # -- life cycle -----------------------------------------------------------------------------

    def __enter__(self) -> VirtuosoServer:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()

    def start(self) -> None:
        """Write the ini, start ``virtuoso-t`` in the foreground and wait until it answers."""
        server, _ = find_virtuoso()
        self._folder = self._given or Path(tempfile.mkdtemp(prefix="intero-virtuoso-"))
        self._folder.mkdir(parents=True, exist_ok=True)
        (self._folder / "vsp").mkdir(exist_ok=True)
        self.sql_port, self.http_port = _free_port(), _free_port()
        while self.http_port == self.sql_port:
            self.http_port = _free_port()
        ini = self._folder / "virtuoso.ini"
        ini.write_text(
            _INI.format(
                d=self._folder,
                sql_port=self.sql_port,
                http_port=self.http_port,
                buffers=self._buffers,
                dirty=self._buffers * 3 // 4,
                max_rows=self._max_rows,
            ),
            encoding="utf-8",
        )
        log = (self._folder / "stdout.log").open("wb")
        try:
            self._proc = subprocess.Popen(  # noqa: S603 - fixed argv, no shell
                [server, "+foreground", "+configfile", str(ini)],
                cwd=self._folder,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        finally:
            log.close()
        logger.info("virtuoso pid %d in %s on %s", self._proc.pid, self._folder, self.base_url)
        try:
            self._wait_ready()
            for statement in _SETUP_SQL:
                try:
                    self.isql(statement)
                except VirtuosoError as exc:
                    if "already have role" not in str(exc):  # a restart on the same database
                        raise
        except BaseException:
            self.stop()
            raise

    def _wait_ready(self) -> None:
        deadline = time.monotonic() + self._startup_timeout
        query = urllib.parse.urlencode({"query": "ASK {}"})
        url = f"{self.sparql_url}?{query}"
        while time.monotonic() < deadline:
            assert self._proc is not None
            if self._proc.poll() is not None:
                raise VirtuosoError(
                    f"virtuoso-t exited with {self._proc.returncode}: {self._log_tail()}"
                )
            try:
                with urllib.request.urlopen(url, timeout=2) as resp:  # noqa: S310 - 127.0.0.1 only
                    if resp.status == 200:
                        return
            except (urllib.error.URLError, OSError):
                pass
            time.sleep(0.2)
        raise VirtuosoError(
            f"virtuoso did not answer at {self.sparql_url} within {self._startup_timeout:.0f} s: "
            f"{self._log_tail()}"
        )

    def _log_tail(self) -> str:
        if self._folder is None:
            return ""
        path = self._folder / "virtuoso.log"
        try:
            return " | ".join(path.read_text(errors="replace").splitlines()[-8:])
        except OSError:
            return "(no log)"

    def isql(self, statement: str, *, timeout: float = 120.0) -> str:
        """Run one SQL statement as ``dba`` through ``isql-vt``; returns its output.

        Raises
        ------
        VirtuosoError
            When isql fails or reports an error.
        """
        _, isql = find_virtuoso()
        try:
            done = subprocess.run(  # noqa: S603 - fixed argv, no shell
                [isql, f"127.0.0.1:{self.sql_port}", "dba", "dba", f"exec={statement}"],
                capture_output=True,
                timeout=timeout,
                check=False,
            )
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise VirtuosoError(f"isql failed on {statement!r}: {exc}") from exc
        out = done.stdout.decode(errors="replace") + done.stderr.decode(errors="replace")
        if done.returncode != 0 or "*** Error" in out:
            raise VirtuosoError(f"isql failed on {statement!r}: {out.strip()}")
        return out

    def kill(self) -> None:
        """SIGKILL the server (a crash, for tests); the folder stays, ``start()`` recovers it."""
        proc, self._proc = self._proc, None
        if proc is not None and proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)

    def stop(self) -> None:
        """Stop the server (SIGTERM, then SIGKILL after 15 s) and remove a folder it created."""
        proc, self._proc = self._proc, None
        if proc is not None and proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=10)
        if self._folder is not None and self._given is None:
            shutil.rmtree(self._folder, ignore_errors=True)
        self._folder = None if self._given is None else self._folder
