"""A scan a round need not redo: on peak tables, a unit on an axis the model did not change.

Data: thesis Appendix A's peak tables (configs/measurements/hembrug100). The model changes
on z (a torsional coupling of 20 kN m/rad switched on there, near Table 3.3's fit); a unit
on x scanned on the design and rescanned from those points on the new model must be the
scan a fresh round would make (its chi^2 shifts by the z part alone), and a unit on z
must not be reused.
"""

from __future__ import annotations

import numpy as np
import pytest

from slides.compare import dataset as dset
from slides.compare import residuals as rsd
from slides.compare.diagnose import EffectUnit, FitContext, FittedModel, run
from slides.compare.diagnose import fit as fit_mod
from slides.compare.model_spec import ModelSpec
from slides.effects import registry
from slides.io import comparisons as cmp


@pytest.fixture(scope="module")
def peaks(configs):
    machine, ms = cmp.load(
        configs / "hembrug100.yaml", configs / "measurements" / "hembrug100" / "manifest.yaml"
    )
    data = dset.build_dataset(ms, machine)
    assert not data.frfs and data.peaks
    return machine, data


def _model(spec, data):
    ev = rsd.Objective(spec, (), data, dset.Options()).evaluate(())
    return FittedModel(spec, (), np.zeros(0), ev)


def test_a_rescan_on_an_untouched_axis_is_the_scan(peaks):
    machine, data = peaks
    design = ModelSpec.from_machine(machine)
    torsion = registry.get("torsion", "torsion.coupled_screw.v1")
    changed = design.switched_on(torsion, "z", data.axes, settings={"coupling_stiffness": 2e4})
    before, after = _model(design, data), _model(changed, data)
    assert after.evaluation.chi2 != before.evaluation.chi2  # the model did change (on z)
    unit = EffectUnit(registry.get("tool_structure", "tool_structure.tool_mode.v1"), "x")
    context = FitContext(machine, data, dset.Options())
    first = fit_mod.scan_unit(unit, before, context)
    fresh = fit_mod.scan_unit(unit, after, context)
    again = fit_mod.rescan_unit(unit, after, context, first.scan_points)
    np.testing.assert_array_equal(again.fit.values, fresh.fit.values)
    assert again.fit.evaluation.chi2 == pytest.approx(fresh.fit.evaluation.chi2, rel=1e-12)
    assert again.bic == pytest.approx(fresh.bic, rel=1e-12)


def test_only_scans_of_untouched_axes_and_local_effects_are_reused(peaks):
    machine, data = peaks
    model = _model(ModelSpec.from_machine(machine), data)
    context = FitContext(machine, data, dset.Options())
    units = [
        EffectUnit(registry.get("tool_structure", "tool_structure.tool_mode.v1"), "x"),
        EffectUnit(registry.get("tool_structure", "tool_structure.tool_mode.v1"), "z"),
        EffectUnit(registry.get("cross_coupling", "cross_coupling.other_axis.v1"), "x"),
    ]
    scans = [fit_mod.scan_unit(u, model, context) for u in units]
    accepted = scans[1]  # a unit on z switched on
    reuse = run._untouched_scans(data, scans, accepted)
    assert list(reuse) == [units[0].label]  # not z, not the effect that reads the other axis
