"""Store commands: ``load``, ``query``, ``update``, ``export``, ``validate``, ``graphs``, ``count``,
``clear``.

Every failure is an :class:`~ontology.errors.InteroError` subclass, so :mod:`service.cli` turns it
into one line on stderr and an exit code (2 bad input, 3 store unavailable).
"""

from __future__ import annotations

__all__ = ["register"]

import argparse
import io
import re
import sys
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import BinaryIO, TextIO, cast

from kg import (
    DATASET_FORMATS,
    FORMAT_EXTENSIONS,
    IRI,
    BNode,
    Literal,
    QueryLimitError,
    QueryTimeoutError,
    RdfFormat,
    ResultLimitError,
    guess_format,
    load_files,
    n3,
    query_form,
    wiping_operations,
)
from ontology.errors import InputError, ValidationError, Violation
from ontology.namespaces import PREFIXES
from service.context import CliContext

_QUERY_FORMATS = (
    "table",
    "json",
    "xml",
    "csv",
    "tsv",
    "turtle",
    "ntriples",
    "nquads",
    "trig",
    "jsonld",
    "rdfxml",
)
_EXPORT_FORMATS = ("trig", "nquads", "jsonld", "turtle", "nt", "rdfxml")
_GRAPH_FORMATS: frozenset[str] = frozenset(DATASET_FORMATS)  # they keep named graphs
_STDIN = ("-", "/dev/stdin")
# Extensions that name RDF for sure (.json and .xml files are often something else).
_RDF_SUFFIXES = frozenset(FORMAT_EXTENSIONS) - {".json", ".xml"}


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the store commands to the ``intero`` parser."""
    p = subparsers.add_parser("load", help="load RDF files into the store (all or nothing)")
    p.add_argument(
        "files",
        nargs="+",
        metavar="FILE",
        type=Path,
        help="RDF files; '-' or /dev/stdin reads standard input (Turtle unless --format)",
    )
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
        help="SELECT: table (default), json, xml, csv, tsv; ASK: true/false, json, xml; "
        "CONSTRUCT/DESCRIBE: turtle (default), ntriples, nquads, trig, jsonld (or json), rdfxml. "
        "Answers stream; --query-timeout and --max-rows bound them",
    )
    p.set_defaults(func=_query)

    p = subparsers.add_parser("update", help="run a SPARQL update (text or @FILE.ru)")
    p.add_argument("update", metavar="UPDATE|@FILE.ru")
    p.add_argument(
        "--yes", action="store_true", help="confirm DROP/CLEAR ALL, DEFAULT or NAMED (as clear)"
    )
    p.set_defaults(func=_update)

    p = subparsers.add_parser("export", help="write the store (or one graph) as RDF")
    p.add_argument("--graph", metavar="IRI", help="only this named graph")
    p.add_argument(
        "--union",
        action="store_true",
        help="merge all graphs into one (for turtle, nt, rdfxml: formats without graphs)",
    )
    p.add_argument(
        "--format",
        metavar="F",
        help=f"one of {', '.join(_EXPORT_FORMATS)} (default: trig, or from --out's extension)",
    )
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


def _check_files(files: Sequence[Path], *, stdin_ok: bool = False) -> None:
    """Refuse what cannot be read as one RDF file, saying what it is instead."""
    for f in files:
        if stdin_ok and str(f) in _STDIN:
            continue
        if f.is_dir():
            rdf = [p for p in f.iterdir() if p.is_file() and p.suffix.lower() in _RDF_SUFFIXES]
            hint = (
                f"it holds {len(rdf)} RDF file(s): name them, e.g. {f}/*{rdf[0].suffix}"
                if rdf
                else "name the files to load"
            )
            raise InputError(f"is a directory, not a file; {hint}", source=str(f))
        if not f.exists():
            raise InputError("no such file", source=str(f))
        if not f.is_file():
            raise InputError(
                "is not a regular file (a device or pipe); to read standard input give '-'",
                source=str(f),
            )


def _sources(files: Sequence[Path], fmt: str | None) -> list[Path | tuple[str, bytes]]:
    """The files to load, standard input ('-', /dev/stdin) read into memory once."""
    out: list[Path | tuple[str, bytes]] = []
    for f in files:
        if str(f) in _STDIN:
            if any(isinstance(o, tuple) for o in out):
                raise InputError("standard input can be loaded once", source=str(f))
            out.append(("<stdin>", sys.stdin.buffer.read()))
        else:
            guess_format(f, fmt)  # fail on an unknown format before touching anything
            out.append(f)
    return out


# -- load / validate -----------------------------------------------------------------------------


def _load(args: argparse.Namespace, ctx: CliContext) -> int:
    files: list[Path] = args.files
    graph = _check_iri(args.graph, "--graph")
    base = _check_iri(args.base, "--base")
    _check_files(files, stdin_ok=True)
    if args.validate and any(str(f) in _STDIN for f in files):
        raise InputError("--validate reads files; save standard input to a file first", source="-")
    if args.format is not None:
        guess_format(None, args.format)
    sources = _sources(files, args.format)
    if args.validate:
        from kg.validate import failing, validate_files

        found = validate_files(files, format=args.format)
        bad = failing(found)
        if bad:
            # service.cli reports the violations of the error on stderr.
            raise ValidationError(bad, source=", ".join(str(f) for f in files))
        _print_violations(found, ctx)  # warnings and notes only
    counts = load_files(ctx.store(), sources, format=args.format, graph=graph, base_iri=base)
    for f, n in zip(files, counts, strict=True):
        print(f"{'<stdin>' if str(f) in _STDIN else f}: {n} triples added", file=ctx.out)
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


def _binary(stream: TextIO) -> BinaryIO:
    """The byte stream under ``stream`` (flushed), for answers written as bytes."""
    stream.flush()
    buffer = getattr(stream, "buffer", None)
    if buffer is None:
        raise InputError("cannot write bytes to this output", source="stdout")
    return cast("BinaryIO", buffer)


def _query(args: argparse.Namespace, ctx: CliContext) -> int:
    text = _read_arg(args.query, "query")
    given: str | None = args.format
    form = query_form(text) or "select"
    graph_answer = form in ("construct", "describe")
    if graph_answer:
        fmt = {None: "turtle", "table": "turtle", "json": "jsonld", "csv": "ntriples"}.get(
            given, given
        )
        fmt = "ntriples" if fmt == "tsv" else fmt
    elif form == "ask" and given in (None, "table"):
        fmt = "csv"  # one line: true / false
    else:
        fmt = given or "table"
    store = ctx.store()
    limits = ctx.settings.query_limits
    try:
        if fmt == "table":
            with tempfile.SpooledTemporaryFile(max_size=16 << 20) as spool:
                cut: ResultLimitError | None = None
                try:
                    store.query_to(cast("BinaryIO", spool), text, format="tsv", limits=limits)
                except ResultLimitError as exc:
                    cut = exc  # the first rows are complete: show them, then say why no more
                spool.seek(0)
                ctx.out.write(_tsv_table(io.TextIOWrapper(spool, encoding="utf-8", newline="\n")))
                if cut is not None:
                    raise cut
        else:
            out = _binary(ctx.out)
            store.query_to(out, text, format=fmt or "table", limits=limits)
            out.flush()
    except QueryLimitError as exc:
        raise _with_hint(exc) from exc
    return 0


def _with_hint(exc: QueryLimitError) -> QueryLimitError:
    if isinstance(exc, QueryTimeoutError):
        return QueryTimeoutError(
            f"{exc}; raise it with --query-timeout S or INTERO_QUERY_TIMEOUT (0: no limit)",
            limit_s=exc.limit_s,
        )
    if isinstance(exc, ResultLimitError):
        return ResultLimitError(
            f"{exc}; raise it with --max-rows N or INTERO_MAX_ROWS (0: no limit), or add LIMIT",
            max_rows=exc.max_rows,
        )
    return exc


def _update(args: argparse.Namespace, ctx: CliContext) -> int:
    text = _read_arg(args.update, "update")
    wipes = wiping_operations(text)
    if wipes and not args.yes:
        raise InputError(
            f"{' and '.join(dict.fromkeys(wipes))} removes data for good; add --yes to confirm",
            source="update",
        )
    store = ctx.store()
    store.update(text)
    print("update applied", file=ctx.err)
    return 0


_TSV_LITERAL = re.compile(r'^"((?:[^"\\]|\\.)*)"(?:@([A-Za-z0-9-]+)|\^\^<([^>]*)>)?$')
_ESCAPES = {"t": "\t", "b": "\b", "n": "\n", "r": "\r", "f": "\f", '"': '"', "'": "'", "\\": "\\"}
_ESCAPE = re.compile(r"\\(?:u([0-9A-Fa-f]{4})|U([0-9A-Fa-f]{8})|(.))")


def _unescape(text: str) -> str:
    def one(m: re.Match[str]) -> str:
        code = m.group(1) or m.group(2)
        return chr(int(code, 16)) if code else _ESCAPES.get(m.group(3), m.group(3))

    return _ESCAPE.sub(one, text)


def _tsv_term(cell: str) -> IRI | BNode | Literal | None:
    """A term of a W3C SPARQL TSV cell (Turtle syntax; numbers and booleans may be bare)."""
    if not cell:
        return None
    if cell.startswith("<") and cell.endswith(">"):
        return IRI(_unescape(cell[1:-1]))
    if cell.startswith("_:"):
        return BNode(cell[2:])
    match = _TSV_LITERAL.match(cell)
    if match:
        value, lang, datatype = match.groups()
        return Literal(_unescape(value), datatype or None, lang)
    return Literal(cell)


def _tsv_table(lines: Iterable[str]) -> str:
    """A TSV answer as aligned text columns (see :func:`select_table`)."""
    rows = iter(lines)
    header = [v.removeprefix("?") for v in next(rows, "").rstrip("\n").split("\t") if v]
    body = [[compact(_tsv_term(c)) for c in line.rstrip("\n").split("\t")] for line in rows]
    if len(header) == 1 and header[0] in ("true", "false"):  # an ASK answer
        return f"{header[0]}\n"
    return select_table(header, body)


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


def select_table(header: Sequence[str], body: Sequence[Sequence[str]]) -> str:
    """Rows of display strings as aligned text columns, with a row count."""
    widths = [max([len(h), *(len(r[i]) for r in body if i < len(r))]) for i, h in enumerate(header)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines.extend(
        "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=False)).rstrip() for r in body
    )
    lines.append(f"({len(body)} row{'s' if len(body) != 1 else ''})")
    return "\n".join(lines) + "\n"


# -- export / graphs / count / clear -------------------------------------------------------------


def _export_format(args: argparse.Namespace) -> RdfFormat:
    out: Path | None = args.out
    given: str | None = args.format
    if given is None and out is not None and out.suffix:
        return guess_format(out)
    return guess_format(None, given or "trig")


def _export(args: argparse.Namespace, ctx: CliContext) -> int:
    """Write the store so that loading the file gives it back.

    Formats without graphs (Turtle, N-Triples, RDF/XML) write one graph (``--graph``) or all
    graphs merged (``--union``) only when asked: a store with named graphs is otherwise refused,
    naming the formats that keep graphs. The default is TriG (a store with no named graphs
    comes out as plain Turtle syntax).
    """
    graph = _check_iri(args.graph, "--graph")
    out: Path | None = args.out
    fmt = _export_format(args)
    if graph is not None and args.union:
        raise InputError("give --graph IRI or --union, not both", source="--union")
    if args.union and fmt in _GRAPH_FORMATS:
        raise InputError(
            f"--union merges the graphs into one: use it with turtle, nt or rdfxml, not {fmt}",
            source="--union",
        )
    store = ctx.store()
    if graph is None and not args.union and fmt not in _GRAPH_FORMATS:
        named = store.graphs()
        if named:
            raise InputError(
                f"the store has {len(named)} named graph(s), which {fmt} cannot keep: export "
                "as trig, nquads or jsonld (they keep graphs), or choose --graph IRI or --union",
                source="--format",
            )
    data = store.export(graph=graph, format=fmt)
    if out is None:
        sink = _binary(ctx.out)
        sink.write(data)
        sink.flush()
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
