"""Scoring extracted facts against a labelled set (``tests/data/rationale_gold.jsonl``).

A gold fact is matched by a predicted fact of the same category with the same object term (the
precondition kind for ``task_sequence``), the same polarity, the same value (within 2 %, when the
gold fact has one; booleans for preferences), the same zone (its ``rdfs:label``, when the gold
fact names one) and the same other robot (when given). Matching is one-to-one per sentence.
"""

from __future__ import annotations

__all__ = ["GoldSentence", "Score", "evaluate", "fact_view", "load_gold", "score_table"]

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nlp.facts import CATEGORIES, Fact
from nlp.lexicon import Lexicon, normalise_phrase


@dataclass(frozen=True, slots=True)
class GoldSentence:
    id: str
    text: str
    split: str
    site: str
    facts: tuple[dict[str, Any], ...]
    robot: str | None = None


def load_gold(path: str | Path) -> list[GoldSentence]:
    out: list[GoldSentence] = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        d = json.loads(line)
        out.append(
            GoldSentence(
                id=d["id"],
                text=d["text"],
                split=d.get("split", "dev"),
                site=d.get("site", "default"),
                facts=tuple(d.get("facts", ())),
                robot=d.get("robot"),
            )
        )
    return out


def _local(iri: str | None) -> str | None:
    if iri is None:
        return None
    return iri.rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def fact_view(f: Fact, lexicon: Lexicon) -> dict[str, Any]:
    """What the scorer compares: category, object name, zone label, value, polarity, robot."""
    zone_iri: str | None = None
    other_robot = None
    if f.category == "task_sequence" and f.precondition is not None:
        zone_iri = f.precondition.gates or f.precondition.at_zone
        if f.precondition.cleared_by:
            entry = lexicon.get(f.precondition.cleared_by)
            other_robot = (entry.robot_id if entry else None) or _local(f.precondition.cleared_by)
    elif f.subject_from_text:
        zone_iri = f.subject
    zone = None
    if zone_iri:
        entry = lexicon.get(zone_iri)
        zone = entry.label if entry else _local(zone_iri)
    return {
        "category": f.category,
        "object": f.object_name,
        "zone": zone,
        "value": f.value,
        "polarity": f.polarity,
        "other_robot": other_robot,
    }


def _same_value(gold: Any, pred: Any) -> bool:
    if gold is None:
        return True
    if isinstance(gold, bool) or isinstance(pred, bool):
        return gold is pred
    if pred is None:
        return False
    return math.isclose(float(gold), float(pred), rel_tol=0.02, abs_tol=1e-6)


def _matches(gold: dict[str, Any], pred: dict[str, Any]) -> bool:
    if gold["category"] != pred["category"] or gold.get("object") != pred["object"]:
        return False
    if bool(gold.get("polarity", True)) != bool(pred["polarity"]):
        return False
    if not _same_value(gold.get("value"), pred["value"]):
        return False
    if gold.get("zone") and normalise_phrase(gold["zone"]) != normalise_phrase(pred["zone"] or ""):
        return False
    return not (gold.get("other_robot") and gold["other_robot"] != pred["other_robot"])


@dataclass
class Score:
    tp: dict[str, int] = field(default_factory=lambda: dict.fromkeys(CATEGORIES, 0))
    fp: dict[str, int] = field(default_factory=lambda: dict.fromkeys(CATEGORIES, 0))
    fn: dict[str, int] = field(default_factory=lambda: dict.fromkeys(CATEGORIES, 0))
    errors: list[tuple[str, str, list[dict[str, Any]], list[dict[str, Any]]]] = field(
        default_factory=list
    )

    def prf(self, category: str | None = None) -> tuple[float, float, float]:
        cats = CATEGORIES if category is None else (category,)
        tp = sum(self.tp[c] for c in cats)
        fp = sum(self.fp[c] for c in cats)
        fn = sum(self.fn[c] for c in cats)
        p = tp / (tp + fp) if tp + fp else (1.0 if fn == 0 else 0.0)
        r = tp / (tp + fn) if tp + fn else 1.0
        f = 2 * p * r / (p + r) if p + r else 0.0
        return p, r, f

    def support(self, category: str) -> int:
        return self.tp[category] + self.fn[category]


def evaluate(
    gold: Sequence[GoldSentence],
    predictions: Iterable[Sequence[Fact]],
    lexicons: dict[str, Lexicon],
) -> Score:
    """Micro-averaged counts per category over all sentences."""
    score = Score()
    for g, preds in zip(gold, predictions, strict=True):
        views = [fact_view(f, lexicons[g.site]) for f in preds]
        unmatched = list(range(len(views)))
        missed: list[dict[str, Any]] = []
        for gf in g.facts:
            hit = next((i for i in unmatched if _matches(gf, views[i])), None)
            if hit is None:
                score.fn[gf["category"]] += 1
                missed.append(gf)
            else:
                unmatched.remove(hit)
                score.tp[gf["category"]] += 1
        for i in unmatched:
            score.fp[views[i]["category"]] += 1
        if missed or unmatched:
            score.errors.append((g.id, g.text, missed, [views[i] for i in unmatched]))
    return score


def score_table(rows: Sequence[tuple[str, Score]]) -> str:
    """A text table: P/R/F1 per category (with support) for each named score."""
    head = f"{'category':<16}" + "".join(f"{name:>28}" for name, _ in rows)
    sub = f"{'':<16}" + "".join(f"{'P':>7}{'R':>7}{'F1':>7}{'n':>7}" for _ in rows)
    lines = [head, sub]
    for cat in (*CATEGORIES, None):
        label = cat or "OVERALL"
        cells = ""
        for _, s in rows:
            p, r, f = s.prf(cat)
            n = sum(s.support(c) for c in CATEGORIES) if cat is None else s.support(cat)
            cells += f"{p:7.3f}{r:7.3f}{f:7.3f}{n:7d}"
        lines.append(f"{label:<16}{cells}")
    return "\n".join(lines)
