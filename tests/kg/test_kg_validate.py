"""SHACL validation (kg.validate) and kg.ensure_ontology."""

from __future__ import annotations

from pathlib import Path

import pytest

from kg import IRI, Literal, OxigraphStore, Quad, RdfParseError, ensure_ontology
from kg.validate import failing, validate_data, validate_file, validate_files, validate_store
from ontology.loader import ONTOLOGY_PATH
from ontology.namespaces import GRAPH_ONTOLOGY, INTERO, OWL, RDFS

PREFIXES = """@prefix intero: <https://w3id.org/intero/ns#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix e: <http://example.org/> .
"""
UNLABELLED_ZONE = PREFIXES + "e:z a intero:Zone .\n"
EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "site"


def test_violations_name_focus_node_path_message_and_source() -> None:
    found = validate_data(UNLABELLED_ZONE, "turtle", source="zone.ttl")
    bad = failing(found)
    assert bad, "a zone without label and region must not conform"
    label = [v for v in bad if v.path == RDFS.label]
    assert len(label) == 1
    v = label[0]
    assert v.focus_node == "http://example.org/z"
    assert v.source == "zone.ttl"
    assert v.severity == "Violation"
    assert v.message
    assert v.shape is not None
    assert any(v.path == INTERO.hasRegion for v in bad)


def test_value_out_of_range_is_reported_with_the_value() -> None:
    robot = PREFIXES + (
        "e:r a intero:DifferentialDriveRobot ;\n"
        '  intero:maxSpeed "-1.0"^^<http://www.w3.org/2001/XMLSchema#double> .\n'
    )
    speed = [v for v in validate_data(robot, "turtle") if v.path == INTERO.maxSpeed]
    assert speed and all(v.value == "-1.0" for v in speed if v.value is not None)


def test_parse_error_has_file_line_column(tmp_path: Path) -> None:
    path = tmp_path / "broken.ttl"
    path.write_text(PREFIXES + 'e:z rdfs:label "unterminated .\n', encoding="utf-8")
    with pytest.raises(RdfParseError) as err:
        validate_file(path)
    assert err.value.source == str(path)
    assert err.value.line == 4 and err.value.column is not None
    with pytest.raises(RdfParseError) as err:
        validate_data(b"<a> <b> .", "ntriples", source="inline")
    assert err.value.source == "inline" and err.value.line == 1


def test_files_validated_together(tmp_path: Path) -> None:
    site = sorted(EXAMPLES.glob("*.ttl"))
    assert site, f"no example site in {EXAMPLES}"
    assert failing(validate_files(site)) == []
    # a bad file among good ones: its violations, and only those, name it
    zone = tmp_path / "zone.ttl"
    zone.write_text(UNLABELLED_ZONE, encoding="utf-8")
    found = failing(validate_files([*site, zone]))
    assert found and {v.source for v in found} == {str(zone)}


def test_validate_store_and_graph() -> None:
    store = OxigraphStore()
    store.load(UNLABELLED_ZONE, graph="http://example.org/g")
    store.load(PREFIXES + 'e:x rdfs:label "not a zone" .')
    assert failing(validate_store(store, "http://example.org/g"))
    assert failing(validate_store(store))
    store.clear(graph="http://example.org/g")
    assert failing(validate_store(store)) == []


def test_ensure_ontology_loads_once_and_reloads_when_changed() -> None:
    store = OxigraphStore()
    added = ensure_ontology(store)
    assert added > 100
    graph = IRI(GRAPH_ONTOLOGY)
    assert store.graphs() == [GRAPH_ONTOLOGY]
    total = store.count(graph=GRAPH_ONTOLOGY)
    assert total == added + 1  # plus the version stamp
    assert store.ask("ASK { GRAPH ?g { $c a ?t } }", {"c": IRI(INTERO.Zone)})
    assert ensure_ontology(store) == 0
    assert store.count(graph=GRAPH_ONTOLOGY) == total
    # a different stamp (the file changed since) makes it replace the graph, not add to it
    [stamp] = store.select(
        "SELECT ?v WHERE { GRAPH $g { $g $p ?v } }", {"g": graph, "p": IRI(OWL.versionInfo)}
    ).column("v")
    assert isinstance(stamp, Literal) and stamp.value.startswith("sha256:")
    store.remove([Quad(graph, IRI(OWL.versionInfo), stamp, graph)])
    store.insert([Quad(graph, IRI(OWL.versionInfo), Literal("sha256:old"), graph)])
    store.insert([Quad(IRI("http://example.org/stale"), IRI(RDFS.label), Literal("x"), graph)])
    assert ensure_ontology(store) == added
    assert store.count(graph=GRAPH_ONTOLOGY) == total
    assert not store.ask("ASK { <http://example.org/stale> ?p ?o }")
    assert ONTOLOGY_PATH.exists()


def test_data_exported_from_oxigraph_still_conforms(tmp_path: Path) -> None:
    # Oxigraph stores xsd:dateTimeStamp as xsd:dateTime: the shapes must accept what it exports.
    store = OxigraphStore()
    for path in sorted(EXAMPLES.glob("*.ttl")):
        store.load(path)
    exported = store.export(format="turtle")
    assert b"dateTimeStamp" not in exported  # the normalisation this test is about
    assert failing(validate_data(exported, "turtle", source="export.ttl")) == []


def test_time_without_zone_is_still_a_violation() -> None:
    data = (
        "@prefix time: <http://www.w3.org/2006/time#> .\n"
        "@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .\n"
        "<http://example.org/i> a time:Instant ;\n"
        '  time:inXSDDateTimeStamp "2026-01-01T08:00:00"^^xsd:dateTime .\n'
    )
    bad = failing(validate_data(data, "turtle", source="t.ttl"))
    assert [v.focus_node for v in bad] == ["http://example.org/i"]
