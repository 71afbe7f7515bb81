"""Fixtures for the effects tests: the baseline axes and designs written as YAML."""

from __future__ import annotations

import textwrap

import pytest

from slides.io.yaml_io import load_machine
from slides.stages.mechanics import axis_mechanics
from slides.stages.plant import plant


@pytest.fixture(scope="session")
def axes(baseline):
    """{name: (axis, mechanics, two-mass plant)} of the Hembrug baseline (Table 2.3)."""
    out = {}
    for name in ("z", "x"):
        ax = baseline.axis(name)
        mech = axis_mechanics(ax)
        out[name] = (ax, mech, plant(mech))
    return out


@pytest.fixture
def design_yaml(tmp_path, configs):
    """Write a design that extends the baseline with ``body`` (YAML text) and load it."""

    def load(body: str):
        path = tmp_path / "design.yaml"
        base = (configs / "hembrug100.yaml").resolve()
        path.write_text(f"extends: {base}\n" + textwrap.dedent(body))
        return load_machine(path)

    return load
