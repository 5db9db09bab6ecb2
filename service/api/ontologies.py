"""``POST /ontologies?graph=IRI``: RDF (by ``Content-Type``) into a named graph, all or nothing."""

from __future__ import annotations

__all__ = ["router"]

from typing import Annotated, Any

from fastapi import APIRouter, Query, Request
from starlette.concurrency import run_in_threadpool

from kg import IRI, RdfFormat, n3, parse_rdf
from ontology.errors import ValidationError
from service.api.deps import WriteAccess, WriteAccessDep
from service.api.schemas import OntologyStored
from service.errors import ProtocolError, UnsupportedMediaTypeError

router = APIRouter(prefix="/ontologies", tags=["ontologies"])

MEDIA_TYPES: dict[str, RdfFormat] = {
    "text/turtle": "turtle",
    "application/x-turtle": "turtle",
    "application/n-triples": "ntriples",
    "application/n-quads": "nquads",
    "application/trig": "trig",
    "application/ld+json": "jsonld",
    "application/rdf+xml": "rdfxml",
}
_BODY: dict[str, Any] = {
    "required": True,
    "content": {m: {"schema": {"type": "string"}} for m in MEDIA_TYPES},
}


def _format(request: Request) -> RdfFormat:
    header = request.headers.get("content-type", "")
    media, _, params = header.partition(";")
    fmt = MEDIA_TYPES.get(media.strip().lower())
    if fmt is None:
        raise UnsupportedMediaTypeError(
            f"Content-Type {media.strip() or '(none)'} is not RDF intero reads; "
            f"use one of {', '.join(MEDIA_TYPES)}",
            source="content-type",
        )
    charset = params.partition("charset=")[2].strip().strip('"').lower()
    if charset and charset not in ("utf-8", "utf8"):
        raise UnsupportedMediaTypeError(f"charset={charset}: RDF must be UTF-8", source="charset")
    return fmt


def _store(access: WriteAccess, body: bytes, fmt: RdfFormat, graph: str, validate: bool) -> int:
    if validate:
        from kg.validate import failing, validate_data

        bad = failing(validate_data(body, fmt, source="<body>"))
        if bad:
            raise ValidationError(bad, source="<body>")
    else:
        parse_rdf(body, fmt, source="<body>")  # a malformed body is refused before the lock
    with access.lock:
        return access.store.load(body, format=fmt, graph=graph, source="<body>")


@router.post(
    "",
    status_code=201,
    summary="Upload RDF into a named graph",
    openapi_extra={"requestBody": _BODY},
    responses={
        400: {"description": "malformed RDF (with line and column); nothing stored"},
        413: {"description": "body over INTERO_MAX_BODY_BYTES"},
        415: {"description": "not an RDF media type"},
        422: {"description": "SHACL violations (with validate=true); nothing stored"},
    },
)
async def upload(
    request: Request,
    access: WriteAccessDep,
    graph: Annotated[str, Query(description="the named graph to add the triples to")],
    validate: Annotated[bool, Query(description="SHACL-validate first (shapes.ttl)")] = False,
) -> OntologyStored:
    """Add the body's triples to ``graph`` in one transaction; a bad body changes nothing."""
    try:
        n3(IRI(graph))
    except ValueError as exc:
        raise ProtocolError(str(exc), source="graph") from exc
    fmt = _format(request)
    body = await request.body()
    added = await run_in_threadpool(_store, access, body, fmt, graph, validate)
    return OntologyStored(graph=graph, format=fmt, triples=added, validated=validate)
