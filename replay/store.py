"""Velocity embeddings in the knowledge store: written with their context, retrieved by SPARQL.

A trained model is one ``intero:VelocityProfileModel`` pointing (``intero:vectorFile``) to an
``.npz`` file with its embedding vectors and each window's place in its context run; every
training window is one ``intero:VelocityEmbedding`` in the graph :data:`GRAPH_REPLAY`::

    <model> a intero:VelocityProfileModel ;
        intero:vectorFile "file:///.../m.vectors.npz"^^xsd:anyURI .
    <model/embedding/17> a intero:VelocityEmbedding ; intero:embeddingOf <model> ;
        intero:replayContext "mud" ; intero:contextTerrain intero:Mud ;
        intero:trialId "demo-3" ; intero:windowIndex 17 ; intero:vectorRow 17 .

``intero:contextTerrain`` is set when the context label is a label of a terrain or hazard type in
the store (``queries/terrain_by_label.rq``). Retrieval (``queries/embeddings_by_context.rq``, the
model and the word bound as terms) matches a context by its own label or by its terrain type's
labels and returns the terrain's speed limit; the nearest-neighbour search then runs on the rows
it names (:mod:`replay.replay`).
"""

from __future__ import annotations

__all__ = [
    "GRAPH_REPLAY",
    "MODEL_BASE",
    "ContextCandidates",
    "StoreRetriever",
    "model_iri",
    "register_model",
    "terrain_of",
    "vector_file_for",
]

import logging
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np

from kg.store import Store
from kg.terms import IRI, Literal, Quad, literal
from ontology.errors import InputError
from ontology.namespaces import INTERO, RDF, XSD
from replay.errors import ReplayError
from replay.model import EmbeddingBank, VelocityModel

logger = logging.getLogger(__name__)

GRAPH_REPLAY = "https://w3id.org/intero/graph/replay"
MODEL_BASE = "https://w3id.org/intero/replay/model/"


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


def model_iri(model: VelocityModel) -> IRI:
    return IRI(f"{MODEL_BASE}{model.model_id}")


def vector_file_for(model_path: str | Path) -> Path:
    """Where the vectors of the model saved at ``model_path`` go: ``<stem>.vectors.npz``."""
    p = Path(model_path)
    return p.with_name(f"{p.stem}.vectors.npz")


def terrain_of(store: Store, word: str) -> tuple[IRI | None, float | None]:
    """The terrain or hazard type the store names by ``word`` and its speed limit (m/s)."""
    rows = store.select(_query("terrain_by_label.rq"), {"word": literal(word.lower())}).rows
    if not rows:
        return None, None
    terrain = rows[0].get("terrain")
    limit = rows[0].get("limit")
    value = float(limit.to_python()) if isinstance(limit, Literal) else None  # type: ignore[arg-type]
    return (IRI(str(terrain)) if terrain is not None else None), value


def register_model(store: Store, model: VelocityModel, vector_file: str | Path) -> int:
    """Write the model's vectors to ``vector_file`` and its embeddings to the store.

    Any earlier statements about the same model are replaced. Returns the quads written.
    """
    path = Path(vector_file).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, allow_pickle=False, **model.bank.to_arrays())
    iri = model_iri(model)
    g = IRI(GRAPH_REPLAY)
    quads = [
        Quad(iri, IRI(RDF.type), IRI(INTERO.VelocityProfileModel), g),
        Quad(iri, IRI(INTERO.vectorFile), Literal(path.as_uri(), XSD.anyURI), g),
    ]
    terrains = {c: terrain_of(store, c)[0] for c in model.bank.contexts()}
    bank = model.bank
    for row in range(len(bank)):
        e = IRI(f"{iri}/embedding/{row}")
        quads += [
            Quad(e, IRI(RDF.type), IRI(INTERO.VelocityEmbedding), g),
            Quad(e, IRI(INTERO.embeddingOf), iri, g),
            Quad(e, IRI(INTERO.replayContext), literal(bank.context[row]), g),
            Quad(e, IRI(INTERO.trialId), literal(bank.trial[row]), g),
            Quad(e, IRI(INTERO.windowIndex), literal(bank.index[row]), g),
            Quad(e, IRI(INTERO.vectorRow), literal(row), g),
        ]
        terrain = terrains[bank.context[row]]
        if terrain is not None:
            quads.append(Quad(e, IRI(INTERO.contextTerrain), terrain, g))
    removed, added = store.replace(_model_quads(store, iri), quads)
    logger.info(
        "stored model %s: %d embeddings (%d quads, %d replaced)", iri, len(bank), added, removed
    )
    return added


def _model_quads(store: Store, iri: IRI) -> list[Quad]:
    rows = store.select(_query("model_quads.rq"), {"g": IRI(GRAPH_REPLAY), "model": iri}).rows
    return [Quad(r["s"], r["p"], r["o"], IRI(GRAPH_REPLAY)) for r in rows]  # type: ignore[arg-type]


@dataclass(frozen=True)
class ContextCandidates:
    """The stored windows of one context: their bank rows and the context's speed limit."""

    context: str
    bank: EmbeddingBank
    speed_limit: float | None


class StoreRetriever:
    """Stored embeddings of one model, by context, through SPARQL and the vector file."""

    def __init__(self, store: Store, model: VelocityModel) -> None:
        self.store = store
        self.iri = model_iri(model)
        if not store.ask(_query("model_registered.rq"), {"model": self.iri}):
            raise ReplayError(
                f"the store holds no embeddings of model {self.iri}: train the model with this "
                "store (intero replay train) first"
            )
        self._cache: dict[str, ContextCandidates] = {}
        self._banks: dict[str, EmbeddingBank] = {}

    def _bank(self, uri: str) -> EmbeddingBank:
        if uri not in self._banks:
            path = Path(unquote(urlparse(uri).path))
            try:
                with np.load(path, allow_pickle=False) as npz:
                    self._banks[uri] = EmbeddingBank.from_arrays(dict(npz))
            except OSError as exc:
                raise InputError(f"cannot read the vector file: {exc}", source=str(path)) from exc
        return self._banks[uri]

    def candidates(self, context: str) -> ContextCandidates:
        """The stored windows whose context (or its terrain type) is named ``context``."""
        word = context.strip().lower()
        if word in self._cache:
            return self._cache[word]
        result = self.store.select(
            _query("embeddings_by_context.rq"), {"model": self.iri, "word": literal(word)}
        )
        rows = result.python_rows()
        limits = [float(r["limit"]) for r in rows if "limit" in r]
        limit = min(limits) if limits else None
        if rows:
            bank = self._bank(str(rows[0]["file"]))
            picked = bank.rows([int(r["row"]) for r in rows])
        else:
            picked = EmbeddingBank.from_arrays(
                {
                    "vectors": np.zeros((0, 1)),
                    "trial": np.array([], dtype=np.str_),
                    "index": np.array([], dtype=np.int64),
                    "context": np.array([], dtype=np.str_),
                    "since": np.zeros(0),
                    "until": np.zeros(0),
                    "previous": np.array([], dtype=np.str_),
                    "following": np.array([], dtype=np.str_),
                }
            )
            if limit is None:
                limit = terrain_of(self.store, word)[1]
        out = ContextCandidates(
            word, picked, limit if limit is None or math.isfinite(limit) else None
        )
        self._cache[word] = out
        return out
