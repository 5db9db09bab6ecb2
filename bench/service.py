"""Service benchmark: ``/sparql`` against Oxigraph's own server and Virtuoso, and a load test.

Same data (the site-like N-Triples of ``bench/store.py``), same client (httpx, async, the same
concurrency), same run, each server in its own process on 127.0.0.1:

- intero: ``intero --store DIR serve`` (embedded Oxigraph on disk; 30 s, 1M rows per query), once
  with ``INTERO_QUERY_ISOLATION=thread`` and once with ``process`` (``Store.query_to``);
- Oxigraph: ``oxigraph serve --union-default-graph --timeout-s 30`` (the ``oxigraph`` wheel,
  pinned in constraints.txt);
- Virtuoso: Debian's ``virtuoso-t`` started as the tests start it (:mod:`kg._virtuoso`).

Queries (a fresh random subject per request, JSON results): a point query (all properties of one
region) and a join (the terrain of one zone's regions). Each measurement runs ``--requests``
requests or ``--budget`` seconds, whichever ends first, after a warm-up. ``--rounds`` short rounds
are interleaved across servers (the order reversed every other round), so each ratio compares
measurements seconds apart under the same load from the rest of the machine (the load average
is printed per round). Ratios: intero's requests per second / the peer's in the same round
(> 1: intero is faster), their median over rounds (and the range), for intero in the query
isolation modes of ``--isolation`` (``process``, the default: a warm worker process per query,
stopped at its deadline; ``thread``: evaluated in the server process).

Only some parts: ``--parts sparql`` (the ratios), ``--parts plan``, ``--parts load``.

``/plan`` (intero alone: no peer plans): the example site (``examples/site``) on a 128 x 128 grid,
two robots crossing it, with the store's knowledge (zones, hazards, interventions, tasks), sent
one after the other; p50/p99 of ``--plan-requests`` requests after a warm-up.

Then a bounded load test on intero alone (``--load-requests`` mixed requests: point queries,
joins, /health, /graphs) reporting throughput and p50/p99 latency.

Usage: ``.venv/bin/python bench/service.py [--triples 100000] [--no-virtuoso]``
"""

from __future__ import annotations

import argparse
import asyncio
import importlib.util
import os
import platform
import random
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import httpx

from kg._sparql_endpoint import SparqlEndpointStore
from kg._virtuoso import VirtuosoServer

HERE = Path(__file__).resolve().parent
EXAMPLE = HERE.parent / "examples" / "site"
RIVERSIDE = "https://example.org/site/riverside#"
PLAN_REQUEST = {
    "site": RIVERSIDE + "riverside",
    "use_knowledge": True,
    "robots": [
        {"id": RIVERSIDE + "amr1", "start": [5, 90], "goal": [120, 20]},
        {"id": RIVERSIDE + "amr2", "start": [120, 10], "goal": [6, 100]},
    ],
}
BIN = Path(sys.executable).parent
NS = "https://w3id.org/intero/ns#"
SITE = "https://example.org/bench/site#"
GRAPH = SITE + "graph"


def _site_ntriples(n: int) -> bytes:
    spec = importlib.util.spec_from_file_location("bench_store", HERE / "store.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    data: bytes = module.site_ntriples(n)
    return data


def point_query(rng: random.Random, regions: int) -> str:
    return f"SELECT ?p ?o WHERE {{ <{SITE}region{rng.randrange(regions)}> ?p ?o }}"


def join_query(rng: random.Random, _regions: int) -> str:
    return (
        f"SELECT ?r ?t WHERE {{ <{SITE}zone{rng.randrange(400)}> <{NS}hasRegion> ?r . "
        f"?r <{NS}hasTerrain> ?t }}"
    )


QUERIES: dict[str, Callable[[random.Random, int], str]] = {
    "point query": point_query,
    "join": join_query,
}


def _default_workers() -> int:
    from kg import OxigraphStore

    store = OxigraphStore(Path(tempfile.mkdtemp(prefix="intero-bench-w-")) / "s")
    try:
        return store._pool.size if store._pool is not None else 0
    finally:
        store.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def _wait(url: str, proc: subprocess.Popen[bytes] | None, timeout: float = 120) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc is not None and proc.poll() is not None:
            raise RuntimeError(f"{url}: the server exited with {proc.returncode}")
        try:
            httpx.get(url, params={"query": "ASK {}"}, timeout=2)
            return
        except httpx.TransportError:
            time.sleep(0.1)
    raise RuntimeError(f"{url} did not answer within {timeout} s")


_TICK = os.sysconf("SC_CLK_TCK")


def _cpu_tree(pid: int) -> float:
    """User + system CPU seconds of ``pid`` and its living descendants (from /proc)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        own = (int(fields[11]) + int(fields[12])) / _TICK  # all its threads, ended ones too
        tasks = list(Path(f"/proc/{pid}/task").iterdir())
    except (OSError, ValueError, IndexError):
        return 0.0  # it ended
    kids: list[int] = []
    for task in tasks:
        try:
            kids += [int(k) for k in (task / "children").read_text().split()]
        except OSError:
            continue  # a thread that ended meanwhile (a server's per-request threads)
    return own + sum(_cpu_tree(k) for k in kids)


@dataclass
class Server:
    name: str
    version: str
    url: str
    proc: subprocess.Popen[bytes] | None = None
    stop: Callable[[], None] | None = None
    pid: int | None = None  # whose CPU time (and its children's) is the server's

    def cpu_seconds(self) -> float | None:
        """CPU time of the server's process and its children so far (``None``: unknown)."""
        pid = self.pid if self.pid is not None else (self.proc.pid if self.proc else None)
        return None if pid is None else _cpu_tree(pid)

    def close(self) -> None:
        if self.proc is not None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        if self.stop is not None:
            self.stop()


def site_files(folder: Path) -> list[Path]:
    """The example site's files, its grid enlarged to 128 x 128 cells (zones stay put)."""
    ttl = (EXAMPLE / "site.ttl").read_text(encoding="utf-8")
    for old, new in (
        ("intero:rows 80 ;", "intero:rows 128 ;"),
        ("intero:cols 120 ;", "intero:cols 128 ;"),
    ):
        if old not in ttl:
            raise RuntimeError(f"examples/site/site.ttl no longer holds {old!r}")
        ttl = ttl.replace(old, new)
    site = folder / "site-128.ttl"
    site.write_text(ttl, encoding="utf-8")
    return [site, *(EXAMPLE / f for f in ("robots.ttl", "interventions.ttl", "tasks.ttl"))]


def start_intero(folder: Path, data: Path, isolation: str) -> Server:
    store = folder / f"intero-store-{isolation}"
    subprocess.run(
        [str(BIN / "intero"), "--store", str(store), "load", str(data), "--graph", GRAPH],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    subprocess.run(
        [str(BIN / "intero"), "--store", str(store), "load", *map(str, site_files(folder))],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    port = _free_port()
    env = {**os.environ, "INTERO_LOG_LEVEL": "WARNING", "INTERO_QUERY_ISOLATION": isolation}
    proc = subprocess.Popen(
        [str(BIN / "intero"), "--store", str(store), "serve", "--port", str(port)], env=env
    )
    url = f"http://127.0.0.1:{port}/sparql"
    _wait(url, proc)
    name = f"intero ({isolation})"
    return Server(
        name, f"intero {version('intero')}, INTERO_QUERY_ISOLATION={isolation}", url, proc
    )


def start_oxigraph(folder: Path, data: Path) -> Server:
    location = folder / "oxigraph-store"
    exe = str(BIN / "oxigraph")
    subprocess.run(
        [exe, "load", "--location", str(location), "--file", str(data), "--graph", GRAPH],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    port = _free_port()
    proc = subprocess.Popen(
        [
            exe,
            "serve",
            "--location",
            str(location),
            "--bind",
            f"127.0.0.1:{port}",
            "--union-default-graph",
            "--timeout-s",
            "30",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    url = f"http://127.0.0.1:{port}/query"
    _wait(url, proc)
    return Server("Oxigraph server", f"oxigraph {version('oxigraph')}", url, proc)


def start_virtuoso(folder: Path, data: bytes) -> Server:
    server = VirtuosoServer(folder / "virtuoso")
    server.start()
    banner = server.isql("SELECT sys_stat('st_dbms_ver');").split()
    dbms = next((w for w in banner if w.startswith(("07.", "7."))), "?")
    store = SparqlEndpointStore(server.sparql_url, timeout=600.0)
    store.load(data, format="ntriples", graph=GRAPH)
    store.close()
    proc = server._proc  # only its pid, for the CPU column
    return Server(
        "Virtuoso",
        f"Virtuoso {dbms}",
        server.sparql_url,
        stop=server.stop,
        pid=proc.pid if proc is not None else None,
    )


@dataclass
class Measured:
    requests: int
    seconds: float
    latencies: list[float]
    errors: int
    cpu: float | None = None  # the server's CPU seconds over the measurement

    @property
    def rps(self) -> float:
        return self.requests / self.seconds

    def pct(self, q: float) -> float:
        ordered = sorted(self.latencies)
        return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def _client(concurrency: int) -> httpx.AsyncClient:
    limits = httpx.Limits(max_connections=concurrency, max_keepalive_connections=concurrency)
    headers = {"Accept": "application/sparql-results+json"}
    return httpx.AsyncClient(limits=limits, timeout=60, headers=headers)


async def _drive(
    make: Callable[[int], tuple[str, str, dict[str, str]]],
    *,
    requests: int,
    budget: float,
    concurrency: int,
    client: httpx.AsyncClient | None = None,
) -> Measured:
    """``make(i)`` gives (method, url, params) of request ``i``; ``concurrency`` in flight (on
    ``client``, kept open between measurements, or a new one)."""
    if client is None:
        async with _client(concurrency) as fresh:
            return await _drive(
                make, requests=requests, budget=budget, concurrency=concurrency, client=fresh
            )
    latencies: list[float] = []
    errors = 0
    next_i = 0
    start = time.perf_counter()

    async def worker() -> None:
        nonlocal next_i, errors
        while next_i < requests and time.perf_counter() - start < budget:
            i = next_i
            next_i += 1
            method, url, params = make(i)
            t0 = time.perf_counter()
            r = await client.request(method, url, params=params)
            await r.aread()
            latencies.append(time.perf_counter() - t0)
            if r.status_code != 200:
                errors += 1

    await asyncio.gather(*(worker() for _ in range(concurrency)))
    return Measured(len(latencies), time.perf_counter() - start, latencies, errors)


async def measure_rounds(
    servers: list[Server],
    query: Callable[[random.Random, int], str],
    regions: int,
    args: argparse.Namespace,
) -> dict[str, list[Measured]]:
    """``args.rounds`` measurements of ``query`` per server, interleaved (the order reversed
    every other round), each server on its own client kept open (warm connections)."""
    rng = random.Random(11)
    clients = {s.name: _client(args.concurrency) for s in servers}
    out: dict[str, list[Measured]] = {s.name: [] for s in servers}
    try:
        for s in servers:

            def make(_i: int, url: str = s.url) -> tuple[str, str, dict[str, str]]:
                return "GET", url, {"query": query(rng, regions)}

            await _drive(  # warm-up
                make, requests=20, budget=10, concurrency=args.concurrency, client=clients[s.name]
            )
        for r in range(args.rounds):
            for s in servers if r % 2 == 0 else servers[::-1]:

                def make(_i: int, url: str = s.url) -> tuple[str, str, dict[str, str]]:
                    return "GET", url, {"query": query(rng, regions)}

                cpu0 = s.cpu_seconds()
                m = await _drive(
                    make,
                    requests=args.requests,
                    budget=args.budget,
                    concurrency=args.concurrency,
                    client=clients[s.name],
                )
                cpu1 = s.cpu_seconds()
                if cpu0 is not None and cpu1 is not None:
                    m.cpu = cpu1 - cpu0
                out[s.name].append(m)
    finally:
        for c in clients.values():
            await c.aclose()
    return out


def measure_plan(server: Server, args: argparse.Namespace) -> Measured:
    """``/plan`` requests one after the other (a planner uses a core; concurrency 1)."""
    url = server.url.removesuffix("/sparql") + "/plan"
    latencies: list[float] = []
    errors = 0
    with httpx.Client(timeout=300) as client:
        first = client.post(url, json=PLAN_REQUEST)
        if first.status_code != 200:
            raise RuntimeError(f"/plan answered {first.status_code}: {first.text[:500]}")
        start = time.perf_counter()
        for _ in range(args.plan_requests):
            t0 = time.perf_counter()
            r = client.post(url, json=PLAN_REQUEST)
            latencies.append(time.perf_counter() - t0)
            errors += r.status_code != 200
    return Measured(len(latencies), time.perf_counter() - start, latencies, errors)


def load_test(server: Server, regions: int, args: argparse.Namespace) -> Measured:
    base = server.url.removesuffix("/sparql")
    rng = random.Random(5)

    def make(i: int) -> tuple[str, str, dict[str, str]]:
        k = i % 10
        if k < 6:
            return "GET", server.url, {"query": point_query(rng, regions)}
        if k < 8:
            return "GET", server.url, {"query": join_query(rng, regions)}
        if k < 9:
            return "GET", f"{base}/health", {}
        return "GET", f"{base}/graphs", {}

    return asyncio.run(
        _drive(make, requests=args.load_requests, budget=600, concurrency=args.concurrency)
    )


def _load() -> str:
    """The 1, 5 and 15 minute load averages (other work on the machine skews every server)."""
    one, five, fifteen = os.getloadavg()
    return f"load {one:.2f} {five:.2f} {fifteen:.2f}"


def bench_sparql(servers: list[Server], regions: int, args: argparse.Namespace) -> None:
    """Interleaved short rounds per query; ratios of the pooled rates (all requests / all
    seconds of each server) and the median and range of the same-round ratios."""
    ox = "Oxigraph server"
    peers = [s for s in servers if not s.name.startswith("intero")]
    rows = []
    for qname, query in QUERIES.items():
        runs = asyncio.run(measure_rounds(servers, query, regions, args))
        if ox in runs:
            each = [a.rps / b.rps for a, b in zip(runs[servers[0].name], runs[ox], strict=True)]
            print(
                f"# {qname}: {servers[0].name} / Oxigraph per round: "
                + " ".join(f"{x:.2f}" for x in each)
                + f"; {_load()}",
                flush=True,
            )
        rows.append((qname, runs))
    print()
    head = "".join(f" {'/ ' + p.name.split()[0]:>12}" for p in peers)
    print(
        f"{'query':<12} {'server':<18} {'req/s':>9} {'p50 ms':>8} {'p99 ms':>8} "
        f"{'errors':>6} {'cpu ms':>7}{head}   (pooled over rounds [median of same-round "
        "ratios; range]; cpu ms: the server's CPU per request, its worker processes included)"
    )

    def pooled(ms: list[Measured]) -> float:
        return sum(m.requests for m in ms) / sum(m.seconds for m in ms)

    for qname, runs in rows:
        for s in servers:
            ms = runs[s.name]
            p50 = statistics.median(m.pct(0.5) for m in ms) * 1000
            p99 = statistics.median(m.pct(0.99) for m in ms) * 1000
            errors = sum(m.errors for m in ms)
            ratios = ""
            if s.name.startswith("intero"):
                for p in peers:
                    each = [a.rps / b.rps for a, b in zip(ms, runs[p.name], strict=True)]
                    ratio = pooled(ms) / pooled(runs[p.name])
                    ratios += (
                        f" {ratio:>11.2f}x [{statistics.median(each):.2f};"
                        f" {min(each):.2f}-{max(each):.2f}]"
                    )
            used = [m.cpu for m in ms if m.cpu is not None]
            per = sum(used) / sum(m.requests for m in ms) * 1000
            cpu = f"{per:>7.3f}" if len(used) == len(ms) else f"{'-':>7}"
            print(
                f"{qname:<12} {s.name:<18} {pooled(ms):>9.1f} {p50:>8.2f} {p99:>8.2f} "
                f"{errors:>6} {cpu}{ratios}"
            )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--triples", type=int, default=100_000)
    parser.add_argument("--requests", type=int, default=2000, help="per measurement, at most")
    parser.add_argument("--budget", type=float, default=1.0, help="seconds per measurement")
    parser.add_argument(
        "--rounds",
        type=int,
        default=20,
        help="/sparql rounds: many short ones, the servers' order reversed every other round, so "
        "each ratio compares measurements seconds apart (the machine's load drifts)",
    )
    parser.add_argument("--concurrency", type=int, default=4)
    parser.add_argument("--load-requests", type=int, default=3000)
    parser.add_argument("--plan-requests", type=int, default=20)
    parser.add_argument("--no-virtuoso", action="store_true")
    parser.add_argument(
        "--parts",
        default="sparql,plan,load",
        help="comma-separated: sparql (the /sparql ratios), plan (/plan), load (the load test)",
    )
    parser.add_argument(
        "--isolation",
        default="process,thread",
        help="intero's INTERO_QUERY_ISOLATION modes to measure (the first is used for /plan "
        "and the load test)",
    )
    args = parser.parse_args()
    parts = set(args.parts.split(","))
    modes = args.isolation.split(",")

    data = _site_ntriples(args.triples)
    regions = sum(1 for line in data.splitlines() if line.endswith(b"CellRegion> ."))
    folder = Path(tempfile.mkdtemp(prefix="intero-bench-service-"))
    nt = folder / "data.nt"
    nt.write_bytes(data)
    servers: list[Server] = []
    try:
        for mode in modes:  # the first: the default configuration
            servers.append(start_intero(folder, nt, mode))
        if "sparql" in parts:
            servers.append(start_oxigraph(folder, nt))
            if not args.no_virtuoso and shutil.which("virtuoso-t"):
                servers.append(start_virtuoso(folder, data))
        print(f"# {platform.platform()}, Python {platform.python_version()}, {os.cpu_count()} cpus")
        print(
            f"# {args.triples} triples, {regions} regions; httpx {version('httpx')}, "
            f"concurrency {args.concurrency}, {args.rounds} rounds; {_load()}"
        )
        print(
            f"# intero in its default configuration unless named: INTERO_QUERY_ISOLATION=process, "
            f"{_default_workers()} query workers, query timeout 30 s, 1M rows; uvicorn "
            f"{version('uvicorn')}, uvloop {version('uvloop')}, httptools {version('httptools')}"
        )
        for s in servers:
            print(f"#   {s.name}: {s.version} at {s.url}")
        if "sparql" in parts:
            bench_sparql(servers, regions, args)
        if "plan" in parts:
            plan = measure_plan(servers[0], args)
            print(
                f"{'/plan':<12} {servers[0].name:<18} {plan.rps:>9.1f} "
                f"{plan.pct(0.5) * 1000:>8.2f} {plan.pct(0.99) * 1000:>8.2f} {plan.errors:>6}   "
                f"(128 x 128 site, 2 robots, knowledge; goal p50 < 100 ms; {plan.requests} "
                f"requests one at a time)"
            )
        if "load" in parts:
            print()
            m = load_test(servers[0], regions, args)
            print(
                f"load test ({servers[0].name}, {m.requests} mixed requests: 60% point, 20% join, "
                f"10% /health, 10% /graphs; concurrency {args.concurrency}): "
                f"{m.rps:.1f} req/s, p50 {m.pct(0.5) * 1000:.2f} ms, "
                f"p99 {m.pct(0.99) * 1000:.2f} ms, {m.errors} errors; {_load()}"
            )
    finally:
        for s in servers:
            s.close()
        shutil.rmtree(folder, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
