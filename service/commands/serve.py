"""``intero serve``: the HTTP service (FastAPI under uvicorn).

    intero [--store DIR | --endpoint URL] serve [--host 127.0.0.1] [--port 8000] [--workers N]

Several workers are separate processes: they need the endpoint backend, since the embedded
store's directory has one writer (its lock admits one process).
"""

from __future__ import annotations

__all__ = ["register"]

import argparse
import os

from ontology.errors import InputError
from service.context import CliContext
from service.settings import Settings


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``serve`` to the ``intero`` parser."""
    p = subparsers.add_parser("serve", help="run the HTTP service (SPARQL endpoint, API, GUI)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    p.add_argument(
        "--workers", type=int, default=1, metavar="N", help="worker processes (N > 1: --endpoint)"
    )
    p.set_defaults(func=_serve)


def _worker_env(settings: Settings) -> dict[str, str]:
    """The settings as the ``INTERO_*`` variables the worker processes read."""
    values = {
        "INTERO_ENDPOINT": settings.endpoint,
        "INTERO_UPDATE_ENDPOINT": settings.update_endpoint,
        "INTERO_USER": settings.user,
        "INTERO_PASSWORD": settings.password,
        "INTERO_AUTH": settings.auth,
        "INTERO_TIMEOUT": str(settings.timeout),
        "INTERO_STORE": str(settings.store_dir),
    }
    return {k: v for k, v in values.items() if v is not None}


def _serve(args: argparse.Namespace, ctx: CliContext) -> int:
    import uvicorn

    settings = ctx.settings
    if args.workers < 1:
        raise InputError("--workers must be at least 1", source="--workers")
    if not 0 <= args.port <= 65535:
        raise InputError(f"no such port: {args.port}", source="--port")
    if args.workers > 1:
        if not settings.endpoint:
            raise InputError(
                f"--workers {args.workers} needs the endpoint backend (--endpoint URL): the "
                "embedded store has one writer, so only one worker process can open it",
                source="--workers",
            )
        os.environ.update(_worker_env(settings))
        uvicorn.run(
            "service.app:app_from_env",
            factory=True,
            host=args.host,
            port=args.port,
            workers=args.workers,
            log_level=settings.log_level.lower(),
        )
        return 0
    from service.app import create_app

    uvicorn.run(
        create_app(settings),
        host=args.host,
        port=args.port,
        log_level=settings.log_level.lower(),
    )
    return 0
