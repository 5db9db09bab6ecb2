"""``GET /graphs``: the named graphs holding data."""

from __future__ import annotations

__all__ = ["router"]

from fastapi import APIRouter
from pydantic import BaseModel

from service.api.deps import StoreDep

router = APIRouter(prefix="/graphs", tags=["graphs"])


class GraphInfo(BaseModel):
    iri: str
    triples: int


class GraphList(BaseModel):
    graphs: list[GraphInfo]


@router.get("", summary="List the named graphs")
def list_graphs(store: StoreDep) -> GraphList:
    """Every named graph with at least one triple, with its triple count."""
    return GraphList(
        graphs=[GraphInfo(iri=g, triples=store.count(graph=g)) for g in store.graphs()]
    )
