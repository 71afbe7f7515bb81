"""Issue 11 phase 2 item 3: long derivations live in one page per topic in
``src/slides/docs/`` (package data); the module docstrings stay short (what, units,
equation numbers) and point to their page."""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "slides"
DOCS = SRC / "docs"

#: module -> its docs page
PAGES = {
    "plant/structural.py": "structural-plant.md",
    "analyses/disturbance.py": "disturbance.md",
    "effects/hydrostatics.py": "hydrostatics.md",
    "effects/cross_coupling.py": "cross-coupling.md",
    "stages/closed_loop.py": "closed-loop.md",
    "stages/tuning/__init__.py": "tuning.md",
    "model/units.py": "units.md",
    "sweep/store.py": "case-store.md",
    "compare/diagnose/run.py": "diagnose.md",
}
#: the most lines a module docstring keeps once its derivation has a page
MAX_LINES = 10


@pytest.mark.parametrize(("module", "page"), sorted(PAGES.items()))
def test_module_docstring_is_short_and_points_to_its_page(module, page):
    doc = ast.get_docstring(ast.parse((SRC / module).read_text()))
    assert len(doc.splitlines()) <= MAX_LINES, f"{module}: move the derivation to {page}"
    assert f"slides/docs/{page}" in doc
    assert (DOCS / page).is_file()


def test_every_page_a_docstring_names_exists():
    named = set()
    for p in SRC.rglob("*.py"):
        named |= set(re.findall(r"slides/docs/([\w.-]+\.md)", p.read_text()))
    assert named, "no module names a docs page"
    missing = sorted(n for n in named if not (DOCS / n).is_file())
    assert not missing, missing


def test_pages_are_package_data_and_listed_in_the_readme():
    import tomllib  # Python 3.11+

    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "docs/*.md" in data["tool"]["setuptools"]["package-data"]["slides"]
    readme = (ROOT / "README.md").read_text()
    (para,) = [p for p in readme.split("\n\n") if p.startswith("**Documentation.**")]
    pages = sorted(p.name for p in DOCS.glob("*.md"))
    assert pages == sorted(set(PAGES.values()))
    for name in pages:
        assert f"src/slides/docs/{name}" in para, name
