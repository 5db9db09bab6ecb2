"""``GET /graphs``: the named graphs holding data."""

from __future__ import annotations

__all__ = ["router"]

from functools import cache
from pathlib import Path

from fastapi import APIRouter
from pydantic import BaseModel
from starlette.concurrency import run_in_threadpool

from kg import Literal, Store
from service.api.deps import StoreDep

router = APIRouter(prefix="/graphs", tags=["graphs"])
_QUERIES = Path(__file__).resolve().parent / "queries"


@cache
def _query(name: str) -> str:
    return (_QUERIES / name).read_text(encoding="utf-8")


class GraphInfo(BaseModel):
    iri: str
    triples: int


class GraphList(BaseModel):
    graphs: list[GraphInfo]


def _graphs(store: Store) -> GraphList:
    # One aggregate query: the store counts, not a loop over every quad here.
    graphs = []
    for row in store.select(_query("graph_counts.rq")).rows:
        count = row.get("triples")
        if isinstance(count, Literal):
            graphs.append(GraphInfo(iri=str(row["graph"]), triples=int(count.value)))
    return GraphList(graphs=graphs)


@router.get("", summary="List the named graphs")
async def list_graphs(store: StoreDep) -> GraphList:
    """Every named graph with at least one triple, with its triple count."""
    return await run_in_threadpool(_graphs, store)
