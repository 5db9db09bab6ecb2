"""The dependencies of the routes, as ``Annotated`` aliases: the only module that defines them.

Tests swap any of them with ``app.dependency_overrides[get_store] = ...``.
"""

from __future__ import annotations

__all__ = [
    "HttpSettingsDep",
    "ServiceStateDep",
    "StoreDep",
    "WriteAccess",
    "WriteAccessDep",
    "bearer",
    "get_http_settings",
    "get_state",
    "get_state_now",
    "get_store",
    "require_write",
]

import secrets
import threading
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from kg import Store
from service.api.state import ServiceState
from service.errors import NotAuthenticatedError, WriteForbiddenError
from service.settings import HttpSettings

_bearer = HTTPBearer(
    auto_error=False,
    description="The token of INTERO_TOKEN; every request that changes data needs it.",
)


# The dependencies that only look things up are ``async``: FastAPI runs a plain ``def`` dependency
# in its thread pool, a thread hop per dependency and request (measured: most of a point query's
# time in the service).


def get_state_now(request: Request) -> ServiceState:
    """The app's state, for a route that takes no dependencies (``/sparql``: they cost time)."""
    state: ServiceState = request.app.state.intero
    return state


async def get_state(request: Request) -> ServiceState:
    return get_state_now(request)


ServiceStateDep = Annotated[ServiceState, Depends(get_state)]


async def get_store(state: ServiceStateDep) -> Store:
    return state.store


async def get_http_settings(state: ServiceStateDep) -> HttpSettings:
    return state.http


StoreDep = Annotated[Store, Depends(get_store)]
HttpSettingsDep = Annotated[HttpSettings, Depends(get_http_settings)]


@dataclass(frozen=True, slots=True)
class WriteAccess:
    """Proof that the caller may write, and the lock every write of this process holds."""

    store: Store
    lock: threading.Lock


def require_write(
    state: ServiceStateDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
) -> WriteAccess:
    """Check ``Authorization: Bearer TOKEN`` against ``INTERO_TOKEN``.

    Raises
    ------
    WriteForbiddenError
        When no token is configured (writes are off) or the token is wrong.
    NotAuthenticatedError
        When the request carries no bearer token.
    """
    expected = state.http.token
    if expected is None or not expected.get_secret_value():
        raise WriteForbiddenError(
            "writes are disabled: start the service with INTERO_TOKEN=<secret> in its "
            "environment and send 'Authorization: Bearer <secret>'"
        )
    if credentials is None or credentials.scheme.lower() != "bearer":
        raise NotAuthenticatedError(
            "this request changes data: send 'Authorization: Bearer <INTERO_TOKEN>'"
        )
    if not secrets.compare_digest(
        credentials.credentials.encode("utf-8"), expected.get_secret_value().encode("utf-8")
    ):
        raise WriteForbiddenError("wrong bearer token")
    return WriteAccess(state.store, state.writes)


WriteAccessDep = Annotated[WriteAccess, Depends(require_write)]


async def bearer(request: Request) -> HTTPAuthorizationCredentials | None:
    """The request's bearer credentials, for routes that need a token only sometimes."""
    return await _bearer(request)
