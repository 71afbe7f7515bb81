"""Shared fixtures: the shipped configs and the thesis's reference tables."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from slides.data import thesis_table
from slides.io.readers.designs import load_machine

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


@pytest.fixture(scope="session", autouse=True)
def _parse_cache(tmp_path_factory):
    """Quantities parsed by pint are kept in a cache of the test session, not the user's
    (``SLIDES_CACHE_DIR``, issue 14); subprocesses inherit it."""
    if "SLIDES_CACHE_DIR" not in os.environ:
        os.environ["SLIDES_CACHE_DIR"] = str(tmp_path_factory.mktemp("slides-cache"))
    yield


@pytest.fixture(scope="session")
def configs() -> Path:
    return CONFIGS


@pytest.fixture(scope="session")
def baseline():
    return load_machine(CONFIGS / "hembrug100.yaml")


@pytest.fixture(scope="session")
def baseline_result(baseline):
    from slides.pipeline import evaluate

    return evaluate(baseline)


@pytest.fixture(scope="session")
def thesis_table_2_3():
    """Table 2.3 as {parameter symbol: {"x": value, "z": value}} in SI."""
    rows = thesis_table("table_2_3_plant_parameters")
    out = {}
    for r in rows:
        scale = 1e-3 if r["unit"] == "mm" else 1.0
        out[r["symbol"]] = {"x": float(r["x_axis"]) * scale, "z": float(r["z_axis"]) * scale}
    return out
