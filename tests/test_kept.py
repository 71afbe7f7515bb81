"""Every module-level store is registered in :mod:`slides.kept`, bounded, seen by
``report()`` and forgotten by ``clear_all()``; the docs' table of them is generated."""

from __future__ import annotations

import ast
import dataclasses
import importlib
import os
import re
from pathlib import Path

import numpy as np
import pytest

from slides import kept

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "slides"
STATE_DOC = ROOT / "docs" / "architecture" / "state.md"
#: the markers around the generated table in the docs page
BEGIN, END = "<!-- kept-table begin -->", "<!-- kept-table end -->"
_MAKERS = ("store", "memo", "register")


def _module(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


@pytest.fixture(scope="module")
def sources() -> list[tuple[Path, ast.Module]]:
    """Every module of the package, parsed once for this file's tests."""
    return [
        (p, ast.parse(p.read_text(encoding="utf-8")))
        for p in sorted(SRC.rglob("*.py"))
        if "__pycache__" not in p.parts
    ]


def _dotted(node) -> str:
    """``functools.lru_cache`` for the expression ``functools.lru_cache(...)``."""
    if isinstance(node, ast.Call):
        node = node.func
    try:
        return ast.unparse(node)
    except Exception:  # pragma: no cover - every node unparses
        return ""


def _registered_in_source(sources) -> dict[str, str]:
    """{store name: owning module} of every ``kept.store/memo/register`` call in src."""
    out = {}
    for p, tree in sources:
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            f = _dotted(node.func)
            if f.split(".")[-1] not in _MAKERS or not f.startswith("kept."):
                continue
            name = next((k.value for k in node.keywords if k.arg == "name"), None)
            if isinstance(name, ast.Constant):
                out[name.value] = _module(p)
    return out


def _import_owners(sources) -> dict[str, str]:
    """Import every module that makes a store (a store reports once imported)."""
    found = _registered_in_source(sources)
    for module in sorted(set(found.values())):
        importlib.import_module(module)
    return found


def test_no_module_level_cache_escapes_the_registry(sources):
    """No bare ``functools.cache``/``lru_cache``, no module-level ``Kept(...)`` and no
    ``atexit`` outside :mod:`slides.kept`: every store is made through it."""
    bad = []
    for p, tree in sources:
        rel = p.relative_to(SRC.parent).as_posix()
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                for d in node.decorator_list:
                    name = _dotted(d)
                    if name in ("functools.cache", "functools.lru_cache", "cache", "lru_cache"):
                        bad.append(f"{rel}:{d.lineno}: @{name} on {node.name}")
            if isinstance(node, ast.Call) and _dotted(node.func) == "atexit.register":
                if rel != "slides/kept.py":
                    bad.append(f"{rel}:{node.lineno}: atexit.register (use kept.register(write=))")
        for node in tree.body:  # module level only: a Kept made inside a call is the caller's
            for call in ast.walk(node):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                    break
                if isinstance(call, ast.Call) and _dotted(call.func) in ("Kept", "kept.Kept"):
                    bad.append(f"{rel}:{call.lineno}: module-level Kept(...) (use kept.store)")
    assert not bad, "register these in slides.kept:\n" + "\n".join(bad)


def test_every_store_in_the_source_is_registered_under_its_owner(sources):
    found = _import_owners(sources)
    rows = {r.name: r for r in kept.report()}
    assert found, "no store found in the source"
    for name, owner in found.items():
        assert name in rows, f"{name} is made in {owner} but not registered"
        assert rows[name].owner == owner
        assert rows[name].invalidated_by.strip()
        if rows[name].kind == "cache":
            assert rows[name].limit is not None and rows[name].limit >= 1


def _fill_every_store():
    """Evaluate the baseline design (and touch the few stores an evaluation does not)."""
    from slides import fingerprint, pipeline
    from slides.compare import optimiser
    from slides.io.readers.designs import load_machine
    from slides.model import quantities, units
    from slides.stages import closed_loop as cl

    machine = load_machine(ROOT / "configs" / "hembrug100.yaml")
    result = pipeline.evaluate(machine)
    blocks = pipeline.axis_model(machine, "z").blocks
    cl.plant_columns(blocks.plant, 1j * cl.default_omega(blocks))
    units.is_rotational("mm/min")  # not a declared unit: asks pint
    units.to_si("3 furlong", "m")
    quantities.unit_factor("mm", "m")
    fingerprint.model_fingerprint()
    optimiser._unit_halton(2, 8)
    from slides.compare.diagnose import parallel

    parallel._JOBS[-1] = []  # what a forked worker reads while a map runs (emptied after)
    return result


def test_clear_all_empties_every_registered_store(sources, tmp_path, monkeypatch):
    monkeypatch.setenv("SLIDES_CACHE_DIR", str(tmp_path))
    kept.clear_all()  # the parse file is read again, from this folder
    _import_owners(sources)
    _fill_every_store()
    held = {r.name: r for r in kept.report() if r.kind == "cache"}
    empty = [n for n, r in held.items() if r.entries == 0]
    assert not empty, f"the baseline left these empty (fill them in the test): {empty}"
    for r in held.values():  # and each within its limit
        assert (r.entries if r.unit == "entries" else r.bytes) <= r.limit, r
    assert held["closed_loop.contours"].bytes > 0
    kept.clear_all(code=False)  # the tests' fixture: keeps what the code alone makes
    after = {r.name: r for r in kept.report() if r.kind == "cache"}
    code = {n for n, r in after.items() if r.code}
    assert code == {"units.pint_registry", "units.rotational_dimensions", "fingerprint.model"}
    assert all(after[n].entries == 1 for n in code)
    assert all(r.entries == 0 and r.bytes == 0 for n, r in after.items() if n not in code)
    kept.clear_all()
    after = [r for r in kept.report() if r.kind == "cache"]
    assert after and all(r.entries == 0 and r.bytes == 0 for r in after), after
    assert Path(held["units.parse_file"].disk).is_file()  # written before it was forgotten


def test_a_cold_evaluation_is_the_warm_one_bit_for_bit():
    from slides import pipeline
    from slides.io.readers.designs import load_machine

    machine = load_machine(ROOT / "configs" / "hembrug100.yaml")
    warm_first = pipeline.evaluate(machine)
    warm = pipeline.evaluate(machine)
    kept.clear_all()
    cold = pipeline.evaluate(machine)
    for a, b in ((warm_first, warm), (warm, cold)):
        for axis in ("z", "x"):
            ra, rb = a.axes[axis], b.axes[axis]
            ca, cb = ra.closed_loop, rb.closed_loop
            assert (ca.gains, ca.cutoff_hz, ca.peak_db) == (cb.gains, cb.cutoff_hz, cb.peak_db)
            assert np.array_equal(ca.position_frf, cb.position_frf)
            assert np.array_equal(ca.speed_open, cb.speed_open)


def test_limits_are_respected():
    calls = []

    @kept.memo(name="test.square", owner=__name__, limit=3, invalidated_by="nothing")
    def square(x):
        calls.append(x)
        return np.full(4, np.sum(x) ** 2)

    try:
        for x in range(10):
            square(x)
        assert len(square.store) == 3
        assert kept.report().get("test.square").entries == 3
        assert kept.report().get("test.square").bytes == 3 * 32
        square(9)  # kept: not computed again
        square(0)  # the least recently used went first
        assert calls == [*range(10), 0]
        assert square([1, 2]) is not None  # unhashable arguments: computed, not kept
        assert len(square.store) == 3
    finally:
        kept.unregister("test.square")
    s = kept.store(name="test.bytes", owner=__name__, limit=3 * 800, invalidated_by="nothing")
    try:
        for i in range(10):
            s.put(i, {"a": np.zeros(100)})  # 800 bytes each
        row = kept.report().get("test.bytes")
        assert row.bytes == s.nbytes == s.size <= row.limit == 3 * 800
        assert row.entries == 3
    finally:
        kept.unregister("test.bytes")


def test_a_store_must_be_bounded_named_once_and_known():
    with pytest.raises(ValueError, match="needs a limit"):
        kept.register({}, name="test.unbounded", owner=__name__, limit=None, invalidated_by="x")
    with pytest.raises(ValueError, match="unknown kind"):
        kept.register({}, name="test.kind", owner=__name__, limit=1, invalidated_by="x", kind="?")
    with pytest.raises(ValueError, match="is taken by slides.model.units"):
        kept.register({}, name="units.parsed_text", owner=__name__, limit=1, invalidated_by="x")


def test_a_registry_of_code_is_listed_not_forgotten():
    code = {"a": 1}
    kept.register(
        code,
        name="test.registry",
        owner=__name__,
        limit=None,
        invalidated_by="code",
        kind="registry",
    )
    try:
        kept.clear_all()
        assert code == {"a": 1}
        row = kept.report().get("test.registry")
        assert (row.kind, row.entries, row.limit_text) == ("registry", 1, "none (code)")
        assert "test.registry" not in kept.markdown_table()
        assert "test.registry" in kept.markdown_table(("registry",))
    finally:
        kept.unregister("test.registry")


def test_the_parse_file_is_written_before_it_is_forgotten(tmp_path, monkeypatch):
    from slides.model import units

    monkeypatch.setenv("SLIDES_CACHE_DIR", str(tmp_path))
    kept.clear_all()
    assert units.to_si("7 inch", "m") == pytest.approx(7 * 0.0254)
    assert kept.report().get("units.parse_file").entries >= 1
    kept.clear_all()  # written, then forgotten
    (path,) = tmp_path.glob("quantities-pint*.json")
    assert "m|0|7 inch" in path.read_text()
    assert kept.report().get("units.parse_file").entries == 0
    units.to_si("7 inch", "m")  # read from the file again
    assert kept.report().get("units.parse_file").entries >= 1
    kept.clear_all(disk=True)
    assert not path.exists()


def test_the_report_prints_and_its_rows_are_frozen(sources):
    _import_owners(sources)
    rows = kept.report()
    text = str(rows)
    assert all(r.name in text and r.owner in text for r in rows)
    assert kept.format_report(rows) == text
    with pytest.raises(dataclasses.FrozenInstanceError):
        rows[0].entries = 5
    with pytest.raises(KeyError, match="known:"):
        rows.get("no.such.store")


def _doc_table() -> str:
    text = STATE_DOC.read_text(encoding="utf-8")
    m = re.search(re.escape(BEGIN) + r"\n(.*?)" + re.escape(END), text, re.S)
    assert m, f"{STATE_DOC} has no {BEGIN} ... {END} block"
    return m.group(1)


def test_the_docs_table_is_the_registry(sources):
    """``docs/architecture/state.md`` lists the stores as :func:`slides.kept.markdown_table`
    writes them; ``SLIDES_UPDATE_DOCS=1`` rewrites the block."""
    _import_owners(sources)
    want = kept.markdown_table()
    if os.environ.get("SLIDES_UPDATE_DOCS") == "1":
        text = STATE_DOC.read_text(encoding="utf-8")
        start, end = text.index(BEGIN) + len(BEGIN) + 1, text.index(END)
        STATE_DOC.write_text(text[:start] + want + text[end:], encoding="utf-8")
    assert _doc_table() == want, (
        "regenerate: SLIDES_UPDATE_DOCS=1 python -m pytest tests/test_kept.py -k docs_table"
    )
