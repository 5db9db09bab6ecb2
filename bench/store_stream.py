"""Bounded queries: memory while a 5-million-row answer streams to a file, and timeout overshoot.

Data: ``--subjects`` (default 2237) triples ``<s_i> <p> i``; the cross join
``SELECT ?a ?b { ?a <p> ?x . ?b <p> ?y }`` answers subjects² rows (2237² = 5,004,169).

Streaming: each case runs in a fresh interpreter (so peak RSS is its own) on the same on-disk
store, writing to a file in a temp folder, and reports wall time, the peak RSS of the process
that called ``Store.query_to`` and of the query child (``getrusage``). The peer, in the same run
on the same store, is pyoxigraph's own streaming serialiser (``QuerySolutions.serialize`` to a
file, Rust, in process); the old path (``Store.select`` then CSV, everything in memory) is shown
at ``--old-rows`` rows for reference. The bound checked is ``--bound-mb`` (300 MB) per process.

Timeout: a sort over a 9M-row cross join (Oxigraph spends minutes before its first row) with
limits of 1, 2 and 5 s, ``--timeout-runs`` runs each, disk and memory stores: the median and
worst overshoot past the limit.

Usage: ``.venv/bin/python bench/store_stream.py [--subjects 2237] [--bound-mb 300]``
"""

from __future__ import annotations

import argparse
import io
import json
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

from kg import OxigraphStore, QueryLimits, QueryTimeoutError

E = "http://example.org/bench/"
XSD_INTEGER = "http://www.w3.org/2001/XMLSchema#integer"
CROSS = f"SELECT ?a ?b WHERE {{ ?a <{E}p> ?x . ?b <{E}p> ?y }}"
CROSS_CONSTRUCT = f"CONSTRUCT {{ ?a <{E}q> ?b }} WHERE {{ ?a <{E}p> ?x . ?b <{E}p> ?y }}"
RUNAWAY = "SELECT ?a ?b ?c WHERE { ?a ?p ?o . ?b ?q ?r . ?c ?x ?y FILTER(?o + ?r + ?y < 0) }"


def _ntriples(subjects: int) -> str:
    return "".join(f'<{E}s{i}> <{E}p> "{i}"^^<{XSD_INTEGER}> .\n' for i in range(subjects))


def _fill(path: Path, subjects: int) -> None:
    store = OxigraphStore(path)
    store.load(_ntriples(subjects), format="ntriples")
    store.close()


def _case(store_dir: str, case: str, out_path: str, rows: int) -> None:
    """One measured case, in this (fresh) process; prints one JSON line."""
    start = time.monotonic()
    written = 0
    if case.startswith("query_to:"):
        fmt = case.split(":", 1)[1]
        store = OxigraphStore(store_dir)
        query = CROSS_CONSTRUCT + f" LIMIT {rows}" if fmt == "ntriples" else CROSS
        with Path(out_path).open("wb") as out:
            outcome = store.query_to(
                out, query, format=fmt, limits=QueryLimits(timeout_s=None, max_rows=None)
            )
        written = outcome.rows
        store.close()
    elif case == "pyoxigraph:csv":
        import pyoxigraph as ox

        db = ox.Store.read_only(store_dir)
        result = db.query(CROSS)
        assert isinstance(result, ox.QuerySolutions)
        with Path(out_path).open("wb") as out:
            result.serialize(out, format=ox.QueryResultsFormat.CSV)
        written = -1
    elif case == "old:select+csv":
        store = OxigraphStore(store_dir)
        answer = store.select(CROSS + f" LIMIT {rows}")
        buf = io.StringIO()
        for row in answer.rows:
            buf.write(f"{row['a']},{row['b']}\r\n")
        Path(out_path).write_text(buf.getvalue(), encoding="utf-8")
        written = len(answer.rows)
        store.close()
    seconds = time.monotonic() - start
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    child = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    size = Path(out_path).stat().st_size
    print(
        json.dumps({"rows": written, "s": seconds, "own_mb": own, "child_mb": child, "bytes": size})
    )


def _run_case(store_dir: Path, case: str, tmp: Path, rows: int) -> dict[str, float]:
    out = tmp / "answer.out"
    done = subprocess.run(
        [
            sys.executable,
            __file__,
            "--case",
            case,
            "--store",
            str(store_dir),
            "--out",
            str(out),
            "--old-rows",
            str(rows),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    out.unlink(missing_ok=True)
    result: dict[str, float] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def _overshoots(store: OxigraphStore, limit: float, runs: int) -> list[float]:
    """Seconds past ``limit`` at which the runaway query was stopped, per run."""
    got = []
    for _ in range(runs):
        start = time.monotonic()
        try:
            store.query_to(io.BytesIO(), RUNAWAY, format="csv", limits=QueryLimits(timeout_s=limit))
        except QueryTimeoutError:
            got.append(time.monotonic() - start - limit)
        else:
            raise SystemExit(f"the runaway query finished within {limit} s: use more data")
    return got


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument("--subjects", type=int, default=2237)
    parser.add_argument("--bound-mb", type=float, default=300.0)
    parser.add_argument("--old-rows", type=int, default=500_000)
    parser.add_argument("--timeout-runs", type=int, default=3)
    parser.add_argument("--case", help=argparse.SUPPRESS)
    parser.add_argument("--store", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.case:
        _case(args.store, args.case, args.out, args.old_rows)
        return 0

    print(
        f"python {platform.python_version()}, pyoxigraph {version('pyoxigraph')}, "
        f"{platform.machine()} {platform.system()}"
    )
    ok = True
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        store_dir = tmp / "store"
        _fill(store_dir, args.subjects)
        rows = args.subjects**2
        print(
            f"\nstreaming {rows:,} rows to a file (bound: {args.bound_mb:.0f} MB RSS per process)"
        )
        print(
            f"{'case':<22}{'rows':>11}{'seconds':>9}{'MB/s':>7}{'caller MB':>11}{'child MB':>10}"
            f"{'vs peer':>9}"
        )
        peer = _run_case(store_dir, "pyoxigraph:csv", tmp, rows)
        cases = ["query_to:csv", "query_to:tsv", "query_to:json", "query_to:xml"]
        results = {c: _run_case(store_dir, c, tmp, rows) for c in cases}
        # CONSTRUCT: Oxigraph keeps every distinct triple to drop duplicates (not bounded here).
        results[f"construct nt @{args.old_rows // 1000}k"] = _run_case(
            store_dir, "query_to:ntriples", tmp, args.old_rows
        )
        results["pyoxigraph:csv (peer)"] = peer
        results[f"old:select+csv @{args.old_rows // 1000}k"] = _run_case(
            store_dir, "old:select+csv", tmp, args.old_rows
        )
        for name, r in results.items():
            mbs = r["bytes"] / r["s"] / 1e6
            ratio = r["s"] / peer["s"]
            shown_rows = f"{int(r['rows']):,}" if r["rows"] >= 0 else f"{rows:,}"
            print(
                f"{name:<22}{shown_rows:>11}{r['s']:>9.1f}{mbs:>7.0f}{r['own_mb']:>11.0f}"
                f"{r['child_mb']:>10.0f}{ratio:>9.2f}"
            )
            if name.startswith("query_to"):
                ok = ok and r["own_mb"] < args.bound_mb and r["child_mb"] < args.bound_mb
                ok = ok and int(r["rows"]) == rows

        print(
            f"\ntimeout overshoot past the limit ({args.timeout_runs} runs each; runaway: "
            "a filter no row passes over a 27-billion-row cross join)"
        )
        print(f"{'store':<8}{'limit s':>8}{'median s':>10}{'worst s':>9}")
        _fill(tmp / "runaway", 3000)
        memory = OxigraphStore()
        memory.load(_ntriples(3000), format="ntriples")
        for label, store in (("disk", OxigraphStore(tmp / "runaway")), ("memory", memory)):
            for limit in (1.0, 2.0, 5.0):
                got = _overshoots(store, limit, args.timeout_runs)
                print(f"{label:<8}{limit:>8.1f}{statistics.median(got):>10.3f}{max(got):>9.3f}")
                ok = ok and max(got) < 1.0
            store.close()
    print("\nPASS" if ok else "\nFAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
