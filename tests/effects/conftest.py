"""Fixtures for the effects tests: the baseline axes and designs written as YAML."""

from __future__ import annotations

import textwrap

import pytest

from slides.effects.base import AxisContext
from slides.io.readers.designs import load_machine
from slides.plant.mechanics import axis_mechanics
from slides.plant.spec import DriveSpec
from slides.plant.structural import Plant


@pytest.fixture(scope="session")
def axes(baseline):
    """{name: (axis, mechanics, two-mass plant)} of the Hembrug baseline (Table 2.3)."""
    out = {}
    for name in ("z", "x"):
        ax = baseline.axis(name)
        mech = axis_mechanics(ax)
        out[name] = (ax, mech, Plant(DriveSpec.from_mechanics(mech, name)))
    return out


def hooked(axes, name, *steps, mech=None, design=True, machine=None, spec=None):
    """The plant of axis ``name`` after the structure hooks ``steps`` = ``(module, params)``.

    The hooks run on the two-mass spec of ``mech`` (default: the baseline mechanics) or
    on ``spec``, with the axis design in their context unless ``design`` is False; with
    ``machine`` the context also holds the other axis's mechanics.
    """
    ax, mech0, _ = axes[name]
    mech = mech0 if mech is None else mech
    mechanics = {name: mech}
    if machine is not None:
        other = "x" if name == "z" else "z"
        mechanics[other] = axis_mechanics(machine.axis(other))
    ctx = AxisContext(name, ax if design else None, machine, mechanics)
    spec = DriveSpec.from_mechanics(mech, name) if spec is None else spec
    for module, params in steps:
        spec = module.structure(ctx, spec, params)
    return Plant(spec)


@pytest.fixture
def design_yaml(tmp_path, configs):
    """Write a design that extends the baseline with ``body`` (YAML text) and load it."""

    def load(body: str):
        path = tmp_path / "design.yaml"
        base = (configs / "hembrug100.yaml").resolve()
        path.write_text(f"extends: {base}\n" + textwrap.dedent(body))
        return load_machine(path)

    return load
