"""``GET /health``: is the service up and its store answering."""

from __future__ import annotations

__all__ = ["router"]

from fastapi import APIRouter
from pydantic import BaseModel

from service.api.deps import StoreDep

router = APIRouter(prefix="/health", tags=["health"])


class Health(BaseModel):
    status: str
    store: str


@router.get("", summary="Liveness and store check")
def health(store: StoreDep) -> Health:
    """``ok`` when the store answers a query; 503 (with the reason) when it cannot be reached."""
    store.ask("ASK {}")
    return Health(status="ok", store=store.location)
