"""Quality floors on the labelled set (tests/data/rationale_gold.jsonl), all and held-out.

The floors are those of issue 3: F1 >= 0.85 overall and >= 0.80 for terrain, hazard,
task_sequence and speed_limit, and at least twice the SVO baseline's F1. The held-out quarter was
not looked at while the rules were written; its floors are the same except where noted.
"""

from __future__ import annotations

import sys
from functools import cache
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "bench"))

import nlp_eval  # noqa: E402

from nlp.evaluate import Score, evaluate, load_gold  # noqa: E402
from nlp.language import load_language  # noqa: E402


@cache
def _scores(split: str) -> tuple[Score, Score, int]:
    nlp = load_language()
    lexicons = nlp_eval.site_lexicons()
    gold = [g for g in load_gold(nlp_eval.GOLD) if split == "all" or g.split == split]
    ours = evaluate(gold, nlp_eval.run_intero(nlp, lexicons, gold), lexicons)
    base = evaluate(gold, nlp_eval.run_baseline(nlp, lexicons, gold), lexicons)
    return ours, base, len(gold)


def test_gold_set_is_large_and_varied() -> None:
    gold = load_gold(nlp_eval.GOLD)
    assert len(gold) >= 200
    assert sum(1 for g in gold if not g.facts) >= 10
    assert sum(1 for g in gold if len(g.facts) >= 2) >= 30
    assert sum(1 for g in gold if any(not f.get("polarity", True) for f in g.facts)) >= 15
    assert 0.2 <= sum(g.split == "heldout" for g in gold) / len(gold) <= 0.3
    assert {g.site for g in gold} == {"riverside", "harbour"}


@pytest.mark.parametrize("split", ["all", "heldout"])
def test_f1_floors(split: str) -> None:
    ours, base, _ = _scores(split)
    assert ours.prf()[2] >= 0.85
    for cat in ("terrain", "hazard", "task_sequence", "speed_limit"):
        assert ours.prf(cat)[2] >= 0.80, cat
    assert ours.prf()[2] >= 2 * base.prf()[2]


def test_every_category_scores_on_all() -> None:
    ours, _, _ = _scores("all")
    for cat in ("safety_margin", "path_preference", "localization", "traffic_rule"):
        assert ours.prf(cat)[2] >= 0.75, cat


def test_scorer_counts_hand_checked_case() -> None:
    from nlp.evaluate import GoldSentence
    from nlp.facts import Fact
    from nlp.lexicon import Lexicon

    g = GoldSentence(
        "x",
        "mud, 2 km/h",
        "dev",
        "s",
        (
            {"category": "terrain", "object": "Mud", "polarity": True},
            {"category": "speed_limit", "object": None, "value": 0.5556, "polarity": True},
        ),
    )
    mud = Fact("terrain", None, "p", "https://w3id.org/intero/ns#Mud")
    wrong_speed = Fact("speed_limit", None, "p", None, value=1.0)
    extra = Fact("hazard", None, "p", "https://w3id.org/intero/ns#Dust")
    s = evaluate([g], [[mud, wrong_speed, extra]], {"s": Lexicon(())})
    assert (s.tp["terrain"], s.fn["speed_limit"], s.fp["speed_limit"], s.fp["hazard"]) == (
        1,
        1,
        1,
        1,
    )
    p, r, f = s.prf()
    assert (p, r) == (1 / 3, 1 / 2) and f == pytest.approx(0.4)


def test_baseline_is_what_it_says(capsys: Any) -> None:
    _, base, _ = _scores("all")
    assert base.prf("task_sequence")[2] == 0.0  # no sequence cues in a plain SVO extractor
