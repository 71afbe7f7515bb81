"""``slides calibrate --set``: a diagnosis's support arrangement written into the design.

The data are those of tests/compare/diagnose/test_units_supports.py: the library's model FRFs
of the z screw held at both ends (far bearing 0.8e9 N/m), 1 % noise. The calibration
holds ``axial_stiffness.z.supports=fixed-fixed`` (what the diagnosis names) and fits the
nut's position, its travel and the far bearing: the calibrated design says
``axes.z.screw.supports: fixed-fixed`` itself (not only inside the effect's parameters),
so the constraints' critical-speed and buckling factors (THK, physics/catalogue.py)
follow it. Tolerances of the fitted values: the fit's 4 sigma plus 1e-3 of the truth
(the model is the library's own).
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from slides.cli import app
from slides.compare.calibrate import calibrate, held_settings
from slides.errors import ValidationError
from slides.io.readers.designs import load_machine
from slides.io.readers.manifest import load_measurements
from slides.physics import catalogue as cat
from slides.pipeline import evaluate

HERE = Path(__file__).resolve().parent
FIT = (
    "axial_stiffness.z.nut_position,axial_stiffness.z.nut_rate,axial_stiffness.z.far_end_stiffness"
)
SET = "axial_stiffness.z.supports=fixed-fixed"


def _supports_module():
    spec = importlib.util.spec_from_file_location(
        "diagnose_test_units_supports", HERE / "diagnose" / "test_units_supports.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def fixed_fixed(tmp_path_factory):
    ts = _supports_module()
    folder = tmp_path_factory.mktemp("cal_fixed_fixed")
    machine = load_machine(ts.DESIGN)
    return ts, machine, ts.write_library_data(folder, ts.fixed_fixed_truth(machine))


def test_a_supports_setting_goes_into_the_design(fixed_fixed):
    _, machine, _ = fixed_fixed
    m2, held, changes = held_settings(machine, SET)
    assert changes == (("axes.z.screw.supports", "fixed-fixed"),)
    assert m2.axis("z").screw.supports == "fixed-fixed" and held == {}
    # a setting without a design field of its own is held in the effect's parameters
    _, held, changes = held_settings(machine, "axial_stiffness.x.fixed_end=far_end")
    assert held == {("axial_stiffness", "x"): {"fixed_end": "far_end"}} and changes == ()
    for bad in (
        "axial_stiffness.z.supports",
        "axial_stiffness.z.colour=red",
        "axes.z.screw.leed=1",
    ):
        with pytest.raises(ValidationError):
            held_settings(machine, bad)


def test_calibrated_fixed_fixed_design(fixed_fixed, tmp_path):
    ts, machine, manifest = fixed_fixed
    cal = calibrate(machine, load_measurements(manifest), FIT, settings=SET)
    got = {q["field"]: q for q in cal.parameters()}
    for name, value in ts.TRUTH.items():
        q = got[name]
        assert q["value"] == pytest.approx(value, abs=4 * q["sigma"] + 1e-3 * abs(value)), q
    assert cal.after.value < 0.1 * cal.before.value
    assert cal.to_dict()["design_changes"] == {"axes.z.screw.supports": "fixed-fixed"}

    out = tmp_path / "calibrated.yaml"
    result = CliRunner().invoke(
        app,
        [
            "calibrate",
            str(ts.DESIGN),
            str(manifest),
            "--fit",
            FIT,
            "--set",
            SET,
            "--out",
            str(out),
            "--json",
            "--no-progress",
        ],
    )
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["design_changes"] == {"axes.z.screw.supports": "fixed-fixed"}
    written = load_machine(out)
    z = written.axis("z")
    assert z.screw.supports == "fixed-fixed"
    assert "supports" not in json.dumps(written.effects.axial_stiffness.params)
    assert written.axis("x").screw.supports == "fixed-supported"  # x untouched
    # the constraints follow the design's supports: THK's critical-speed factor of a
    # screw held at both ends (lambda 4.730, squared) instead of fixed-supported's
    r = evaluate(written)
    check = next(c for c in r.axes["z"].constraints.checks if c.name == "critical_speed")
    base = next(
        c for c in evaluate(machine).axes["z"].constraints.checks if c.name == "critical_speed"
    )
    ratio = cat.critical_speed_factor("fixed-fixed") / cat.critical_speed_factor("fixed-supported")
    assert check.capacity / base.capacity == pytest.approx(ratio, rel=1e-12)
