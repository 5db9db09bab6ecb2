"""service.jsonout: valid JSON that reads back to the same value, with flat lists on one line."""

from __future__ import annotations

import json
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from service.jsonout import dumps

_json = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(),
    lambda children: st.lists(children) | st.dictionaries(st.text(), children),
    max_leaves=30,
)  # fmt: skip


@given(_json)
def test_round_trips(doc: Any) -> None:
    assert json.loads(dumps(doc)) == doc


def test_cells_stay_on_one_line_objects_are_indented() -> None:
    text = dumps({"path": [[70, 10], [71, 11]], "waits": [{"at": [1, 2], "reason": "x"}]})
    assert '"path": [[70, 10], [71, 11]]' in text
    assert '    {\n      "at": [1, 2],' in text


def test_nan_is_refused() -> None:
    with pytest.raises(ValueError):
        dumps({"cost": float("nan")})
