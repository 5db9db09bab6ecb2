"""A way named by its kind and a landmark beside it ("the lane by the bricks") is the zone of that
kind whose region touches the landmark's: the site's geometry decides, in sentences written for
these tests (none is from a gold, blind or paraphrase set), with near misses."""

from __future__ import annotations

import pytest

from kg import OxigraphStore
from nlp.extract import Context, RationaleExtractor
from nlp.language import load_language
from nlp.lexicon import load_lexicon
from tests.nlp.sites import REPO, site_facts, site_lexicon

R = "https://example.org/site/riverside#"


def _places(text: str, site: str = "riverside") -> set[str | None]:
    return {f.subject for f in site_facts(text, site) if f.category in ("terrain", "hazard")}


def test_the_site_lexicon_knows_which_places_touch() -> None:
    lex = site_lexicon("riverside")
    assert R + "eastPathway" in lex.neighbours(R + "brickStack")
    assert R + "westPathway" not in lex.neighbours(R + "brickStack")
    assert R + "southGate" in lex.neighbours(R + "laydownYard")
    # the harbour site has no grid map: nothing is known to touch
    assert not site_lexicon("harbour").touching


@pytest.mark.parametrize(
    ("text", "zone"),
    [
        ("rubble all over the lane by the bricks", "eastPathway"),
        # "corridor" alone is an altLabel of the west pathway: the landmark says which one
        ("electricians are working in the corridor next to the brick stack", "eastPathway"),
        ("standing water on the track beside the site office", "eastPathway"),
        ("the path along the perimeter fence is rutted", "westPathway"),
        ("the gate by the laydown yard is flooded", "southGate"),
    ],
)
def test_a_way_beside_a_landmark_is_the_zone_that_touches_it(text: str, zone: str) -> None:
    assert _places(text) == {R + zone}, _places(text)


@pytest.mark.parametrize(
    ("text", "zone"),
    [
        # named already: the landmark only says where along it
        ("mud on the west lane by the fence", "westPathway"),
        # a landmark that is no place of the site: an unresolved place, not a guess
        ("mud on the lane by the welfare cabin", None),
    ],
)
def test_a_way_named_already_or_by_an_unknown_landmark_stays(text: str, zone: str | None) -> None:
    facts = [f for f in site_facts(text) if f.category == "terrain"]
    assert facts, text
    if zone is None:
        assert all(f.place_unresolved for f in facts), facts
    else:
        assert {f.subject for f in facts} == {R + zone}


def test_a_kind_of_place_is_no_typo_of_another_word() -> None:
    # "path" is one edit from "patch" (the loose-gravel patch): a pathway, never that patch
    assert R + "looseGravelPatch" not in _places("deep ruts on the path along the fence")


TWO_LANES = REPO / "tests" / "data" / "two_lanes_site.ttl"
SKIP_REGION = REPO / "tests" / "data" / "two_lanes_skip.ttl"


def _two_lanes() -> RationaleExtractor:
    store = OxigraphStore()
    store.load(TWO_LANES)
    store.load(SKIP_REGION)
    return RationaleExtractor(load_language(), load_lexicon(store), semantic=None)


def test_two_ways_touching_the_landmark_are_an_ambiguity_not_a_guess() -> None:
    ex = _two_lanes()
    (fact,) = [
        f
        for f in ex.extract("mud on the lane by the silo", Context(subject="urn:rec")).facts
        if f.category == "terrain"
    ]
    assert fact.place_unresolved
    assert set(fact.candidates) == {"https://example.org/t#north", "https://example.org/t#south"}
    (one,) = [
        f
        for f in ex.extract("mud on the lane by the skip", Context(subject="urn:rec")).facts
        if f.category == "terrain"
    ]
    assert one.subject == "https://example.org/t#south" and not one.place_unresolved


def test_the_one_way_of_its_kind_by_an_unknown_landmark_is_a_candidate_not_a_certainty() -> None:
    (fact,) = [
        f
        for f in site_facts("standing water on the road outside the net loft", "harbour", "agv1")
        if f.category == "terrain"
    ]
    assert fact.place_unresolved and fact.candidates == (
        "https://example.org/site/harbour#pierRoad",
    )
    # named alone, it is that way
    (alone,) = [
        f
        for f in site_facts("standing water on the road", "harbour", "agv1")
        if f.category == "terrain"
    ]
    assert alone.subject == "https://example.org/site/harbour#pierRoad"
    # a landmark the riverside haul road does not touch: not surely the haul road
    (far,) = [
        f for f in site_facts("ruts on the road behind the site office") if f.category == "terrain"
    ]
    assert far.place_unresolved
