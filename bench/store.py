"""Store benchmark: load time and query latency on the same generated site data, per backend.

Backends, in one run on the same machine and the same N-Triples bytes:
embedded Oxigraph in memory (the reference, ratio 1.00), Oxigraph on disk, rdflib's in-memory
``Graph`` (the peer named by the issue), and a Virtuoso endpoint started for the run (the same
way the test fixture does, :class:`kg._virtuoso.VirtuosoServer`).

Load: median wall time of ``--load-runs`` fresh loads (Virtuoso: the endpoint store's atomic
path: local parse, Graph Store Protocol upload into a staging graph, one ADD commit).
Queries: median latency of ``--query-runs`` executions (after one warm-up), results included
(SELECT over HTTP + JSON parsing for Virtuoso). Ratios are backend / Oxigraph-in-memory: > 1 is
slower.

Usage: ``.venv/bin/python bench/store.py [--triples 150000] [--no-virtuoso]``
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from importlib.metadata import version
from pathlib import Path

import numpy as np

from kg import OxigraphStore, Store
from kg._sparql_endpoint import SparqlEndpointStore
from kg._virtuoso import VirtuosoServer

NS = "https://w3id.org/intero/ns#"
SITE = "https://example.org/bench/site#"
XSD = "http://www.w3.org/2001/XMLSchema#"
RDF_TYPE = "http://www.w3.org/1999/02/22-rdf-syntax-ns#type"
LABEL = "http://www.w3.org/2000/01/rdf-schema#label"
TERRAIN = ["Mud", "Gravel", "LooseGravel", "Pothole", "Ramp", "WetConcrete", "Debris", "Puddle"]

PREFIX = f"PREFIX intero: <{NS}>\nPREFIX s: <{SITE}>\n"
QUERIES: dict[str, str] = {
    "lookup by subject": PREFIX + "SELECT ?p ?o WHERE { s:region1234 ?p ?o }",
    "join + FILTER": PREFIX
    + """SELECT ?r ?z ?limit WHERE {
  ?z intero:hasRegion ?r ; intero:speedLimit ?limit .
  ?r intero:hasTerrain intero:Mud ; intero:rowMin ?row .
  FILTER(?row >= 100 && ?row < 140 && ?limit < 1.0)
}""",
    "COUNT/GROUP BY": PREFIX
    + """SELECT ?t (COUNT(?r) AS ?n) (AVG(?c) AS ?cols) WHERE {
  ?r intero:hasTerrain ?t ; intero:colMin ?c .
} GROUP BY ?t ORDER BY ?t""",
}


def site_ntriples(n_triples: int, seed: int = 7) -> bytes:
    """Site-like data: zones with speed limits, cell regions with terrain, interventions."""
    rng = np.random.default_rng(seed)
    lines: list[str] = []

    def lit(value: object, dtype: str) -> str:
        return f'"{value}"^^<{XSD}{dtype}>'

    n_zones = 400
    for z in range(n_zones):
        zone = f"<{SITE}zone{z}>"
        lines += [
            f"{zone} <{RDF_TYPE}> <{NS}Zone> .",
            f'{zone} <{LABEL}> "Zone {z}" .',
            f"{zone} <{NS}speedLimit> {lit(round(float(rng.uniform(0.2, 2.0)), 2), 'double')} .",
        ]
    r = 0
    while len(lines) < n_triples * 0.9:
        region = f"<{SITE}region{r}>"
        row, col = int(rng.integers(0, 480)), int(rng.integers(0, 320))
        terrain = TERRAIN[int(rng.integers(0, len(TERRAIN)))]
        lines += [
            f"{region} <{RDF_TYPE}> <{NS}CellRegion> .",
            f"<{SITE}zone{r % n_zones}> <{NS}hasRegion> {region} .",
            f"{region} <{NS}rowMin> {lit(row, 'integer')} .",
            f"{region} <{NS}rowMax> {lit(row + int(rng.integers(0, 8)), 'integer')} .",
            f"{region} <{NS}colMin> {lit(col, 'integer')} .",
            f"{region} <{NS}colMax> {lit(col + int(rng.integers(0, 8)), 'integer')} .",
            f"{region} <{NS}hasTerrain> <{NS}{terrain}> .",
        ]
        r += 1
    i = 0
    while len(lines) < n_triples:
        act = f"<{SITE}intervention{i}>"
        lines += [
            f"{act} <{RDF_TYPE}> <{NS}Intervention> .",
            f'{act} <{NS}rationaleText> "slowed down: mud near zone {i % n_zones}" .',
            f"{act} <{NS}robotVelocity> {lit(round(float(rng.uniform(0, 1.5)), 3), 'double')} .",
            f'{act} <{NS}recordId> "rec-{i}" .',
        ]
        i += 1
    return ("\n".join(lines) + "\n").encode("utf-8")


def timed(fn: Callable[[], object]) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def median_time(fn: Callable[[], object], runs: int, budget_s: float = 20.0) -> tuple[float, int]:
    fn()  # warm-up
    times: list[float] = []
    spent = 0.0
    while len(times) < runs and (spent < budget_s or len(times) < 3):
        t = timed(fn)
        times.append(t)
        spent += t
    return statistics.median(times), len(times)


class Backend:
    name: str
    version: str

    def load(self, data: bytes) -> int:
        raise NotImplementedError

    def query(self, text: str) -> int:
        raise NotImplementedError

    def close(self) -> None:
        return None


class OxigraphBackend(Backend):
    def __init__(self, on_disk: bool) -> None:
        self.name = "Oxigraph (disk)" if on_disk else "Oxigraph (memory)"
        self.version = f"pyoxigraph {version('pyoxigraph')}"
        self._dir = Path(tempfile.mkdtemp(prefix="intero-bench-")) if on_disk else None
        self._n = 0
        self.store: Store | None = None

    def load(self, data: bytes) -> int:
        if self.store is not None:
            self.store.close()
        path = self._dir / f"s{self._n}" if self._dir else None
        self._n += 1
        self.store = OxigraphStore(path)
        return self.store.load(data, format="ntriples")

    def query(self, text: str) -> int:
        assert self.store is not None
        return len(self.store.select(text))

    def close(self) -> None:
        if self.store is not None:
            self.store.close()
        if self._dir:
            shutil.rmtree(self._dir, ignore_errors=True)


class RdflibBackend(Backend):
    def __init__(self) -> None:
        self.name = "rdflib Graph (memory)"
        self.version = f"rdflib {version('rdflib')}"
        self.graph: object = None

    def load(self, data: bytes) -> int:
        from rdflib import Graph

        graph = Graph()
        graph.parse(data=data, format="nt")
        self.graph = graph
        return len(graph)

    def query(self, text: str) -> int:
        return len(list(self.graph.query(text)))  # type: ignore[attr-defined]


class VirtuosoBackend(Backend):
    def __init__(self, server: VirtuosoServer) -> None:
        self.name = "Virtuoso endpoint"
        banner = server.isql("SELECT sys_stat('st_dbms_ver');").split()
        dbms = next((w for w in banner if w.startswith("07.") or w.startswith("7.")), "?")
        self.version = f"Virtuoso {dbms} (HTTP, SPARQL 1.1 Protocol)"
        self.store = SparqlEndpointStore(server.sparql_url, timeout=600.0)

    def load(self, data: bytes) -> int:
        self.store.clear()
        return self.store.load(data, format="ntriples", graph=SITE + "graph")

    def query(self, text: str) -> int:
        return len(self.store.select(text))

    def close(self) -> None:
        self.store.close()


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument("--triples", type=int, default=150_000)
    parser.add_argument("--load-runs", type=int, default=3)
    parser.add_argument("--query-runs", type=int, default=15)
    parser.add_argument("--no-virtuoso", action="store_true")
    args = parser.parse_args()

    data = site_ntriples(args.triples)
    n = data.count(b"\n")
    print(f"data: {n} triples of generated site data ({len(data) / 1e6:.1f} MB N-Triples, seed 7)")
    print(
        f"python {platform.python_version()}, {platform.machine()}, {platform.system()}, "
        f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}"
    )

    server: VirtuosoServer | None = None
    backends: list[Backend] = [OxigraphBackend(False), OxigraphBackend(True), RdflibBackend()]
    if not args.no_virtuoso:
        server = VirtuosoServer()
        server.start()
    try:
        if server is not None:
            backends.append(VirtuosoBackend(server))
        results: dict[str, dict[str, float]] = {}
        rows_seen: dict[str, dict[str, int]] = {}
        for b in backends:
            loads = []
            for _ in range(args.load_runs):
                loads.append(timed(lambda b=b: b.load(data)))
            results[b.name] = {"load": statistics.median(loads)}
            rows_seen[b.name] = {}
            for qname, text in QUERIES.items():
                t, _runs = median_time(lambda b=b, text=text: b.query(text), args.query_runs)
                results[b.name][qname] = t
                rows_seen[b.name][qname] = b.query(text)
            print(f"  measured {b.name}", flush=True)
        ref = results[backends[0].name]
        cols = ["load", *QUERIES]
        header = f"{'backend':<24}{'version':<44}" + "".join(f"{c:>24}" for c in cols)
        print()
        print(header)
        print("-" * len(header))
        for b in backends:
            cells = []
            for c in cols:
                value = results[b.name][c]
                shown = f"{value:.2f} s" if c == "load" else f"{value * 1e3:.2f} ms"
                cells.append(f"{shown} (x{value / ref[c]:.2f})")
            print(f"{b.name:<24}{b.version:<44}" + "".join(f"{c:>24}" for c in cells))
        print()
        print("rows returned (must agree):")
        for b in backends:
            print(f"  {b.name:<24}" + "  ".join(f"{q}={rows_seen[b.name][q]}" for q in QUERIES))
        agree = all(rows_seen[b.name] == rows_seen[backends[0].name] for b in backends)
        print(
            f"load = median of {args.load_runs}; queries = median of up to {args.query_runs}"
            f" runs after a warm-up; ratio = backend / Oxigraph (memory)"
        )
        return 0 if agree else 1
    finally:
        for b in backends:
            b.close()
        if server is not None:
            server.stop()


if __name__ == "__main__":
    sys.exit(main())
