"""The intero HTTP service: ``create_app(settings)`` builds the FastAPI app.

Settings are read when the app is built, never at import. The store is opened by the app's
lifespan (or handed in, for tests) and closed when it stops. Domain errors become HTTP statuses
and JSON bodies through :mod:`service.errors`, the one place that maps them.
"""

from __future__ import annotations

__all__ = ["app_from_env", "create_app"]

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from kg import Store
from ontology.errors import InteroError
from service.api import ROUTERS, sparql
from service.api.gui import STATIC
from service.api.reports import router as reports_router
from service.api.state import ServiceState
from service.context import CliContext
from service.errors import PayloadTooLargeError, error_body, http_status
from service.settings import HttpSettings, Settings

logger = logging.getLogger(__name__)

_DESCRIPTION = """A memory of what supervisors taught construction-site robots.

* **/sparql**: the SPARQL 1.1 Protocol (queries and updates at one path).
* Writes (updates, uploads, rationale, events) need `Authorization: Bearer <INTERO_TOKEN>`.
"""


class BodyLimit:
    """Refuse request bodies over ``limit`` bytes with 413.

    A declared ``Content-Length`` over the limit is refused before the body is read. A body
    without one (chunked) is read here first, up to the limit, and handed on whole: the routes
    then never see a partial body, and a JSON route answers 413 too, not a parse error.
    """

    def __init__(self, app: ASGIApp, limit: int) -> None:
        self.app = app
        self.limit = limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = None
        chunked = False
        for name, value in scope["headers"]:
            if name == b"content-length":
                try:
                    declared = int(value)
                except ValueError:
                    declared = None
            elif name == b"transfer-encoding":
                chunked = True
        if not chunked:  # no body, or one the server holds to its declared length
            if declared is not None and declared > self.limit:
                await self._refuse(scope, receive, send)
                return
            await self.app(scope, receive, send)
            return
        body = bytearray()
        more = True
        while more:
            message = await receive()
            if message["type"] != "http.request":
                await self.app(scope, receive, send)  # a disconnect: let the app see it
                return
            body += message.get("body", b"")
            more = message.get("more_body", False)
            if len(body) > self.limit:
                await self._refuse(scope, receive, send)
                return
        replayed = False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": bytes(body), "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _refuse(self, scope: Scope, receive: Receive, send: Send) -> None:
        exc = PayloadTooLargeError(
            f"the request body is over the limit of {self.limit} bytes (INTERO_MAX_BODY_BYTES)"
        )
        response = JSONResponse(
            error_body(exc), status_code=http_status(exc), headers={"Connection": "close"}
        )
        await response(scope, receive, send)


class FastPath:
    """Serve ``path`` by ``endpoint`` (a plain ASGI app) ahead of FastAPI's routing, its domain
    errors mapped as the app maps them (other exceptions reach the app's 500 handler)."""

    def __init__(self, app: ASGIApp, path: str, endpoint: ASGIApp) -> None:
        self.app = app
        self.path = path
        self.endpoint = endpoint

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["path"] != scope.get("root_path", "") + self.path:
            await self.app(scope, receive, send)
            return
        try:
            await self.endpoint(scope, receive, send)
        except InteroError as exc:
            await _error_response(exc)(scope, receive, send)


def _error_response(exc: InteroError) -> JSONResponse:
    status = http_status(exc)
    headers = {"WWW-Authenticate": 'Bearer realm="intero"'} if status == 401 else None
    if status >= 500:
        logger.warning("%s: %s", type(exc).__name__, exc)
    return JSONResponse(error_body(exc), status_code=status, headers=headers)


async def _domain_error(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, InteroError)
    return _error_response(exc)


async def _internal_error(_request: Request, exc: Exception) -> JSONResponse:
    # The outermost handler: a bug must not leak a traceback to the client.
    logger.error("internal error", exc_info=exc)
    return JSONResponse(
        {"error": "InternalError", "message": f"{type(exc).__name__} (see the service log)"},
        status_code=500,
    )


def create_app(
    settings: Settings, http: HttpSettings | None = None, *, store: Store | None = None
) -> FastAPI:
    """The app for ``settings`` (``http``: from ``INTERO_*`` now, when not given).

    Parameters
    ----------
    store
        Serve this store (the caller closes it) instead of opening the one of ``settings``.
    """
    http_settings = http if http is not None else HttpSettings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        ctx = CliContext(settings)
        served = store if store is not None else ctx.store()
        app.state.intero = ServiceState(settings=settings, http=http_settings, store=served)
        logger.info("serving %s", served.location)
        try:
            yield
        finally:
            app.state.intero.query_threads.shutdown(wait=False, cancel_futures=True)
            ctx.close()

    app = FastAPI(
        title="intero",
        version="0.1.0",
        description=_DESCRIPTION,
        lifespan=lifespan,
        # No OpenTelemetry here: FastAPI's check for a configured provider on every request
        # cost 4% of a point query's time in this process.
        telemetry={"tracing": False, "metrics": False, "logs": False},
    )
    for router in ROUTERS:
        app.include_router(router)
    described = app.openapi

    def openapi() -> dict[str, Any]:
        spec = described()  # built once, then cached by FastAPI: the addition is kept
        spec["paths"].setdefault("/sparql", sparql.OPENAPI)
        return spec

    app.openapi = openapi  # type: ignore[method-assign]
    app.include_router(reports_router)
    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    app.add_exception_handler(InteroError, _domain_error)
    app.add_exception_handler(Exception, _internal_error)
    app.add_middleware(FastPath, path="/sparql", endpoint=sparql.endpoint)  # inside BodyLimit
    app.add_middleware(BodyLimit, limit=http_settings.max_body_bytes)
    return app


def app_from_env() -> FastAPI:
    """The app of the environment's settings: the factory ``uvicorn --factory`` workers call."""
    return create_app(Settings.from_env())
