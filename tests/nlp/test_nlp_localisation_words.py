"""Localisation said with a good word negated ("gps not reliable") is the loss, not its end."""

from __future__ import annotations

import pytest

from tests.nlp.sites import site_facts


@pytest.mark.parametrize(
    ("text", "lost"),
    [
        ("gps not reliable by block A", True),
        ("pose isn't very stable at the ramp", True),
        ("gps wasnt good by block A", True),
        ("amr1 lost loc on ramp top", True),
        ("gps is reliable again by block A", False),
        ("loc fine now on the ramp", False),
    ],
)
def test_a_negated_good_word_is_the_loss(text: str, lost: bool) -> None:
    found = [f.polarity for f in site_facts(text) if f.object_name == "LocalisationLoss"]
    assert found == [lost]
