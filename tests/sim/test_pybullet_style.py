"""Every pybullet call in the twin names its physics client (never the implicit global one)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.sim

TWIN = Path(__file__).resolve().parents[2] / "sim" / "pybullet"
# functions of the pybullet module that take no client (constants and the connection itself)
_NO_CLIENT = {"connect", "error"}


def _calls(path: Path) -> list[tuple[int, str, bool]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and isinstance(node.func.value, ast.Name)
            and node.func.value.id == "p"
        ):
            named = any(k.arg == "physicsClientId" for k in node.keywords)
            out.append((node.lineno, node.func.attr, named))
    return out


@pytest.mark.parametrize("path", sorted(TWIN.glob("*.py")), ids=lambda p: p.name)
def test_every_pybullet_call_passes_the_client(path: Path) -> None:
    calls = _calls(path)
    missing = [f"{path.name}:{line} p.{fn}" for line, fn, named in calls if not named]
    missing = [m for m in missing if m.rsplit("p.", 1)[1] not in _NO_CLIENT]
    assert not missing, missing


def test_the_check_sees_calls() -> None:
    assert any(fn == "stepSimulation" for _, fn, _ in _calls(TWIN / "backend.py"))
