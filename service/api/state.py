"""What every request of the app shares: settings, the store, the write lock, the NLP model."""

from __future__ import annotations

__all__ = ["ServiceState"]

import threading
from dataclasses import dataclass, field
from typing import Any

from kg import Store
from kg.store import QueryLimits
from service.settings import HttpSettings, Settings


@dataclass
class ServiceState:
    """Built once by :func:`service.app.create_app`'s lifespan; held in ``app.state.intero``.

    ``writes`` serialises every write of this process: the embedded store has one writer, and
    read-check-write sequences (re-ingesting a record, a SPARQL update) must not interleave.
    """

    settings: Settings
    http: HttpSettings
    store: Store
    writes: threading.Lock = field(default_factory=threading.Lock)
    nlp_lock: threading.Lock = field(default_factory=threading.Lock)
    _nlp: Any = None
    _nlp_lock: threading.Lock = field(default_factory=threading.Lock)
    inline_slots: threading.BoundedSemaphore = field(init=False)

    def __post_init__(self) -> None:
        self.inline_slots = threading.BoundedSemaphore(self.http.inline_queries)

    @property
    def limits(self) -> QueryLimits:
        """The bounds of every ``/sparql`` query (INTERO_QUERY_TIMEOUT_S, INTERO_MAX_ROWS)."""
        return QueryLimits(timeout_s=self.http.query_timeout_s, max_rows=self.http.max_rows)

    def language(self) -> Any:
        """The spaCy pipeline of the settings, loaded on first use (seconds), then shared."""
        with self._nlp_lock:
            if self._nlp is None:
                from nlp.language import load_language

                s = self.settings
                self._nlp = load_language(
                    s.spacy_models, backend=s.nlp_backend, stanza_dir=s.stanza_dir
                )
            return self._nlp
