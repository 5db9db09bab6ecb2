"""The import direction ontology <- kg <- {nlp, planner, replay} <- sim <- service holds, and no
module imports itself back through others (no import cycle, inside packages either)."""

from __future__ import annotations

import ast
import graphlib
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
# kg/_bounded.py (the query child process), kg/_results.py (answer writers) and
# kg/_endpoint_stream.py (streaming readers) work on pyoxigraph terms for Oxigraph's store.
BACKEND_LIBS = {
    "pyoxigraph": {
        "kg/_oxigraph.py",
        "kg/_bounded.py",
        "kg/_results.py",
        "kg/_endpoint_stream.py",
    },
    "httpx": {"kg/_sparql_endpoint.py"},
}


def _type_checking_only(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(path: Path) -> list[tuple[str, int, list[str]]]:
    """``(module, line, names)`` of every import in ``path`` outside ``if TYPE_CHECKING:``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: list[tuple[str, int, list[str]]] = []
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _type_checking_only(node):
            skip |= {id(n) for child in node.body for n in ast.walk(child)}
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            found.extend((alias.name, node.lineno, []) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.module, node.lineno, [a.name for a in node.names]))
    return found


def _module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def import_graph(root: Path, packages: tuple[str, ...]) -> dict[str, set[str]]:
    """Module -> project modules it imports (``from pkg import sub`` counts as ``pkg.sub``)."""
    files = {
        _module_name(root, p): p for pkg in packages for p in sorted((root / pkg).rglob("*.py"))
    }
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        for target, _line, names in _imports(path):
            if target.split(".")[0] not in packages:
                continue
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in files]
            for dep in subs or [target]:
                if dep in files and dep != mod:
                    graph[mod].add(dep)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph``, or ``None``."""
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as exc:
        return list(exc.args[1])
    return None


def reverse_arrows(root: Path, packages: tuple[str, ...]) -> list[str]:
    out = []
    for pkg in packages:
        for path in sorted((root / pkg).rglob("*.py")):
            for module, line, _names in _imports(path):
                top = module.split(".")[0]
                if top in packages and top not in ALLOWED.get(pkg, {pkg}):
                    out.append(f"{path.relative_to(root)}:{line} imports {module}: {pkg} -> {top}")
    return out


def _sources() -> list[Path]:
    return [p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))]


def test_imports_flow_one_way() -> None:
    assert reverse_arrows(ROOT, PACKAGES) == []


def test_no_import_cycle_anywhere() -> None:
    assert find_cycle(import_graph(ROOT, PACKAGES)) is None


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_backend_libraries_stay_in_their_module(path: Path) -> None:
    rel = str(path.relative_to(ROOT))
    for module, line, _names in _imports(path):
        top = module.split(".")[0]
        if top in BACKEND_LIBS:
            assert rel in BACKEND_LIBS[top], f"{rel}:{line} imports {module}"


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        f = tmp_path / name
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text, encoding="utf-8")
    return tmp_path


def test_a_reverse_arrow_is_caught(tmp_path: Path) -> None:
    root = _tree(
        tmp_path,
        {
            "kg/__init__.py": "",
            "kg/bad.py": "from service.cli import main\n",
            "service/__init__.py": "",
            "service/cli.py": "def main(): ...\n",
        },
    )
    found = reverse_arrows(root, ("kg", "service"))
    assert found == ["kg/bad.py:1 imports service.cli: kg -> service"]


def test_a_cycle_inside_a_package_is_caught(tmp_path: Path) -> None:
    root = _tree(
        tmp_path,
        {
            "planner/__init__.py": "",
            "planner/a.py": "from planner.b import f\n",
            "planner/b.py": "def f():\n    from planner import c\n",
            "planner/c.py": "from planner.a import g\n",
            "planner/d.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
            "    from planner.a import g\n",
        },
    )
    cycle = find_cycle(import_graph(root, ("planner",)))
    assert cycle is not None and set(cycle) == {"planner.a", "planner.b", "planner.c"}
    # a TYPE_CHECKING import is not a cycle
    assert "planner.a" not in import_graph(root, ("planner",))["planner.d"]
