"""Store commands: ``load``, ``query``, ``update``, ``export``, ``validate``, ``graphs``, ``count``,
``clear``.

Every failure is an :class:`~ontology.errors.InteroError` subclass, so :mod:`service.cli` turns it
into one line on stderr and an exit code (2 bad input, 3 store unavailable).
"""

from __future__ import annotations

__all__ = ["register"]

import argparse
import csv
import io
import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from kg import (
    IRI,
    BNode,
    Literal,
    RdfFormat,
    SelectResult,
    guess_format,
    load_files,
    n3,
    run_query,
    serialize_triples,
)
from ontology.errors import InputError, ValidationError, Violation
from ontology.namespaces import PREFIXES, XSD
from service.context import CliContext

_QUERY_FORMATS = ("table", "json", "csv", "tsv", "turtle")
_EXPORT_FORMATS = ("turtle", "nt", "nquads", "trig", "jsonld")


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the store commands to the ``intero`` parser."""
    p = subparsers.add_parser("load", help="load RDF files into the store (all or nothing)")
    p.add_argument("files", nargs="+", metavar="FILE", type=Path)
    p.add_argument(
        "--graph", metavar="IRI", help="named graph to load into (default graph if absent)"
    )
    p.add_argument("--format", metavar="F", help="RDF format (default: from the file extension)")
    p.add_argument("--base", metavar="IRI", help="base IRI for relative IRIs")
    p.add_argument(
        "--validate", action="store_true", help="SHACL-validate first; load nothing on a violation"
    )
    p.set_defaults(func=_load)

    p = subparsers.add_parser("query", help="run a SPARQL query (text or @FILE.rq)")
    p.add_argument("query", metavar="QUERY|@FILE.rq")
    p.add_argument(
        "--format",
        choices=_QUERY_FORMATS,
        help="SELECT: table (default), json, csv, tsv; CONSTRUCT/DESCRIBE: turtle (default), "
        "json (JSON-LD); ASK: true/false, or json",
    )
    p.set_defaults(func=_query)

    p = subparsers.add_parser("update", help="run a SPARQL update (text or @FILE.ru)")
    p.add_argument("update", metavar="UPDATE|@FILE.ru")
    p.set_defaults(func=_update)

    p = subparsers.add_parser("export", help="write the store (or one graph) as RDF")
    p.add_argument("--graph", metavar="IRI", help="only this named graph")
    p.add_argument("--format", metavar="F", help=f"one of {', '.join(_EXPORT_FORMATS)}")
    p.add_argument("--out", metavar="FILE", type=Path, help="write here instead of stdout")
    p.set_defaults(func=_export)

    p = subparsers.add_parser("validate", help="SHACL-validate files against ontology/shapes.ttl")
    p.add_argument("files", nargs="+", metavar="FILE", type=Path)
    p.add_argument("--format", metavar="F", help="RDF format (default: from the file extension)")
    p.set_defaults(func=_validate)

    p = subparsers.add_parser("graphs", help="list the named graphs holding data")
    p.set_defaults(func=_graphs)

    p = subparsers.add_parser("count", help="count the quads in the store or one graph")
    p.add_argument("--graph", metavar="IRI")
    p.set_defaults(func=_count)

    p = subparsers.add_parser("clear", help="remove everything (or one graph)")
    p.add_argument("--graph", metavar="IRI")
    p.add_argument("--yes", action="store_true", help="confirm")
    p.set_defaults(func=_clear)


# -- helpers -------------------------------------------------------------------------------------


def _read_arg(text: str, what: str) -> str:
    """``text`` itself, or the content of the file named after ``@`` (``-`` = stdin)."""
    if text == "-":
        return sys.stdin.read()
    if not text.startswith("@"):
        return text
    path = Path(text[1:])
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the {what}: {exc}", source=str(path)) from exc


def _check_iri(value: str | None, option: str) -> str | None:
    if value is None:
        return None
    try:
        n3(IRI(value))
    except ValueError as exc:
        raise InputError(str(exc), source=option) from exc
    return value


def _check_files(files: Sequence[Path]) -> None:
    for f in files:
        if not f.is_file():
            raise InputError("no such file", source=str(f))


# -- load / validate -----------------------------------------------------------------------------


def _load(args: argparse.Namespace, ctx: CliContext) -> int:
    files: list[Path] = args.files
    graph = _check_iri(args.graph, "--graph")
    base = _check_iri(args.base, "--base")
    _check_files(files)
    for f in files:
        guess_format(f, args.format)  # fail on an unknown format before touching anything
    if args.validate:
        from kg.validate import failing, validate_files

        found = validate_files(files, format=args.format)
        bad = failing(found)
        if bad:
            # service.cli reports the violations of the error on stderr.
            raise ValidationError(bad, source=", ".join(str(f) for f in files))
        _print_violations(found, ctx)  # warnings and notes only
    counts = load_files(ctx.store(), files, format=args.format, graph=graph, base_iri=base)
    for f, n in zip(files, counts, strict=True):
        print(f"{f}: {n} triples added", file=ctx.out)
    if len(files) > 1:
        print(f"total: {sum(counts)} triples added", file=ctx.out)
    return 0


def _print_violations(violations: Sequence[Violation], ctx: CliContext) -> None:
    """One line per result: file, focus node, path, message (and the offending value)."""
    for v in violations:
        parts = [
            v.source or "-",
            compact(IRI(v.focus_node)) if "://" in v.focus_node else v.focus_node,
            compact(IRI(v.path)) if v.path and "://" in v.path else (v.path or "-"),
            v.message if v.severity == "Violation" else f"{v.severity}: {v.message}",
        ]
        if v.value is not None:
            parts.append(f"(value: {v.value})")
        print("  ".join(parts), file=ctx.out)


def _validate(args: argparse.Namespace, ctx: CliContext) -> int:
    from kg.validate import failing, validate_files

    files: list[Path] = args.files
    _check_files(files)
    found = validate_files(files, format=args.format)
    _print_violations(found, ctx)
    bad = failing(found)
    if bad:
        print(f"{len(bad)} violation(s)", file=ctx.err)
        return 1
    others = f" ({len(found)} warning(s) or note(s))" if found else ""
    print(f"conforms{others}", file=ctx.out)
    return 0


# -- query / update ------------------------------------------------------------------------------


def _query(args: argparse.Namespace, ctx: CliContext) -> int:
    text = _read_arg(args.query, "query")
    result = run_query(ctx.store(), text)
    fmt: str | None = args.format
    if isinstance(result, bool):
        if fmt == "json":
            print(_json({"head": {}, "boolean": result}), file=ctx.out)
        else:
            print("true" if result else "false", file=ctx.out)
    elif isinstance(result, SelectResult):
        if fmt == "turtle":
            raise InputError(
                "a SELECT result has no Turtle form; use table, json, csv or tsv", source="--format"
            )
        if fmt == "json":
            print(result.to_json_text(), file=ctx.out)
        elif fmt == "csv":
            ctx.out.write(select_csv(result))
        elif fmt == "tsv":
            ctx.out.write(select_tsv(result))
        else:
            ctx.out.write(select_table(result))
    else:
        fmt_rdf: RdfFormat = (
            "ntriples" if fmt in ("csv", "tsv") else "jsonld" if fmt == "json" else "turtle"
        )
        ctx.out.write(serialize_triples(result, fmt_rdf).decode("utf-8"))
    return 0


def _update(args: argparse.Namespace, ctx: CliContext) -> int:
    text = _read_arg(args.update, "update")
    store = ctx.store()
    store.update(text)
    print("update applied", file=ctx.err)
    return 0


def _json(doc: Any) -> str:
    return json.dumps(doc, ensure_ascii=False, indent=2)


def _csv_value(term: IRI | BNode | Literal | None) -> str:
    # W3C SPARQL 1.1 CSV: IRIs bare, literals as their lexical form, blank nodes as _:id.
    if term is None:
        return ""
    if isinstance(term, BNode):
        return f"_:{term}"
    if isinstance(term, Literal):
        return term.value
    return str(term)


def select_csv(result: SelectResult) -> str:
    """``result`` in the W3C SPARQL 1.1 Query Results CSV format (CRLF line ends)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\r\n")
    writer.writerow(result.variables)
    for row in result.rows:
        writer.writerow([_csv_value(row.get(v)) for v in result.variables])
    return buf.getvalue()


def _tsv_value(term: IRI | BNode | Literal | None) -> str:
    # W3C SPARQL 1.1 TSV: terms in Turtle syntax; integers, decimals, doubles, booleans may be bare.
    if term is None:
        return ""
    if isinstance(term, Literal) and _bare_ok(term):
        return term.value
    return n3(term)


def _bare_ok(term: Literal) -> bool:
    patterns = {
        XSD.integer: r"[+-]?[0-9]+",
        XSD.decimal: r"[+-]?[0-9]*\.[0-9]+",
        XSD.double: r"[+-]?(?:[0-9]+\.[0-9]*|\.?[0-9]+)[eE][+-]?[0-9]+",
        XSD.boolean: r"true|false",
    }
    pattern = patterns.get(term.datatype or "")
    return pattern is not None and re.fullmatch(pattern, term.value) is not None


def select_tsv(result: SelectResult) -> str:
    """``result`` in the W3C SPARQL 1.1 Query Results TSV format."""
    lines = ["\t".join(f"?{v}" for v in result.variables)]
    lines.extend("\t".join(_tsv_value(row.get(v)) for v in result.variables) for row in result.rows)
    return "\n".join(lines) + "\n"


def compact(term: IRI | BNode | Literal | None) -> str:
    """A short human form of ``term``: ``prefix:local`` where a known prefix fits."""
    if term is None:
        return ""
    if isinstance(term, BNode):
        return f"_:{term}"
    if isinstance(term, Literal):
        text = term.value.replace("\\", "\\\\").replace("\n", "\\n").replace("\t", "\\t")
        if term.lang:
            return f'"{text}"@{term.lang}'
        return text
    iri = str(term)
    for prefix, ns in PREFIXES.items():
        local = iri[len(ns) :]
        if iri.startswith(ns) and local and all(c.isalnum() or c in "_-." for c in local):
            return f"{prefix}:{local}"
    return f"<{iri}>"


def select_table(result: SelectResult) -> str:
    """``result`` as aligned text columns with known prefixes compacted."""
    header = list(result.variables)
    body = [[compact(row.get(v)) for v in header] for row in result.rows]
    widths = [max([len(h), *(len(r[i]) for r in body)]) for i, h in enumerate(header)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines.extend(
        "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in body
    )
    lines.append(f"({len(body)} row{'s' if len(body) != 1 else ''})")
    return "\n".join(lines) + "\n"


# -- export / graphs / count / clear -------------------------------------------------------------


def _export(args: argparse.Namespace, ctx: CliContext) -> int:
    graph = _check_iri(args.graph, "--graph")
    out: Path | None = args.out
    given: str | None = args.format
    if given is None and out is not None and out.suffix:
        fmt = guess_format(out)
    else:
        fmt = guess_format(None, given or "turtle")
    if fmt == "rdfxml":
        raise InputError("export supports turtle, nt, nquads, trig and jsonld", source="--format")
    data = ctx.store().export(graph=graph, format=fmt)
    if out is None:
        ctx.out.write(data.decode("utf-8"))
        return 0
    try:
        out.write_bytes(data)
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror}", source=str(out)) from exc
    print(f"{out}: {len(data)} bytes written", file=ctx.err)
    return 0


def _graphs(_args: argparse.Namespace, ctx: CliContext) -> int:
    for g in ctx.store().graphs():
        print(g, file=ctx.out)
    return 0


def _count(args: argparse.Namespace, ctx: CliContext) -> int:
    graph = _check_iri(args.graph, "--graph")
    print(ctx.store().count(graph=graph), file=ctx.out)
    return 0


def _clear(args: argparse.Namespace, ctx: CliContext) -> int:
    graph = _check_iri(args.graph, "--graph")
    if not args.yes:
        raise InputError("clear removes data for good; add --yes to confirm", source="clear")
    store = ctx.store()
    store.clear(graph=graph)
    print(f"cleared {graph or 'the whole store'}", file=ctx.err)
    return 0
