"""Scoring extracted facts against a labelled set (``tests/data/rationale_gold.jsonl``).

A gold fact is matched by a predicted fact of the same category with the same object term (the
precondition kind for ``task_sequence``), the same polarity, the same value (within 2 %, when the
gold fact has one; booleans for preferences), the same zone (its ``rdfs:label``, when the gold
fact names one) and the same other robot (when given). Matching is one-to-one per sentence.
"""

from __future__ import annotations

__all__ = [
    "BlindScore",
    "BlindSentence",
    "GoldSentence",
    "Score",
    "SiteModel",
    "blind_view",
    "evaluate",
    "evaluate_blind",
    "fact_view",
    "load_blind",
    "load_gold",
    "place_right",
    "score_table",
]

import json
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

from kg.regions import MapRegions
from nlp.facts import CATEGORIES, Fact
from nlp.lexicon import Lexicon, normalise_phrase, ontology_store
from nlp.places import normalise_place, zone_at
from nlp.storage import incompatible_with, region_quads
from ontology.namespaces import INTERO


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
    if gold["category"] != pred["category"]:
        return False
    # the first gold set predates typed traffic rules: its rules have no object
    untyped_rule = gold["category"] == "traffic_rule" and gold.get("object") is None
    if gold.get("object") != pred["object"] and not untyped_rule:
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


# --- the blind set: facts with the place each belongs to ------------------------------------------
#
# ``tests/data/rationale_blind_dev.jsonl`` and ``bench/data/rationale_blind_heldout.jsonl`` were
# written by people who saw only the category definitions and the sites. Each fact names its place:
# ``{"kind": "zone", "label": ...}`` (a modelled zone or obstacle, by its rdfs:label),
# ``{"kind": "unresolved", "words": ...}`` (a place the site does not model) or ``{"kind":
# "record"}`` (no place named: the zone holding the record's cell, else the cell's region).


@dataclass(frozen=True, slots=True)
class BlindSentence:
    id: str
    text: str
    split: str
    site: str
    facts: tuple[dict[str, Any], ...]
    robot: str | None = None
    cell: tuple[int, int] | None = None
    style: tuple[str, ...] = ()


def load_blind(path: str | Path, *, cell_order: str = "row-col") -> list[BlindSentence]:
    """The labelled sentences of a blind set. ``cell_order`` "x-y": the set gives cells as
    (column, row). A fact's place of kind "here" is the record's place (kind "record")."""
    out: list[BlindSentence] = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        d = json.loads(line)
        cell = d.get("cell")
        out.append(
            BlindSentence(
                id=d["id"],
                text=d["text"],
                split=d.get("split", "dev"),
                site=d["site"],
                facts=tuple(_normalised(f) for f in d.get("facts", ())),
                robot=d.get("robot"),
                cell=_cell(cell, cell_order),
                style=tuple(d.get("style", ())),
            )
        )
    return out


def _cell(cell: Sequence[int] | None, order: str) -> tuple[int, int] | None:
    if not cell:
        return None
    if order == "x-y":
        return int(cell[1]), int(cell[0])
    return int(cell[0]), int(cell[1])


def _normalised(fact: dict[str, Any]) -> dict[str, Any]:
    """One labelling convention: a path preference's value as prefer (true) / avoid (false)
    (some writers typed +1 / -1), the place "here" as the record's place."""
    if (fact.get("place") or {}).get("kind") == "here":
        fact = {**fact, "place": {"kind": "record"}}
    value = fact.get("value")
    if fact.get("category") != "path_preference" or isinstance(value, bool):
        return fact
    if isinstance(value, int | float):
        return {**fact, "value": value > 0}
    return fact


@dataclass(frozen=True)
class SiteModel:
    """What scoring needs of a site: its lexicon, and the place of a record's cell."""

    name: str
    lexicon: Lexicon
    map_iri: str
    regions: MapRegions | None = None

    def record_place(self, cell: tuple[int, int] | None) -> str | None:
        """The zone holding ``cell``, else the cell's region (as ingestion grounds it)."""
        if cell is None:
            return None
        if self.regions is not None:
            zone = zone_at(self.regions, self.lexicon, cell)
            if zone is not None:
                return zone
        return str(region_quads(self.map_iri, cell, None)[0])


def blind_view(f: Fact, lexicon: Lexicon) -> dict[str, Any]:
    """What the blind scorer compares (:func:`fact_view` plus the subject and its kind)."""
    view = fact_view(f, lexicon)
    if f.predicate == INTERO.keepOut:
        view["object"] = "NoEntry"  # keep out is the no-entry rule, stated as intero:keepOut
    subject = f.subject
    if f.category == "task_sequence" and f.precondition is not None:
        subject = f.precondition.gates or f.precondition.at_zone or f.subject
    entry = lexicon.get(subject) if subject else None
    view["subject"] = subject
    view["subject_label"] = entry.label if entry else (f.zone_label or "")
    view["unresolved"] = f.place_unresolved
    return view


@cache
def _rule_names() -> dict[str, str]:
    """Traffic rules by their names' words run together ("KeepOut" is the rule "no entry",
    whose altLabel is "keep out")."""
    q = (Path(__file__).parent / "queries" / "traffic_rule_names.rq").read_text(encoding="utf-8")
    out: dict[str, str] = {}
    for r in ontology_store().select(q).python_rows():
        key = re.sub(r"[^a-z]", "", str(r["name"]).lower())
        out.setdefault(key, str(r["rule"]).rsplit("#", 1)[-1])
    return out


def _canonical(obj: Any) -> Any:
    """A gold object named by a rule's other name ("KeepOut") as the rule's individual."""
    if not isinstance(obj, str):
        return obj
    return _rule_names().get(obj.lower(), obj) if obj not in _rule_names().values() else obj


def _same_condition(gold: dict[str, Any], pred: dict[str, Any]) -> bool:
    """Same object and polarity, or a stated condition that excludes the negated one ("dry"
    excludes slippery: ``intero:incompatibleWith`` in the ontology)."""
    g_pol = bool(gold.get("polarity", True))
    if _canonical(gold.get("object")) == pred["object"]:
        return g_pol == bool(pred["polarity"])
    if not g_pol and pred["polarity"] and gold.get("object") and pred["object"]:
        return INTERO[gold["object"]] in incompatible_with(INTERO[pred["object"]])
    return False


def _blind_matches(gold: dict[str, Any], pred: dict[str, Any]) -> bool:
    if gold["category"] != pred["category"] or not _same_condition(gold, pred):
        return False
    if not _same_value(gold.get("value"), pred["value"]):
        return False
    robot = gold.get("robot")
    return not (gold["category"] == "task_sequence" and robot and robot != pred["other_robot"])


def _words(text: str) -> set[str]:
    return {w for w in normalise_place(text).split() if len(w) > 1 or w.isdigit()}


def place_right(gold: dict[str, Any], pred: dict[str, Any], record_place: str | None) -> bool:
    """Whether the predicted fact is attached where the gold fact says it belongs."""
    place = gold.get("place") or {"kind": "record"}
    kind = place.get("kind")
    if kind == "zone":
        return not pred["unresolved"] and normalise_phrase(pred["subject_label"]) == (
            normalise_phrase(str(place.get("label", "")))
        )
    if kind == "unresolved":
        return bool(pred["unresolved"] and _words(pred["subject_label"]) & _words(place["words"]))
    return pred["subject"] is not None and pred["subject"] == record_place


@dataclass
class BlindScore(Score):
    """Counts per category, and how many matched facts are attached to the right place."""

    place_ok: dict[str, int] = field(default_factory=dict)
    place_n: dict[str, int] = field(default_factory=dict)

    def place_accuracy(self, kind: str | None = None) -> float:
        kinds = list(self.place_n) if kind is None else [kind]
        n = sum(self.place_n.get(k, 0) for k in kinds)
        return sum(self.place_ok.get(k, 0) for k in kinds) / n if n else 1.0


def evaluate_blind(
    gold: Sequence[BlindSentence],
    predictions: Iterable[Sequence[Fact]],
    sites: dict[str, SiteModel],
) -> BlindScore:
    """Micro-averaged P/R/F1 per category; place accuracy over the matched facts.

    Matching is one-to-one per sentence; among the predictions that match a gold fact, one
    attached to the right place is preferred.
    """
    score = BlindScore()
    for g, preds in zip(gold, predictions, strict=True):
        site = sites[g.site]
        record = site.record_place(g.cell)
        views = [blind_view(f, site.lexicon) for f in preds]
        unmatched = list(range(len(views)))
        missed: list[dict[str, Any]] = []
        for gf in g.facts:
            hits = [i for i in unmatched if _blind_matches(gf, views[i])]
            kind = str((gf.get("place") or {}).get("kind", "record"))
            if not hits:
                score.fn[gf["category"]] += 1
                missed.append(gf)
                continue
            right = [i for i in hits if place_right(gf, views[i], record)]
            hit = (right or hits)[0]
            unmatched.remove(hit)
            score.tp[gf["category"]] += 1
            score.place_n[kind] = score.place_n.get(kind, 0) + 1
            if right:
                score.place_ok[kind] = score.place_ok.get(kind, 0) + 1
            else:
                missed.append({**gf, "wrong_place": views[hit]["subject_label"]})
        for i in unmatched:
            score.fp[views[i]["category"]] += 1
        if missed or unmatched:
            score.errors.append((g.id, g.text, missed, [views[i] for i in unmatched]))
    return score
