"""A query of the embedded store evaluated in this process, its answer streamed to a file.

:meth:`kg.OxigraphStore.query_to` runs every query in a child process so that it can be stopped at
its deadline; starting that process costs 0.1 s and more, which caps a server at a few queries a
second. This is the same evaluation and the same writers (:mod:`kg._bounded`, :mod:`kg._results`)
without the child: no deadline of its own. For callers that bound time themselves and accept that
a query past its deadline keeps running to its end in the background (the HTTP service's
``INTERO_QUERY_ISOLATION=thread``).
"""

from __future__ import annotations

__all__ = ["query_inline"]

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, BinaryIO

from kg._bounded import QueryJob, _evaluate
from kg._forms import query_form, syntax_error
from kg._results import RowLimitReached, Sink, check_format
from kg.errors import ResultLimitError, StoreError
from kg.store import QueryOutcome
from ontology.namespaces import PREFIXES

if TYPE_CHECKING:  # kg._oxigraph answers its lookups here
    from kg._oxigraph import OxigraphStore


def query_inline(
    store: OxigraphStore,
    out: BinaryIO,
    query: str,
    *,
    format: str,
    max_rows: int | None = 1_000_000,
    default_graphs: Sequence[str] | None = None,
    named_graphs: Sequence[str] | None = None,
) -> QueryOutcome:
    """Evaluate ``query`` here and stream its answer to ``out`` (as :meth:`kg.Store.query_to`,
    without the time limit).

    Raises
    ------
    QuerySyntaxError, ResultFormatError
        The query is malformed, or ``format`` does not fit it (nothing written).
    ResultLimitError
        The answer has more than ``max_rows`` rows (``max_rows`` were written).
    StoreError
        Evaluation failed.
    """
    form = query_form(query)
    if form is not None:
        check_format("graph" if form in ("construct", "describe") else form, format)  # type: ignore[arg-type]
    job = QueryJob(
        path=None,
        query=query,
        format=format,
        max_rows=max_rows,
        default_graphs=tuple(default_graphs) if default_graphs is not None else None,
        named_graphs=tuple(named_graphs) if named_graphs is not None else None,
        prefixes=tuple(PREFIXES.items()),
    )
    start = time.monotonic()
    # pyoxigraph's result iterators must be dropped on the thread that made them: errors are
    # raised only after the except blocks, so no traceback keeps _evaluate's frame alive.
    error: Exception | None = None
    try:
        kind, rows = _evaluate(store._db, job, Sink(out.write))
    except RowLimitReached as exc:
        # kg._results keeps the limit exception in a local it re-raises (a frame <-> traceback
        # cycle holding the result iterator): cut it here, so the iterator goes now, on this
        # thread (a full gc.collect() took seconds in a process holding language models).
        exc.__traceback__ = None
        error = ResultLimitError(
            f"{store.location}: the answer has more than {max_rows} rows, the row limit; "
            f"the first {exc.rows} were written",
            max_rows=exc.rows,
        )
    except SyntaxError as exc:
        error = syntax_error(str(exc), query, source="<query>")
    except (OSError, RuntimeError, ValueError, TypeError) as exc:
        error = StoreError(f"{store.location}: query failed: {type(exc).__name__}: {exc}")
    if error is not None:
        raise error
    return QueryOutcome(kind=kind, rows=rows, seconds=time.monotonic() - start)
