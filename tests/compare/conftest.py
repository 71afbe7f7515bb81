"""Fixtures for the compare tests: the synthetic generator, its data sets, the real data."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DESIGN = ROOT / "configs" / "hembrug100-measured.yaml"
HEMBRUG = ROOT / "configs" / "measurements" / "hembrug100" / "manifest.yaml"


def load_synthetic():
    """tests/compare/synthetic.py as a module (the tests folder is not a package)."""
    name = "compare_synthetic"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, HERE / "synthetic.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def syn():
    return load_synthetic()


@pytest.fixture(scope="session")
def design_path() -> Path:
    return DESIGN


@pytest.fixture(scope="session")
def machine():
    from slides.io.readers.designs import load_machine

    return load_machine(DESIGN)


@pytest.fixture(scope="session")
def hembrug():
    from slides.io.readers.manifest import load_measurements

    return load_measurements(HEMBRUG)


@pytest.fixture(scope="session")
def dataset(tmp_path_factory, syn):
    """``dataset(case, kinds=..., positions=...)`` -> (Dataset, MeasurementSet), cached."""
    from slides.io.readers.manifest import load_measurements

    cache: dict = {}

    def make(case: str, *, kinds=("speed", "slide", "tool"), positions=None, noise=0.01, seed=0):
        key = (case, tuple(kinds), positions, noise, seed)
        if key not in cache:
            folder = tmp_path_factory.mktemp(f"syn_{case}")
            hidden = syn.Hidden() if case == "none" else syn.case(case)
            ds = syn.write(
                folder,
                hidden,
                design=DESIGN,
                kinds=kinds,
                positions=positions or syn.Z_POSITIONS,
                noise=noise,
                seed=seed,
            )
            cache[key] = (ds, load_measurements(ds.manifest))
        return cache[key]

    return make


@pytest.fixture(scope="session")
def diagnosed(dataset, machine):
    """``diagnosed(case, **dataset kwargs)`` -> (Dataset, Diagnosis), cached per session."""
    from slides.compare.diagnose import diagnose

    cache: dict = {}

    def run(case: str, **kw):
        key = (case, tuple(sorted(kw.items())))
        if key not in cache:
            ds, ms = dataset(case, **kw)
            cache[key] = (ds, diagnose(machine, ms))
        return cache[key]

    return run
