"""A plain OpenIE baseline: SVO triples from the dependency parse, typed by lexicon linking.

Each (subject, relation, object) triple of :func:`nlp.clauses.extract_clauses` becomes a fact
when one of its arguments names a lexicon term (the category is the term's kind), the relation's
negation gives the polarity, and a quantity inside the triple gives a speed limit or a margin.
No clause splitting, fragment handling, sequence cues or spatial grounding beyond the triple: this
is what an off-the-shelf OpenIE system linked to the same ontology would produce.
"""

from __future__ import annotations

__all__ = ["StanfordOpenIEBaseline", "SvoBaseline"]

from typing import Any

from nlp.clauses import extract_clauses
from nlp.facts import Fact, condition_claim, quantity_claim
from nlp.lexicon import Lexicon
from nlp.matching import DomainMatcher
from nlp.quantities import find_quantities


class SvoBaseline:
    """See the module docstring; ``extract(text)`` returns a list of facts."""

    def __init__(self, nlp: Any, lexicon: Lexicon) -> None:
        self.nlp = nlp
        self._matcher = DomainMatcher(nlp, lexicon)

    def extract_many(self, texts: list[str]) -> list[list[Fact]]:
        return [self._facts(doc) for doc in self.nlp.pipe(texts, batch_size=64)]

    def extract(self, text: str) -> list[Fact]:
        return self._facts(self.nlp(text))

    def _facts(self, doc: Any) -> list[Fact]:
        mentions = self._matcher.mentions(doc)
        quantities = find_quantities(doc.text)
        out: list[Fact] = []
        for c in extract_clauses(doc):
            inside = [m for m in mentions if c.start <= doc[m.start].idx < c.end]
            places = [m for m in inside if m.kind in ("zone", "obstacle")]
            subject = places[0].iri if places else None
            for m in inside:
                if m.kind not in ("terrain", "hazard"):
                    continue
                cat, predicate = condition_claim(m.kind, m.iri)
                out.append(
                    Fact(
                        category=cat,
                        subject=subject,
                        predicate=predicate,
                        object=m.iri,
                        polarity=not c.negated,
                        confidence=0.5,
                        span=(c.start, c.end),
                        subject_from_text=subject is not None,
                    )
                )
            for q in quantities:
                if c.start <= q.start < c.end:
                    category, predicate, unit = quantity_claim(q.kind)
                    out.append(
                        Fact(
                            category=category,
                            subject=subject,
                            predicate=predicate,
                            object=None,
                            value=q.si_value,
                            unit=unit,
                            confidence=0.5,
                            span=(q.start, q.end),
                            subject_from_text=subject is not None,
                        )
                    )
        seen: set[tuple[Any, ...]] = set()
        unique: list[Fact] = []
        for f in out:
            key = (f.category, f.object, f.value, f.polarity, f.subject)
            if key not in seen:
                seen.add(key)
                unique.append(f)
        return unique


class StanfordOpenIEBaseline:
    """The ``triplet-extract`` port of Stanford OpenIE (clause splitting, no entailment, which
    would load another spaCy model), its triples typed by the same lexicon linking as
    :class:`SvoBaseline`.

    Raises
    ------
    ImportError
        When ``triplet-extract`` is not installed.
    """

    def __init__(self, nlp: Any, lexicon: Lexicon) -> None:
        from triplet_extract import OpenIEExtractor

        self.nlp = nlp
        self._openie = OpenIEExtractor(nlp=nlp, enable_entailment=False)
        self._matcher = DomainMatcher(nlp, lexicon)

    def extract_many(self, texts: list[str]) -> list[list[Fact]]:
        return [self.extract(t) for t in texts]

    def extract(self, text: str) -> list[Fact]:
        triples = self._openie.extract_triplet_objects(text)
        out: list[Fact] = []
        seen: set[tuple[Any, ...]] = set()
        joined = [f"{t.subject} {t.relation} {t.object}" for t in triples]
        for t, doc in zip(triples, self.nlp.pipe(joined), strict=True):
            negated = any(
                w in f" {t.relation} ".lower() for w in (" not ", " no ", "n't", " never ")
            )
            mentions = self._matcher.mentions(doc)
            places = [m for m in mentions if m.kind in ("zone", "obstacle")]
            subject = places[0].iri if places else None
            facts = []
            for m in mentions:
                if m.kind in ("terrain", "hazard"):
                    cat, predicate = condition_claim(m.kind, m.iri)
                    facts.append(
                        Fact(
                            category=cat,
                            subject=subject,
                            predicate=predicate,
                            object=m.iri,
                            polarity=not negated,
                            confidence=0.5,
                            subject_from_text=subject is not None,
                        )
                    )
            for q in find_quantities(doc.text):
                category, predicate, unit = quantity_claim(q.kind)
                facts.append(
                    Fact(
                        category=category,
                        subject=subject,
                        predicate=predicate,
                        object=None,
                        value=q.si_value,
                        unit=unit,
                        confidence=0.5,
                        subject_from_text=subject is not None,
                    )
                )
            for f in facts:
                key = (f.category, f.object, f.value, f.polarity, f.subject)
                if key not in seen:
                    seen.add(key)
                    out.append(f)
        return out
