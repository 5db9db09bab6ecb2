"""The ingest use case reads which places touch from the store, and reads it again when a region
is drawn: "the lane by the silo" is the lane beside the silo once the silo has a region."""

from __future__ import annotations

from kg import OxigraphStore
from nlp.records import RationaleRecord
from service.settings import Settings
from service.usecases.ingest import Ingestor

SITE = """
@prefix intero: <https://w3id.org/intero/ns#> .
@prefix bot: <https://w3id.org/bot#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix t: <https://example.org/t#> .
t:site a intero:Site ; intero:hasGridMap t:map ; bot:containsZone t:north, t:south .
t:map a intero:GridMap ; intero:rows 20 ; intero:cols 20 ; intero:resolution 0.5e0 .
t:north a intero:Pathway ; rdfs:label "north lane"@en ; intero:hasRegion t:nr .
t:nr a intero:CellRegion ;
    intero:rowMin 0 ; intero:rowMax 3 ; intero:colMin 0 ; intero:colMax 19 .
t:south a intero:Pathway ; rdfs:label "south lane"@en ; intero:hasRegion t:sr .
t:sr a intero:CellRegion ;
    intero:rowMin 14 ; intero:rowMax 17 ; intero:colMin 0 ; intero:colMax 19 .
t:silo a intero:Obstacle ; rdfs:label "silo"@en .
"""
SILO_REGION = """
@prefix intero: <https://w3id.org/intero/ns#> .
@prefix t: <https://example.org/t#> .
t:silo intero:hasRegion t:or .
t:or a intero:CellRegion ; intero:onMap t:map ;
    intero:rowMin 10 ; intero:rowMax 12 ; intero:colMin 8 ; intero:colMax 11 .
"""


def _subjects(ing: Ingestor, text: str) -> set[str]:
    rec = RationaleRecord(text=text, site="https://example.org/t#site")
    outcomes, _ = ing.ingest([rec], source="test", dry_run=True)
    return {f["subject"] for o in outcomes for f in o.result.facts if f["category"] == "terrain"}


def test_a_region_drawn_later_makes_the_landmark_a_neighbour() -> None:
    store = OxigraphStore()
    store.load(SITE, format="turtle")
    s = Settings()
    ing = Ingestor(lambda: store, spacy_models=s.spacy_models, embedding_model=None)
    text = "thick mud on the lane by the silo"
    before = _subjects(ing, text)
    assert len(before) == 1 and "/place/" in next(iter(before)), before  # no region: unknown
    store.load(SILO_REGION, format="turtle")  # 2 m from the south lane, 5 m from the north one
    assert _subjects(ing, text) == {"https://example.org/t#south"}
