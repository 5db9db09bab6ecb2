"""Which form a SPARQL query has (SELECT, ASK, CONSTRUCT, DESCRIBE), without parsing it."""

from __future__ import annotations

__all__ = ["QueryForm", "query_form"]

import re
from typing import Literal

QueryForm = Literal["select", "ask", "construct", "describe"]

# Strings, IRIs and comments can hold the keywords; skip them (same token rules as kg.terms.bind).
_SKIP = re.compile(
    r'"""(?:[^"\\]|\\.|"(?!""))*"""'
    r"|'''(?:[^'\\]|\\.|'(?!''))*'''"
    r'|"(?:[^"\\\n\r]|\\.)*"'
    r"|'(?:[^'\\\n\r]|\\.)*'"
    r'|<[^<>"{}|^`\\\x00-\x20]*>'
    r"|\#[^\n\r]*",
    re.DOTALL,
)
# A keyword, not a prefixed name (ask:x), a variable (?ask) or part of a longer word.
_FORM = re.compile(r"(?<![\w:?$-])(SELECT|ASK|CONSTRUCT|DESCRIBE)(?![\w:-])", re.IGNORECASE)


def query_form(query: str) -> QueryForm | None:
    """The form of ``query``'s first query keyword, or ``None`` when it has none."""
    text = _SKIP.sub(" ", query)
    match = _FORM.search(text)
    if match is None:
        return None
    return match.group(1).lower()  # type: ignore[return-value]
