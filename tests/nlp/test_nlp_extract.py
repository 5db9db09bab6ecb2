"""Extraction on real supervisor wording: categories, negation, units, sequence, grounding."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg import OxigraphStore
from nlp.errors import ModelUnavailableError, RationaleInputError
from nlp.extract import Context, RationaleExtractor
from nlp.facts import CATEGORIES
from nlp.language import load_language
from nlp.lexicon import load_lexicon
from nlp.records import MAX_TEXT_CHARS, RationaleRecord
from ontology.namespaces import INTERO

REPO = Path(__file__).resolve().parents[2]
SEEDS = REPO / ".." / "shared" / "data" / "seed_rationale_examples.jsonl"
SITE = "https://example.org/site/riverside#"
HB = "https://example.org/site/harbour#"


@cache
def _nlp() -> Any:
    return load_language()


@cache
def _extractor(site: str = "riverside") -> RationaleExtractor:
    store = OxigraphStore()
    files = (
        sorted((REPO / "examples" / "site").glob("*.ttl"))
        if site == "riverside"
        else [REPO / "tests" / "data" / "harbour_site.ttl"]
    )
    for f in files:
        store.load(f)
    return RationaleExtractor(_nlp(), load_lexicon(store))


def facts(text: str, ctx: Context | None = None, site: str = "riverside") -> list[tuple[Any, ...]]:
    ex = _extractor(site)
    return [
        (f.category, f.object_name, f.subject, f.value, f.polarity)
        for f in ex.extract(text, ctx).facts
    ]


def test_seed_texts_give_the_expected_facts() -> None:
    if not SEEDS.exists():
        pytest.skip(f"shared data folder {SEEDS.parent} is absent")
    expected = {
        "Loss of GPS signals": {("localization", "LocalisationLoss")},
        "Limited visibility": {("hazard", "LimitedVisibility")},
        "Cautious maneuvers around loose gravel": {("terrain", "LooseGravel")},
        "Fast passing near unfinished structures that pose risks of falling debris": {
            ("hazard", "UnfinishedStructure"),
            ("hazard", "FallingDebris"),
        },
    }
    for line in SEEDS.read_text(encoding="utf-8").splitlines():
        text = json.loads(line)["text"]
        got = {(c, o) for c, o, *_ in facts(text)}
        if text in expected:
            assert got == expected[text], text
        else:
            assert got, text


def test_pothole_seed_has_two_terrain_facts() -> None:
    got = {
        (c, o)
        for c, o, *_ in facts(
            "Slowing down to navigate uneven terrain (a pothole) to prevent tipping and damage "
            "to the payload"
        )
    }
    assert got == {("terrain", "UnevenGround"), ("terrain", "Pothole")}


@pytest.mark.parametrize(
    ("text", "obj"),
    [
        ("no longer muddy", "Mud"),
        ("not slippery anymore", "Slippery"),
        ("no ice today", "Ice"),
        ("the pothole at the north gate has been filled", "Pothole"),
        ("debris cleared from the east lane", "Debris"),
        ("mud is gone from the laydown yard", "Mud"),
    ],
)
def test_negations_flip_polarity(text: str, obj: str) -> None:
    (fact,) = [f for f in facts(text) if f[1] == obj]
    assert fact[4] is False


def test_prohibition_is_not_a_negated_condition() -> None:
    (fact,) = facts("Do not drive over the wet concrete near the workspace")
    assert fact[:3] == ("terrain", "WetConcrete", SITE + "workspace") and fact[4] is True


def test_dry_now_states_dry_ground_on_the_zone() -> None:
    # dry ground ends the wet conditions (intero:incompatibleWith), see test_nlp_storage
    assert facts("The ramp is dry now") == [("terrain", "DryGround", SITE + "ramp", None, True)]


def test_several_facts_with_units_and_zones() -> None:
    got = set(facts("trench at the north gate, keep 1.5 m back, 0.2 m/s"))
    gate = SITE + "northGate"
    assert got == {
        ("hazard", "Excavation", gate, None, True),
        ("safety_margin", None, gate, 1.5, True),
        ("speed_limit", None, gate, 0.2, True),
    }


def test_km_per_hour_is_normalised_on_the_fact() -> None:
    (fact,) = facts("speed limit 5 km/h at the north gate")
    assert fact[0] == "speed_limit" and fact[3] == pytest.approx(5 / 3.6)


def test_dimension_sizes_the_condition() -> None:
    (fact,) = facts("There is a 30 cm deep pothole at the north gate")
    assert fact[1] == "Pothole" and fact[3] == pytest.approx(0.3)


def test_path_preference_prefer_and_avoid() -> None:
    got = set(facts("don't use the ramp, use the west lane"))
    assert got == {
        ("path_preference", None, SITE + "ramp", False, True),
        ("path_preference", None, SITE + "westPathway", True, True),
    }


def test_traffic_rules() -> None:
    (fact,) = facts("no entry to the laydown yard")
    assert fact[0] == "traffic_rule" and fact[2] == SITE + "laydownYard"
    (rule,) = facts("east pathway is one way")
    assert rule[0] == "traffic_rule"


def test_task_sequence_names_robots_and_zone() -> None:
    ex = _extractor()
    ctx = ex.context_for(RationaleRecord(text="x", robot="amr2"))
    (f,) = ex.extract("wait for amr1 to clear the east pathway", ctx).facts
    assert f.category == "task_sequence" and f.precondition is not None
    p = f.precondition
    assert p.kind == "PathwayClearedBy"
    assert p.cleared_by == SITE + "amr1" and p.applies_to == SITE + "amr2"
    assert p.gates == SITE + "eastPathway"
    assert f.object == INTERO.PathwayClearedBy


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("wait for the tiles to be delivered to the workspace", "ObjectAvailableAt"),
        ("wait until the workspace is free", "WorkspaceFree"),
        ("wait for the handover to finish", "TaskCompleted"),
        ("queue behind amr1", "PathwayClearedBy"),
        (
            "Temporarily halting to queue and wait for the delivery vehicle to unload materials",
            "ObjectAvailableAt",
        ),
    ],
)
def test_sequence_kinds(text: str, kind: str) -> None:
    seq = [f for f in _extractor().extract(text).facts if f.category == "task_sequence"]
    assert [f.precondition.kind for f in seq if f.precondition] == [kind]


def test_object_available_names_the_store_object() -> None:
    (f,) = [
        f
        for f in _extractor().extract("wait for the tiles to be delivered to the workspace").facts
        if f.category == "task_sequence"
    ]
    assert f.precondition is not None
    assert f.precondition.requires_object == SITE + "tilePallet"
    assert f.precondition.at_zone == SITE + "workspace"


def test_spatial_cue_before_a_zone_is_not_a_sequence() -> None:
    assert [c for c, *_ in facts("slow down before the ramp, loose gravel")] == ["terrain"]


def test_record_location_is_the_default_subject() -> None:
    ex = _extractor()
    ctx = ex.context_for(RationaleRecord(text="x", zone="laydown yard"))
    (f,) = ex.extract("potholes", ctx).facts
    assert f.subject == SITE + "laydownYard" and not f.subject_from_text


def test_override_direction_is_evidence() -> None:
    ex = _extractor()
    slow = ex.context_for(RationaleRecord(text="x", v_human=-0.4))
    fast = ex.context_for(RationaleRecord(text="x", v_human=+0.4))
    (a,) = ex.extract("mud", slow).facts
    (b,) = ex.extract("mud", fast).facts
    assert a.confidence > b.confidence
    (c,) = ex.extract("no longer muddy", fast).facts
    (d,) = ex.extract("no longer muddy", slow).facts
    assert c.confidence > d.confidence


def test_spans_point_into_the_text() -> None:
    text = "GPS keeps dropping along the east pathway, stay 2 m clear of the crane base."
    for f in _extractor().extract(text).facts:
        s, e = f.span
        assert 0 <= s < e <= len(text)
        assert 0.0 <= f.confidence <= 1.0 and f.category in CATEGORIES
    spans = {f.category: text[f.span[0] : f.span[1]] for f in _extractor().extract(text).facts}
    assert spans["safety_margin"] == "2 m"


@pytest.mark.parametrize(
    "text",
    [
        "asdfgh qwerty zxcvb",
        "Der Boden ist hier sehr rutschig",
        "El camino está bloqueado",
        "????",
        "12345",
        "{} ; DROP ALL ; \\",
        "ok thanks",
    ],
)
def test_gibberish_and_other_languages_give_no_fact_and_a_reason(text: str) -> None:
    result = _extractor().extract(text)
    assert result.facts == ()
    assert result.reason


def test_empty_and_over_long_text_are_refused() -> None:
    with pytest.raises(RationaleInputError, match="text"):
        _extractor().extract("  ")
    with pytest.raises(RationaleInputError, match=str(MAX_TEXT_CHARS)):
        _extractor().extract("mud " * 3000)


def test_new_site_names_are_recognised_without_code_changes() -> None:
    got = facts("mud on quay 3, keep 2 m from the reach stacker", site="harbour")
    assert ("terrain", "Mud", HB + "quay3", None, True) in got
    assert ("safety_margin", None, HB + "reachStacker", 2.0, True) in got
    # and the other site's names mean nothing there: "the ramp" is at most a place harbour
    # does not know (an unresolved place), never riverside's ramp
    got = facts("mud on the ramp", site="harbour")
    assert ("terrain", "Mud") in {(f[0], f[1]) for f in got}
    assert not any(str(f[2] or "").startswith(SITE) for f in got)


def test_batch_extraction_equals_one_by_one() -> None:
    ex = _extractor()
    texts = ["mud on the ramp", "max 0.3 m/s", "wait for amr1", "gibberish qqq"]
    batch = ex.extract_many([(t, None) for t in texts])
    single = [ex.extract(t) for t in texts]
    assert [b.facts for b in batch] == [s.facts for s in single]


def test_missing_model_names_what_was_tried() -> None:
    with pytest.raises(ModelUnavailableError) as info:
        load_language(("no_such_model_xyz", "another_missing_model"))
    msg = str(info.value)
    assert "no_such_model_xyz" in msg and "another_missing_model" in msg and "pip install" in msg


def test_stanza_without_local_models_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ModelUnavailableError, match="stanza"):
        load_language(backend="stanza", stanza_dir=tmp_path)
    with pytest.raises(ModelUnavailableError, match="backend"):
        load_language(backend="nltk")


def test_until_a_time_is_validity_not_a_sequence() -> None:
    result = _extractor().extract(
        "Crane is lifting until eleven: stay 2 m clear of the crane base."
    )
    assert {f.category for f in result.facts} == {"hazard", "safety_margin"}
    assert {f.until for f in result.facts} == {(11, 0)}
    assert all(f.to_json()["valid_until"] == "11:00" for f in result.facts)


@given(st.text(max_size=200).filter(lambda t: t.strip()))
@settings(max_examples=60, deadline=None)
def test_any_text_gives_facts_or_a_reason_never_a_crash(text: str) -> None:
    result = _extractor().extract(text)
    assert bool(result.facts) != bool(result.reason)
    for f in result.facts:
        assert 0 <= f.span[0] <= f.span[1] <= len(text)
        assert 0.0 <= f.confidence <= 1.0


@given(
    st.lists(
        st.sampled_from(
            [
                "mud",
                "on the ramp",
                "no",
                "not",
                "0.3 m/s",
                "wait for amr1",
                ",",
                "and",
                "keep 2 m",
                "workers",
                "avoid",
                "the west lane",
                "until",
                "dry",
                "zxq",
                "GPS",
                "loss",
                "{",
                "\\",
            ]
        ),
        min_size=1,
        max_size=12,
    )
)
@settings(max_examples=80, deadline=None)
def test_domain_word_salad_never_crashes(words: list[str]) -> None:
    text = " ".join(words)
    result = _extractor().extract(text)
    assert all(f.category in CATEGORIES for f in result.facts)
