"""``GET /``: the supervisors' page (plain HTML/JS in ``service/static``, no build step);
``GET /yasgui``: YASGUI (vendored from npm, unchanged) pointed at ``/sparql``."""

from __future__ import annotations

__all__ = ["STATIC", "router"]

from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse

STATIC = Path(__file__).resolve().parent.parent / "static"

router = APIRouter(tags=["gui"])


@router.get("/", include_in_schema=False)
async def page() -> FileResponse:
    return FileResponse(STATIC / "index.html", media_type="text/html")


@router.get("/yasgui", include_in_schema=False)
async def yasgui() -> FileResponse:
    return FileResponse(STATIC / "yasgui" / "index.html", media_type="text/html")
