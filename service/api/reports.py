"""``GET /reports/demo/``: the report ``intero demo`` wrote (``index.html``, its plots, its JSON).

The directory is ``app.state.reports_dir`` when the app sets one, else ``out/demo`` in the
repository (where ``make demo`` writes it). Only files inside it are served.
"""

from __future__ import annotations

__all__ = ["DEFAULT_REPORTS", "router"]

from pathlib import Path

from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import FileResponse

DEFAULT_REPORTS = Path(__file__).resolve().parents[2] / "out" / "demo"

router = APIRouter(prefix="/reports", tags=["reports"])

_TYPES = {".html": "text/html", ".png": "image/png", ".json": "application/json"}


def _directory(request: Request) -> Path:
    given = getattr(request.app.state, "reports_dir", None)
    return Path(given) if given is not None else DEFAULT_REPORTS


def _file(request: Request, name: str) -> FileResponse:
    root = _directory(request).resolve()
    path = (root / name).resolve()
    if not path.is_relative_to(root) or path.suffix not in _TYPES or not path.is_file():
        raise HTTPException(status_code=404, detail=f"no report file {name!r} (run intero demo)")
    return FileResponse(path, media_type=_TYPES[path.suffix])


@router.get("/demo/", include_in_schema=False)
async def demo_page(request: Request) -> FileResponse:
    return _file(request, "index.html")


@router.get("/demo/{name:path}", include_in_schema=False)
async def demo_file(request: Request, name: str) -> FileResponse:
    return _file(request, name)
