"""What a command gets: the settings, the store it asked for (opened lazily), output streams."""

from __future__ import annotations

__all__ = ["CliContext"]

import sys
from dataclasses import dataclass, field
from typing import TextIO

from kg import Store, open_store
from service.settings import Settings


@dataclass
class CliContext:
    settings: Settings
    out: TextIO = field(default_factory=lambda: sys.stdout)
    err: TextIO = field(default_factory=lambda: sys.stderr)
    _store: Store | None = None

    def store(self) -> Store:
        """The store of ``--store``/``--endpoint`` (opened on first use, closed by the CLI)."""
        if self._store is None:
            s = self.settings
            if s.endpoint:
                self._store = open_store(
                    endpoint=s.endpoint,
                    update_endpoint=s.update_endpoint,
                    user=s.user,
                    password=s.password,
                    auth=s.auth,
                    timeout=s.timeout,
                )
            else:
                s.store_dir.parent.mkdir(parents=True, exist_ok=True)
                self._store = open_store(store_dir=s.store_dir, query_workers=s.query_workers)
        return self._store

    def close(self) -> None:
        if self._store is not None:
            self._store.close()
            self._store = None
