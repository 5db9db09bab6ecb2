"""The end-to-end scenario on the embedded store, as a user would type it.

Each step is an ``intero`` command; the demo prints it, runs it and shows its output. It starts
from an empty store under ``out/demo/`` so it can be run again and again.

    make demo            # or: .venv/bin/python examples/demo.py [--out DIR]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import shlex
import shutil
import sys
from pathlib import Path

from service.cli import main as intero

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


Step = tuple[str, list[str], Path | None]  # title, intero arguments, file to save stdout in


def _steps(out: Path) -> list[Step]:
    store = ["--store", str(out / "store")]
    site = sorted(str(p.relative_to(ROOT)) for p in (HERE / "site").glob("*.ttl"))
    queries = sorted((HERE / "queries").glob("*.rq"))
    steps: list[Step] = [
        ("Validate the example site against the SHACL shapes", ["validate", *site], None),
        (
            "Load the ontology",
            [
                *store,
                "load",
                "ontology/intero.ttl",
                "--graph",
                "https://w3id.org/intero/graph/ontology",
            ],
            None,
        ),
        ("Load the example site", [*store, "load", *site, "--validate"], None),
    ]
    steps += [
        (
            f"Ask: {q.stem.replace('_', ' ')}",
            [*store, "query", f"@{q.relative_to(ROOT)}", "--format", "table"],
            None,
        )
        for q in queries
    ]
    steps += [
        (
            "A supervisor slows amr1 and says why",
            [
                *store,
                "ingest",
                "--text",
                "East pathway is muddy after the rain, keep it under 0.3 m/s",
                "--site",
                "https://example.org/site/riverside#riverside",
                "--robot",
                "amr1",
                "--author",
                "Dana (site supervisor)",
                "--id",
                "demo-1",
            ],
            None,
        ),
        (
            "Another one sets the order of work",
            [
                *store,
                "ingest",
                "--text",
                "amr2 wait until amr1 has cleared the east pathway before entering the workspace",
                "--site",
                "https://example.org/site/riverside#riverside",
                "--robot",
                "amr2",
                "--author",
                "Dana (site supervisor)",
                "--id",
                "demo-2",
            ],
            None,
        ),
        (
            "Plan amr1's delivery with the knowledge (explanation cites the facts)",
            [
                *store,
                "plan",
                "--site",
                "https://example.org/site/riverside#riverside",
                "--start",
                "70,10",
                "--goal",
                "20,100",
                "--format",
                "json",
            ],
            out / "plan.json",
        ),
        (
            "Plan the two-robot delivery and handover",
            [
                *store,
                "plan",
                "--site",
                "https://example.org/site/riverside#riverside",
                "--robots",
                "examples/handover/robots.json",
                "--format",
                "json",
            ],
            out / "handover_plan.json",
        ),
        (
            "Run shared control on that plan with a supervisor's input",
            [
                *store,
                "simulate-control",
                "--plan",
                str(out / "handover_plan.json"),
                "--human",
                "examples/motion/human.json",
                "--site",
                "https://example.org/site/riverside#riverside",
                "--out",
                str(out / "control"),
            ],
            None,
        ),
        (
            "The dissonance events are in the store",
            [*store, "query", "@examples/queries/dissonance_events.rq", "--format", "table"],
            None,
        ),
    ]
    return steps


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "demo")
    parser.add_argument("--keep-going", action="store_true", help="do not stop at a failed step")
    args = parser.parse_args(argv)
    if (args.out / "store").exists():
        shutil.rmtree(args.out / "store")
    args.out.mkdir(parents=True, exist_ok=True)
    failed = 0
    for n, (title, argv_step, save) in enumerate(_steps(args.out), 1):
        print(f"\n== {n}. {title}\n$ intero {shlex.join(argv_step)}", flush=True)
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            code = intero(argv_step)
        text = buf.getvalue()
        if save is not None:
            save.write_text(text, encoding="utf-8")
            print(f"(output saved in {save})")
        lines = text.splitlines()
        print(
            "\n".join(lines[:40])
            + (f"\n... ({len(lines) - 40} more lines)" if len(lines) > 40 else "")
        )
        if code != 0:
            print(f"(exit code {code})")
            failed += 1
            if not args.keep_going:
                return code
    print(f"\nDemo finished: {failed} failed step(s). Output in {args.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
