"""Held out: a unit refitted on part of the data must predict the rest beyond noise.

Data: tests/compare/synthetic.py (numpy only, apart from the library) at thesis Table
3.2's z positions 160 / 288 / 480 mm, encoder delays hidden (250 us motor encoder, 400 us
linear encoder).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from slides.compare import dataset as dset
from slides.compare import residuals as rsd
from slides.compare.diagnose import EffectUnit, FitContext, FittedModel, fit_unit
from slides.compare.diagnose import held_out as ho
from slides.compare.model_spec import ModelSpec
from slides.effects import registry


@pytest.fixture(scope="module")
def delay_data(machine, dataset):
    _, ms = dataset("delay", kinds=("speed", "slide"))
    return dset.build_dataset(ms, machine).thinned(100)


def _model(machine, data):
    spec = ModelSpec.from_machine(machine)
    ev = rsd.Objective(spec, (), data, dset.Options()).evaluate(())
    return FittedModel(spec, (), np.zeros(0), ev), FitContext(machine, data, dset.Options())


def test_three_positions_hold_out_the_middle_one(delay_data):
    fitted, kept, by = ho.split(delay_data, "z")
    z_fit = sorted({s[2] for s in fitted.settings})
    z_out = sorted({s[2] for s in kept.settings})
    assert z_fit == pytest.approx([0.160, 0.480]) and z_out == pytest.approx([0.288])
    assert by.startswith("positions ")
    assert len(fitted.frfs) + len(kept.frfs) == len(delay_data.frfs)


def test_one_position_holds_out_every_other_point(delay_data):
    one = delay_data.select(lambda p: abs(p[1] - 0.160) < 1e-9)
    fitted, kept, by = ho.split(one, "z")
    assert by == "every other frequency point"
    for a, b, whole in zip(fitted.frfs, kept.frfs, one.frfs, strict=True):
        assert not set(a.index) & set(b.index)
        assert sorted([*a.index, *b.index]) == sorted(whole.index)


def test_the_right_unit_predicts_the_held_out_position(machine, delay_data):
    model, context = _model(machine, delay_data)
    trial = fit_unit(EffectUnit(registry.get("sensors", "sensors.delay.v1"), "z"), model, context)
    check = ho.check(trial, model, delay_data, dset.Options())
    assert check is not None and check.passes, check
    assert check.margin == pytest.approx(2 * math.sqrt(2 * check.n))
    assert check.error_after < check.error_before and check.chi2_before - check.chi2_after > 0
    assert check.why == ""


def test_a_unit_that_does_not_explain_the_data_fails_held_out(machine, delay_data):
    # viscous friction cannot make a dead time: whatever it trims on the fitted
    # positions, it does not predict the held-out one beyond the noise
    model, context = _model(machine, delay_data)
    unit = EffectUnit(registry.get("friction", "friction.viscous.v1"), "z")
    trial = fit_unit(unit, model, context)
    check = ho.check(trial, model, delay_data, dset.Options())
    assert check is not None and not check.passes
    assert "held-out data" in check.why and "positions" in check.why
