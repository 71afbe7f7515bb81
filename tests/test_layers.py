"""physics/ and stages/ import nothing from IO, CLI, YAML or plotting (STYLE.md)."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "slides"
FORBIDDEN = ("slides.io", "slides.cli", "yaml", "typer", "matplotlib", "slides.sweep")


def imports(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module


@pytest.mark.parametrize("layer", ["physics", "stages"])
def test_layer_imports(layer):
    bad = []
    for p in sorted((SRC / layer).rglob("*.py")):
        for mod in imports(p):
            if any(mod == f or mod.startswith(f + ".") for f in FORBIDDEN):
                bad.append(f"{p.name}: {mod}")
    assert not bad, bad


def test_physics_imports_no_stages():
    for p in sorted((SRC / "physics").rglob("*.py")):
        assert not [m for m in imports(p) if m.startswith("slides.stages")], p
