"""The loop closed, as ``make demo`` runs it: ``intero demo`` on the example site in the twin.

Episode 1 runs the tile hand-over with the site model only, while a scripted supervisor who knows
the site's hidden truth (``examples/site/hidden_truth.json``) corrects the robots and says why;
the rationale becomes facts where it happened, replay learns the supervisor's profiles, and the
next episodes plan and drive with what was learned. The report is ``out/demo/index.html``
(``summary.json``, plots); the table is printed at the end.

``--walkthrough`` first runs the single steps of the loop as a user would type them (validate,
load, queries, ingest, plan, simulate-control, ingest --pending), each printed with its output.

    make demo            # or: .venv/bin/python examples/demo.py [--out DIR] [--episodes N]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import shlex
import shutil
import sys
import time
from pathlib import Path

from ontology.namespaces import GRAPH_ONTOLOGY
from service import jsonout
from service.cli import main as intero

SITE = "https://example.org/site/riverside#riverside"
MUD_TEXT = "East pathway is muddy after the rain, keep it under 0.3 m/s"
ORDER_TEXT = "amr2 wait until amr1 has cleared the east pathway before entering the workspace"
HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


Step = tuple[str, list[str], Path | None]  # title, intero arguments, file to save stdout in


def _steps(out: Path) -> list[Step]:
    site_files = " ".join(sorted(str(p.relative_to(ROOT)) for p in (HERE / "site").glob("*.ttl")))
    queries = sorted((HERE / "queries").glob("*.rq"))
    s = f"--store {out / 'store'}"
    plan = out / "handover_plan.json"
    lines: list[tuple[str, str, Path | None]] = [
        ("Validate the example site against the SHACL shapes", f"validate {site_files}", None),
        ("Load the ontology", f"{s} load ontology/intero.ttl --graph {GRAPH_ONTOLOGY}", None),
        ("Load the example site", f"{s} load {site_files} --validate", None),
    ]
    lines += [
        (f"Ask: {q.stem.replace('_', ' ')}", f"{s} query @{q.relative_to(ROOT)}", None)
        for q in queries
        if q.stem != "dissonance_events"
    ]
    lines += [
        (
            "A supervisor slows amr1 and says why",
            f"{s} ingest --text {shlex.quote(MUD_TEXT)} --site {SITE} --robot amr1"
            " --author 'Dana (site supervisor)' --id demo-1",
            None,
        ),
        (
            "Another one sets the order of work",
            f"{s} ingest --text {shlex.quote(ORDER_TEXT)} --site {SITE} --robot amr2"
            " --author 'Dana (site supervisor)' --id demo-2",
            None,
        ),
        (
            "Plan a route across the site with that knowledge: the explanation cites the facts",
            f"{s} plan --site {SITE} --start 70,10 --goal 20,100 --format json",
            out / "plan.json",
        ),
        (
            "Plan the two-robot delivery and handover (waits carry their reasons)",
            f"{s} plan --site {SITE} --robots examples/handover/robots.json --format json",
            plan,
        ),
        (
            "Shared control on that plan, with a supervisor slowing amr2 on rough ground",
            f"{s} simulate-control --plan {plan} --human examples/handover/human_inputs.json"
            f" --site {SITE} --out {out / 'control'}",
            None,
        ),
        (
            "The dissonance events are in the store, with the supervisor's words",
            f"{s} query @examples/queries/dissonance_events.rq",
            None,
        ),
        (
            "The rationale behind that dissonance becomes knowledge where it happened",
            f"{s} ingest --pending --site {SITE}",
            None,
        ),
        (
            "The next plan through that place takes it into account",
            f"{s} plan --site {SITE} --start 57,80 --goal 57,60 --format json",
            out / "transport_plan.json",
        ),
    ]
    return [(title, shlex.split(cmd), save) for title, cmd, save in lines]


def _compact(value: object) -> object:
    """Long lists of cells or times shortened, so a plan reads on one screen."""
    if isinstance(value, dict):
        return {k: _compact(v) for k, v in value.items()}
    if isinstance(value, list):
        if len(value) > 6 and all(not isinstance(v, dict) for v in value):
            return [*value[:2], f"... {len(value) - 3} more ...", value[-1]]
        return [_compact(v) for v in value]
    if isinstance(value, float):
        return round(value, 3)
    return value


def _show(text: str) -> str:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError:
        return text
    return jsonout.dumps(_compact(doc))


def _walkthrough(out: Path, *, keep_going: bool) -> int:
    if (out / "store").exists():
        shutil.rmtree(out / "store")
    out.mkdir(parents=True, exist_ok=True)
    failed = 0
    for n, (title, argv_step, save) in enumerate(_steps(out), 1):
        print(f"\n== {n}. {title}\n$ intero {shlex.join(argv_step)}", flush=True)
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            code = intero(argv_step)
        text = buf.getvalue()
        if save is not None:
            save.write_text(text, encoding="utf-8")
            print(f"(output saved in {save})")
        lines = _show(text).splitlines()
        print(
            "\n".join(lines[:40])
            + (f"\n... ({len(lines) - 40} more lines)" if len(lines) > 40 else "")
        )
        if code != 0:
            print(f"(exit code {code})")
            failed += 1
            if not keep_going:
                return code
    print(f"\nWalkthrough finished: {failed} failed step(s). Output in {out}")
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "demo")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--backend", choices=("pybullet", "kinematic"), default="pybullet")
    parser.add_argument("--site", choices=("example", "harbour"), default="example")
    parser.add_argument("--walkthrough", action="store_true", help="the single steps first")
    parser.add_argument("--keep-going", action="store_true", help="do not stop at a failed step")
    args = parser.parse_args(argv)
    if args.walkthrough:
        code = _walkthrough(args.out / "walkthrough", keep_going=args.keep_going)
        if code and not args.keep_going:
            return code
    loop = ["demo", "--out", str(args.out), "--episodes", str(args.episodes)]
    loop += ["--backend", args.backend, "--site", args.site]
    print(f"\n== The loop closed over {args.episodes} episodes\n$ intero {shlex.join(loop)}")
    started = time.perf_counter()
    code = intero(loop)
    print(f"(demo wall time {time.perf_counter() - started:.0f} s; open {args.out / 'index.html'})")
    return code


if __name__ == "__main__":
    sys.exit(main())
