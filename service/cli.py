"""The ``intero`` command line.

Global options choose the store (``--store DIR`` or ``--endpoint URL``); each command group lives
in a module of :mod:`service.commands`. Domain errors become one line on stderr and an exit code
(see :mod:`service.errors`); no traceback reaches the user unless ``--debug`` is given.
"""

from __future__ import annotations

__all__ = ["build_parser", "main"]

import argparse
import dataclasses
import importlib
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from ontology.errors import InputError, InteroError, ValidationError
from service.commands import COMMAND_MODULES
from service.context import CliContext
from service.errors import EXIT_ERROR, EXIT_INPUT, exit_code
from service.settings import Settings, parse_rows, parse_seconds

logger = logging.getLogger(__name__)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="intero",
        description="A memory of what supervisors taught construction-site robots.",
    )
    store = parser.add_argument_group("store (default: embedded Oxigraph under INTERO_STORE)")
    store.add_argument("--store", metavar="DIR", help="Oxigraph store directory")
    store.add_argument("--endpoint", metavar="URL", help="SPARQL 1.1 query endpoint")
    store.add_argument("--update-endpoint", metavar="URL", help="SPARQL 1.1 update endpoint")
    store.add_argument("--user", help="user for the endpoint")
    store.add_argument("--password", help="password for the endpoint")
    store.add_argument("--auth", choices=("basic", "digest"), help="HTTP authentication scheme")
    store.add_argument("--timeout", type=float, metavar="S", help="endpoint timeout in seconds")
    store.add_argument(
        "--query-timeout",
        metavar="S",
        help="stop any query after S seconds (default 30, INTERO_QUERY_TIMEOUT; 0: no limit)",
    )
    store.add_argument(
        "--max-rows",
        metavar="N",
        help="refuse answers of more than N rows (default 1000000, INTERO_MAX_ROWS; 0: none)",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more logging")
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def _settings(args: argparse.Namespace) -> Settings:
    """The environment's settings with the global flags applied (a flag beats its variable).

    Raises
    ------
    InputError
        A malformed value, an empty ``--store``, both ``--store`` and ``--endpoint``, or an
        endpoint that is not an http(s) URL.
    """
    s = Settings.from_env()
    changes: dict[str, object] = {}
    if args.store is not None and args.endpoint:
        raise InputError("give either --store or --endpoint, not both", source="--store/--endpoint")
    if args.store is not None:
        if not args.store.strip():
            raise InputError(
                "is empty: give the store directory (an empty path would put the store's "
                "files in the current directory)",
                source="--store",
            )
        changes["store_dir"] = Path(args.store)
        changes["store_from_user"] = True
        changes["endpoint"] = None
    if args.endpoint:
        changes["endpoint"] = args.endpoint
        changes["store_from_user"] = False
    for name in ("update_endpoint", "user", "password", "auth", "timeout"):
        value = getattr(args, name)
        if value is not None:
            changes[name] = value
    if args.query_timeout is not None:
        changes["query_timeout"] = parse_seconds(args.query_timeout, "--query-timeout")
    if args.max_rows is not None:
        changes["max_rows"] = parse_rows(args.max_rows, "--max-rows")
    settings = dataclasses.replace(s, **changes)  # type: ignore[arg-type]
    settings.check()
    return settings


def _report(exc: InteroError, stream: TextIO) -> None:
    print(f"intero: error: {exc}", file=stream)
    if isinstance(exc, ValidationError):
        for v in exc.violations[:50]:
            where = f"{v.source}: " if v.source else ""
            print(f"  - {where}{v.focus_node} {v.path or ''}: {v.message}", file=stream)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        settings = _settings(args)
    except InputError as exc:
        print(f"intero: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    level = logging.DEBUG if args.verbose > 1 else logging.INFO if args.verbose else None
    logging.basicConfig(
        level=level or getattr(logging, settings.log_level.upper(), logging.WARNING),
        format="%(levelname)s %(name)s: %(message)s",
    )
    ctx = CliContext(settings)
    try:
        code: int = args.func(args, ctx)
    except InteroError as exc:
        if args.debug:
            raise
        _report(exc, ctx.err)
        code = exit_code(exc)
    except KeyboardInterrupt:
        code = 130
    except BrokenPipeError:
        code = 0
    except OSError as exc:
        if args.debug:
            raise
        print(f"intero: error: {exc}", file=sys.stderr)
        code = EXIT_INPUT
    except Exception as exc:  # the outermost handler: never a bare traceback
        if args.debug:
            raise
        logger.debug("unexpected error", exc_info=True)
        print(
            f"intero: internal error: {type(exc).__name__}: {exc} (run with --debug)",
            file=sys.stderr,
        )
        code = EXIT_ERROR
    finally:
        try:
            ctx.close()
        except InteroError as exc:
            _report(exc, ctx.err)
    return code


if __name__ == "__main__":
    sys.exit(main())
