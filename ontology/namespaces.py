"""IRIs of the intero vocabulary and of the W3C vocabularies it reuses, as plain strings."""

from __future__ import annotations

__all__ = [
    "BOT",
    "GRAPH_EVENTS",
    "GRAPH_MAPS",
    "GRAPH_ONTOLOGY",
    "GRAPH_SOURCE",
    "INTERO",
    "MAP_BASE",
    "OWL",
    "PREFIXES",
    "PROV",
    "QUDT",
    "RDF",
    "RDFS",
    "SH",
    "SKOS",
    "SOSA",
    "TIME",
    "UNIT",
    "XSD",
    "Namespace",
    "sparql_prefixes",
]


class Namespace(str):
    """A namespace IRI; ``NS.term`` and ``NS["term"]`` give full IRIs as ``str``."""

    __slots__ = ()

    def __getattr__(self, name: str) -> str:
        if name.startswith("__"):
            raise AttributeError(name)
        return f"{self}{name}"

    def __getitem__(self, name: str) -> str:  # type: ignore[override]
        return f"{self}{name}"


INTERO = Namespace("https://w3id.org/intero/ns#")
BOT = Namespace("https://w3id.org/bot#")
SOSA = Namespace("http://www.w3.org/ns/sosa/")
PROV = Namespace("http://www.w3.org/ns/prov#")
TIME = Namespace("http://www.w3.org/2006/time#")
QUDT = Namespace("http://qudt.org/schema/qudt/")
UNIT = Namespace("http://qudt.org/vocab/unit/")
SKOS = Namespace("http://www.w3.org/2004/02/skos/core#")
RDF = Namespace("http://www.w3.org/1999/02/22-rdf-syntax-ns#")
RDFS = Namespace("http://www.w3.org/2000/01/rdf-schema#")
OWL = Namespace("http://www.w3.org/2002/07/owl#")
XSD = Namespace("http://www.w3.org/2001/XMLSchema#")
SH = Namespace("http://www.w3.org/ns/shacl#")

GRAPH_ONTOLOGY = "https://w3id.org/intero/graph/ontology"
GRAPH_MAPS = "https://w3id.org/intero/graph/maps"
GRAPH_EVENTS = "https://w3id.org/intero/graph/events"
GRAPH_SOURCE = Namespace("https://w3id.org/intero/graph/source/")
MAP_BASE = Namespace("https://w3id.org/intero/map/")

PREFIXES: dict[str, str] = {
    "intero": INTERO,
    "bot": BOT,
    "sosa": SOSA,
    "prov": PROV,
    "time": TIME,
    "qudt": QUDT,
    "unit": UNIT,
    "skos": SKOS,
    "rdf": RDF,
    "rdfs": RDFS,
    "owl": OWL,
    "xsd": XSD,
    "sh": SH,
}


def sparql_prefixes() -> str:
    """``PREFIX`` lines for every namespace above, to prepend to a query."""
    return "".join(f"PREFIX {p}: <{iri}>\n" for p, iri in PREFIXES.items())
