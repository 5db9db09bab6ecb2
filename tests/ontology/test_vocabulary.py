"""The intero vocabulary, its SHACL shapes, the Riverside example site and the example queries.

Everything here parses the real files: ``ontology/intero.ttl``, ``ontology/shapes.ttl``,
``examples/site/*.ttl`` and ``examples/queries/*.rq``.
"""

from __future__ import annotations

import math
import re
from collections import deque
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pyoxigraph as ox
import pyshacl
import pytest
from rdflib import Graph, Literal, Namespace, URIRef
from rdflib.collection import Collection
from rdflib.namespace import OWL, RDF, RDFS, SH, SKOS
from rdflib.plugins.sparql.algebra import translateQuery
from rdflib.plugins.sparql.parser import parseQuery
from rdflib.plugins.sparql.processor import SPARQLProcessor
from rdflib.plugins.sparql.sparql import Query
from rdflib.term import Node

from ontology.loader import ONTOLOGY_PATH, SHAPES_PATH
from ontology.namespaces import GRAPH_ONTOLOGY
from ontology.namespaces import INTERO as INTERO_IRI

ROOT = Path(__file__).resolve().parents[2]
SITE_DIR = ROOT / "examples" / "site"
QUERY_DIR = ROOT / "examples" / "queries"
DESIGN = ROOT / "docs" / "DESIGN.md"

INTERO = Namespace(INTERO_IRI)
SHAPE = Namespace("https://w3id.org/intero/shapes#")
SITE = Namespace("https://example.org/site/riverside#")
QUDT = Namespace("http://qudt.org/schema/qudt/")
UNIT = Namespace("http://qudt.org/vocab/unit/")
DCTERMS = Namespace("http://purl.org/dc/terms/")
PROV = Namespace("http://www.w3.org/ns/prov#")
VANN = Namespace("http://purl.org/vocab/vann/")
# a plain Namespace: pytest probing rdflib's XSD DefinedNamespace for attributes warns
XSD = Namespace("http://www.w3.org/2001/XMLSchema#")

SITE_FILES = sorted(SITE_DIR.glob("*.ttl"))
QUERY_FILES = sorted(QUERY_DIR.glob("*.rq"))
TURTLE_FILES = [ONTOLOGY_PATH, SHAPES_PATH, *SITE_FILES]
DECLARATION_TYPES = (
    OWL.Class,
    OWL.ObjectProperty,
    OWL.DatatypeProperty,
    OWL.AnnotationProperty,
    OWL.NamedIndividual,
)


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


# --------------------------------------------------------------------------------------------------
# Fixtures
# --------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ontology() -> Graph:
    return Graph().parse(ONTOLOGY_PATH, format="turtle")


@pytest.fixture(scope="module")
def shapes() -> Graph:
    return Graph().parse(SHAPES_PATH, format="turtle")


@pytest.fixture(scope="module")
def site() -> Graph:
    graph = Graph()
    for path in SITE_FILES:
        graph.parse(path, format="turtle")
    return graph


@pytest.fixture(scope="module")
def everything(ontology: Graph, site: Graph) -> Graph:
    return ontology + site


@pytest.fixture(scope="module")
def declared(ontology: Graph) -> set[Node]:
    return {
        s
        for t in DECLARATION_TYPES
        for s in ontology.subjects(RDF.type, t)
        if isinstance(s, URIRef) and s.startswith(INTERO_IRI)
    }


@pytest.fixture(scope="module")
def store() -> ox.Store:
    """Ontology in its named graph, the example site in the default graph, as `intero load` does."""
    st = ox.Store()
    st.load(
        path=str(ONTOLOGY_PATH), format=ox.RdfFormat.TURTLE, to_graph=ox.NamedNode(GRAPH_ONTOLOGY)
    )
    for path in SITE_FILES:
        st.load(path=str(path), format=ox.RdfFormat.TURTLE)
    return st


def _individuals(graph: Graph, cls: URIRef) -> list[Node]:
    return sorted(graph.subjects(RDF.type, cls))


def _subclasses(graph: Graph, cls: URIRef) -> set[Node]:
    return set(graph.transitive_subjects(RDFS.subClassOf, cls))


def _instances(graph: Graph, cls: URIRef) -> set[Node]:
    return {s for c in _subclasses(graph, cls) for s in graph.subjects(RDF.type, c)}


# --------------------------------------------------------------------------------------------------
# Parsing
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", TURTLE_FILES, ids=_rel)
def test_turtle_parses_identically_in_rdflib_and_pyoxigraph(path: Path) -> None:
    graph = Graph().parse(path, format="turtle")
    triples = set(ox.parse(path=str(path), format=ox.RdfFormat.TURTLE))
    assert len(graph) > 0
    assert len(triples) == len(graph)


def test_loader_points_at_the_files() -> None:
    assert ONTOLOGY_PATH.is_file()
    assert SHAPES_PATH.is_file()


# --------------------------------------------------------------------------------------------------
# The ontology
# --------------------------------------------------------------------------------------------------


def test_ontology_header(ontology: Graph) -> None:
    header = URIRef("https://w3id.org/intero/ns")
    assert (header, RDF.type, OWL.Ontology) in ontology
    assert ontology.value(header, OWL.versionInfo) is not None
    assert ontology.value(header, OWL.versionIRI) is not None
    assert ontology.value(header, DCTERMS.license) == URIRef("https://opensource.org/licenses/MIT")
    assert ontology.value(header, DCTERMS.creator) is not None
    assert str(ontology.value(header, VANN.preferredNamespaceUri)) == INTERO_IRI


@pytest.mark.parametrize("kind", DECLARATION_TYPES, ids=lambda t: t.split("#")[-1])
def test_every_term_has_an_english_label_and_comment(ontology: Graph, kind: URIRef) -> None:
    terms = [s for s in ontology.subjects(RDF.type, kind) if str(s).startswith(INTERO_IRI)]
    assert terms, f"no {kind} in the intero namespace"
    missing = []
    for term in terms:
        for prop in (RDFS.label, RDFS.comment):
            values = list(ontology.objects(term, prop))
            if not any(isinstance(v, Literal) and v.language == "en" and str(v) for v in values):
                missing.append(f"{term.split('#')[-1]} lacks {prop.split('#')[-1]}@en")
    assert not missing, missing


def test_every_intero_iri_in_the_ontology_is_declared(ontology: Graph, declared: set[Node]) -> None:
    used = {t for triple in ontology for t in triple if isinstance(t, URIRef)}
    undeclared = {t for t in used if t.startswith(INTERO_IRI)} - declared
    assert not undeclared, sorted(undeclared)


def test_object_and_datatype_properties_have_domain_and_range(ontology: Graph) -> None:
    missing = [
        str(p)
        for kind in (OWL.ObjectProperty, OWL.DatatypeProperty)
        for p in ontology.subjects(RDF.type, kind)
        if str(p).startswith(INTERO_IRI)
        and (ontology.value(p, RDFS.domain) is None or ontology.value(p, RDFS.range) is None)
    ]
    assert not missing, missing


def test_every_class_and_property_is_in_the_design_contract(ontology: Graph) -> None:
    """docs/DESIGN.md names every class and property (individuals may be elided with '...')."""
    design = DESIGN.read_text(encoding="utf-8")
    named = set(re.findall(r"intero:([A-Za-z][A-Za-z0-9]*)", design))
    terms = {
        str(s).removeprefix(INTERO_IRI)
        for kind in DECLARATION_TYPES[:4]
        for s in ontology.subjects(RDF.type, kind)
        if str(s).startswith(INTERO_IRI)
    }
    assert not terms - named, sorted(terms - named)


QUANTITY_UNITS = {
    "resolution": UNIT.M,
    "originX": UNIT.M,
    "originY": UNIT.M,
    "radius": UNIT.M,
    "overlap": UNIT.M,
    "speedLimit": UNIT["M-PER-SEC"],
    "safetyMargin": UNIT.M,
    "maxSpeed": UNIT["M-PER-SEC"],
    "maxAcceleration": UNIT["M-PER-SEC2"],
    "footprintRadius": UNIT.M,
    "wheelBase": UNIT.M,
    "wheelRadius": UNIT.M,
    "payload": UNIT.KiloGM,
    "reach": UNIT.M,
    "mass": UNIT.KiloGM,
    "robotVelocity": UNIT["M-PER-SEC"],
    "humanIncrement": UNIT["M-PER-SEC"],
    "duration": UNIT.SEC,
    "minDistance": UNIT.M,
    "distanceThreshold": UNIT.M,
    "costMultiplier": UNIT.UNITLESS,
    "preferenceFactor": UNIT.UNITLESS,
    "confidence": UNIT.UNITLESS,
    "peakDissonance": UNIT.UNITLESS,
    "meanDissonance": UNIT.UNITLESS,
    "rollingResistance": UNIT.UNITLESS,
    "lateralFriction": UNIT.UNITLESS,
}


@pytest.mark.parametrize(("name", "unit"), sorted(QUANTITY_UNITS.items()))
def test_quantity_property_declares_its_fixed_unit(
    ontology: Graph, name: str, unit: URIRef
) -> None:
    prop = INTERO[name]
    assert ontology.value(prop, RDFS.range) == XSD.double
    assert list(ontology.objects(prop, QUDT.unit)) == [unit]


def test_every_double_property_declares_a_unit(ontology: Graph) -> None:
    doubles = {
        str(p).removeprefix(INTERO_IRI)
        for p in ontology.subjects(RDFS.range, XSD.double)
        if str(p).startswith(INTERO_IRI) and ontology.value(p, QUDT.unit) is not None
    }
    # intero:value is the one double without a fixed unit: the fact carries it in intero:unit.
    unitless = {
        str(p).removeprefix(INTERO_IRI) for p in ontology.subjects(RDFS.range, XSD.double)
    } - doubles
    assert unitless == {"value"}
    assert doubles == set(QUANTITY_UNITS)


def test_fact_categories_match_the_json_names(ontology: Graph) -> None:
    names = {
        str(c).removeprefix(INTERO_IRI): str(ontology.value(c, INTERO.categoryName))
        for c in ontology.subjects(RDFS.subClassOf, INTERO.Fact)
    }
    assert names == {
        "TerrainFact": "terrain",
        "HazardFact": "hazard",
        "SpeedLimitFact": "speed_limit",
        "SafetyMarginFact": "safety_margin",
        "PathPreferenceFact": "path_preference",
        "TaskSequenceFact": "task_sequence",
        "LocalizationFact": "localization",
        "TrafficRuleFact": "traffic_rule",
        "OtherFact": "other",
    }
    assert (INTERO.Fact, RDFS.subClassOf, RDF.Statement) in ontology


# --------------------------------------------------------------------------------------------------
# Terrain and hazard individuals: the data planners and the NLP lexicon are built from
# --------------------------------------------------------------------------------------------------

DESIGN_TERRAINS = (
    "Mud",
    "Gravel",
    "LooseGravel",
    "Pothole",
    "UnevenGround",
    "Ramp",
    "Slope",
    "WetConcrete",
    "Debris",
    "Puddle",
    "Rebar",
    "Sand",
    "Ice",
    "Slippery",
    "PavedGround",
)
DESIGN_HAZARDS = (
    "FallingDebris",
    "LimitedVisibility",
    "OverheadLoad",
    "LocalisationLoss",
    "Excavation",
    "WorkersPresent",
    "UnfinishedStructure",
    "ElectricalHazard",
    "CraneOperation",
    "BlindCorner",
    "Dust",
)


def _double(graph: Graph, subject: Node, prop: URIRef) -> float:
    values = list(graph.objects(subject, prop))
    assert len(values) == 1, f"{subject} needs exactly one {prop}"
    (value,) = values
    assert isinstance(value, Literal), (subject, prop)
    assert value.datatype == XSD.double, f"{subject} {prop} is {value.datatype}, not xsd:double"
    return float(value)


def test_the_design_individuals_exist(ontology: Graph) -> None:
    terrains = set(_individuals(ontology, INTERO.TerrainType))
    hazards = set(_individuals(ontology, INTERO.HazardType))
    assert {INTERO[n] for n in DESIGN_TERRAINS} <= terrains
    assert {INTERO[n] for n in DESIGN_HAZARDS} <= hazards
    assert not terrains & hazards


def test_terrain_types_carry_cost_and_speed(ontology: Graph) -> None:
    for terrain in _individuals(ontology, INTERO.TerrainType):
        assert (terrain, RDF.type, OWL.NamedIndividual) in ontology
        assert _double(ontology, terrain, INTERO.costMultiplier) >= 1.0
        assert 0.0 < _double(ontology, terrain, INTERO.speedLimit) <= 10.0
    assert _double(ontology, INTERO.PavedGround, INTERO.costMultiplier) == 1.0
    # mud is slower and costlier than gravel, which is worse than paving
    assert _double(ontology, INTERO.Mud, INTERO.speedLimit) < _double(
        ontology, INTERO.Gravel, INTERO.speedLimit
    )
    assert (
        _double(ontology, INTERO.Mud, INTERO.costMultiplier)
        > _double(ontology, INTERO.Gravel, INTERO.costMultiplier)
        > _double(ontology, INTERO.PavedGround, INTERO.costMultiplier)
    )


def test_hazard_types_carry_cost_speed_avoid_and_margin(ontology: Graph) -> None:
    for hazard in _individuals(ontology, INTERO.HazardType):
        assert (hazard, RDF.type, OWL.NamedIndividual) in ontology
        assert _double(ontology, hazard, INTERO.costMultiplier) >= 1.0
        assert 0.0 < _double(ontology, hazard, INTERO.speedLimit) <= 10.0
        assert _double(ontology, hazard, INTERO.safetyMargin) >= 0.0
        (avoid,) = ontology.objects(hazard, INTERO.avoid)
        assert isinstance(avoid, Literal) and avoid.datatype == XSD.boolean
    assert ontology.value(INTERO.Excavation, INTERO.avoid).toPython() is True
    assert ontology.value(INTERO.WorkersPresent, INTERO.avoid).toPython() is False


def _lexicon(ontology: Graph) -> dict[str, list[Node]]:
    words: dict[str, list[Node]] = {}
    for cls in (INTERO.TerrainType, INTERO.HazardType):
        for individual in _individuals(ontology, cls):
            for prop in (RDFS.label, SKOS.altLabel):
                for label in ontology.objects(individual, prop):
                    words.setdefault(str(label).casefold(), []).append(individual)
    return words


def test_every_terrain_and_hazard_has_many_alt_labels(ontology: Graph) -> None:
    for cls in (INTERO.TerrainType, INTERO.HazardType):
        for individual in _individuals(ontology, cls):
            labels = list(ontology.objects(individual, SKOS.altLabel))
            assert len(labels) >= 6, f"{individual} has only {len(labels)} skos:altLabel"
            assert all(isinstance(x, Literal) and x.language == "en" for x in labels)


def test_lexicon_strings_are_lower_case_and_unambiguous(ontology: Graph) -> None:
    lexicon = _lexicon(ontology)
    ambiguous = {w: owners for w, owners in lexicon.items() if len(set(owners)) > 1}
    assert not ambiguous
    duplicated = {w for w, owners in lexicon.items() if len(owners) > 1}
    assert not duplicated, f"label repeated on the same individual: {sorted(duplicated)}"
    for cls in (INTERO.TerrainType, INTERO.HazardType):
        for individual in _individuals(ontology, cls):
            for prop in (RDFS.label, SKOS.altLabel):
                for label in ontology.objects(individual, prop):
                    assert str(label) == str(label).lower(), label


@pytest.mark.parametrize(
    ("word", "individual"),
    [
        ("mud", "Mud"),
        ("mudd", "Mud"),
        ("muddy", "Mud"),
        ("gravle", "Gravel"),
        ("loose gravel", "LooseGravel"),
        ("pothole", "Pothole"),
        ("pot hole", "Pothole"),
        ("potholes", "Pothole"),
        ("wet conc", "WetConcrete"),
        ("uneven terrain", "UnevenGround"),
        ("rough ground", "UnevenGround"),
        ("slick", "Slippery"),
        ("slippery surface", "Slippery"),
        ("puddles", "Puddle"),
        ("icy", "Ice"),
        ("gps loss", "LocalisationLoss"),
        ("localization loss", "LocalisationLoss"),
        ("open trench", "Excavation"),
        ("suspended load", "OverheadLoad"),
        ("poor visibility", "LimitedVisibility"),
        ("workers", "WorkersPresent"),
        ("live cables", "ElectricalHazard"),
        ("crane lifting", "CraneOperation"),
        ("blind corner", "BlindCorner"),
        ("dusty", "Dust"),
    ],
)
def test_lexicon_knows_the_words_people_use(ontology: Graph, word: str, individual: str) -> None:
    assert _lexicon(ontology).get(word) == [INTERO[individual]]


# --------------------------------------------------------------------------------------------------
# Every intero IRI used in shapes and examples is declared (catches typos)
# --------------------------------------------------------------------------------------------------

_PREFIXED = re.compile(r"(?<![\w/#-])intero:([A-Za-z_][A-Za-z0-9_-]*)")
_FULL = re.compile(re.escape("<" + INTERO_IRI) + r"([^>\s]+)>")


def _intero_names(path: Path) -> set[str]:
    """Local names written as intero:X or <https://w3id.org/intero/ns#X>, also inside literals."""
    text = path.read_text(encoding="utf-8")
    return set(_PREFIXED.findall(text)) | set(_FULL.findall(text))


@pytest.mark.parametrize("path", [SHAPES_PATH, *SITE_FILES, *QUERY_FILES], ids=_rel)
def test_intero_iris_used_are_declared(path: Path, declared: set[Node]) -> None:
    names = _intero_names(path)
    if path.suffix == ".ttl":
        graph = Graph().parse(path, format="turtle")
        names |= {
            str(t).removeprefix(INTERO_IRI)
            for triple in graph
            for t in triple
            if isinstance(t, URIRef) and str(t).startswith(INTERO_IRI) and str(t) != INTERO_IRI
        }
    assert names, f"{path} uses no intero term"
    undeclared = {n for n in names if INTERO[n] not in declared}
    assert not undeclared, sorted(undeclared)


# --------------------------------------------------------------------------------------------------
# SHACL: the example site conforms, broken data does not
# --------------------------------------------------------------------------------------------------


_PREPARED: dict[tuple[str, str | None, frozenset[tuple[str, Any]]], Query] = {}


@contextmanager
def _sparql_prepared_once() -> Iterator[None]:
    """Parse each distinct SPARQL text once while the block runs.

    pyshacl re-parses a SPARQL constraint for every focus node (~40 ms each, with the same text and
    only the initial bindings changing); a prepared query is re-evaluated with each node's bindings
    instead, exactly as ``rdflib.plugins.sparql.prepareQuery`` intends. Results are unchanged.
    """
    prepared = _PREPARED
    original = SPARQLProcessor.query

    def query(
        self: SPARQLProcessor,
        text: str | Query,
        initBindings: Any = None,  # noqa: N803 - rdflib's signature
        initNs: Any = None,  # noqa: N803
        base: str | None = None,
        DEBUG: bool = False,  # noqa: N803
    ) -> Any:
        if isinstance(text, str):
            key = (text, base, frozenset((initNs or {}).items()))
            if key not in prepared:
                prepared[key] = translateQuery(parseQuery(text), base, initNs)
            text = prepared[key]
        return original(self, text, initBindings, initNs, base, DEBUG)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(SPARQLProcessor, "query", query)
        yield


def _validate(data: Graph, shapes: Graph, ontology: Graph, inference: str = "none") -> Graph:
    with _sparql_prepared_once():
        _conforms, report, _text = pyshacl.validate(
            data,
            shacl_graph=shapes,
            ont_graph=ontology,
            inference=inference,
            advanced=True,
            allow_warnings=False,
        )
    return report


Result = tuple[Node | None, Node | None, Node | None, Node | None]


def _results(report: Graph) -> list[Result]:
    """(focus node, source shape, source constraint, severity) of each validation result."""
    return [
        (
            report.value(r, SH.focusNode),
            report.value(r, SH.sourceShape),
            report.value(r, SH.sourceConstraint),
            report.value(r, SH.resultSeverity),
        )
        for r in report.subjects(RDF.type, SH.ValidationResult)
    ]


def test_example_site_conforms(site: Graph, shapes: Graph, ontology: Graph) -> None:
    """No result at all, not even a warning (inference "none", as kg.validate runs it)."""
    report = _validate(site, shapes, ontology)
    results = [
        str(report.value(r, SH.resultMessage))
        for r in report.subjects(RDF.type, SH.ValidationResult)
    ]
    assert not results, results


def _shape_nodes(shapes: Graph) -> Iterator[Node]:
    yield from shapes.subjects(RDF.type, SH.NodeShape)
    yield from shapes.subjects(RDF.type, SH.PropertyShape)
    yield from shapes.objects(None, SH.property)
    yield from shapes.objects(None, SH.sparql)
    for head in shapes.objects(None, SH["or"]):
        yield from Collection(shapes, head)


def test_every_shape_has_a_message(shapes: Graph) -> None:
    nodes = set(_shape_nodes(shapes))
    assert len(nodes) > 50
    silent = [n for n in nodes if shapes.value(n, SH.message) is None]
    assert not silent, silent


def test_every_target_class_is_declared(shapes: Graph, declared: set[Node]) -> None:
    targets = {t for t in shapes.objects(None, SH.targetClass) if str(t).startswith(INTERO_IRI)}
    assert targets
    assert targets <= declared


_PREFIXES = """
@prefix intero: <https://w3id.org/intero/ns#> .
@prefix site:   <https://example.org/site/riverside#> .
@prefix prov:   <http://www.w3.org/ns/prov#> .
@prefix time:   <http://www.w3.org/2006/time#> .
@prefix unit:   <http://qudt.org/vocab/unit/> .
@prefix rdf:    <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix rdfs:   <http://www.w3.org/2000/01/rdf-schema#> .
@prefix xsd:    <http://www.w3.org/2001/XMLSchema#> .
"""

# A small valid world the broken snippets build on; test_valid_context_conforms proves it valid, so
# each snippet fails because of its own defect.
_CONTEXT = """
site:map a intero:GridMap ; intero:rows 10 ; intero:cols 20 ; intero:resolution 0.5e0 ;
    intero:originX 0.0e0 ; intero:originY 0.0e0 .
site:lane a intero:Pathway ; rdfs:label "lane" ; intero:hasRegion site:laneRegion .
site:laneRegion a intero:CellRegion ; intero:onMap site:map ;
    intero:rowMin 2 ; intero:rowMax 3 ; intero:colMin 0 ; intero:colMax 19 .
site:bay a intero:Workspace ; rdfs:label "bay" ; intero:hasRegion site:bayRegion .
site:bayRegion a intero:CellRegion ; intero:onMap site:map ;
    intero:centerRow 7 ; intero:centerCol 10 ; intero:radius 1.0e0 .
site:bot a intero:DifferentialDriveRobot ; rdfs:label "bot" ; intero:robotId "bot1" ;
    intero:maxSpeed 1.0e0 ; intero:footprintRadius 0.35e0 ; intero:wheelBase 0.55e0 ;
    intero:wheelRadius 0.165e0 ; intero:payload 100.0e0 ; intero:startRow 2 ; intero:startCol 0 .
site:crate a intero:Material ; rdfs:label "crate" ; intero:mass 20.0e0 ;
    intero:locatedIn site:lane .
site:move a intero:TransportTask ; rdfs:label "move the crate" ; intero:assignedTo site:bot ;
    intero:handles site:crate ; intero:fromZone site:lane ; intero:toZone site:bay .
site:boss a prov:Person ; rdfs:label "boss" .
site:said a intero:Intervention ; prov:wasAssociatedWith site:boss ; intero:robot site:bot ;
    prov:startedAtTime "2026-01-05T08:00:00Z"^^xsd:dateTime ;
    intero:rationaleText "The lane is muddy." .
"""

_FACT = """
site:f a rdf:Statement, intero:Fact, intero:TerrainFact ;
    rdf:subject site:lane ; rdf:predicate intero:hasTerrain ; rdf:object intero:Mud ;
    intero:polarity true ; intero:confidence {confidence} ;
    intero:spanStart 4 ; intero:spanEnd {end}
    {provenance} .
"""

BROKEN = {
    "robot without robotId": (
        """site:r2 a intero:DifferentialDriveRobot ; rdfs:label "r2" ; intero:maxSpeed 1.0e0 ;
            intero:footprintRadius 0.3e0 ; intero:wheelBase 0.5e0 ; intero:wheelRadius 0.1e0 ;
            intero:startRow 1 ; intero:startCol 1 .""",
        SHAPE["Robot-robotId"],
        "r2",
    ),
    "confidence 1.5": (
        _FACT.format(confidence="1.5e0", end=17, provenance="; prov:wasDerivedFrom site:said"),
        SHAPE["Fact-confidence"],
        "f",
    ),
    "fact without provenance": (
        _FACT.format(confidence="0.9e0", end=17, provenance=""),
        SHAPE["Fact-provenance"],
        "f",
    ),
    "fact span beyond the text": (
        _FACT.format(confidence="0.9e0", end=40, provenance="; prov:wasDerivedFrom site:said"),
        SHAPE["Intervention-spansInsideText"],
        "said",
    ),
    "rowMin > rowMax": (
        """site:r a intero:CellRegion ; intero:onMap site:map ;
            intero:rowMin 5 ; intero:rowMax 4 ; intero:colMin 0 ; intero:colMax 1 .""",
        SHAPE["CellRegion-rowMin"],
        "r",
    ),
    "region outside the map": (
        """site:r a intero:CellRegion ; intero:onMap site:map ;
            intero:rowMin 5 ; intero:rowMax 10 ; intero:colMin 0 ; intero:colMax 1 .""",
        SHAPE["GridMap-regionsInside"],
        "map",
    ),
    "region without an extent": (
        """site:r a intero:CellRegion ; intero:onMap site:map ;
            intero:rowMin 1 ; intero:rowMax 2 .""",
        SHAPE.CellRegion,
        "r",
    ),
    "speed limit given as a string": (
        """site:lane intero:speedLimit "0.5" .""",
        SHAPE["SpeedLimitValue-value"],
        "lane",
    ),
    "speed limit given as a decimal": (
        """site:lane intero:speedLimit 0.5 .""",
        SHAPE["SpeedLimitValue-value"],
        "lane",
    ),
    "speed limit above 10 m/s": (
        """site:lane intero:speedLimit 12.0e0 .""",
        SHAPE["SpeedLimitValue-value"],
        "lane",
    ),
    "preference factor 0": (
        """site:lane intero:preferred true ; intero:preferenceFactor 0.0e0 .""",
        SHAPE["PreferenceFactorValue-value"],
        "lane",
    ),
    "terrain that is a hazard": (
        """site:lane intero:hasTerrain intero:Excavation .""",
        SHAPE["TerrainAssertion-value"],
        "lane",
    ),
    "terrain fact about a hazard": (
        _FACT.format(
            confidence="0.9e0", end=17, provenance="; prov:wasDerivedFrom site:said"
        ).replace("rdf:object intero:Mud", "rdf:object intero:Dust"),
        SHAPE["TerrainFact-object"],
        "f",
    ),
    "speed-limit fact in km/h": (
        """site:f a rdf:Statement, intero:Fact, intero:SpeedLimitFact ;
            rdf:subject site:lane ; rdf:predicate intero:speedLimit ; rdf:object 1.0e0 ;
            intero:value 1.0e0 ; intero:unit unit:KiloM-PER-HR ; intero:polarity true ;
            intero:confidence 0.9e0 ; prov:wasDerivedFrom site:said .""",
        SHAPE["SpeedLimitFact-unit"],
        "f",
    ),
    "validity instant without time zone": (
        _FACT.format(confidence="0.9e0", end=17, provenance="; prov:wasDerivedFrom site:said ;")
        + """ site:f intero:validDuring [ a time:Interval ; time:hasBeginning site:t0 ] .
        site:t0 a time:Instant ; time:inXSDDateTimeStamp "2026-01-05T08:00:00"^^xsd:dateTime .""",
        SHAPE["Instant-timestamp"],
        "t0",
    ),
    "intervention with two rationale texts": (
        """site:said intero:rationaleText "Second text." .""",
        SHAPE["Intervention-rationaleText"],
        "said",
    ),
    "terrain type with cost below 1": (
        """site:velvet a intero:TerrainType ; rdfs:label "velvet" ;
            intero:costMultiplier 0.5e0 ; intero:speedLimit 1.0e0 .""",
        SHAPE["CostMultiplierValue-value"],
        "velvet",
    ),
    "hazard type without avoid": (
        """site:noise a intero:HazardType ; rdfs:label "noise" ; intero:costMultiplier 1.1e0 ;
            intero:speedLimit 1.0e0 ; intero:safetyMargin 0.0e0 .""",
        SHAPE["HazardType-avoid"],
        "noise",
    ),
    "two robots with one id": (
        """site:twin a intero:ArmRobot ; rdfs:label "twin" ; intero:robotId "bot1" ;
            intero:maxSpeed 1.0e0 ; intero:footprintRadius 0.3e0 .""",
        SHAPE["Robot-uniqueId"],
        "twin",
    ),
    "task heavier than the payload": (
        """site:engine a intero:Material ; rdfs:label "engine" ; intero:mass 150.0e0 .
        site:move intero:handles site:engine .""",
        SHAPE["DifferentialDriveRobot-payload"],
        "bot",
    ),
    "tasks depending on each other": (
        """site:back a intero:NavigateTask ; rdfs:label "back" ; intero:assignedTo site:bot ;
            intero:toZone site:lane ; intero:dependsOn site:move .
        site:move intero:dependsOn site:back .""",
        SHAPE["Task-acyclic"],
        "move",
    ),
    "precondition without gates": (
        """site:p a intero:TaskCompleted ; intero:appliesTo site:move ;
            intero:requiresTask site:move .""",
        SHAPE["Precondition-gates"],
        "p",
    ),
    "pathway cleared by nobody": (
        """site:p a intero:PathwayClearedBy ; intero:gates site:lane ;
            intero:appliesTo site:move .""",
        SHAPE["PathwayClearedBy-clearedBy"],
        "p",
    ),
    "fact from an intervention without text": (
        _FACT.format(confidence="0.9e0", end=10, provenance="; prov:wasDerivedFrom site:input")
        + """site:input a intero:Intervention ;
            prov:startedAtTime "2026-01-05T08:00:00Z"^^xsd:dateTime .""",
        SHAPE["Fact-provenance"],
        "f",
    ),
    "proximity alert with one robot": (
        """site:alert a intero:ProximityAlert ; intero:robot site:bot ;
            time:hasBeginning site:t1 ; intero:minDistance 0.5e0 ; intero:distanceThreshold 1.0e0 .
        site:t1 a time:Instant ;
            time:inXSDDateTimeStamp "2026-01-05T08:00:00Z"^^xsd:dateTimeStamp .""",
        SHAPE["ProximityAlert-robot"],
        "alert",
    ),
    "task with two robots": (
        """site:move intero:assignedTo site:twin .
        site:twin a intero:ArmRobot ; rdfs:label "twin" ; intero:robotId "twin" ;
            intero:maxSpeed 1.0e0 ; intero:footprintRadius 0.3e0 .""",
        SHAPE["Task-assignedTo"],
        "move",
    ),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_broken_data_fails_with_the_expected_shape(
    snippet_results: list[Result], case: str
) -> None:
    _snippet, expected_shape, focus_name = BROKEN[case]
    mine = _results_of(snippet_results, case)
    assert mine, "validation passed"
    hits = [
        focus
        for focus, shape, constraint, severity in mine
        if expected_shape in (shape, constraint) and severity == SH.Violation
    ]
    assert hits, f"expected a violation of {expected_shape}, got {mine}"
    assert URIRef(_case_namespace(case) + focus_name) in hits


# What the nlp and kg.events packages write on purpose when they know less: a fact the text did
# not ground, a robot known only by its id, a placeholder task, an intervention without text yet, a
# dissonance event informed by two interventions. These warn; they must not fail validation.
_INCOMPLETE = """
site:input a intero:Intervention ; prov:startedAtTime "2026-01-05T08:00:00Z"^^xsd:dateTime .
site:input2 a intero:Intervention ; prov:startedAtTime "2026-01-05T08:00:02Z"^^xsd:dateTime .
site:ghost a intero:Robot ; intero:robotId "ghost" .
site:later a intero:Task ; rdfs:label "the handover" .
site:wait a intero:TaskCompleted ; intero:gates site:bay ; intero:appliesTo site:bot ;
    intero:requiresTask site:later .
site:f a rdf:Statement, intero:Fact, intero:TerrainFact ; rdf:predicate intero:hasTerrain ;
    intero:polarity false ; intero:confidence 0.6e0 ; intero:spanStart 0 ; intero:spanEnd 8 ;
    prov:wasDerivedFrom site:said .
site:q a rdf:Statement, intero:Fact, intero:TaskSequenceFact ;
    rdf:subject site:bot ; rdf:predicate intero:hasPrecondition ; rdf:object site:wait ;
    intero:polarity true ; intero:confidence 0.8e0 ; prov:wasDerivedFrom site:said .
site:rule a rdf:Statement, intero:Fact, intero:TrafficRuleFact ;
    rdf:subject site:lane ; rdf:predicate intero:trafficRule ; rdf:object "one way" ;
    intero:polarity true ; intero:confidence 0.75e0 ; prov:wasDerivedFrom site:said .
site:d a intero:DissonanceEvent ; intero:robot site:ghost ;
    prov:wasInfluencedBy site:input, site:input2 ; time:hasBeginning site:t2 ;
    intero:peakDissonance 0.4e0 .
site:t2 a time:Instant ; time:inXSDDateTimeStamp "2026-01-05T08:00:01Z"^^xsd:dateTimeStamp .
"""


_VALID_FACT = _FACT.format(confidence="0.9e0", end=17, provenance="; prov:wasDerivedFrom site:said")


def _snippets() -> dict[str, str]:
    """Every snippet validated on top of _CONTEXT: the broken cases and two controls."""
    return {
        **{case: snippet for case, (snippet, _shape, _focus) in BROKEN.items()},
        "control: valid": _VALID_FACT,
        "control: incomplete but legitimate": _INCOMPLETE,
    }


def _case_namespace(case: str) -> str:
    return f"https://example.org/case/{sorted(_snippets()).index(case)}#"


def _results_of(results: list[Result], case: str) -> list[Result]:
    namespace = _case_namespace(case)
    return [r for r in results if str(r[0]).startswith(namespace)]


@pytest.fixture(scope="module")
def snippet_results(shapes: Graph, ontology: Graph) -> list[Result]:
    """Every snippet validated in ONE pyshacl run (a run costs ~0.5 s).

    Each snippet, on its own copy of _CONTEXT, lives in its own namespace (and uses its own robot
    id), so its results are told apart by their focus node.
    """
    data = Graph()
    for n, (case, snippet) in enumerate(sorted(_snippets().items())):
        text = _PREFIXES + _CONTEXT + snippet
        text = text.replace("<https://example.org/site/riverside#>", f"<{_case_namespace(case)}>")
        text = text.replace('"bot1"', f'"bot{n}"')
        data.parse(data=text, format="turtle")
    return _results(_validate(data, shapes, ontology))


def test_valid_context_conforms(snippet_results: list[Result]) -> None:
    """The context the broken snippets build on is valid: each fails for its own defect."""
    assert _results_of(snippet_results, "control: valid") == []


def test_legitimately_incomplete_data_only_warns(snippet_results: list[Result]) -> None:
    mine = _results_of(snippet_results, "control: incomplete but legitimate")
    severities = {(str(shape).split("#")[-1], severity) for _f, shape, _c, severity in mine}
    assert severities == {
        ("Fact-grounded", SH.Warning),  # site:f has no subject ...
        ("Fact-hasObject", SH.Warning),  # ... and no object
        ("Robot-speedKnown", SH.Warning),  # site:ghost: speed ...
        ("Robot-footprintKnown", SH.Warning),  # ... and footprint unknown
        ("Task-assigned", SH.Warning),  # site:later has no robot
        ("Intervention-explained", SH.Warning),  # site:input and site:input2 have no text yet
    }, severities


# --------------------------------------------------------------------------------------------------
# The example site: data types, geometry, connectivity, the task chain
# --------------------------------------------------------------------------------------------------


def test_example_literals_have_the_declared_datatypes(ontology: Graph, site: Graph) -> None:
    """0.3 in Turtle is an xsd:decimal: quantities must be written as doubles (0.3e0)."""
    wrong = []
    for s, p, o in site:
        expected = ontology.value(p, RDFS.range) if str(p).startswith(INTERO_IRI) else None
        if expected in (XSD.double, XSD.integer, XSD.boolean, XSD.string):
            datatype = o.datatype if isinstance(o, Literal) else None
            if isinstance(o, Literal) and datatype is None and o.language is None:
                datatype = XSD.string  # RDF 1.1: a simple literal is an xsd:string
            if datatype != expected:
                wrong.append(f"{s} {p} {o!r}")
    assert not wrong, wrong


MAP_ROWS, MAP_COLS, RESOLUTION = 80, 120, 0.5
Cell = tuple[int, int]


def _cells(graph: Graph, region: Node) -> set[Cell]:
    """Cells of a region: its rectangle, its disc (cell centres within radius) and its parts."""
    cells: set[Cell] = set()

    def value(prop: str) -> int | float | None:
        v = graph.value(region, INTERO[prop])
        return None if v is None else v.toPython()

    if value("rowMin") is not None:
        cells |= {
            (r, c)
            for r in range(int(value("rowMin")), int(value("rowMax")) + 1)
            for c in range(int(value("colMin")), int(value("colMax")) + 1)
        }
    if value("centerRow") is not None:
        cells |= _disc(int(value("centerRow")), int(value("centerCol")), float(value("radius")))
    for part in graph.objects(region, INTERO.hasPart):
        cells |= _cells(graph, part)
    return cells


def _disc(row: int, col: int, radius: float) -> set[Cell]:
    reach = int(radius / RESOLUTION) + 1
    return {
        (r, c)
        for r in range(row - reach, row + reach + 1)
        for c in range(col - reach, col + reach + 1)
        if math.hypot(r - row, c - col) * RESOLUTION <= radius + 1e-9
    }


def _region_cells(graph: Graph, thing: Node) -> set[Cell]:
    region = graph.value(thing, INTERO.hasRegion)
    assert region is not None, f"{thing} has no region"
    return _cells(graph, region)


def _inflate(cells: Iterable[Cell], margin: float) -> set[Cell]:
    """Grow cells by ``margin`` metres, rounded up to whole cells (0.35 m -> 1 cell)."""
    offsets = _disc(0, 0, math.ceil(margin / RESOLUTION - 1e-9) * RESOLUTION)
    return {(r + dr, c + dc) for r, c in cells for dr, dc in offsets}


def _blocked(graph: Graph, *, inflate_by: float = 0.0) -> set[Cell]:
    """Obstacles inflated by their own safety margin plus ``inflate_by``, and keep-out zones."""
    blocked: set[Cell] = set()
    for obstacle in _instances(graph, INTERO.Obstacle):
        margin = graph.value(obstacle, INTERO.safetyMargin)
        extra = (0.0 if margin is None else float(margin)) + inflate_by
        blocked |= _inflate(_region_cells(graph, obstacle), extra)
    for zone in _instances(graph, INTERO.Zone):
        if graph.value(zone, INTERO.keepOut) == Literal(True):
            blocked |= _inflate(_region_cells(graph, zone), inflate_by)
    return {(r, c) for r, c in blocked if 0 <= r < MAP_ROWS and 0 <= c < MAP_COLS}


def _reachable(start: Cell, blocked: set[Cell]) -> set[Cell]:
    seen = {start}
    queue = deque([start])
    while queue:
        r, c = queue.popleft()
        for nxt in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
            if (
                0 <= nxt[0] < MAP_ROWS
                and 0 <= nxt[1] < MAP_COLS
                and nxt not in blocked
                and nxt not in seen
            ):
                seen.add(nxt)
                queue.append(nxt)
    return seen


def _start(graph: Graph, robot: Node) -> Cell:
    return (int(graph.value(robot, INTERO.startRow)), int(graph.value(robot, INTERO.startCol)))


def test_map_is_40_by_60_metres(everything: Graph) -> None:
    assert everything.value(SITE.map, INTERO.rows).toPython() == MAP_ROWS
    assert everything.value(SITE.map, INTERO.cols).toPython() == MAP_COLS
    assert everything.value(SITE.map, INTERO.resolution).toPython() == RESOLUTION
    assert (MAP_ROWS * RESOLUTION, MAP_COLS * RESOLUTION) == (40.0, 60.0)
    assert (SITE.riverside, INTERO.hasGridMap, SITE.map) in everything


def test_every_region_lies_inside_the_map(everything: Graph) -> None:
    for region in _instances(everything, INTERO.CellRegion):
        assert everything.value(region, INTERO.onMap) == SITE.map
        for r, c in _cells(everything, region):
            assert 0 <= r < MAP_ROWS and 0 <= c < MAP_COLS, (region, r, c)


def test_the_site_lists_every_zone(everything: Graph) -> None:
    zones = _instances(everything, INTERO.Zone)
    assert (
        set(everything.objects(SITE.riverside, URIRef("https://w3id.org/bot#containsZone")))
        == zones
    )
    expected = {
        SITE.northGate: INTERO.Gate,
        SITE.southGate: INTERO.Gate,
        SITE.eastPathway: INTERO.Pathway,
        SITE.westPathway: INTERO.Pathway,
        SITE.workspace: INTERO.Workspace,
        SITE.dropZone: INTERO.MaterialDropZone,
        SITE.laydownYard: INTERO.LaydownYard,
        SITE.excavationZone: INTERO.KeepOutZone,
        SITE.muddyArea: INTERO.Zone,
        SITE.looseGravelPatch: INTERO.Zone,
        SITE.ramp: INTERO.Zone,
    }
    for zone, cls in expected.items():
        assert (zone, RDF.type, cls) in everything
    assert (SITE.muddyArea, INTERO.hasTerrain, INTERO.Mud) in everything
    assert (SITE.looseGravelPatch, INTERO.hasTerrain, INTERO.LooseGravel) in everything
    assert (SITE.ramp, INTERO.hasTerrain, INTERO.Ramp) in everything
    assert (SITE.towerCraneBase, INTERO.safetyMargin, Literal(2.0)) in everything


def test_obstacles_cover_no_zone_except_keep_out(everything: Graph) -> None:
    obstacle_cells = {
        o: _region_cells(everything, o) for o in _instances(everything, INTERO.Obstacle)
    }
    for zone in _instances(everything, INTERO.Zone) - _instances(everything, INTERO.KeepOutZone):
        zone_cells = _region_cells(everything, zone)
        for obstacle, cells in obstacle_cells.items():
            assert not zone_cells & cells, f"{obstacle} covers part of {zone}"


def test_inflated_obstacles_leave_gates_and_pathways_open(everything: Graph) -> None:
    blocked = _blocked(everything)  # obstacles inflated by their safety margins
    for cls in (INTERO.Gate, INTERO.Pathway):
        for zone in _instances(everything, cls):
            assert not _region_cells(everything, zone) & blocked, zone


def test_free_space_is_connected(everything: Graph) -> None:
    blocked = _blocked(everything)
    free = {(r, c) for r in range(MAP_ROWS) for c in range(MAP_COLS)} - blocked
    assert _reachable(_start(everything, SITE.amr1), blocked) == free


def test_east_pathway_is_a_corridor(everything: Graph) -> None:
    """Both long sides of the east pathway are walled in by obstacles over its whole length."""
    region = everything.value(SITE.eastPathway, INTERO.hasRegion)
    r0, r1, c0, c1 = (
        int(everything.value(region, INTERO[p])) for p in ("rowMin", "rowMax", "colMin", "colMax")
    )
    obstacles = set().union(
        *(_region_cells(everything, o) for o in _instances(everything, INTERO.Obstacle))
    )
    assert all((r, c0 - 1) in obstacles and (r, c1 + 1) in obstacles for r in range(r0, r1 + 1))
    assert (r1 - r0 + 1) * RESOLUTION >= 10.0  # a real corridor, not a doorway


def test_robots_start_on_free_cells_in_their_home_zone(everything: Graph) -> None:
    for robot in _instances(everything, INTERO.Robot):
        cell = _start(everything, robot)
        assert cell not in _blocked(everything), robot
        home = everything.value(robot, INTERO.homeZone)
        assert cell in _region_cells(everything, home), robot


def test_amrs_fit_through_the_site(everything: Graph) -> None:
    """With obstacles inflated by the AMR footprint, the task chain's zones stay reachable, and the
    east pathway itself still has a free lane."""
    radius = float(everything.value(SITE.amr1, INTERO.footprintRadius))
    blocked = _blocked(everything, inflate_by=radius)
    reach = _reachable(_start(everything, SITE.amr1), blocked)
    assert _start(everything, SITE.amr2) in reach
    for zone in (
        SITE.dropZone,
        SITE.eastPathway,
        SITE.workspace,
        SITE.laydownYard,
        SITE.westPathway,
    ):
        assert _region_cells(everything, zone) & reach, zone
    # the east pathway alone connects the drop zone to the workspace
    pathway = _region_cells(everything, SITE.eastPathway) - blocked
    drop = _region_cells(everything, SITE.dropZone) & reach
    corridor_only = set(pathway) | drop | _region_cells(everything, SITE.workspace)
    outside = {(r, c) for r in range(MAP_ROWS) for c in range(MAP_COLS)} - corridor_only
    start = next(iter(sorted(drop)))
    assert _region_cells(everything, SITE.workspace) & _reachable(start, blocked | outside)


def test_robots_match_the_husky_and_panda_specs(everything: Graph) -> None:
    ids = {
        str(everything.value(r, INTERO.robotId)): r for r in _instances(everything, INTERO.Robot)
    }
    assert set(ids) == {"amr1", "amr2", "panda1"}
    for amr in ("amr1", "amr2"):
        robot = ids[amr]
        assert (robot, RDF.type, INTERO.DifferentialDriveRobot) in everything
        assert _double(everything, robot, INTERO.maxSpeed) == 1.0
        assert _double(everything, robot, INTERO.footprintRadius) == 0.35
        assert _double(everything, robot, INTERO.wheelBase) == 0.55
        assert _double(everything, robot, INTERO.wheelRadius) == 0.165
    assert (ids["panda1"], RDF.type, INTERO.ArmRobot) in everything
    assert _start(everything, ids["panda1"]) in _region_cells(everything, SITE.workspace)


def test_materials(everything: Graph) -> None:
    masses = {
        str(everything.value(m, RDFS.label)): _double(everything, m, INTERO.mass)
        for m in _instances(everything, INTERO.Material)
    }
    assert masses == {"pallet of floor tiles": 180.0, "rebar bundle": 250.0, "glass panel": 60.0}
    for material in _instances(everything, INTERO.Material):
        assert everything.value(material, INTERO.locatedIn) in _instances(everything, INTERO.Zone)


def test_the_handover_chain(everything: Graph) -> None:
    g = everything

    def has(s: Node, p: str, o: Node) -> bool:
        return (s, INTERO[p], o) in g

    assert has(SITE.deliverTiles, "assignedTo", SITE.amr1)
    assert has(SITE.deliverTiles, "handles", SITE.tilePallet)
    assert has(SITE.deliverTiles, "fromZone", SITE.dropZone)
    assert has(SITE.deliverTiles, "toZone", SITE.workspace)
    assert has(SITE.deliverTiles, "viaZone", SITE.eastPathway)
    assert (SITE.clearEastPathway, RDF.type, INTERO.ClearPathwayTask) in g
    assert has(SITE.clearEastPathway, "assignedTo", SITE.amr1)
    assert has(SITE.clearEastPathway, "dependsOn", SITE.deliverTiles)
    assert g.value(SITE.clearEastPathway, INTERO.inReverse) == Literal(True)
    # amr2 waits: pathway cleared by amr1 AND tiles available at the workspace
    waits = {p: g.value(p, RDF.type) for p in g.subjects(INTERO.appliesTo, SITE.approachWorkspace)}
    assert set(waits.values()) == {INTERO.PathwayClearedBy, INTERO.ObjectAvailableAt}
    for precondition, kind in waits.items():
        assert has(SITE.approachWorkspace, "hasPrecondition", precondition)
        if kind == INTERO.PathwayClearedBy:
            assert has(precondition, "gates", SITE.eastPathway)
            assert has(precondition, "clearedBy", SITE.amr1)
        else:
            assert has(precondition, "gates", SITE.workspace)
            assert has(precondition, "requiresObject", SITE.tilePallet)
            assert has(precondition, "atZone", SITE.workspace)
    assert has(SITE.approachWorkspace, "assignedTo", SITE.amr2)
    assert has(SITE.handoverTiles, "assignedTo", SITE.panda1)
    assert has(SITE.handoverTiles, "recipient", SITE.amr2)
    assert has(SITE.transportTiles, "assignedTo", SITE.amr2)
    assert has(SITE.transportTiles, "toZone", SITE.laydownYard)
    (completed,) = g.subjects(INTERO.appliesTo, SITE.transportTiles)
    assert (completed, RDF.type, INTERO.TaskCompleted) in g
    assert has(completed, "requiresTask", SITE.handoverTiles)


def test_fact_spans_quote_the_rationale(everything: Graph) -> None:
    facts = _instances(everything, INTERO.Fact)
    assert len(facts) >= 5
    for fact in facts:
        text = str(
            everything.value(everything.value(fact, PROV.wasDerivedFrom), INTERO.rationaleText)
        )
        start = everything.value(fact, INTERO.spanStart).toPython()
        end = everything.value(fact, INTERO.spanEnd).toPython()
        assert 0 <= start < end <= len(text)
        assert text[start:end].strip() == text[start:end], (fact, text[start:end])


# --------------------------------------------------------------------------------------------------
# The example queries
# --------------------------------------------------------------------------------------------------


def _select(store: ox.Store, path: Path) -> list[dict[str, str]]:
    solutions = store.query(path.read_text(encoding="utf-8"), use_default_graph_as_union=True)
    assert isinstance(solutions, ox.QuerySolutions)
    names = [v.value for v in solutions.variables]
    return [{n: s[n].value for n in names if s[n] is not None} for s in solutions]


def test_there_are_at_least_six_queries() -> None:
    assert len(QUERY_FILES) >= 6


@pytest.mark.parametrize("path", QUERY_FILES, ids=lambda p: p.name)
def test_query_is_commented_portable_sparql(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert text.startswith("# "), "start with a comment saying what the query answers"
    # drop comments, keeping IRIs and strings (which may contain '#')
    code = re.sub(r'(<[^>\s]*>|"[^"\n]*")|#[^\n]*', lambda m: m.group(1) or "", text)
    for vendor in ("bif:", "sql:", "DEFINE ", "OPTION (", "openlinksw"):
        assert vendor not in code, vendor
    # Virtuoso 7.2 silently drops rows when a transitive path is joined with other patterns.
    assert not re.search(r"[\w>)]\s*[*+](?=\s*(intero:|\?|<))", code), "no transitive paths"


@pytest.mark.parametrize("path", QUERY_FILES, ids=lambda p: p.name)
def test_query_returns_rows_on_oxigraph(store: ox.Store, path: Path) -> None:
    assert _select(store, path)


def test_muddy_zones(store: ox.Store) -> None:
    rows = _select(store, QUERY_DIR / "muddy_zones.rq")
    found = {(r["zone"], r["source"]) for r in rows}
    # the muddy area (site data), the west pathway (a current fact); not the laydown yard (its
    # mud fact ended and a current negation says "no more mud there")
    assert found == {(str(SITE.muddyArea), "site data"), (str(SITE.westPathway), "rationale")}


def test_speed_limit_on_the_ramp(store: ox.Store) -> None:
    (row,) = _select(store, QUERY_DIR / "zone_speed_limit.rq")
    assert row["zone"] == str(SITE.ramp)
    assert float(row["speedLimit"]) == 0.3
    assert set(row["because"].split(", ")) == {"zone speed limit", "ramp", "gravel"}


def test_task_dependencies(store: ox.Store) -> None:
    rows = _select(store, QUERY_DIR / "task_dependencies.rq")
    edges = {(r["task"], r["waitsFor"], r["how"]) for r in rows}
    assert edges == {
        (str(SITE.clearEastPathway), str(SITE.deliverTiles), "depends on"),
        (str(SITE.approachWorkspace), str(SITE.clearEastPathway), "pathway cleared by"),
        (str(SITE.approachWorkspace), str(SITE.deliverTiles), "object available at"),
        (str(SITE.approachWorkspace), str(SITE.clearEastPathway), "rationale"),
        (str(SITE.handoverTiles), str(SITE.deliverTiles), "depends on"),
        (str(SITE.handoverTiles), str(SITE.approachWorkspace), "depends on"),
        (str(SITE.transportTiles), str(SITE.handoverTiles), "task completed"),
    }


def test_robots_query(store: ox.Store) -> None:
    rows = {r["robotId"]: r for r in _select(store, QUERY_DIR / "robots.rq")}
    assert set(rows) == {"amr1", "amr2", "panda1"}
    assert float(rows["amr1"]["maxSpeed"]) == 1.0
    assert rows["amr2"]["kind"] == "differential-drive robot"
    assert float(rows["panda1"]["reach"]) == 0.855


def test_obstacle_margins_query(store: ox.Store) -> None:
    rows = _select(store, QUERY_DIR / "obstacle_margins.rq")
    assert rows[0]["obstacle"] == str(SITE.towerCraneBase)
    assert float(rows[0]["safetyMargin"]) == 2.0
    assert (rows[0]["centerRow"], rows[0]["centerCol"]) == ("44", "66")
    fence_parts = [r for r in rows if r["obstacle"] == str(SITE.perimeterFence)]
    assert len(fence_parts) == 6


def test_materials_query(store: ox.Store) -> None:
    rows = {r["label"]: r for r in _select(store, QUERY_DIR / "materials.rq")}
    assert float(rows["pallet of floor tiles"]["mass"]) == 180.0
    assert rows["pallet of floor tiles"]["zone"] == str(SITE.dropZone)
    assert len(rows["pallet of floor tiles"]["tasks"].split(" | ")) == 3
    assert rows["glass panel"]["zone"] == str(SITE.laydownYard)


def test_interventions_query(store: ox.Store) -> None:
    rows = _select(store, QUERY_DIR / "interventions.rq")
    assert [r["recordId"] for r in rows] == [f"rr-2026-03-03-00{i}" for i in range(1, 5)]
    assert rows[0]["author"].startswith("Maria Keller")
    assert "mud" in rows[0]["rationaleText"]
    assert sum(int(r["facts"]) for r in rows) == 9


def test_current_conditions_query(store: ox.Store) -> None:
    rows = _select(store, QUERY_DIR / "current_conditions.rq")
    found = {(r["zoneLabel"], r["condition"], r["source"]) for r in rows}
    assert ("east pathway", str(INTERO.LocalisationLoss), "rationale") in found
    assert ("west pathway", str(INTERO.Mud), "rationale") in found
    assert not any(zone == "laydown yard" and cond == str(INTERO.Mud) for zone, cond, _ in found)
    excavation = next(r for r in rows if r["condition"] == str(INTERO.Excavation))
    assert excavation["avoid"] == "true"


def test_queries_see_the_ontology_only_through_the_union(store: ox.Store) -> None:
    """The ontology is in its own named graph: without the union default graph, class tests fail."""
    text = (QUERY_DIR / "robots.rq").read_text(encoding="utf-8")
    assert list(store.query(text, use_default_graph_as_union=False)) == []
