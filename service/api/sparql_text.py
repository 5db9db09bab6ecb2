"""What the service needs to know about SPARQL text without parsing it: a tokenizer.

Strings, IRIs, comments, variables, prefixed names, blank nodes and language tags are tokens of
their own, so a keyword found here is a keyword (``ex:LOAD``, ``?service``, ``"LOAD"`` and
``# LOAD`` are not). Used to refuse ``LOAD``/``SERVICE`` to hosts not allowed, to find the
``USING``/``WITH`` clauses that conflict with a protocol dataset, and to add the protocol's
``using-graph-uri`` as ``USING`` clauses. The store's parser still has the last word on syntax.
"""

from __future__ import annotations

__all__ = [
    "Token",
    "fetch_targets",
    "has_relative_iri",
    "host_of",
    "keywords",
    "plain",
    "tokens",
    "with_base",
    "with_using",
]

import re
import urllib.parse
from collections.abc import Sequence
from typing import NamedTuple

from kg.terms import IRI, n3

_PN_CHARS = r"\w\u00B7\u00C0-\uFFFF"
_TOKEN = re.compile(
    r'(?P<string>"""(?:[^"\\]|\\.|"(?!""))*"""'
    r"|'''(?:[^'\\]|\\.|'(?!''))*'''"
    r'|"(?:[^"\\\n\r]|\\.)*"'
    r"|'(?:[^'\\\n\r]|\\.)*')"
    r"|(?P<comment>\#[^\n\r]*)"
    r'|(?P<iri><[^<>"{}|^`\\\x00-\x20]*>)'
    rf"|(?P<var>[?$][{_PN_CHARS}]+)"
    rf"|(?P<bnode>_:[{_PN_CHARS}.-]+)"
    rf"|(?P<pname>(?:[A-Za-z\u00C0-\uFFFF][{_PN_CHARS}.-]*)?:(?:[{_PN_CHARS}.:%-]|\\.)*)"
    r"|(?P<lang>@[A-Za-z]+(?:-[A-Za-z0-9]+)*)"
    r"|(?P<word>[A-Za-z_][A-Za-z0-9_]*)"
    r"|(?P<open>\{)|(?P<close>\})",
    re.DOTALL,
)
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")


class Token(NamedTuple):
    kind: str  # string comment iri var bnode pname lang word open close
    text: str
    start: int
    end: int


def tokens(text: str) -> list[Token]:
    """The tokens of ``text`` that matter here (numbers and punctuation other than braces are
    left out)."""
    out = []
    for m in _TOKEN.finditer(text):
        kind = m.lastgroup
        assert kind is not None
        if kind != "comment":
            out.append(Token(kind, m.group(0), m.start(), m.end()))
    return out


def keywords(text: str) -> set[str]:
    """The bare words of ``text``, upper-cased (keywords, and ``a``/``true``/function names)."""
    return {t.text.upper() for t in tokens(text) if t.kind == "word"}


def fetch_targets(text: str | list[Token]) -> list[tuple[str, str | None]]:
    """Every ``LOAD`` and ``SERVICE`` with the IRI it names (``None``: a variable or a prefixed
    name, whose target cannot be checked here). ``text`` may be given as its tokens."""
    toks = tokens(text) if isinstance(text, str) else text
    out: list[tuple[str, str | None]] = []
    for i, tok in enumerate(toks):
        word = tok.text.upper()
        if tok.kind != "word" or word not in ("LOAD", "SERVICE"):
            continue
        j = i + 1
        if j < len(toks) and toks[j].kind == "word" and toks[j].text.upper() == "SILENT":
            j += 1
        target = toks[j].text[1:-1] if j < len(toks) and toks[j].kind == "iri" else None
        out.append((word, target))
    return out


def host_of(iri: str) -> str | None:
    """The lower-cased host of an ``http(s)`` IRI, else ``None``."""
    parts = urllib.parse.urlsplit(iri)
    if parts.scheme.lower() not in ("http", "https"):
        return None
    return parts.hostname.lower() if parts.hostname else None


_MAY_FETCH = re.compile(r"load|service", re.IGNORECASE)
# Every IRI token, and more (text in strings and comments, ``?a<?b>``): over-estimates only.
_ANY_IRI = re.compile(r'<([^<>"{}|^`\x00-\x20]*)>')


def plain(text: str) -> bool:
    """Whether ``text`` surely has no ``LOAD``/``SERVICE`` and no relative IRI, so the
    tokenizer need not look at it (most queries; a regex search costs a tenth of tokenizing).

    ``False`` says only that it may have one of them.
    """
    if _MAY_FETCH.search(text):
        return False
    return all(_SCHEME.match(m.group(1)) for m in _ANY_IRI.finditer(text))


def has_relative_iri(text: str | list[Token]) -> bool:
    """Whether an IRI of ``text`` (or of its tokens) has no scheme (so it needs a base)."""
    toks = tokens(text) if isinstance(text, str) else text
    return any(t.kind == "iri" and not _SCHEME.match(t.text[1:-1]) for t in toks)


def with_base(text: str, base: str) -> tuple[str, int]:
    """``text`` with ``BASE <base>`` in front, on the same first line; and the columns added.

    Raises
    ------
    ValueError
        When ``base`` is not an absolute IRI.
    """
    head = f"BASE {n3(IRI(base))} "
    return head + text, len(head)


def with_using(update: str, default: Sequence[str], named: Sequence[str]) -> str:
    """``update`` with ``USING <g>``/``USING NAMED <g>`` before the ``WHERE`` of every
    ``DELETE/INSERT ... WHERE`` operation (the protocol's ``using-graph-uri`` and
    ``using-named-graph-uri``; SPARQL 1.1 Protocol, 2.2.3). ``DELETE WHERE`` takes no ``USING``.

    Raises
    ------
    ValueError
        When a graph is not an absolute IRI.
    """
    clause = " ".join(
        [*(f"USING {n3(IRI(g))}" for g in default), *(f"USING NAMED {n3(IRI(g))}" for g in named)]
    )
    if not clause:
        return update
    depth = 0
    inserts: list[int] = []
    previous: Token | None = None
    for tok in tokens(update):
        if tok.kind == "open":
            depth += 1
        elif tok.kind == "close":
            depth -= 1
        elif tok.kind == "word" and depth == 0 and tok.text.upper() == "WHERE":
            after_delete = (
                previous is not None
                and previous.kind == "word"
                and previous.text.upper() == "DELETE"
            )
            if not after_delete:
                inserts.append(tok.start)
        if tok.kind != "string":
            previous = tok
    out = update
    for pos in reversed(inserts):
        out = f"{out[:pos]}{clause} {out[pos:]}"
    return out
