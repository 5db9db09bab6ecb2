"""A condition said of a noun however far apart ("the gravel by the sidings is loose": loose
gravel), and wheels sinking where loose stuff is named (its looseness, not mud), in sentences
written for these tests (none is from a gold, blind or paraphrase set), with near misses."""

from __future__ import annotations

import pytest

from tests.nlp.sites import site_facts


def _terrain(text: str) -> set[tuple[str, bool]]:
    return {
        (str(f.object).rsplit("#", 1)[-1], f.polarity)
        for f in site_facts(text)
        if f.category == "terrain"
    }


@pytest.mark.parametrize(
    ("text", "terrain"),
    [
        # the adjective said of the noun by a copula, a place between them
        ("gravel on the ramp is loose", "LooseGravel"),
        ("the gravel round the back of the tool store is loose", "LooseGravel"),
    ],
)
def test_a_condition_said_of_a_noun_far_off_is_read(text: str, terrain: str) -> None:
    assert _terrain(text) == {(terrain, True)}


def test_a_place_between_the_words_stays_the_place() -> None:
    facts = site_facts("the gravel round the back of the tool store is loose")
    assert {str(f.subject).rsplit("/", 1)[-1] for f in facts} == {"tool-store"}


def test_a_copula_phrase_of_its_own_keeps_its_reading() -> None:
    # "cured concrete" said of a quay is paved ground, not concrete that has cured
    facts = site_facts("quay 3 is cured concrete", "harbour", "bot3")
    assert {str(f.object).rsplit("#", 1)[-1] for f in facts} == {"PavedGround"}


@pytest.mark.parametrize(
    ("text", "terrain"),
    [
        ("pea shingle dumped by the skip, wheels digging in", "LooseGravel"),
        ("gravel over by the old sidings, tyres sinking", "LooseGravel"),
        ("sand by the tool store, wheels sinking", "Sand"),
        # the stuff named only in a zone's name
        ("keep off the gravel patch, wheels sink right in", "LooseGravel"),
    ],
)
def test_wheels_sinking_in_loose_stuff_are_its_looseness(text: str, terrain: str) -> None:
    assert _terrain(text) == {(terrain, True)}


@pytest.mark.parametrize(
    "text",
    [
        # mud named, or nothing loose named: sinking wheels are mud
        "mud by the skip, wheels sinking",
        "wheels keep sinking in by the fence",
    ],
)
def test_wheels_sinking_with_no_loose_stuff_are_mud(text: str) -> None:
    assert ("Mud", True) in _terrain(text)
