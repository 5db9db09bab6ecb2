"""The ingest use case reads which places touch from the store, and reads it again when a region
is drawn: "the lane by the skip" is the lane beside the skip once the skip has a region."""

from __future__ import annotations

from pathlib import Path

from kg import OxigraphStore
from nlp.records import RationaleRecord
from service.settings import Settings
from service.usecases.ingest import Ingestor

DATA = Path(__file__).resolve().parents[1] / "data"


def _subjects(ing: Ingestor, text: str) -> set[str]:
    rec = RationaleRecord(text=text, site="https://example.org/t#site")
    outcomes, _ = ing.ingest([rec], source="test", dry_run=True)
    return {f["subject"] for o in outcomes for f in o.result.facts if f["category"] == "terrain"}


def test_a_region_drawn_later_makes_the_landmark_a_neighbour() -> None:
    store = OxigraphStore()
    store.load(DATA / "two_lanes_site.ttl")
    s = Settings()
    ing = Ingestor(lambda: store, spacy_models=s.spacy_models, embedding_model=None)
    text = "thick mud on the lane by the skip"
    before = _subjects(ing, text)
    assert len(before) == 1 and "/place/" in next(iter(before)), before  # no region: unknown
    store.load(DATA / "two_lanes_skip.ttl")  # beside the south lane, 6 m from the north one
    assert _subjects(ing, text) == {"https://example.org/t#south"}
