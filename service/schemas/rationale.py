"""Rationale ingestion (``intero ingest`` and ``POST /rationale``): records in, facts out."""

from __future__ import annotations

__all__ = ["IngestRequest", "IngestResponse", "IngestedRecord"]

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field

from nlp.records import RationaleRecord


class IngestRequest(BaseModel):
    """Records to extract facts from; ``dry_run`` stores nothing."""

    model_config = ConfigDict(extra="forbid")

    records: list[RationaleRecord] = Field(min_length=1)
    source: Annotated[str, Field(min_length=1, max_length=200)] = "api"
    dry_run: bool = False


class IngestedRecord(BaseModel):
    """One record's outcome: its IRI, its facts (``nlp.facts.Fact.to_json``), and why it has
    none when it has none."""

    record: str
    facts: list[dict[str, Any]]
    reason: str | None = None


class IngestResponse(BaseModel):
    results: list[IngestedRecord]
