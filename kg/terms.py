"""RDF terms as plain value types, and their safe serialisation into SPARQL.

This module is the only way user-provided values reach SPARQL text: every term is serialised by
:func:`n3`, which escapes literals and rejects IRIs that could break out of ``<...>``.
"""

from __future__ import annotations

__all__ = [
    "IRI",
    "BNode",
    "Literal",
    "Quad",
    "Term",
    "Triple",
    "bind",
    "literal",
    "n3",
]

import datetime as dt
import math
import re
from collections.abc import Mapping
from typing import NamedTuple

from ontology.namespaces import XSD


class IRI(str):
    """An absolute IRI."""

    __slots__ = ()

    def __repr__(self) -> str:
        return f"IRI({str.__repr__(self)})"


class BNode(str):
    """A blank node identifier (without ``_:``)."""

    __slots__ = ()

    def __repr__(self) -> str:
        return f"BNode({str.__repr__(self)})"


class Literal(NamedTuple):
    """An RDF literal: lexical form with a datatype IRI or a language tag."""

    value: str
    datatype: str | None = None
    lang: str | None = None

    def to_python(self) -> str | int | float | bool | dt.datetime:
        """The literal as a Python value where its datatype maps to one, else its lexical form."""
        d = self.datatype
        try:
            if d in _INTEGER_TYPES:
                return int(self.value)
            if d in (XSD.double, XSD.float, XSD.decimal):
                return float(self.value)
            if d == XSD.boolean:
                return self.value.strip() in ("true", "1")
            if d in (XSD.dateTime, XSD.dateTimeStamp):
                return dt.datetime.fromisoformat(self.value.replace("Z", "+00:00"))
        except ValueError:
            return self.value
        return self.value

    def __str__(self) -> str:
        return self.value


Term = IRI | BNode | Literal


class Triple(NamedTuple):
    subject: IRI | BNode
    predicate: IRI
    object: Term


class Quad(NamedTuple):
    subject: IRI | BNode
    predicate: IRI
    object: Term
    graph: IRI | None = None


_INTEGER_TYPES = frozenset(
    XSD[n]
    for n in (
        "integer",
        "int",
        "long",
        "short",
        "byte",
        "nonNegativeInteger",
        "positiveInteger",
        "negativeInteger",
        "nonPositiveInteger",
        "unsignedInt",
        "unsignedLong",
        "unsignedShort",
        "unsignedByte",
    )
)

# Characters that may not appear in an IRIREF (SPARQL 1.1 grammar, production [139]).
_BAD_IRI = re.compile(r'[\x00-\x20<>"{}|^`\\]')
_LANG = re.compile(r"^[A-Za-z]{1,8}(-[A-Za-z0-9]{1,8})*$")
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")
_ESCAPES = {
    "\\": "\\\\",
    '"': '\\"',
    "\n": "\\n",
    "\r": "\\r",
    "\t": "\\t",
    "\b": "\\b",
    "\f": "\\f",
}


def literal(value: str | int | float | bool | dt.datetime | dt.date) -> Literal:
    """A typed literal for a Python value (``str`` gives a plain ``xsd:string``).

    Raises
    ------
    ValueError
        For a non-finite float or a naive datetime.
    """
    if isinstance(value, bool):
        return Literal("true" if value else "false", XSD.boolean)
    if isinstance(value, int):
        return Literal(str(value), XSD.integer)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"not a finite number: {value!r}")
        return Literal(repr(value), XSD.double)
    if isinstance(value, dt.datetime):
        if value.tzinfo is None:
            raise ValueError(f"datetime without time zone: {value.isoformat()}")
        return Literal(value.isoformat(), XSD.dateTime)
    if isinstance(value, dt.date):
        return Literal(value.isoformat(), XSD.date)
    return Literal(value)


def _escape(text: str) -> str:
    return "".join(_ESCAPES.get(ch, ch) for ch in text)


def check_iri(iri: str) -> str:
    """Return ``iri`` if it is safe to write as ``<iri>``.

    Raises
    ------
    ValueError
        When it has no scheme or holds a character IRIs may not hold.
    """
    if not _SCHEME.match(iri) or _BAD_IRI.search(iri):
        raise ValueError(f"not an absolute IRI: {iri!r}")
    return iri


def n3(term: Term) -> str:
    """The SPARQL / N-Triples form of ``term``, escaped so it cannot alter the surrounding text.

    Raises
    ------
    ValueError
        For an unsafe IRI, datatype, language tag or blank-node id.
    """
    if isinstance(term, Literal):
        body = f'"{_escape(term.value)}"'
        if term.lang:
            if not _LANG.match(term.lang):
                raise ValueError(f"not a language tag: {term.lang!r}")
            return f"{body}@{term.lang}"
        if term.datatype and term.datatype != XSD.string:
            return f"{body}^^<{check_iri(term.datatype)}>"
        return body
    if isinstance(term, BNode):
        if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", term):
            raise ValueError(f"not a blank node id: {term!r}")
        return f"_:{term}"
    return f"<{check_iri(term)}>"


# Tokens that can contain a '?' or '$' that is not a variable, in the order the scanner tries them.
_TOKEN = re.compile(
    r'(?P<skip>"""(?:[^"\\]|\\.|"(?!""))*"""'
    r"|'''(?:[^'\\]|\\.|'(?!''))*'''"
    r'|"(?:[^"\\\n\r]|\\.)*"'
    r"|'(?:[^'\\\n\r]|\\.)*'"
    r'|<[^<>"{}|^`\\\x00-\x20]*>'
    r"|\#[^\n\r]*)"
    r"|(?P<var>[?$][A-Za-z_0-9\u00B7\u00C0-\uFFFF]+)",
    re.DOTALL,
)


def bind(query: str, bindings: Mapping[str, Term] | None) -> str:
    """Substitute the variables named in ``bindings`` (without ``?``/``$``) by serialised terms.

    Strings, IRIs and comments in ``query`` are left alone. Bound variables must not be projected
    (``SELECT ?x`` with ``x`` bound would no longer parse): by convention parameters are written
    ``$name`` in intero's ``.rq`` files.

    Raises
    ------
    ValueError
        When a term is unsafe (see :func:`n3`) or a binding names no variable of the query.
    """
    if not bindings:
        return query
    rendered = {name.lstrip("?$"): n3(term) for name, term in bindings.items()}
    used: set[str] = set()

    def _replace(match: re.Match[str]) -> str:
        var = match.group("var")
        if var is None:
            return match.group(0)
        name = var[1:]
        if name in rendered:
            used.add(name)
            return rendered[name]
        return var

    out = _TOKEN.sub(_replace, query)
    unused = set(rendered) - used
    if unused:
        raise ValueError(f"bindings name no variable of the query: {sorted(unused)}")
    return out
