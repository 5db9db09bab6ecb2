"""The rationale extractor's settings read from the environment: a bad value names its variable."""

from __future__ import annotations

import pytest

from nlp.semantic import DEFAULT_NOTE_PROBABILITY
from ontology.errors import InputError
from service.settings import Settings


def test_the_note_probability_defaults_to_the_learned_layers() -> None:
    assert Settings.from_env({}).note_probability == DEFAULT_NOTE_PROBABILITY


def test_the_note_probability_is_read() -> None:
    assert Settings.from_env({"INTERO_NOTE_PROBABILITY": "0.75"}).note_probability == 0.75


@pytest.mark.parametrize("value", ["high", "1.5", "-0.1"])
def test_a_bad_note_probability_names_its_variable(value: str) -> None:
    with pytest.raises(InputError) as err:
        Settings.from_env({"INTERO_NOTE_PROBABILITY": value})
    assert "INTERO_NOTE_PROBABILITY" in str(err.value)
