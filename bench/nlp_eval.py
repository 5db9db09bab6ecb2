"""Rationale extraction quality and speed on the labelled set, next to a plain OpenIE baseline.

    .venv/bin/python bench/nlp_eval.py [--split all|dev|dev2|dev3|dev4|dev5|para|para2|persona|
        dev6|dev7|dev8|dev9|dev10|dev11|dev12|dev13|dev14|heldout]
        [--errors] [--runs N] [--set gold|blind|speed|both] [--no-model]

Prints precision, recall and F1 per category and overall for intero's extractor and for the SVO
baseline (:mod:`nlp.baseline`: triples from the same spaCy parse, typed by the same lexicon),
and sentences per second (median of ``--runs`` runs over the set, model already loaded).
The labelled set is ``tests/data/rationale_gold.jsonl``; zone names come from
``examples/site/*.ttl`` (Riverside) and ``tests/data/harbour_site.ttl`` (a second site).

The blind set (``--set blind``) was written by people who saw only the category definitions and
the two sites: its dev split is ``tests/data/rationale_blind_dev.jsonl``, its frozen held-out
split ``bench/data/rationale_blind_heldout.jsonl`` (scored, never printed: ``--errors`` lists dev
errors only); two more dev splits by other writers, ``rationale_blind_dev2.jsonl`` and
``rationale_blind_dev3.jsonl``, give cells as (x, y), and so do ``rationale_blind_dev4.jsonl``
and ``rationale_blind_dev5.jsonl`` (written from a rewritten copy of the definitions; dev4 is
scored only, its errors are never listed); ``rationale_blind_dev6.jsonl``/``dev7`` (one set
written blind from the definitions alone, alternate notes; dev7 scored only) and
``rationale_blind_dev8.jsonl`` came later, then ``dev9``/``dev10`` (alternate notes of one
set of 390 by three writers: sequences, notes and nothing, a two-week log; dev10 scored only),
then ``dev11``/``dev12`` (alternate notes of 220 by two writers, weighted to orderings and
notes; dev12 scored only), then ``dev13``/``dev14`` (alternate notes of 340 by two writers,
each as several supervisors; dev14 scored only).
Besides P/R/F1 it reports how many matched
facts are attached to the right place: the zone (by label), an unresolved place (its label
shares a word with the gold words) or, with no place named, the zone holding the record's cell
(else the cell's region). ``--no-model`` runs the rules alone (no sentence-embedding layer).
``--set speed`` times ingestion's way of reading (one record at a time) with the model on and
off.
"""

from __future__ import annotations

import argparse
import datetime as dt
import functools
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from kg import IRI, OxigraphStore  # noqa: E402
from kg.regions import load_regions  # noqa: E402
from nlp.baseline import StanfordOpenIEBaseline, SvoBaseline  # noqa: E402
from nlp.errors import ModelUnavailableError  # noqa: E402
from nlp.evaluate import (  # noqa: E402
    BlindScore,
    BlindSentence,
    GoldSentence,
    Score,
    SiteModel,
    evaluate,
    evaluate_blind,
    load_blind,
    load_gold,
    score_table,
)
from nlp.extract import Context, RationaleExtractor  # noqa: E402
from nlp.facts import CATEGORIES, Fact  # noqa: E402
from nlp.language import DEFAULT_SPACY_MODELS, load_language  # noqa: E402
from nlp.lexicon import Lexicon, load_lexicon  # noqa: E402
from nlp.records import RationaleRecord  # noqa: E402
from nlp.semantic import SemanticModel, load_semantic_model  # noqa: E402

GOLD = ROOT / "tests" / "data" / "rationale_gold.jsonl"
# how each set writes a cell: (row, col) unless named here
CELL_ORDER = {
    "dev2": "x-y",
    "dev3": "x-y",
    "dev4": "x-y",
    "dev5": "x-y",
    "para": "x-y",
    "para2": "x-y",
    "dev6": "x-y",
    "dev7": "x-y",
    "dev8": "x-y",
    "dev9": "x-y",
    "dev10": "x-y",
    "dev11": "x-y",
    "dev12": "x-y",
    "dev13": "x-y",
    "dev14": "x-y",
}
# scored, their errors never listed: checks on text the rules were not tuned on
SCORED_ONLY = ("dev4", "dev7", "dev10", "dev12", "dev14", "heldout")
BLIND = {
    "dev": ROOT / "tests" / "data" / "rationale_blind_dev.jsonl",
    "dev2": ROOT / "tests" / "data" / "rationale_blind_dev2.jsonl",  # cells as (x, y)
    "dev3": ROOT / "tests" / "data" / "rationale_blind_dev3.jsonl",  # cells as (x, y)
    # written blind on 2026-12-24 from a rewritten copy of the category definitions: dev5 used
    # for development, dev4 scored only (its errors not read) as a check beside the held-out
    "dev4": ROOT / "tests" / "data" / "rationale_blind_dev4.jsonl",  # cells as (x, y)
    "dev5": ROOT / "tests" / "data" / "rationale_blind_dev5.jsonl",  # cells as (x, y)
    # two paraphrases of each dev, dev2 and dev3 sentence with a hazard, sequence or note, by a
    # writer who saw those sentences but not the extractor: do the rules fit the words or the
    # meaning? (development data; cells as (x, y))
    "para": ROOT / "tests" / "data" / "rationale_paraphrase_dev.jsonl",
    # one paraphrase of each other dev, dev2 and dev3 sentence (terrain, places, margins, rules,
    # speeds, preferences) and of each dev5 sentence with a hazard, sequence or note, by two
    # writers who saw those sentences and facts but not the extractor
    "para2": ROOT / "tests" / "data" / "rationale_paraphrase_dev2.jsonl",
    # every dev, dev2, dev3 and dev5 sentence with a fact, rewritten as six kinds of writer
    # would type it (terse, chatty, British, American, non-native, formal) by three writers who
    # saw those sentences and facts but not the extractor
    "persona": ROOT / "tests" / "data" / "rationale_persona_dev.jsonl",
    # written blind on 2026-12-24 (evening) from the definitions alone, by three writers given
    # a focus each (sequences and notes; hazards; ground and localisation); alternate notes
    # split into dev6 (development) and dev7 (scored only, its errors never listed)
    "dev6": ROOT / "tests" / "data" / "rationale_blind_dev6.jsonl",
    "dev7": ROOT / "tests" / "data" / "rationale_blind_dev7.jsonl",
    # written blind the same evening from the definitions alone by two more writers: hazards and
    # ground said the way people talk; a week's shift log with follow-ups (development data)
    "dev8": ROOT / "tests" / "data" / "rationale_blind_dev8.jsonl",
    # written blind on 2026-12-24 (late evening) from a fresh copy of the definitions (the
    # ontology's types with their comments, no altLabels) by three writers: waits and orderings;
    # notes, nothing and things gone; a two-week log by three supervisors. Alternate notes split
    # into dev9 (development) and dev10 (scored only)
    "dev9": ROOT / "tests" / "data" / "rationale_blind_dev9.jsonl",
    "dev10": ROOT / "tests" / "data" / "rationale_blind_dev10.jsonl",
    # written blind on 2026-12-24 (night) from the same definitions by two writers: orderings
    # (waits called off among them) and notes in varied wording; a three-day log by four
    # supervisors. Alternate notes split into dev11 (development) and dev12 (scored only)
    "dev11": ROOT / "tests" / "data" / "rationale_blind_dev11.jsonl",
    "dev12": ROOT / "tests" / "data" / "rationale_blind_dev12.jsonl",
    # written blind on 2026-12-25 from the same definitions by two writers, each as several
    # supervisors (a UK foreman on his phone, a graduate engineer, radio shorthand, non-native
    # English; an American superintendent, a safety officer, a crane coordinator, run-on notes,
    # many typos), weighted to variant names, effects, endings and orderings. Alternate notes
    # split into dev13 (development) and dev14 (scored only)
    "dev13": ROOT / "tests" / "data" / "rationale_blind_dev13.jsonl",
    "dev14": ROOT / "tests" / "data" / "rationale_blind_dev14.jsonl",
    "heldout": ROOT / "bench" / "data" / "rationale_blind_heldout.jsonl",
}
SITES = {
    "riverside": sorted((ROOT / "examples" / "site").glob("*.ttl")),
    "harbour": [ROOT / "tests" / "data" / "harbour_site.ttl"],
}


def site_lexicons() -> dict[str, Lexicon]:
    return {name: site.lexicon for name, site in site_models().items()}


_SITES: dict[str, SiteModel] = {}
MAPS = {
    "riverside": "https://example.org/site/riverside#map",
    "harbour": "https://example.org/site/harbour#map",  # the harbour site has no grid map
}


def site_models() -> dict[str, SiteModel]:
    """Each site's lexicon and, where it has a grid map, its regions (built once)."""
    if not _SITES:
        for name, files in SITES.items():
            store = OxigraphStore(None)
            for f in files:
                store.load(f)
            regions = None
            head = store.select(
                "PREFIX intero: <https://w3id.org/intero/ns#> SELECT ?r ?c ?res WHERE "
                "{ $map intero:rows ?r ; intero:cols ?c ; intero:resolution ?res }",
                {"map": IRI(MAPS[name])},
            ).python_rows()
            if head:
                shape = (int(head[0]["r"]), int(head[0]["c"]))
                regions = load_regions(store, MAPS[name], shape=shape, res=float(head[0]["res"]))
            _SITES[name] = SiteModel(name, load_lexicon(store), MAPS[name], regions)
    return _SITES


_BUILT: dict[int, RationaleExtractor] = {}
USE_MODEL = True
_BUILT_SVO: dict[int, SvoBaseline] = {}


def _extractor(nlp: object, lex: Lexicon) -> RationaleExtractor:
    # Built once per lexicon: the timings measure extraction, not matcher construction.
    if id(lex) not in _BUILT:
        _BUILT[id(lex)] = RationaleExtractor(nlp, lex, semantic="default" if USE_MODEL else None)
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


def run_intero_blind(nlp: object, gold: list[BlindSentence]) -> list[list[Fact]]:
    """The extractor with each record's context: its robot and place (zone holding its cell)."""
    sites = site_models()
    out: list[list[Fact]] = [[] for _ in gold]
    for name, site in sites.items():
        ex = _extractor(nlp, site.lexicon)
        idx = [i for i, g in enumerate(gold) if g.site == name]
        items = []
        for i in idx:
            g = gold[i]
            base = ex.context_for_robot(g.robot)
            place = site.record_place(g.cell)
            items.append((g.text, Context(subject=place, robot=base.robot, robot_id=g.robot)))
        for i, extraction in zip(idx, ex.extract_many(items), strict=True):
            out[i] = list(extraction.facts)
    return out


def run_baseline_blind(nlp: object, gold: list[BlindSentence], kind: str) -> list[list[Fact]]:
    out: list[list[Fact]] = [[] for _ in gold]
    for name, site in site_models().items():
        base = (
            _svo(nlp, site.lexicon) if kind == "svo" else StanfordOpenIEBaseline(nlp, site.lexicon)
        )
        idx = [i for i, g in enumerate(gold) if g.site == name]
        for i, facts in zip(idx, base.extract_many([gold[i].text for i in idx]), strict=True):
            out[i] = facts
    return out


_COLD: list[Any] = []  # the sentence-embedding cache before any bench sentence


def keep_cold_model_cache() -> None:
    """Remember the sentence-embedding cache as it is before any bench sentence is embedded: each
    timed speed run starts from it, so that no sentence of an earlier section is embedded for free
    (what an extractor embeds when it is built, its prototypes, is embedded again untimed)."""
    model = _embedding_model()
    if model is not None:
        _COLD[:] = [model.snapshot()]


def _cold_model() -> None:
    model = _embedding_model()
    if model is not None and _COLD:
        model.restore(_COLD[0])


def _embedding_model() -> SemanticModel | None:
    try:
        return load_semantic_model()
    except ModelUnavailableError:
        return None


def _load() -> str:
    return "/".join(f"{x:.1f}" for x in os.getloadavg())


def ingest_speed(nlp: object, runs: int) -> None:
    """Sentences per second the way ingestion reads them (``service.usecases.ingest``: batches
    of 64 records, parsed and embedded together), the model on and off, median of ``runs``.
    Every run starts with the model's cache of sentence embeddings as it was before any bench
    sentence was embedded (the prototypes' vectors, built once per extractor, stay): no sentence
    is embedded for free."""
    gold = [*load_blind(BLIND["dev"]), *load_blind(BLIND["dev2"], cell_order="x-y")]
    site = site_models()["riverside"]
    items = [(g.text, Context(subject=site.record_place(g.cell))) for g in gold]
    rows = []
    load_before = _load()
    for label, semantic in (("model on", "default"), ("rules only", None)):
        _cold_model()
        ex = RationaleExtractor(nlp, site.lexicon, semantic=semantic)
        ex.extract("warm up: mud on the ramp")
        kept = ex.semantic.snapshot() if ex.semantic is not None else None
        times, cpu = [], []
        for _ in range(runs):
            if ex.semantic is not None and kept is not None:
                ex.semantic.restore(kept)
            t0, c0 = time.perf_counter(), time.process_time()
            for k in range(0, len(items), 64):
                ex.extract_many(items[k : k + 64])
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        rows.append(
            (label, len(items) / statistics.median(times), len(items) / statistics.median(cpu))
        )
    print(
        f"\n== ingest speed (extraction only, batches of 64, {len(items)} dev and dev2 "
        f"sentences; load average {load_before} -> {_load()}) =="
    )
    for label, rate, cpu_rate in rows:
        print(f"  {label:<12} {rate:8.0f} sentences/s ({cpu_rate:.0f} per CPU second)")
    print(f"  model on / rules only: {rows[0][1] / rows[1][1]:.2f}x")


def _same(store: OxigraphStore) -> OxigraphStore:
    return store


def _bench_store(tmp: str) -> OxigraphStore:
    store = OxigraphStore(Path(tmp) / "store")
    store.load(ROOT / "ontology" / "intero.ttl")
    for f in SITES["riverside"]:
        store.load(f)
    return store


_RIVERSIDE = "https://example.org/site/riverside#riverside"


def _records(gold: list[BlindSentence], prefix: str) -> list[RationaleRecord]:
    return [
        RationaleRecord(text=g.text, id=f"{prefix}-{i}", site=_RIVERSIDE, cell=g.cell)
        for i, g in enumerate(gold)
    ]


def stored_ingest_speed(runs: int) -> None:
    """Sentences per second end to end, the way ``intero ingest --file`` runs them: grounded at
    their cell of the riverside site, extracted with the model on, and stored with their
    provenance and contradiction check in a fresh on-disk store holding the ontology and the
    site and the facts of 3 x the riverside dev2 sentences (the language model and the lexicon
    loaded before the clock starts; the lexicon is read again inside it, as the history named new
    places). Each run starts with the sentence-embedding cache cold (:func:`_cold_model`), into
    a new store; wall-clock and CPU time, median of ``runs``."""
    import tempfile

    from service.usecases.ingest import Ingestor

    gold = [g for g in load_blind(BLIND["dev"]) if g.site == "riverside"]
    history = [g for g in load_blind(BLIND["dev2"], cell_order="x-y") if g.site == "riverside"] * 3
    times, cpu, loads = [], [], []
    for run in range(runs):
        _cold_model()
        with tempfile.TemporaryDirectory() as tmp:
            store = _bench_store(tmp)
            try:
                ing = Ingestor(functools.partial(_same, store), spacy_models=DEFAULT_SPACY_MODELS)
                warm = RationaleRecord(text="mud on the ramp", id=f"warm{run}", site=_RIVERSIDE)
                ing.ingest([warm], source="bench")
                # a store with a history: the contradiction check then has facts to look through
                ing.ingest(_records(history, f"h{run}"), source="history")
                records = _records(gold, f"r{run}")
                loads.append(os.getloadavg()[0])
                t0, c0 = time.perf_counter(), time.process_time()
                ing.ingest(records, source="bench")
                times.append(time.perf_counter() - t0)
                cpu.append(time.process_time() - c0)
            finally:
                store.close()
    rate = len(gold) / statistics.median(times)
    print(
        f"\n== stored ingest ({len(gold)} riverside dev sentences, on-disk store holding "
        f"{len(history)} earlier records, model on) =="
    )
    print(
        f"  {rate:8.0f} sentences/s (median of {runs} runs; goal >= 100), "
        f"{len(gold) / statistics.median(cpu):.0f} per CPU second; runs: "
        + ", ".join(f"{len(gold) / t:.0f}/s" for t in times)
        + f"; 1-min load average {statistics.median(loads):.1f} (2 cores)"
    )


def storage_speed(nlp: object, runs: int) -> None:
    """The storing alone, on the same grounded extractions as :func:`stored_ingest_speed`:
    :func:`nlp.storage.store_extractions` (one query for the whole call) against the peer,
    :func:`nlp.storage.store_extraction` record by record (one query per fact); each run into a
    new on-disk store holding the same history. Medians of ``runs``; both must store the same
    quads (checked)."""
    import tempfile

    from nlp.grounding import ground_record
    from nlp.storage import RecordToStore, store_extraction, store_extractions

    gold = [g for g in load_blind(BLIND["dev"]) if g.site == "riverside"]
    history = [g for g in load_blind(BLIND["dev2"], cell_order="x-y") if g.site == "riverside"] * 3
    lexicon = site_models()["riverside"].lexicon
    ex = RationaleExtractor(nlp, lexicon, semantic="default" if USE_MODEL else None)

    def prepared(store: OxigraphStore, records: list[RationaleRecord]) -> list[RecordToStore]:
        grounded = [ground_record(r, lexicon, store=store, maps={}) for r in records]
        items = [
            (r.text, ex.context_for(r, subject=g.location))
            for r, g in zip(records, grounded, strict=True)
        ]
        return [
            RecordToStore(r, e, g.location, g.robot, g.quads)
            for r, g, e in zip(records, grounded, ex.extract_many(items), strict=True)
        ]

    with tempfile.TemporaryDirectory() as tmp:
        store = _bench_store(tmp)
        try:
            earlier = prepared(store, _records(history, "h"))
            items = prepared(store, _records(gold, "r"))
        finally:
            store.close()
    times: dict[str, list[float]] = {"one call": [], "record by record": []}
    dumps: dict[str, bytes] = {}
    for _ in range(runs):
        for label in times:
            with tempfile.TemporaryDirectory() as tmp:
                store = _bench_store(tmp)
                try:
                    store_extractions(store, earlier, source="history", now=_T_BENCH)
                    t0 = time.perf_counter()
                    if label == "one call":
                        store_extractions(store, items, source="bench", now=_T_BENCH)
                    else:
                        for it in items:
                            store_extraction(
                                store,
                                it.record,
                                it.extraction,
                                source="bench",
                                location=it.location,
                                robot=it.robot,
                                extra_quads=it.extra_quads,
                                now=_T_BENCH,
                            )
                    times[label].append(time.perf_counter() - t0)
                    # (the site data's blank nodes get new labels in every store: left out)
                    lines = store.export(format="nquads").splitlines()
                    dumps[label] = b"\n".join(sorted(ln for ln in lines if b"_:" not in ln))
                finally:
                    store.close()
    same = dumps["one call"] == dumps["record by record"]
    fast, slow = (len(gold) / statistics.median(times[k]) for k in times)
    print(f"\n== storing alone ({len(gold)} records, the same extractions; {_load()} load) ==")
    print(f"  store_extractions (one call)      {fast:8.0f} records/s")
    print(f"  store_extraction record by record {slow:8.0f} records/s")
    print(f"  ratio {fast / slow:.2f}x; same quads stored: {'yes' if same else 'NO'}")


_T_BENCH = dt.datetime(2026, 3, 3, 12, 0, tzinfo=dt.UTC)


def _pending_store(tmp: str, gold: list[BlindSentence]) -> OxigraphStore:
    """A fresh on-disk store holding the ontology, the site and ``gold`` as the interventions of
    one simulated run, each at its cell a minute after the one before, as ``intero
    simulate-control`` leaves them (nothing derived from them yet)."""
    from kg.events import CellBox, InterventionRecord, write_control_events

    store = _bench_store(tmp)
    start = _T_BENCH - dt.timedelta(minutes=len(gold))
    inputs = [
        InterventionRecord(
            key=f"i{i}",
            robot=g.robot or "amr1",
            started_at=start + dt.timedelta(minutes=i),
            duration_s=2.0,
            increment_mps=-0.4,
            text=g.text,
            region=None if g.cell is None else CellBox(g.cell[0], g.cell[0], g.cell[1], g.cell[1]),
        )
        for i, g in enumerate(gold)
    ]
    write_control_events(
        store, run_id="bench", started_at=start, interventions=inputs, map_iri=MAPS["riverside"]
    )
    return store


def pending_speed(nlp: object, runs: int) -> None:
    """Sentences per second of ``intero ingest --pending`` (:func:`nlp.pending.ingest_pending`:
    parsed and embedded in batches of 64, the facts stored with one query for all contradiction
    checks) against the peer, the path before batching: each pending intervention extracted
    (:meth:`RationaleExtractor.extract`) and stored (:func:`nlp.storage.store_derived_facts`,
    one query per fact) alone. The riverside dev sentences, as :func:`_pending_store` writes
    them, into a new store every run; the model's embedding cache restored before each timed run
    to what the extractor's warm-up left. Medians of ``runs``, the two paths alternating; both
    must store the same quads (checked)."""
    import tempfile

    from nlp.pending import DEFAULT_SOURCE, ingest_pending, pending_interventions
    from nlp.storage import store_derived_facts

    gold = [g for g in load_blind(BLIND["dev"]) if g.site == "riverside"]
    _cold_model()
    ex = RationaleExtractor(
        nlp, site_models()["riverside"].lexicon, semantic="default" if USE_MODEL else None
    )
    ex.extract("warm up: mud on the ramp")
    kept = ex.semantic.snapshot() if ex.semantic is not None else None

    def one_at_a_time(store: OxigraphStore) -> None:
        for p in pending_interventions(store):
            extraction = p.refused() or ex.extract(p.text, p.context())
            moment = p.begins(_T_BENCH)
            store_derived_facts(
                store, p.iri, extraction, source=DEFAULT_SOURCE, moment=moment, now=_T_BENCH
            )

    paths = {
        "batched": lambda store: ingest_pending(store, ex, now=_T_BENCH),
        "one at a time": one_at_a_time,
    }
    times: dict[str, list[float]] = {k: [] for k in paths}
    dumps: dict[str, bytes] = {}
    load_before = _load()
    for run in range(runs):
        for label in sorted(paths, reverse=run % 2 == 1):
            with tempfile.TemporaryDirectory() as tmp:
                store = _pending_store(tmp, gold)
                try:
                    if ex.semantic is not None and kept is not None:
                        ex.semantic.restore(kept)
                    t0 = time.perf_counter()
                    paths[label](store)
                    times[label].append(time.perf_counter() - t0)
                    # (the site data's blank nodes get new labels in every store: left out)
                    lines = store.export(format="nquads").splitlines()
                    dumps[label] = b"\n".join(sorted(ln for ln in lines if b"_:" not in ln))
                finally:
                    store.close()
    rates = {k: len(gold) / statistics.median(v) for k, v in times.items()}
    print(
        f"\n== ingest --pending ({len(gold)} riverside dev sentences as stored interventions, "
        f"model {'on' if USE_MODEL else 'off'}; load average {load_before} -> {_load()}) =="
    )
    for label, rate in rates.items():
        print(
            f"  {label:<14} {rate:8.0f} sentences/s; runs: "
            + ", ".join(f"{len(gold) / t:.0f}/s" for t in times[label])
        )
    same = dumps["batched"] == dumps["one at a time"]
    print(
        f"  batched / one at a time: {rates['batched'] / rates['one at a time']:.2f}x; "
        f"same quads stored: {'yes' if same else 'NO'}"
    )


def place_line(name: str, s: BlindScore) -> str:
    kinds = ", ".join(
        f"{k} {s.place_ok.get(k, 0)}/{s.place_n[k]}"
        for k in ("zone", "unresolved", "record")
        if k in s.place_n
    )
    return f"  {name:<24} place right {s.place_accuracy():.3f} ({kinds})"


def run_blind(nlp: object, args: argparse.Namespace) -> None:
    for split, path in BLIND.items():
        if args.split not in ("all", split) or not path.exists():
            continue
        gold = load_blind(path, cell_order=CELL_ORDER.get(split, "row-col"))
        ours, t_ours = timed(lambda gold=gold: run_intero_blind(nlp, gold), args.runs)
        base = run_baseline_blind(nlp, gold, "svo")
        oie = run_baseline_blind(nlp, gold, "openie")
        sites = site_models()
        s_ours = evaluate_blind(gold, ours, sites)
        s_base = evaluate_blind(gold, base, sites)
        s_oie = evaluate_blind(gold, oie, sites)
        print(
            f"\n== blind set, split: {split} ({len(gold)} sentences, "
            f"{sum(len(g.facts) for g in gold)} facts) =="
        )
        print(
            score_table(
                [("intero", s_ours), ("SVO baseline", s_base), ("triplet-extract OpenIE", s_oie)]
            )
        )
        worst = min((s_ours.prf(c)[2], c) for c in CATEGORIES if s_ours.support(c) > 0)
        print(
            f"overall F1 {s_ours.prf()[2]:.3f}; lowest category {worst[1]} {worst[0]:.3f}; "
            f"sentences/s {len(gold) / t_ours:.0f} (median of {args.runs} runs, "
            f"model {'on' if USE_MODEL else 'off'})"
        )
        for name, sc in (("intero", s_ours), ("SVO baseline", s_base), ("OpenIE", s_oie)):
            print(place_line(name, sc))
        if args.errors and split not in SCORED_ONLY:
            for gid, text, missed, extra in s_ours.errors:
                print(f"\n{gid}: {text}")
                for m in missed:
                    print(f"   missed: {m}")
                for e in extra:
                    print(f"   extra:  {e}")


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
    parser.add_argument("--split", choices=("all", *BLIND), default="all")
    parser.add_argument("--errors", action="store_true", help="list the sentences with errors")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--model", action="append", help="spaCy model (repeatable)")
    parser.add_argument("--set", choices=("gold", "blind", "speed", "both"), default="both")
    parser.add_argument("--no-model", action="store_true", help="rules only, no embeddings")
    args = parser.parse_args(argv)
    global USE_MODEL
    USE_MODEL = not args.no_model

    import spacy

    nlp = load_language(tuple(args.model) if args.model else DEFAULT_SPACY_MODELS)
    keep_cold_model_cache()  # before any section embeds a bench sentence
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
    if args.set in ("blind", "both"):
        run_blind(nlp, args)
    if args.set in ("speed", "both"):
        ingest_speed(nlp, args.runs)
        stored_ingest_speed(args.runs)
        storage_speed(nlp, args.runs)
        pending_speed(nlp, args.runs)
    if args.set == "speed":
        return 0
    if args.set == "blind":
        return 0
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
