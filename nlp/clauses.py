"""OpenIE-style clause extraction from a dependency parse: (subject, relation, object) triples.

A plain extractor in the spirit of ReVerb/ClausIE over spaCy's parse: each verb (or copula with
an adjective or noun complement) gives a relation; its nominal subject and direct object,
prepositional object or complement give the arguments. It knows nothing of the domain: it is the
fallback for what the lexicon does not cover and, alone, the baseline of ``bench/nlp_eval.py``.
"""

from __future__ import annotations

__all__ = ["Clause", "extract_clauses"]

from dataclasses import dataclass
from typing import Any

_SUBJ = frozenset({"nsubj", "nsubjpass", "csubj", "expl"})
_OBJ = frozenset({"dobj", "attr", "acomp", "oprd", "xcomp", "dative"})


@dataclass(frozen=True, slots=True)
class Clause:
    """One subject-relation-object triple with its negation and character span."""

    subject: str
    relation: str
    object: str
    negated: bool
    start: int
    end: int
    relation_lemma: str = ""


def _phrase(tok: Any) -> tuple[str, int, int]:
    """The text of ``tok``'s subtree without leading punctuation, with its character span."""
    toks = [t for t in tok.subtree if not t.is_punct]
    if not toks:
        return tok.text, tok.idx, tok.idx + len(tok)
    start = toks[0].idx
    end = toks[-1].idx + len(toks[-1])
    return tok.doc.text[start:end], start, end


def extract_clauses(doc: Any) -> list[Clause]:
    """Every (subject, relation, object) the parse of ``doc`` (a ``Doc`` or ``Span``) supports."""
    out: list[Clause] = []
    for tok in doc:
        if tok.pos_ not in ("VERB", "AUX") or (tok.pos_ == "AUX" and tok.dep_ == "aux"):
            continue
        children = list(tok.children)
        subjects = [c for c in children if c.dep_ in _SUBJ]
        if (
            not subjects
            and tok.dep_ in ("conj", "xcomp", "advcl")
            and tok.head.pos_ in ("VERB", "AUX")
        ):
            subjects = [c for c in tok.head.children if c.dep_ in _SUBJ]
        negated = any(c.dep_ == "neg" for c in children)
        particles = [c for c in children if c.dep_ == "prt"]
        relation = " ".join([tok.text, *(p.text for p in particles)])
        objects: list[tuple[str, str, int, int]] = []
        for c in children:
            if c.dep_ in _OBJ:
                text, s, e = _phrase(c)
                objects.append((relation, text, s, e))
            elif c.dep_ == "prep":
                pobj = [g for g in c.children if g.dep_ == "pobj"]
                if pobj:
                    text, s, e = _phrase(pobj[0])
                    objects.append((f"{relation} {c.text}", text, s, e))
        if not subjects and not objects:
            continue
        subj_text, s0, e0 = _phrase(subjects[0]) if subjects else ("", tok.idx, tok.idx)
        if not objects:
            objects = [(relation, "", tok.idx, tok.idx + len(tok))]
        for rel, obj, s, e in objects:
            start = min(s0, tok.idx, s) if subj_text else min(tok.idx, s)
            end = max(e0, tok.idx + len(tok), e)
            out.append(Clause(subj_text, rel, obj, negated, start, end, tok.lemma_.lower()))
    return out
