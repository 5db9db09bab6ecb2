"""In-process ``/plan`` timing on the service bench's case, without HTTP: where the time goes.

The store is the one ``bench/service.py`` serves (``--triples`` generated site triples plus the
example site on a 128 x 128 grid); the request is its ``PLAN_REQUEST`` (two robots, with
knowledge), planned by :func:`service.usecases.plan.plan`. Prints the cold request (fresh
caches), the first request after a write (one triple inserted: what follows every ingested
rationale), the median and p99 of ``--requests`` warm ones, and with ``--profile`` the top of a
cProfile of the warm requests (``--profile-write``: of the request after the write).

Usage: ``.venv/bin/python bench/plan_profile.py [--triples 100000] [--requests 20] [--profile]``
"""

from __future__ import annotations

import argparse
import cProfile
import importlib.util
import pstats
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType

HERE = Path(__file__).resolve().parent
# bench/service.py would shadow the service package when this runs as a script from bench/
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE]

from kg import OxigraphStore  # noqa: E402


def _bench_service() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_service", HERE / "service.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--triples", type=int, default=100_000, help="0: the site files alone")
    parser.add_argument("--requests", type=int, default=20)
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--profile-write", action="store_true")
    parser.add_argument("--store", type=Path, help="reuse (or create) the store at this path")
    args = parser.parse_args()

    from service.schemas.plan import PlanRequest
    from service.usecases import plan as usecase

    bench = _bench_service()
    folder = Path(tempfile.mkdtemp(prefix="intero-plan-profile-"))
    try:
        location = args.store or folder / "store"
        fresh = not location.exists()
        store = OxigraphStore(location)
        if fresh:
            if args.triples:
                store.load(bench._site_ntriples(args.triples), format="ntriples", graph=bench.GRAPH)
            for f in bench.site_files(folder):
                store.load(f)
        req = PlanRequest.model_validate(bench.PLAN_REQUEST)
        t0 = time.perf_counter()
        doc = usecase.plan(lambda: store, req)
        cold = time.perf_counter() - t0
        # Any write changes the store's state: the next request reads (and compiles) again.
        store.update(
            "INSERT DATA { <https://example.org/bench/write> "
            "<http://www.w3.org/2000/01/rdf-schema#comment> 'a write' }"
        )
        wprof = cProfile.Profile() if args.profile_write else None
        t0 = time.perf_counter()
        if wprof is not None:
            wprof.enable()
        usecase.plan(lambda: store, req)
        if wprof is not None:
            wprof.disable()
        after_write = time.perf_counter() - t0
        warm: list[float] = []
        prof = cProfile.Profile() if args.profile else None
        for _ in range(args.requests):
            t0 = time.perf_counter()
            if prof is not None:
                prof.enable()
            usecase.plan(lambda: store, req)
            if prof is not None:
                prof.disable()
            warm.append(time.perf_counter() - t0)
        warm.sort()
        sys.stdout.write(
            f"{args.triples} triples + site; cold {cold * 1000:.1f} ms; after a write "
            f"{after_write * 1000:.1f} ms; warm p50 "
            f"{statistics.median(warm) * 1000:.1f} ms, p99 "
            f"{warm[min(len(warm) - 1, int(0.99 * len(warm)))] * 1000:.1f} ms "
            f"({len(warm)} requests); makespan {doc.makespan}\n"
        )
        if wprof is not None:
            pstats.Stats(wprof, stream=sys.stdout).sort_stats("cumulative").print_stats(35)
        if prof is not None:
            pstats.Stats(prof, stream=sys.stdout).sort_stats("cumulative").print_stats(35)
        store.close()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
