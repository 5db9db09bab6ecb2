"""Which form a SPARQL query has (SELECT, ASK, CONSTRUCT, DESCRIBE), without parsing it."""

from __future__ import annotations

__all__ = ["QueryForm", "query_form", "syntax_error", "wiping_operations"]

import re
from typing import Literal

from kg.errors import QuerySyntaxError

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


# Oxigraph's parser messages: "error at 3:17: expected one of ABS, AVG, [_], ['0'..='9'], ...".
_OX_POSITION = re.compile(r"^error at (\d+):(\d+): (.*)$", re.DOTALL)
_KEYWORD_OR_PUNCT = re.compile(r'[A-Za-z][A-Za-z0-9_]*|"[^"\\\w\s]{1,3}"')
_PREFIXED_NAME = re.compile(r"([A-Za-z][\w.-]*)?:[\w.-]*$")
_EXCERPT = 20


def _expected(detail: str) -> str:
    """The parser's expectations in a few words, or ``""`` when they are only noise.

    Character ranges (``'\\u{00C0}'..='\\u{00D6}'``), ``[_]`` and long lists say nothing a user
    can act on; keywords and punctuation do.
    """
    body = detail.removeprefix("expected one of ").removeprefix("expected ")
    noise = "..=" in body or "\\u{" in body
    items = [] if noise else [s.strip() for s in body.split(", ")]
    keep = [s for s in items if _KEYWORD_OR_PUNCT.fullmatch(s)]
    if not keep or len(keep) > 6:
        return ""
    return f"; expected {keep[0]}" if len(keep) == 1 else f"; expected one of {', '.join(keep)}"


def syntax_error(message: str, text: str, *, source: str) -> QuerySyntaxError:
    """A :class:`QuerySyntaxError` from an Oxigraph parser message: line, column, an excerpt.

    The position goes into the error's ``line``/``column`` (not again into the message), the
    excerpt shows the text from that point, and the expectation list is kept only when it is
    short and readable.
    """
    match = _OX_POSITION.match(message.strip())
    if match is None:
        return QuerySyntaxError(message.strip(), source=source)
    line, column, detail = int(match.group(1)), int(match.group(2)), match.group(3)
    lines = text.splitlines() or [""]
    row = lines[line - 1] if 0 < line <= len(lines) else ""
    before, rest = row[: column - 1], row[column - 1 :]
    if "Prefix not found" in detail:
        name = _PREFIXED_NAME.search(before)
        prefix = f"{name.group(1) or ''}:" if name else "a prefix"
        what = f"undeclared prefix {prefix!r} (add PREFIX {prefix} <...>)"
        return QuerySyntaxError(what, source=source, line=line, column=column)
    # What comes before the point, whitespace collapsed, across lines.
    upto = "\n".join([*lines[: line - 1], before])
    head = " ".join(upto.split())[-_EXCERPT:]
    tail = rest.rstrip()[:_EXCERPT]
    if not "".join(lines[line - 1 :])[len(before) :].strip():
        where = f"unexpected end of the text after '{head}'"
    else:
        ellipsis = "..." if len(rest.rstrip()) > _EXCERPT else ""
        where = f"syntax error here: '{head} >>{tail}{ellipsis}'"
    return QuerySyntaxError(where + _expected(detail), source=source, line=line, column=column)


# DROP/CLEAR of every graph, the default graph or all named graphs (not of one named graph).
_WIPE = re.compile(
    r"(?<![\w:?$-])(DROP|CLEAR)\s+(?:SILENT\s+)?(ALL|DEFAULT|NAMED)(?![\w:-])", re.IGNORECASE
)


def wiping_operations(update: str) -> list[str]:
    """The ``DROP``/``CLEAR`` ``ALL``/``DEFAULT``/``NAMED`` operations in ``update``.

    Strings, IRIs and comments are skipped first, so ``INSERT DATA { <a> <b> "DROP ALL" }`` or a
    ``# CLEAR ALL`` comment do not count.
    """
    text = _SKIP.sub(" ", update)
    return [" ".join(m.group(1, 2)).upper() for m in _WIPE.finditer(text)]
