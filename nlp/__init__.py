"""Rationale text to grounded facts with provenance.

>>> from nlp import RationaleExtractor, load_language, load_lexicon   # doctest: +SKIP
>>> ex = RationaleExtractor(load_language(), load_lexicon(store))       # doctest: +SKIP
>>> ex.extract("mud on the ramp, 0.3 m/s max").facts                   # doctest: +SKIP

Records (:mod:`nlp.records`), the lexicon from the store's labels (:mod:`nlp.lexicon`), quantities
(:mod:`nlp.quantities`), extraction rules over spaCy's parse (:mod:`nlp.extract`), storage with
PROV-O and OWL-Time (:mod:`nlp.storage`), facts from the interventions already stored
(:mod:`nlp.pending`), scoring (:mod:`nlp.evaluate`) and the OpenIE baselines
(:mod:`nlp.baseline`).
"""

from __future__ import annotations

from nlp.errors import ExtractionError, ModelUnavailableError, RationaleInputError
from nlp.extract import Context, RationaleExtractor, robot_iri
from nlp.facts import CATEGORIES, Extraction, Fact, Precondition
from nlp.language import DEFAULT_SPACY_MODELS, load_language
from nlp.lexicon import Lexicon, load_lexicon
from nlp.pending import PendingIntervention, PendingResult, ingest_pending, pending_interventions
from nlp.records import MAX_TEXT_CHARS, RationaleRecord, parse_record, read_records
from nlp.storage import (
    current_facts,
    record_iri,
    source_graph,
    store_derived_facts,
    store_derived_facts_many,
    store_extraction,
)

__all__ = [
    "CATEGORIES",
    "DEFAULT_SPACY_MODELS",
    "MAX_TEXT_CHARS",
    "Context",
    "Extraction",
    "ExtractionError",
    "Fact",
    "Lexicon",
    "ModelUnavailableError",
    "PendingIntervention",
    "PendingResult",
    "Precondition",
    "RationaleExtractor",
    "RationaleInputError",
    "RationaleRecord",
    "current_facts",
    "ingest_pending",
    "load_language",
    "load_lexicon",
    "parse_record",
    "pending_interventions",
    "read_records",
    "record_iri",
    "robot_iri",
    "source_graph",
    "store_derived_facts",
    "store_derived_facts_many",
    "store_extraction",
]
