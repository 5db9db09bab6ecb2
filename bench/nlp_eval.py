"""Rationale extraction quality and speed on the labelled set, next to a plain OpenIE baseline.

    .venv/bin/python bench/nlp_eval.py [--split all|dev|heldout] [--errors] [--runs N]

Prints precision, recall and F1 per category and overall for intero's extractor and for the SVO
baseline (:mod:`nlp.baseline`: triples from the same spaCy parse, typed by the same lexicon),
and sentences per second (median of ``--runs`` runs over the set, model already loaded).
The labelled set is ``tests/data/rationale_gold.jsonl``; zone names come from
``examples/site/*.ttl`` (Riverside) and ``tests/data/harbour_site.ttl`` (a second site).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from kg import OxigraphStore  # noqa: E402
from nlp.baseline import StanfordOpenIEBaseline, SvoBaseline  # noqa: E402
from nlp.evaluate import GoldSentence, Score, evaluate, load_gold, score_table  # noqa: E402
from nlp.extract import RationaleExtractor  # noqa: E402
from nlp.facts import Fact  # noqa: E402
from nlp.language import DEFAULT_SPACY_MODELS, load_language  # noqa: E402
from nlp.lexicon import Lexicon, load_lexicon  # noqa: E402

GOLD = ROOT / "tests" / "data" / "rationale_gold.jsonl"
SITES = {
    "riverside": sorted((ROOT / "examples" / "site").glob("*.ttl")),
    "harbour": [ROOT / "tests" / "data" / "harbour_site.ttl"],
}


def site_lexicons() -> dict[str, Lexicon]:
    out: dict[str, Lexicon] = {}
    for name, files in SITES.items():
        store = OxigraphStore(None)
        for f in files:
            store.load(f)
        out[name] = load_lexicon(store)
    return out


_BUILT: dict[int, RationaleExtractor] = {}
_BUILT_SVO: dict[int, SvoBaseline] = {}


def _extractor(nlp: object, lex: Lexicon) -> RationaleExtractor:
    # Built once per lexicon: the timings measure extraction, not matcher construction.
    if id(lex) not in _BUILT:
        _BUILT[id(lex)] = RationaleExtractor(nlp, lex)
    return _BUILT[id(lex)]


def _svo(nlp: object, lex: Lexicon) -> SvoBaseline:
    if id(lex) not in _BUILT_SVO:
        _BUILT_SVO[id(lex)] = SvoBaseline(nlp, lex)
    return _BUILT_SVO[id(lex)]


def run_intero(
    nlp: object, lexicons: dict[str, Lexicon], gold: list[GoldSentence]
) -> list[list[Fact]]:
    extractors = {k: _extractor(nlp, lex) for k, lex in lexicons.items()}
    out: list[list[Fact]] = [[] for _ in gold]
    for site, ex in extractors.items():
        idx = [i for i, g in enumerate(gold) if g.site == site]
        items = [(gold[i].text, ex.context_for_robot(gold[i].robot)) for i in idx]
        for i, extraction in zip(idx, ex.extract_many(items), strict=True):
            out[i] = list(extraction.facts)
    return out


def run_baseline(
    nlp: object, lexicons: dict[str, Lexicon], gold: list[GoldSentence]
) -> list[list[Fact]]:
    out: list[list[Fact]] = [[] for _ in gold]
    for site, lex in lexicons.items():
        base = _svo(nlp, lex)
        idx = [i for i, g in enumerate(gold) if g.site == site]
        for i, facts in zip(idx, base.extract_many([gold[i].text for i in idx]), strict=True):
            out[i] = facts
    return out


def run_openie(
    nlp: object, lexicons: dict[str, Lexicon], gold: list[GoldSentence]
) -> list[list[Fact]]:
    out: list[list[Fact]] = [[] for _ in gold]
    for site, lex in lexicons.items():
        base = StanfordOpenIEBaseline(nlp, lex)
        idx = [i for i, g in enumerate(gold) if g.site == site]
        for i, facts in zip(idx, base.extract_many([gold[i].text for i in idx]), strict=True):
            out[i] = facts
    return out


def timed(fn: object, runs: int) -> tuple[list[list[Fact]], float]:
    times: list[float] = []
    result: list[list[Fact]] = []
    for _ in range(runs):
        t0 = time.perf_counter()
        result = fn()  # type: ignore[operator]
        times.append(time.perf_counter() - t0)
    return result, statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", choices=("all", "dev", "heldout"), default="all")
    parser.add_argument("--errors", action="store_true", help="list the sentences with errors")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--model", action="append", help="spaCy model (repeatable)")
    args = parser.parse_args(argv)

    import spacy

    nlp = load_language(tuple(args.model) if args.model else DEFAULT_SPACY_MODELS)
    lexicons = site_lexicons()
    gold_all = load_gold(GOLD)
    splits = ["all", "dev", "heldout"] if args.split == "all" else [args.split]
    import triplet_extract

    print(
        f"python {platform.python_version()}, triplet-extract {triplet_extract.__version__}, "
        f"spaCy {spacy.about.__version__}, model "
        f"{nlp.meta.get('name')} {nlp.meta.get('version')}, {len(gold_all)} sentences "
        f"({sum(len(g.facts) for g in gold_all)} gold facts)"
    )
    for split in splits:
        gold = [g for g in gold_all if split == "all" or g.split == split]
        ours, t_ours = timed(lambda gold=gold: run_intero(nlp, lexicons, gold), args.runs)
        base, t_base = timed(lambda gold=gold: run_baseline(nlp, lexicons, gold), args.runs)
        oie, t_oie = timed(lambda gold=gold: run_openie(nlp, lexicons, gold), 1)
        s_ours: Score = evaluate(gold, ours, lexicons)
        s_base: Score = evaluate(gold, base, lexicons)
        s_oie: Score = evaluate(gold, oie, lexicons)
        print(f"\n== split: {split} ({len(gold)} sentences) ==")
        print(
            score_table(
                [("intero", s_ours), ("SVO baseline", s_base), ("triplet-extract OpenIE", s_oie)]
            )
        )
        f_ours, f_base, f_oie = s_ours.prf()[2], s_base.prf()[2], s_oie.prf()[2]
        ratio = f_ours / f_base if f_base else float("inf")
        ratio_oie = f_ours / f_oie if f_oie else float("inf")
        print(
            f"F1 ratio intero/SVO baseline: {ratio:.2f}x, intero/triplet-extract: "
            f"{ratio_oie:.2f}x; sentences/s: intero {len(gold) / t_ours:.0f}, SVO baseline "
            f"{len(gold) / t_base:.0f} (median of {args.runs} runs), triplet-extract "
            f"{len(gold) / t_oie:.0f} (1 run)"
        )
        if args.errors and split != "heldout":
            for gid, text, missed, extra in s_ours.errors:
                print(f"\n{gid}: {text}")
                for m in missed:
                    print(f"   missed: {m}")
                for e in extra:
                    print(f"   extra:  {e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
