"""Make the first plan of a fresh process fast: build the kernels ahead of time, warm the JIT cache.

Run at install time: ``python -m planner.warmup`` (add ``--no-aot`` to skip the ahead-of-time
build). It

1. compiles ``planner/_kernels.py`` with ``numba.pycc`` for this machine's CPU into
   ``planner/_astar_aot*.so`` and records the source hash in ``planner/_astar_aot.hash`` (a later
   edit of the kernels makes the build stale, and :mod:`planner.astar` falls back to the JIT);
2. runs the JIT kernels once so numba's on-disk cache holds them too (the fallback path), and
   the multi-robot space-time kernels and the LaCAM kernels (:mod:`planner.lacam`) likewise.

Without a C compiler step 1 fails with a warning and the JIT path is used.
"""

from __future__ import annotations

__all__ = ["build_aot", "main"]

import argparse
import importlib
import logging
import sys
import time
import warnings
from pathlib import Path
from typing import Any

from planner import astar

logger = logging.getLogger(__name__)


def build_aot(output_dir: Path | None = None) -> bool:
    """Compile the kernels ahead of time; False (and a warning) when that is not possible."""
    out = output_dir or Path(astar.__file__).parent
    try:
        # Typed as Any: numba's own annotations are partial.
        pycc: Any = importlib.import_module("numba.pycc")
        types: Any = importlib.import_module("numba.types")
        from planner import _kernels
    except ImportError as exc:  # pragma: no cover - numba without pycc
        logger.warning("cannot build the planner kernels ahead of time: %s", exc)
        return False
    cc = pycc.CC("_astar_aot")
    cc.output_dir = str(out)
    cc.target_cpu = "host"
    cc.verbose = False
    f8, i8, i4, b1 = types.float64, types.int64, types.int32, types.boolean
    search_sig = types.Tuple((f8, i8))(
        types.uint8[::1], f8[::1], f8[::1], i4[::1], i8, i8, i8, b1, f8, f8, f8, b1, f8, i8
    )
    cc.export("search", search_sig)(_kernels.search)
    cc.export("trace", i8[::1](i4[::1], i8, i8))(_kernels.trace)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cc.compile()
    except Exception as exc:  # noqa: BLE001 - any compiler failure means: use the JIT
        logger.warning("ahead-of-time build of the planner kernels failed: %s", exc)
        return False
    astar.aot_stamp_path().write_text(astar.kernels_hash() + "\n", encoding="ascii")
    return True


def main(argv: list[str] | None = None) -> int:
    """Build (unless ``--no-aot``) and warm up; prints what was done."""
    parser = argparse.ArgumentParser(prog="python -m planner.warmup")
    parser.add_argument("--no-aot", action="store_true", help="skip the ahead-of-time build")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    built = False if args.no_aot else build_aot()
    t1 = time.perf_counter()
    astar.use_backend("jit")
    jit_seconds = astar.warm_up()
    astar.use_backend("auto")
    backend = astar.kernels()[2]
    t2 = time.perf_counter()
    # The multi-robot kernels are JIT-only; filling numba's on-disk cache keeps them out of the
    # first plan's time limit.
    from planner import spacetime

    spacetime.warm_up()
    from planner import lacam

    lacam.warm_up()
    from planner import replan  # D* Lite replanning kernels (JIT-only, cached on disk)

    replan.warm_up()
    from planner import sipp  # safe-interval geometry kernels (JIT-only, cached on disk)

    sipp.warm_up()
    t3 = time.perf_counter()
    sys.stdout.write(
        f"planner kernels: ahead-of-time build {'done' if built else 'skipped'} "
        f"({t1 - t0:.1f} s), JIT cache warm ({jit_seconds:.1f} s), active backend: {backend}; "
        f"space-time and LaCAM kernels cached ({t3 - t2:.1f} s)\n"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
