"""The import direction ontology <- kg <- {nlp, planner, replay} <- sim <- service holds."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("ontology", "kg", "nlp", "planner", "replay", "sim", "service")
# What each package may import from the project.
ALLOWED: dict[str, set[str]] = {
    "ontology": {"ontology"},
    "kg": {"ontology", "kg"},
    "nlp": {"ontology", "kg", "nlp"},
    "planner": {"ontology", "kg", "planner"},
    "replay": {"ontology", "kg", "replay"},
    "sim": {"ontology", "kg", "nlp", "planner", "replay", "sim"},
    "service": set(PACKAGES),
}
# Only these modules may talk to a backend library directly.
BACKEND_LIBS = {"pyoxigraph": {"kg/_oxigraph.py"}, "httpx": {"kg/_sparql_endpoint.py"}}


def _imports(path: Path) -> list[tuple[str, int]]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: list[tuple[str, int]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.extend((alias.name, node.lineno) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.module, node.lineno))
    return found


def _sources() -> list[Path]:
    return [p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))]


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_flow_one_way(path: Path) -> None:
    package = path.relative_to(ROOT).parts[0]
    for module, line in _imports(path):
        top = module.split(".")[0]
        if top in PACKAGES:
            assert top in ALLOWED[package], f"{path}:{line} imports {module}: {package} -> {top}"


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_backend_libraries_stay_in_their_module(path: Path) -> None:
    rel = str(path.relative_to(ROOT))
    for module, line in _imports(path):
        top = module.split(".")[0]
        if top in BACKEND_LIBS:
            assert rel in BACKEND_LIBS[top], f"{rel}:{line} imports {module}"


def test_a_reverse_arrow_is_caught(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("from service.cli import main\n", encoding="utf-8")
    assert ("service.cli", 1) in _imports(bad)
    assert "service" not in ALLOWED["kg"]
