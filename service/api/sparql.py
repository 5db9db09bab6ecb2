"""``/sparql``: the SPARQL 1.1 Protocol, queries and updates at one path.

Queries: ``GET ?query=``, ``POST`` form (``application/x-www-form-urlencoded``) or ``POST
application/sparql-query``, with ``default-graph-uri``/``named-graph-uri``. Updates: ``POST`` form
``update=`` or ``POST application/sparql-update``, with ``using-graph-uri``/
``using-named-graph-uri``, and a bearer token. Answers by ``Accept``: SPARQL results JSON, XML,
CSV, TSV; Turtle, N-Triples, JSON-LD, RDF/XML (and N-Quads, TriG) for graphs, written by the
store's own serialisers (:meth:`kg.Store.query_to`) and streamed.

The 4xx cases of the protocol: a method other than GET/POST (405), an update by GET, a repeated
or missing ``query``/``update``, a dataset given both by the protocol and by ``USING``/``WITH``
(400), a body without one of the three media types or not in UTF-8 (415), no acceptable answer
format (406), a malformed query (400, with line and column). ``LOAD`` and ``SERVICE`` are refused
(403) unless ``INTERO_FETCH_HOSTS`` lists the host.
"""

from __future__ import annotations

__all__ = ["OPENAPI", "endpoint"]

import urllib.parse
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.types import Receive, Scope, Send

from kg import IRI, QuerySyntaxError, n3, query_form
from service.api.deps import bearer, require_write
from service.api.sparql_results import stream_answer
from service.api.sparql_text import (
    Token,
    fetch_targets,
    has_relative_iri,
    host_of,
    keywords,
    plain,
    tokens,
    with_base,
    with_using,
)
from service.api.state import ServiceState
from service.errors import FetchRefusedError, ProtocolError, UnsupportedMediaTypeError

FORM = "application/x-www-form-urlencoded"
QUERY = "application/sparql-query"
UPDATE = "application/sparql-update"

_DATASET_DOC = {
    "default-graph-uri": "a default graph of the query's dataset (repeatable)",
    "named-graph-uri": "a named graph of the query's dataset (repeatable)",
    "using-graph-uri": "a default graph for the update's WHERE (repeatable)",
    "using-named-graph-uri": "a named graph for the update's WHERE (repeatable)",
}
_PARAMETERS: list[dict[str, Any]] = [
    {
        "name": "query",
        "in": "query",
        "required": False,
        "schema": {"type": "string"},
        "description": "the SPARQL query (GET, or POST with a SPARQL body's dataset)",
    },
    *(
        {
            "name": name,
            "in": "query",
            "required": False,
            "schema": {"type": "array", "items": {"type": "string"}},
            "style": "form",
            "explode": True,
            "description": doc,
        }
        for name, doc in _DATASET_DOC.items()
    ),
]
_ANSWERS: dict[str, Any] = {
    "200": {
        "description": "the answer, in the format the Accept header asks for",
        "content": {
            m: {"schema": {"type": "string"}}
            for m in (
                "application/sparql-results+json",
                "application/sparql-results+xml",
                "text/csv",
                "text/tab-separated-values",
                "text/turtle",
                "application/n-triples",
                "application/ld+json",
                "application/rdf+xml",
            )
        },
    }
}


@dataclass(frozen=True, slots=True)
class Operation:
    """One protocol request, checked: a query or an update, with its dataset."""

    kind: str  # "query" or "update"
    text: str
    default_graphs: tuple[str, ...] = ()
    named_graphs: tuple[str, ...] = ()
    params: dict[str, list[str]] = field(default_factory=dict)


def _pairs(text: str, where: str) -> list[tuple[str, str]]:
    try:
        return urllib.parse.parse_qsl(
            text, keep_blank_values=True, strict_parsing=False, encoding="utf-8", errors="strict"
        )
    except (UnicodeDecodeError, ValueError) as exc:
        raise ProtocolError(f"the {where} is not UTF-8 percent-encoding: {exc}") from exc


def _grouped(pairs: Sequence[tuple[str, str]]) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for key, value in pairs:
        out.setdefault(key, []).append(value)
    return out


def _graphs(params: dict[str, list[str]], name: str) -> tuple[str, ...]:
    graphs = params.get(name, [])
    for g in graphs:
        try:
            n3(IRI(g))
        except ValueError as exc:
            raise ProtocolError(f"{name}: {exc}", source=name) from exc
    return tuple(graphs)


def _one(params: dict[str, list[str]], name: str) -> str:
    values = params.get(name, [])
    if len(values) != 1:
        raise ProtocolError(f"give exactly one {name!r} parameter, not {len(values)}", source=name)
    return values[0]


def _operation(kind: str, text: str, params: dict[str, list[str]]) -> Operation:
    if kind == "query":
        wrong: list[str] = [p for p in ("using-graph-uri", "using-named-graph-uri") if p in params]
        if wrong:
            raise ProtocolError(f"{wrong[0]} is for updates; a query takes default-graph-uri")
        return Operation(
            "query",
            text,
            _graphs(params, "default-graph-uri"),
            _graphs(params, "named-graph-uri"),
            params,
        )
    wrong = [p for p in ("default-graph-uri", "named-graph-uri") if p in params]
    if wrong:
        raise ProtocolError(f"{wrong[0]} is for queries; an update takes using-graph-uri")
    return Operation(
        "update",
        text,
        _graphs(params, "using-graph-uri"),
        _graphs(params, "using-named-graph-uri"),
        params,
    )


def _media_type(request: Request) -> tuple[str | None, dict[str, str]]:
    header = request.headers.get("content-type")
    if not header:
        return None, {}
    media, *rest = header.split(";")
    options = {}
    for item in rest:
        key, _, value = item.partition("=")
        options[key.strip().lower()] = value.strip().strip('"')
    return media.strip().lower(), options


def _decode(body: bytes, charset: str | None) -> str:
    if charset is not None and charset.lower().replace("_", "-") not in ("utf-8", "utf8"):
        raise UnsupportedMediaTypeError(
            f"charset={charset}: the SPARQL protocol body must be UTF-8", source="content-type"
        )
    try:
        return body.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UnsupportedMediaTypeError(
            f"the body is not UTF-8 (byte {exc.start})", source="body"
        ) from exc


def parse_get(query_string: str) -> Operation:
    """The operation of a GET: a query (an update by GET is refused)."""
    params = _grouped(_pairs(query_string, "query string"))
    if "update" in params:
        raise ProtocolError("an update must be sent by POST, not GET", source="update")
    return _operation("query", _one(params, "query"), params)


def parse_post(
    query_string: str, media: str | None, options: dict[str, str], body: bytes
) -> Operation:
    """The operation of a POST, by its media type."""
    url_params = _grouped(_pairs(query_string, "query string"))
    if media == FORM:
        text = _decode(body, options.get("charset"))
        params = _grouped([*_pairs(query_string, "query string"), *_pairs(text, "form body")])
        if "query" in params and "update" in params:
            raise ProtocolError("give either 'query' or 'update', not both")
        if "update" in params:
            return _operation("update", _one(params, "update"), params)
        return _operation("query", _one(params, "query"), params)
    if media in (QUERY, UPDATE):
        kind = "query" if media == QUERY else "update"
        for name in ("query", "update"):
            if name in url_params:
                raise ProtocolError(
                    f"the {kind} is the body ({media}): no {name!r} parameter too", source=name
                )
        return _operation(kind, _decode(body, options.get("charset")), url_params)
    raise UnsupportedMediaTypeError(
        f"POST needs Content-Type {FORM}, {QUERY} or {UPDATE}"
        + (f", not {media}" if media else " (none was given)"),
        source="content-type",
    )


def _check_fetches(toks: list[Token], allowed: Sequence[str]) -> None:
    for keyword, target in fetch_targets(toks):
        host = host_of(target) if target else None
        if host is None or host not in allowed:
            what = f"<{target}>" if target else "a target given by a variable or prefixed name"
            hint = (
                "add its host to INTERO_FETCH_HOSTS"
                if host
                else "only absolute http(s) IRIs of INTERO_FETCH_HOSTS are allowed"
            )
            raise FetchRefusedError(
                f"{keyword} {what} is refused: the service fetches no URL for a caller ({hint})",
                source=keyword,
            )


def _based(text: str, base: str, toks: list[Token] | None = None) -> tuple[str, int]:
    if not has_relative_iri(toks if toks is not None else text):
        return text, 0
    return with_base(text, base)


def _unshift(exc: QuerySyntaxError, shift: int) -> QuerySyntaxError:
    """The error with its column back in the caller's text (the added BASE is on line 1)."""
    if shift and exc.line == 1 and exc.column is not None:
        return QuerySyntaxError(
            exc.message, source=exc.source, line=1, column=max(1, exc.column - shift)
        )
    return exc


def _base_iri(request: Request, state: ServiceState) -> str:
    if state.http.base_iri:
        return state.http.base_iri
    url = request.url
    return f"{url.scheme}://{url.netloc}{url.path}"


def _run_update(state: ServiceState, op: Operation, base: str) -> None:
    if op.default_graphs or op.named_graphs:
        clash = keywords(op.text) & {"USING", "WITH"}
        if clash:
            raise ProtocolError(
                f"the update has {sorted(clash)[0]} and the request using-graph-uri/"
                "using-named-graph-uri: give the dataset one way",
                source="using-graph-uri",
            )
    text = with_using(op.text, op.default_graphs, op.named_graphs)
    text, shift = _based(text, base)
    with state.writes:
        try:
            state.store.update(text)
        except QuerySyntaxError as exc:
            raise _unshift(exc, shift) from exc


async def _execute(request: Request, state: ServiceState, op: Operation) -> Response:
    if op.kind == "update":
        _check_fetches(tokens(op.text), state.http.fetch_hosts)
        require_write(state, await bearer(request))
        await run_in_threadpool(_run_update, state, op, _base_iri(request, state))
        return Response(status_code=204)
    text, shift = op.text, 0
    if not plain(op.text):
        toks = tokens(op.text)  # once: for LOAD/SERVICE, and for relative IRIs
        _check_fetches(toks, state.http.fetch_hosts)
        text, shift = _based(op.text, _base_iri(request, state), toks)
    dataset = bool(op.default_graphs or op.named_graphs)
    try:
        return await stream_answer(
            state,
            text,
            form=query_form(text),
            accept=request.headers.get("accept"),
            default_graphs=list(op.default_graphs) if dataset else None,
            named_graphs=list(op.named_graphs) if dataset else None,
        )
    except QuerySyntaxError as exc:
        raise _unshift(exc, shift) from exc


# The OpenAPI description of /sparql (a plain ASGI endpoint: FastAPI does not see it), merged
# into the app's spec by service.app.
OPENAPI: dict[str, Any] = {
    "get": {
        "tags": ["sparql"],
        "summary": "SPARQL query by GET",
        "description": "A query in `?query=` with its dataset in `default-graph-uri`/"
        "`named-graph-uri`.",
        "operationId": "sparql_get",
        "parameters": _PARAMETERS,
        "responses": _ANSWERS,
    },
    "post": {
        "tags": ["sparql"],
        "summary": "SPARQL query or update by POST",
        "description": "A query or an update, by form or as the body; updates need the bearer "
        "token.",
        "operationId": "sparql_post",
        "parameters": _PARAMETERS,
        "responses": _ANSWERS,
        "requestBody": {
            "required": True,
            "content": {
                FORM: {
                    "schema": {
                        "type": "object",
                        "properties": {
                            "query": {"type": "string"},
                            "update": {"type": "string"},
                        },
                    }
                },
                QUERY: {"schema": {"type": "string"}},
                UPDATE: {"schema": {"type": "string"}},
            },
        },
    },
}


async def endpoint(scope: Scope, receive: Receive, send: Send) -> None:
    """``/sparql`` as a plain ASGI app, served ahead of FastAPI's routing (its route and
    dependency machinery cost about as much as the rest of a point query's request).

    Raises the domain errors (:class:`ontology.errors.InteroError`) for the app to map.
    """
    request = Request(scope, receive)
    state: ServiceState = scope["app"].state.intero
    method = scope["method"]
    if method == "GET":
        op = parse_get(scope["query_string"].decode("latin-1"))
    elif method == "POST":
        media, options = _media_type(request)
        body = await request.body()
        op = parse_post(scope["query_string"].decode("latin-1"), media, options, body)
    else:
        response: Response = JSONResponse(
            {
                "error": "MethodNotAllowed",
                "message": f"/sparql takes GET (a query) or POST (a query or an update), "
                f"not {method}",
            },
            status_code=405,
            headers={"Allow": "GET, POST"},
        )
        await response(scope, receive, send)
        return
    response = await _execute(request, state, op)
    await response(scope, receive, send)
