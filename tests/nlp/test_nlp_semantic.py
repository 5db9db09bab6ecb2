"""The learned layer (``nlp.semantic``): a classifier over prototypes proposing conditions.

The sentences here are written for these tests; none is in the labelled examples or any
evaluation set (the first test checks that the examples stay out of the evaluation sets).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from nlp.errors import ModelUnavailableError
from nlp.lexicon import Lexicon, load_lexicon
from nlp.semantic import (
    ConditionProposer,
    NoteClassifier,
    SemanticModel,
    labelled_examples,
    load_semantic_model,
    note_examples,
)
from ontology.namespaces import INTERO

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"


def _model() -> SemanticModel:
    try:
        return load_semantic_model()
    except ModelUnavailableError as exc:  # the model is a dependency: say so, do not hide it
        pytest.fail(f"the packaged embedding model does not load: {exc}")


@pytest.fixture(scope="module")
def lexicon() -> Lexicon:
    return load_lexicon(None)


@pytest.fixture(scope="module")
def proposer(lexicon: Lexicon) -> ConditionProposer:
    return ConditionProposer(_model(), lexicon)


def _norm(text: str) -> str:
    return " ".join(text.lower().split())


def test_no_example_is_a_sentence_of_an_evaluation_set() -> None:
    # The examples are written from the types' definitions; a sentence copied from a scored set
    # would make its score meaningless (the frozen held-out split is not read by tests at all).
    sets = sorted(DATA.glob("rationale_*.jsonl"))
    scored = {
        _norm(json.loads(line)["text"])
        for path in sets
        if path.exists()
        for line in path.read_text(encoding="utf-8").splitlines()
        if line.strip()
    }
    examples = {_norm(text) for _, _, text in (*labelled_examples(), *note_examples())}
    assert len(examples) >= 600
    clash = examples & scored
    assert not clash, f"{len(clash)} labelled examples are evaluation sentences"


def test_examples_cover_every_condition_type_and_nothing(lexicon: Lexicon) -> None:
    kinds = {iri for kind, iri, _ in labelled_examples() if kind != "none"}
    types = {e.iri for e in lexicon.of_kind("terrain", "hazard")}
    assert types <= kinds, sorted(t.rsplit("#", 1)[-1] for t in types - kinds)
    assert sum(1 for kind, _, _ in labelled_examples() if kind == "none") >= 30


@pytest.mark.parametrize(
    ("clause", "iri"),
    [
        ("the wheels keep sinking into the soggy earth", INTERO.Mud),
        ("people walking through all day", INTERO.WorkersPresent),
        ("a pallet hanging from the hook above the path", INTERO.OverheadLoad),
        ("sparks everywhere from the welding bench", INTERO.HotWork),
    ],
)
def test_a_paraphrase_is_proposed_as_its_type(
    proposer: ConditionProposer, clause: str, iri: str
) -> None:
    (proposal,) = proposer.propose([clause])
    assert proposal is not None, clause
    assert proposal.iri == iri
    assert proposal.kind in ("terrain", "hazard")
    assert proposer.min_probability <= proposal.confidence <= 1.0
    assert proposal.similarity >= proposer.threshold


@pytest.mark.parametrize(
    "clause", ["thanks, speak later", "the tablet needs charging", "meeting moved to friday"]
)
def test_chatter_gets_no_proposal(proposer: ConditionProposer, clause: str) -> None:
    assert proposer.propose([clause]) == [None]


def test_both_gates_hold_back_a_proposal(lexicon: Lexicon) -> None:
    clause = "the wheels keep sinking into the soggy earth"
    model = _model()
    assert ConditionProposer(model, lexicon).propose([clause])[0] is not None
    assert ConditionProposer(model, lexicon, min_probability=1.01).propose([clause]) == [None]
    assert ConditionProposer(model, lexicon, threshold=1.01).propose([clause]) == [None]


def test_own_examples_teach_a_type(lexicon: Lexicon) -> None:
    # Only the given examples (and the lexicon's names) are prototypes: a word no type names
    # becomes that type once the examples say so.
    model = _model()
    clause = "zorbly out there today"
    none = [("none", "", "hello there"), ("none", "", "see you later")]
    taught = [
        *none,
        ("terrain", INTERO.Snow, "zorbly out there today, all white"),
        ("terrain", INTERO.Snow, "it is zorbly"),
    ]
    before = ConditionProposer(model, lexicon, examples=none).propose([clause])[0]
    after = ConditionProposer(model, lexicon, examples=taught).propose([clause])[0]
    assert before is None or before.iri != INTERO.Snow
    assert after is not None and after.iri == INTERO.Snow


def test_no_clauses_no_proposals(proposer: ConditionProposer) -> None:
    assert proposer.propose([]) == []


# --- notes no rule reads ------------------------------------------------------------------------


def test_note_examples_have_both_kinds() -> None:
    kinds = [kind for kind, _, _ in note_examples()]
    assert kinds.count("other") >= 150
    assert kinds.count("none") >= 100


@pytest.fixture(scope="module")
def notes() -> NoteClassifier:
    return NoteClassifier(_model())


_NOTES = (
    "the compressor on bot3 keeps cutting out, vendor informed",
    "client walkround with the directors, keep the yard presentable",
    "hoarding panel blown over by the gate, told the site manager",
)
_CHATTER = ("cheers, all sorted", "oops pressed it by accident", "ta, carrying on")


def test_notes_worth_keeping_rank_above_chatter(notes: NoteClassifier) -> None:
    kept, chatter = notes.probabilities(_NOTES), notes.probabilities(_CHATTER)
    assert min(kept) > 0.5 > max(chatter), (kept, chatter)
    assert all(notes.keeps(text) is None for text in _CHATTER)
    assert notes.keeps(_NOTES[2]) is not None


def test_a_condition_is_no_note(notes: NoteClassifier) -> None:
    # the third class: what the proposer's types describe is not an ``other`` note
    assert notes.keeps("thick mud everywhere, wheels spinning") is None


def test_a_note_kept_by_the_model_is_less_sure_than_one_the_rules_read(lexicon: Lexicon) -> None:
    from nlp.extract import RationaleExtractor
    from nlp.language import DEFAULT_SPACY_MODELS, load_language

    ex = RationaleExtractor(load_language(DEFAULT_SPACY_MODELS), lexicon, semantic=_model())
    learned = ex.extract(_NOTES[2]).facts
    ruled = ex.extract("the compressor on bot3 is getting serviced tomorrow").facts
    assert [f.category for f in learned] == ["other"]
    assert [f.category for f in ruled] == ["other"]
    assert learned[0].confidence < ruled[0].confidence
    rules_only = RationaleExtractor(load_language(DEFAULT_SPACY_MODELS), lexicon, semantic=None)
    assert (
        rules_only.extract("the compressor on bot3 keeps cutting out, vendor informed").facts == ()
    )
