"""``intero ingest``: supervisors' rationale to facts in the store (or printed, with --dry-run).

    intero ingest --text TEXT [--map FILE | --site IRI] [--cell R,C] [--radius M]
                  [--zone NAME|IRI] [--robot ID] [--author NAME] [--time ISO8601] [--id ID]
                  [--format json|turtle] [--dry-run]
    intero ingest --file FILE.jsonl [same flags as defaults for every record]
    intero ingest --pending [--site IRI] [--source NAME] [--dry-run]

A cell (``--cell``/``--pose``) is on the ``--map`` file, else on ``--map-iri``, else on the grid
map of ``--site`` in the store. ``--pending`` reads the interventions already in the store that
carry rationale text and have no facts derived from them yet (``intero simulate-control`` writes
them), each in its own context (robot, author, time, place), and stores their facts as derived
from those interventions.

JSON output: ``{"record": IRI, "facts": [...]}`` (one line per record for ``--file``, per
intervention for ``--pending``); a record without facts also carries ``"reason"``.
"""

from __future__ import annotations

__all__ = ["register"]

import argparse
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from kg import serialize_triples
from kg.terms import Triple
from nlp.errors import RationaleInputError
from nlp.records import RationaleRecord, parse_record, parse_time, scan_records
from ontology.errors import InputError
from service.context import CliContext
from service.progress import progress
from service.usecases.ingest import Ingestor


def _cell(text: str) -> list[int]:
    try:
        r, c = (int(p) for p in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected R,C (two integers), got {text!r}") from exc
    return [r, c]


def _pose(text: str) -> list[float]:
    try:
        x, y = (float(p) for p in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected X,Y (two numbers), got {text!r}") from exc
    return [x, y]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``ingest`` to the ``intero`` parser."""
    p = subparsers.add_parser(
        "ingest", help="extract facts from supervisors' rationale and store them with provenance"
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--text", help="the rationale text of one record")
    src.add_argument("--file", type=Path, help="JSON or JSON Lines records (flags are defaults)")
    src.add_argument(
        "--pending",
        action="store_true",
        help="the stored interventions with rationale text and no facts yet (--site: of one site)",
    )
    where = p.add_argument_group("where (all optional)")
    where.add_argument("--map", metavar="FILE", help="grid map file the cell refers to")
    where.add_argument("--map-iri", metavar="IRI", help="IRI to register the map under")
    where.add_argument(
        "--site", metavar="IRI", help="site: its zones' names, its grid map for --cell/--pose"
    )
    where.add_argument("--cell", type=_cell, metavar="R,C", help="cell [row, col] of the map")
    where.add_argument("--radius", type=float, metavar="METRES", help="radius around the cell")
    where.add_argument("--pose", type=_pose, metavar="X,Y", help="metric pose on the map")
    where.add_argument("--zone", metavar="NAME|IRI", help="zone name or IRI")
    p.add_argument("--robot", metavar="ID", help="robot id")
    p.add_argument("--author", metavar="NAME", help="who wrote the rationale")
    p.add_argument("--time", metavar="ISO8601", help="when (default: now)")
    p.add_argument("--id", metavar="ID", help="record id (re-ingesting an id replaces it)")
    p.add_argument("--v-robot", type=float, metavar="M/S", help="the robot's own velocity")
    p.add_argument("--v-human", type=float, metavar="M/S", help="the human's increment")
    p.add_argument("--source", metavar="NAME", help="source name of the named graph")
    p.add_argument("--format", choices=("json", "turtle"), default="json")
    p.add_argument("--dry-run", action="store_true", help="extract and print, store nothing")
    p.add_argument(
        "--skip-bad",
        action="store_true",
        help="with --file: store the good records, report the bad lines (default: all or nothing)",
    )
    p.set_defaults(func=_ingest)


def _defaults(args: argparse.Namespace) -> dict[str, Any]:
    raw: dict[str, Any] = {
        "map": args.map,
        "map_iri": args.map_iri,
        "site": args.site,
        "cell": args.cell,
        "radius_m": args.radius,
        "pose": args.pose,
        "zone": args.zone,
        "robot": args.robot,
        "author": args.author,
        "v_robot": args.v_robot,
        "v_human": args.v_human,
    }
    given = {k: v for k, v in raw.items() if v is not None}
    parsed = parse_record({"text": "x", **given}, source="options")
    out = {k: getattr(parsed, k) for k in given}
    if args.time:
        out["time"] = parse_time(args.time, field="--time")
    return out


def _records(
    args: argparse.Namespace,
) -> tuple[list[RationaleRecord], list[tuple[str | None, int | None]], list[InputError]]:
    """The records, where each is (file, line), and the bad lines (only with --skip-bad)."""
    defaults = _defaults(args)
    if args.file is not None:
        if args.id:
            raise RationaleInputError("--id applies to --text only", source="--id")
        lines = scan_records(args.file)
        bad: list[InputError] = [ln.error for ln in lines if ln.error is not None]
        good = [ln for ln in lines if ln.record is not None]
        records = [ln.record.with_defaults(defaults) for ln in good if ln.record is not None]
        return records, [(ln.source, ln.line) for ln in good], bad
    if args.skip_bad:
        raise InputError("--skip-bad goes with --file", source="--skip-bad")
    obj: dict[str, Any] = {"text": args.text}
    if args.id:
        obj["id"] = args.id
    return [parse_record(obj, source="--text").with_defaults(defaults)], [(None, None)], []


# Flags that describe a record: meaningless with --pending, whose interventions carry their own.
_RECORD_FLAGS = (
    "map",
    "map_iri",
    "cell",
    "radius",
    "pose",
    "zone",
    "robot",
    "author",
    "time",
    "id",
    "v_robot",
    "v_human",
)


def _ingestor(ctx: CliContext) -> Ingestor:
    s = ctx.settings
    return Ingestor(
        ctx.store,
        spacy_models=s.spacy_models,
        backend=s.nlp_backend,
        stanza_dir=s.stanza_dir,
        embedding_model=s.embedding_model,
        embedding_threshold=s.embedding_threshold,
        note_probability=s.note_probability,
    )


def _ingest_pending(args: argparse.Namespace, ctx: CliContext) -> int:
    given = [f"--{k.replace('_', '-')}" for k in _RECORD_FLAGS if getattr(args, k) is not None]
    if given:
        raise InputError(
            f"{', '.join(given)}: --pending reads each intervention's own context", source=given[0]
        )
    if args.format != "json":
        raise InputError("--pending writes JSON lines only", source="--format")
    results = _ingestor(ctx).pending(site=args.site, source=args.source, dry_run=args.dry_run)
    for result in results:
        ctx.out.write(json.dumps(result.to_json(), ensure_ascii=False) + "\n")
    return 0


def _ingest(args: argparse.Namespace, ctx: CliContext) -> int:
    if args.pending:
        return _ingest_pending(args, ctx)
    records, where, bad = _records(args)  # all records are validated before anything is stored
    source = args.source or (args.file.stem if args.file is not None else "cli")

    def bar(todo: list[RationaleRecord]) -> Iterable[RationaleRecord]:
        return progress(todo, total=len(todo), desc="rationale", stream=ctx.err)

    outcomes, skipped = _ingestor(ctx).ingest(
        records,
        source=source,
        dry_run=args.dry_run,
        progress=bar,
        where=where,
        skip_bad=args.skip_bad,
        bad=bad,
    )
    for err in skipped:
        ctx.err.write(f"intero: skipped: {err}\n")
    for outcome in outcomes:
        if args.format == "turtle":
            triples = [Triple(q.subject, q.predicate, q.object) for q in outcome.quads]
            ctx.out.write(serialize_triples(triples, "turtle").decode("utf-8"))
            continue
        ctx.out.write(
            json.dumps(outcome.result.model_dump(exclude_none=True), ensure_ascii=False) + "\n"
        )
    return 0
