"""What every request of the app shares: settings, the store, the write lock, the ingestor."""

from __future__ import annotations

__all__ = ["ServiceState"]

import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

from kg import Store
from kg.store import QueryLimits
from service.settings import HttpSettings, Settings
from service.usecases.ingest import Ingestor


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
    inline_slots: threading.BoundedSemaphore = field(init=False)
    query_threads: ThreadPoolExecutor = field(init=False)
    ingestor: Ingestor = field(init=False)

    def __post_init__(self) -> None:
        self.inline_slots = threading.BoundedSemaphore(self.http.inline_queries)
        # The threads that run /sparql queries (a query waits there for its worker process, or
        # is evaluated there in thread mode); kept, since starting a thread per request blocks the
        # event loop until the new thread runs.
        self.query_threads = ThreadPoolExecutor(
            max_workers=self.http.inline_queries + 32, thread_name_prefix="intero-sparql"
        )
        s = self.settings
        # One per app: the language model (seconds to load) and the lexicons are kept.
        self.ingestor = Ingestor(
            lambda: self.store,
            spacy_models=s.spacy_models,
            backend=s.nlp_backend,
            stanza_dir=s.stanza_dir,
        )

    @property
    def limits(self) -> QueryLimits:
        """The bounds of every ``/sparql`` query (INTERO_QUERY_TIMEOUT, INTERO_MAX_ROWS)."""
        return self.settings.query_limits
