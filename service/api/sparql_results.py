"""Answers of ``/sparql``: the format by ``Accept``, the store's serialiser, streamed.

The query runs in a thread that writes the store's serialisation (:meth:`kg.Store.query_to`) into
a :class:`_Relay`. Small answers (under :data:`HOLD_BYTES`) are held until the query is done, so an
error or a limit still becomes a proper 4xx/503 response; larger ones stream as they are written
(a limit hit after that cuts the stream, and the log says so).

With the default ``INTERO_QUERY_ISOLATION=process`` an on-disk store's query is awaited from a
warm worker process (:meth:`kg.OxigraphStore.query_to_async`), except a lookup (one triple pattern
with an IRI subject), answered here by :meth:`kg.OxigraphStore.query_lookup`.

With ``INTERO_QUERY_ISOLATION=thread`` an embedded store's query is evaluated in that thread
(:func:`kg._inline.query_inline`) instead of a child process: the deadline is kept here (422, and
the relay refuses further output, which stops a query that is producing rows; one stuck before its
first row runs on in the background, holding one of ``INTERO_INLINE_QUERIES`` slots).
"""

from __future__ import annotations

__all__ = ["HOLD_BYTES", "negotiate", "stream_answer"]

import asyncio
import contextlib
import logging
import queue
import time
from collections.abc import AsyncIterator, Callable, Sequence
from typing import Any

from fastapi import Response
from fastapi.responses import StreamingResponse

from kg import OxigraphStore, QueryForm, StoreUnavailableError
from kg._inline import query_inline
from kg.errors import QueryTimeoutError
from service.api.state import ServiceState
from service.errors import NotAcceptableError

logger = logging.getLogger(__name__)

HOLD_BYTES = 256 * 1024
"""Answers up to this size are sent whole, with the status the query ended with."""

_SOLUTIONS: tuple[tuple[str, str], ...] = (
    ("application/sparql-results+json", "json"),
    ("application/sparql-results+xml", "xml"),
    ("text/csv", "csv"),
    ("text/tab-separated-values", "tsv"),
    ("application/json", "json"),
    ("application/xml", "xml"),
    ("text/xml", "xml"),
)
_BOOLEAN = tuple(c for c in _SOLUTIONS if c[1] in ("json", "xml"))
_GRAPHS: tuple[tuple[str, str], ...] = (
    ("text/turtle", "turtle"),
    ("application/n-triples", "ntriples"),
    ("application/ld+json", "jsonld"),
    ("application/rdf+xml", "rdfxml"),
    ("application/n-quads", "nquads"),
    ("application/trig", "trig"),
    ("application/x-turtle", "turtle"),
    ("text/plain", "ntriples"),
    ("application/json", "jsonld"),
    ("application/xml", "rdfxml"),
)
# The media type an answer is labelled with, per format.
_LABEL = {
    "json": "application/sparql-results+json",
    "xml": "application/sparql-results+xml",
    "csv": "text/csv; charset=utf-8",
    "tsv": "text/tab-separated-values; charset=utf-8",
    "turtle": "text/turtle; charset=utf-8",
    "ntriples": "application/n-triples",
    "jsonld": "application/ld+json",
    "rdfxml": "application/rdf+xml",
    "nquads": "application/n-quads",
    "trig": "application/trig",
}


def _ranges(accept: str) -> list[tuple[str, float]]:
    out = []
    for item in accept.split(","):
        media, *params = item.split(";")
        media = media.strip().lower()
        if not media:
            continue
        q = 1.0
        for p in params:
            key, _, value = p.partition("=")
            if key.strip().lower() == "q":
                try:
                    q = float(value.strip())
                except ValueError:
                    q = 0.0
        out.append((media, q))
    return out


def _quality(media: str, ranges: Sequence[tuple[str, float]]) -> float:
    """The q of the most specific range matching ``media`` (RFC 9110, 12.5.1)."""
    kind = media.split("/")[0]
    best, rank = 0.0, -1
    for pattern, q in ranges:
        if pattern == media:
            r = 2
        elif pattern == f"{kind}/*":
            r = 1
        elif pattern == "*/*":
            r = 0
        else:
            continue
        if r > rank:
            best, rank = q, r
    return best


_CHOSEN: dict[tuple[QueryForm | None, str | None], str] = {}  # clients send a few Accept headers
_CHOSEN_MAX = 256


def negotiate(form: QueryForm | None, accept: str | None) -> str:
    """:func:`choose`, remembered for the last few hundred (form, Accept) pairs."""
    key = (form, accept)
    fmt = _CHOSEN.get(key)
    if fmt is None:
        fmt = choose(form, accept)
        if len(_CHOSEN) >= _CHOSEN_MAX:
            _CHOSEN.clear()
        _CHOSEN[key] = fmt
    return fmt


def choose(form: QueryForm | None, accept: str | None) -> str:
    """The store format for ``form``'s answer that ``accept`` likes best (ours first on ties).

    Raises
    ------
    NotAcceptableError
        When ``accept`` excludes every format the answer can be written in.
    """
    if form in ("construct", "describe"):
        candidates = _GRAPHS
    elif form == "ask":
        candidates = _BOOLEAN
    else:
        candidates = _SOLUTIONS
    if not accept or not accept.strip():
        return candidates[0][1]
    ranges = _ranges(accept)
    best, chosen = 0.0, None
    for media, fmt in candidates:
        q = _quality(media, ranges)
        if q > best:
            best, chosen = q, fmt
    if chosen is None:
        offered = ", ".join(dict.fromkeys(m for m, _ in candidates))
        raise NotAcceptableError(
            f"cannot answer as {accept!r}; offered: {offered}", source="accept"
        )
    return chosen


class _Abandoned(Exception):  # noqa: N818 -- stops a query nobody waits for any more
    pass


class _Relay:
    """The file the query thread writes into; hands the bytes over to the response."""

    def __init__(self, hold: int, on_stream: Callable[[], None]) -> None:
        self._hold = hold
        self._on_stream = on_stream
        self._held = bytearray()
        self.streaming = False
        self.abandoned = False
        self.chunks: queue.Queue[bytes | BaseException | None] = queue.Queue(maxsize=64)

    def write(self, data: bytes | bytearray | memoryview) -> int:
        if self.abandoned:
            raise _Abandoned
        size = len(data)
        if self.streaming:
            self._put(bytes(data))
            return size
        self._held += data
        if len(self._held) >= self._hold:
            self.streaming = True
            self._put(bytes(self._held))
            self._held.clear()
            self._on_stream()
        return size

    def _put(self, chunk: bytes | BaseException | None) -> None:
        # Wait for a slow reader, but never for one that has gone.
        while True:
            if self.abandoned:
                raise _Abandoned
            try:
                self.chunks.put(chunk, timeout=0.5)
                return
            except queue.Full:
                continue

    def end(self, item: BaseException | None) -> None:
        """Tell the reader the answer ended (``None``) or failed."""
        with contextlib.suppress(_Abandoned):
            self._put(item)

    def held(self) -> bytes:
        return bytes(self._held)


async def stream_answer(
    state: ServiceState,
    query: str,
    *,
    form: QueryForm | None,
    accept: str | None,
    default_graphs: list[str] | None,
    named_graphs: list[str] | None,
) -> Response:
    """Run ``query`` and answer with its serialisation (see the module docstring).

    Raises
    ------
    NotAcceptableError
        Before running anything, when no acceptable format fits the query's form.
    QuerySyntaxError, QueryTimeoutError, ResultLimitError, StoreError
        When the query ends so before its answer outgrew :data:`HOLD_BYTES`.
    """
    fmt = negotiate(form, accept)
    store = state.store
    if (
        state.http.query_isolation == "process"
        and isinstance(store, OxigraphStore)
        and store.queries_async
    ):
        answer = store.query_lookup(
            query, format=fmt, default_graphs=default_graphs, named_graphs=named_graphs
        )
        if answer is not None:  # a lookup, answered here: bounded by its shape (see there)
            return Response(answer, media_type=_LABEL[fmt], headers={"Vary": "Accept"})
        return await _answer_async(store, state, query, fmt, default_graphs, named_graphs)
    inline = state.http.query_isolation == "thread" and isinstance(state.store, OxigraphStore)
    limit = state.limits.timeout_s
    if inline and not state.inline_slots.acquire(blocking=False):
        raise StoreUnavailableError(
            f"{state.http.inline_queries} queries are running (INTERO_INLINE_QUERIES); "
            "try again shortly",
            location=state.store.location,
        )
    loop = asyncio.get_running_loop()
    started: asyncio.Future[BaseException | None] = loop.create_future()

    def signal(value: BaseException | None) -> None:
        if not started.done():
            started.set_result(value)

    def streaming() -> None:
        loop.call_soon_threadsafe(signal, None)

    relay = _Relay(HOLD_BYTES, streaming)

    def run() -> None:
        try:
            _query_to(state, relay, query, fmt, default_graphs, named_graphs, inline=inline)
        except Exception as exc:  # handed over: raised in the request, or logged
            logger.debug("query ended with %s", type(exc).__name__, exc_info=True)
            # The traceback would keep the store's result iterator alive on another thread.
            exc.__traceback__ = None
            exc.__context__ = None
            if relay.abandoned:
                logger.info("a query past its deadline ended: %s", type(exc).__name__)
            elif relay.streaming:
                logger.warning("answer cut after streaming began: %s", exc)
                relay.end(exc)
            loop.call_soon_threadsafe(signal, exc)
            return
        finally:
            if inline:
                state.inline_slots.release()
        if relay.streaming:
            relay.end(None)
        loop.call_soon_threadsafe(signal, None)

    deadline = None if limit is None else time.monotonic() + limit
    state.query_threads.submit(run)
    try:
        error = await asyncio.wait_for(asyncio.shield(started), limit if inline else None)
    except TimeoutError:
        assert limit is not None
        relay.abandoned = True
        raise QueryTimeoutError(
            f"{state.store.location}: no answer within the time limit of {limit:g} s",
            limit_s=limit,
        ) from None
    headers = {"Vary": "Accept"}
    if not relay.streaming:
        if error is not None:
            raise error
        return Response(relay.held(), media_type=_LABEL[fmt], headers=headers)
    return StreamingResponse(
        _drain(relay, deadline if inline else None), media_type=_LABEL[fmt], headers=headers
    )


async def _answer_async(
    store: OxigraphStore,
    state: ServiceState,
    query: str,
    fmt: str,
    default_graphs: list[str] | None,
    named_graphs: list[str] | None,
) -> Response:
    """The answer of a query on the store's worker processes, awaited on the event loop.

    As the threaded path: held whole up to :data:`HOLD_BYTES` (so errors keep their status),
    streamed beyond; a client that goes away cancels the query (its worker is killed).
    """
    loop = asyncio.get_running_loop()
    started: asyncio.Future[BaseException | None] = loop.create_future()
    chunks: asyncio.Queue[bytes | None] | None = None  # made once the answer streams
    held = bytearray()
    streaming = False

    async def write(chunk: bytes) -> None:
        nonlocal streaming, chunks
        if chunks is not None:
            await chunks.put(chunk)
            return
        held.extend(chunk)
        if len(held) >= HOLD_BYTES:
            streaming = True
            chunks = asyncio.Queue(maxsize=64)
            await chunks.put(bytes(held))
            held.clear()
            started.set_result(None)

    async def run() -> None:
        try:
            await store.query_to_async(
                write,
                query,
                format=fmt,
                limits=state.limits,
                default_graphs=default_graphs,
                named_graphs=named_graphs,
            )
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # handed over: raised in the request, or logged
            logger.debug("query ended with %s", type(exc).__name__, exc_info=True)
            if chunks is not None:
                logger.warning("answer cut after streaming began: %s", exc)
                await chunks.put(None)
            elif not started.done():
                started.set_result(exc)
            return
        if chunks is not None:
            await chunks.put(None)
        elif not started.done():
            started.set_result(None)

    task = asyncio.create_task(run())
    try:
        error = await asyncio.shield(started)
    except asyncio.CancelledError:
        task.cancel()
        raise
    headers = {"Vary": "Accept"}
    if not streaming:
        if error is not None:
            raise error
        return Response(bytes(held), media_type=_LABEL[fmt], headers=headers)

    queued = chunks
    assert queued is not None

    async def drain() -> AsyncIterator[bytes]:
        try:
            while (item := await queued.get()) is not None:
                yield item
        finally:
            task.cancel()  # the client went away, or the answer is done (then a no-op)

    return StreamingResponse(drain(), media_type=_LABEL[fmt], headers=headers)


def _next_chunk(relay: _Relay, deadline: float | None) -> bytes | BaseException | None:
    if deadline is None:
        return relay.chunks.get()
    try:
        return relay.chunks.get(timeout=max(0.0, deadline - time.monotonic()))
    except queue.Empty:
        relay.abandoned = True
        logger.warning("answer cut at the query time limit")
        return None


async def _drain(relay: _Relay, deadline: float | None) -> AsyncIterator[bytes]:
    try:
        while True:
            item = await asyncio.to_thread(_next_chunk, relay, deadline)
            if item is None or isinstance(item, BaseException):
                return
            yield item
    finally:
        relay.abandoned = True  # the client went away, or the answer is done


def _query_to(
    state: ServiceState,
    out: Any,
    query: str,
    fmt: str,
    default_graphs: list[str] | None,
    named_graphs: list[str] | None,
    *,
    inline: bool,
) -> None:
    if inline:
        assert isinstance(state.store, OxigraphStore)
        query_inline(
            state.store,
            out,
            query,
            format=fmt,
            max_rows=state.limits.max_rows,
            default_graphs=default_graphs,
            named_graphs=named_graphs,
        )
        return
    state.store.query_to(
        out,
        query,
        format=fmt,
        limits=state.limits,
        default_graphs=default_graphs,
        named_graphs=named_graphs,
    )
