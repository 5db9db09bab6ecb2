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
        # the "no" of a phrase for the loss, said of the faults it names: none of them
        ("no gps dropouts by block A today", False),
        ("no more GPS dropouts at the ramp", False),
        # near misses: no signal is the loss
        ("no gps at the ramp", True),
        ("no gps signal by block A", True),
    ],
)
def test_a_negated_good_word_or_no_faults_of_a_signal(text: str, lost: bool) -> None:
    found = [f.polarity for f in site_facts(text) if f.object_name == "LocalisationLoss"]
    assert found == [lost]
