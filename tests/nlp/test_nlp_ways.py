"""Ways said short or by reference, in sentences written for these tests (none is from a gold,
blind or paraphrase set): a robot and its way with the verb left out, a way "not round by" a
place, "another way" than the place named before (in the sentence or the one before), a robot
"sent round by" a way; near misses where the place named is where to go."""

from __future__ import annotations

import pytest

from tests.nlp.sites import site_facts


def _prefs(text: str, site: str = "riverside", robot: str = "amr1") -> set[tuple[str, bool]]:
    return {
        (str(f.subject).rsplit("#", 1)[-1], bool(f.value))
        for f in site_facts(text, site, robot)
        if f.category == "path_preference"
    }


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("amr1 via the west pathway pls", {("westPathway", True)}),
        (
            "amr2 via west pathway, not past the skip",
            {("westPathway", True), ("wasteSkip", False)},
        ),
        ("the ramp's a skating rink, take amr1 another way", {("ramp", False)}),
        (
            "cars parked all down the east pathway. Send it some other way.",
            {("eastPathway", False)},
        ),
        ("I'm sending amr2 round by the west pathway this afternoon", {("westPathway", True)}),
    ],
)
def test_a_way_said_short_or_by_reference(text: str, want: set[tuple[str, bool]]) -> None:
    assert want <= _prefs(text)


@pytest.mark.parametrize(
    "text",
    [
        "find another way to the drop zone",  # where to go, not a way to avoid
        "bricks came in via the site entrance this morning",  # a delivery's way, no robot's
    ],
)
def test_a_destination_or_a_delivery_is_no_way_to_avoid(text: str) -> None:
    assert not any(not value for _, value in _prefs(text)), _prefs(text)


def test_a_compass_direction_is_no_place() -> None:
    # "south" is a way to head, not the south gate
    facts = site_facts("one way only on here, north to south")
    assert facts and all(f.subject == "urn:rec" for f in facts), facts
    assert not any(f.place_unresolved for f in site_facts("go round by the south"))


def test_a_place_named_by_its_direction_is_still_that_place() -> None:
    (f,) = [f for f in site_facts("one way only at the south gate") if f.category == "traffic_rule"]
    assert str(f.subject).endswith("#southGate")


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("the ramp is a mess today, don't send it that way", {("ramp", False)}),
        ("cones all along the east pathway, don't route that way", {("eastPathway", False)}),
        ("no shortcuts through the laydown yard today", {("laydownYard", False)}),
        ("don't take a short cut across the loose gravel patch", {("looseGravelPatch", False)}),
    ],
)
def test_a_way_avoided_by_reference_or_as_a_shortcut(
    text: str, want: set[tuple[str, bool]]
) -> None:
    assert want <= _prefs(text)


@pytest.mark.parametrize(
    ("text", "way"),
    [
        # where to go is no way to take: only the way is preferred
        ("use the west pathway to get to the drop zone", "westPathway"),
        ("take the east pathway to reach the workspace", "eastPathway"),
    ],
)
def test_a_destination_is_not_the_way(text: str, way: str) -> None:
    assert _prefs(text) == {(way, True)}


def test_a_way_said_by_it_is_not_where_it_leads() -> None:
    # the way is "it" (a strip no zone is known for), the drop zone where it leads
    assert ("dropZone", True) not in _prefs(
        "the north strip is clear, use it to get to the drop zone"
    )


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # the words of ways misspelt
        ("sitck to the west pathway today", {("westPathway", True)}),
        ("dont dirve thru the laydown yard", {("laydownYard", False)}),
        # a shortcut named by where it goes is that place
        ("don't take the shortcut through the laydown yard", {("laydownYard", False)}),
        ("no shrotcuts across the laydown yard", {("laydownYard", False)}),
    ],
)
def test_ways_misspelt_and_shortcuts_by_where_they_go(
    text: str, want: set[tuple[str, bool]]
) -> None:
    assert _prefs(text) == want


def test_a_shortcut_named_alone_is_a_place_of_its_own() -> None:
    # near miss: no place says which shortcut: it is kept as a place of its own words
    prefs = _prefs("take the shortcut, it's quicker")
    assert {(s.rsplit("/", 1)[-1], v) for s, v in prefs} == {("shortcut", True)}, prefs
