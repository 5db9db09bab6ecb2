"""``GET /sites/layers`` and ``GET /sites/pending``: what the supervisors' page draws and lists."""

from __future__ import annotations

__all__ = ["check_site_iri", "router"]

import math
from typing import Annotated

from fastapi import APIRouter, Query
from pydantic import BaseModel, Field
from starlette.concurrency import run_in_threadpool

from kg import IRI, Store, n3
from kg.compile import compile_site
from nlp.grounding import check_site
from nlp.pending import PendingIntervention, pending_interventions
from service.api.deps import StoreDep
from service.errors import ProtocolError

router = APIRouter(prefix="/sites", tags=["sites"])

SiteParam = Annotated[str, Query(min_length=1, description="site (or grid map) IRI")]


class Layers(BaseModel):
    """A site's compiled layers as one character per cell, rows top (row 0) to bottom.

    ``.`` free, ``#`` blocked by the map or site data, ``X`` blocked by a fact, ``c`` a cost a
    fact or the site adds, ``s`` a speed limit.
    """

    map_iri: str
    rows: int
    cols: int
    resolution: float
    cells: list[str]
    facts: list[str] = Field(description="IRIs of the facts that shape the layers")


class Pending(BaseModel):
    iri: str
    text: str
    robot_id: str | None
    started_at: str | None
    place: str | None


def check_site_iri(site: str, store: Store) -> None:
    """Refuse (400) a site that is not an absolute IRI or that the store does not know."""
    try:
        n3(IRI(site))
    except ValueError as exc:
        raise ProtocolError(str(exc), source="site") from exc
    check_site(site, store)


def _layers(store: Store, site: str) -> Layers:
    check_site_iri(site, store)
    layers = compile_site(store, site)
    rows, cols = layers.shape
    out = []
    for r in range(rows):
        line = []
        for c in range(cols):
            if layers.blocked[r, c]:
                line.append("#" if layers.base_blocked[r, c] else "X")
            elif math.isfinite(float(layers.speed_limit[r, c])):
                line.append("s")
            elif float(layers.cost[r, c]) != float(layers.base_cost[r, c]):
                line.append("c")
            else:
                line.append(".")
        out.append("".join(line))
    facts = sorted({e.source for e in layers.effects if e.is_fact})
    return Layers(
        map_iri=layers.map_iri,
        rows=rows,
        cols=cols,
        resolution=layers.resolution,
        cells=out,
        facts=facts,
    )


@router.get("/layers", summary="A site's map with the knowledge overlays")
async def site_layers(site: SiteParam, store: StoreDep) -> Layers:
    """The compiled layers of ``site`` now: blocked cells, costs and speed limits, and the facts
    behind them."""
    return await run_in_threadpool(_layers, store, site)


@router.get("/pending", summary="Interventions awaiting a rationale's facts")
async def pending(store: StoreDep, site: Annotated[str | None, Query()] = None) -> list[Pending]:
    """Stored interventions with rationale text and no facts derived from them yet."""

    def find() -> list[PendingIntervention]:
        if site is not None:
            check_site_iri(site, store)
        return pending_interventions(store, site=site)

    found = await run_in_threadpool(find)
    return [
        Pending(
            iri=p.iri,
            text=p.text,
            robot_id=p.robot_id,
            started_at=p.started_at.isoformat() if p.started_at else None,
            place=p.place,
        )
        for p in found
    ]
