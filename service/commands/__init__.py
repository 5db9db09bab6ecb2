"""One module per command group of the ``intero`` CLI; each exposes ``register(subparsers)``."""

from __future__ import annotations

__all__ = ["COMMAND_MODULES"]

# Each module defines ``register(subparsers: argparse._SubParsersAction) -> None`` and sets
# ``func=(args, ctx) -> int`` on the parsers it adds. Order = order in ``intero --help``.
COMMAND_MODULES: tuple[str, ...] = (
    "service.commands.store_cmds",
    "service.commands.motion",
    "service.commands.plan",
    "service.commands.masks",
    "service.commands.ingest",
    "service.commands.sim",
    "service.commands.replay",
    "service.commands.serve",
    "service.commands.demo",
)
