"""The diagnosis's candidates: nulls inside the ranges, sub-units, essentials, suspects.

"A fit with an effect on came out worse than without it; an effect's null must be inside
its range" (seen on the independent sets): every effect a diagnosis can fit
declares the parameter values at which it changes nothing, and those must reproduce the
model without the effect on real data (tolerance: the FRFs agree to 1e-3 relative, far
below 1 % measurement noise; what is left is a mode pushed beyond the data, e.g. a
rigid-screw torsional mode near 20 kHz).
"""

from __future__ import annotations

import numpy as np
import pytest

from slides.compare import dataset as dset
from slides.compare import model_spec as msp
from slides.compare import residuals as rsd
from slides.compare.diagnose import units as un
from slides.effects import registry
from slides.model.effects import SLOTS

FITTABLE = [
    (slot, name)
    for slot in SLOTS
    for name in un.newest(registry.known(slot)[slot])
    if un.stages(registry.get(slot, name))
]


@pytest.fixture(scope="module")
def data(dataset, machine):
    _, ms = dataset("none")
    return dset.build_dataset(ms, machine).thinned(120)


@pytest.mark.parametrize(("slot", "name"), FITTABLE)
def test_every_effect_has_its_null_inside_its_range(slot, name, data, machine):
    eff = registry.get(slot, name)
    if slot == "current_loop":
        pytest.skip("needs setpoint FRFs (the data have motor-torque FRFs only)")
    fields = [f for stage in un.stages(eff) for f in stage]
    nulls = eff.null_values(machine.axis("z"))
    assert nulls, f"{name} declares no null"
    spec = msp.ModelSpec.from_machine(machine)
    setup = un.unit_parameters(
        spec, (), np.zeros(0), eff, "z", machine, data, dset.Options(), fields
    )
    spec1, new = setup.model_spec, setup.parameters
    # every null lies inside the fitted range (the fit can reach "off")
    for p in new:
        if p.field in nulls:
            assert p.lower <= nulls[p.field] <= p.upper or nulls[p.field] == 0.0, p
    base = rsd.Objective(spec, (), data).evaluate(())
    start = [min(max(nulls.get(p.field, p.start), p.lower), p.upper) for p in new]
    at_null = rsd.Objective(spec1, new, data).evaluate(start)
    assert not at_null.failed, at_null.failed
    for m0, m1 in zip(base.frf_model, at_null.frf_model, strict=True):
        assert np.max(np.abs(m1 / m0 - 1)) < 1e-3, name


def test_only_the_newest_version_is_a_candidate():
    assert un.newest(["none", "a.b.v1", "a.b.v3", "a.b.v2", "c.d.v1"]) == ["a.b.v3", "c.d.v1"]


def test_a_delay_on_one_path_only_drops_the_other(dataset, machine):
    # a delay present on one sensor path only; the fit put the other
    # path's delay at "none", and the old rule threw the whole effect away. Now the
    # parameter at its null is dropped and the smaller unit scored.
    from slides.compare.diagnose import diagnose

    _, ms = dataset("delay_position", kinds=("speed", "slide"))
    d = diagnose(machine, ms, only=["sensors"])
    (c,) = d.accepted
    assert c.effect == "sensors.delay.v1" and c.fields == ("position_delay",)
    (q,) = c.parameters
    assert q["value"] == pytest.approx(400e-6, rel=0.02)
    assert c.error_after < 0.5 * c.error_before


def test_suspect_fields_name_the_design_value_and_by_how_much(machine):
    ax = machine.axis("z")
    tors = registry.get("torsion", "torsion.coupled_screw.v1")
    (field, msg), *_ = tors.suspects(ax, {"torsional_stiffness_factor": 1.8}, np.array([0.2]))
    assert field == "screw.diameter" and "1.80 x as stiff in torsion" in msg
    nut = registry.get("axial_stiffness", "axial_stiffness.nut_position.v1")
    out = dict(nut.suspects(ax, {"nut_position": 0.95, "nut_rate": -1.0}, np.array([0.0, 0.2])))
    assert "span of 0.95 m" in out["screw.length"] and "0.72 m long" in out["screw.length"]
    assert not nut.suspects(ax, {"nut_position": 0.6, "nut_rate": -1.0}, np.array([0.1, 0.4]))


@pytest.mark.slow
def test_a_wrong_design_value_is_not_an_effect(dataset, design_path, tmp_path):
    # independent sets: with the design's values a few % off, flexible effects
    # (a nut span that does not move, a cross-axis coupling) could move the axial mode to
    # where the data have it; the design's own values refitted do that as well, so
    # nothing is switched on, the field is named, and nothing is left "unexplained"
    from slides.compare.diagnose import diagnose
    from slides.io.readers.designs import load_machine

    _, ms = dataset("none", kinds=("speed", "slide"))
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(
        f"extends: {design_path}\nname: nut-10pct-stiff\n"
        "axes: {z: {stiffness: {nut: {stiffness: 5.5e8 N/m}}}}\n",
        encoding="utf-8",
    )
    d = diagnose(load_machine(wrong), ms)
    assert d.before.frf_db > 0.3  # the axial mode is off (10 % on the nut: ~3 % on k)
    assert not d.accepted
    assert not d.unexplained
    fields = {s.field: s.message for s in d.suspects}
    assert set(fields) & {"axes.z.stiffness.nut.stiffness", "axes.z.masses.slide"}, fields
    assert any("a design value is off" in c.note for c in d.rounds[0]), [
        c.note for c in d.rounds[0]
    ]


def test_the_other_support_arrangement_is_a_unit_of_its_own(data, machine):
    # the design holds each screw at one end (fixed-supported): the nut-position effect
    # is tried as it is and held at both ends, on each axis; no other effect has
    # alternatives, and "which end" is not one (the fitted nut rate covers it)
    spec = msp.ModelSpec.from_machine(machine)
    units, _ = un.candidate_units(spec, data)
    nut = [u for u in units if u.effect.name == "axial_stiffness.nut_position.v1"]
    assert [(u.axis, u.settings) for u in nut] == [
        (a, s) for a in data.axes for s in ({}, {"supports": "fixed-fixed"})
    ]
    assert all(not u.settings for u in units if u.effect.slot != "axial_stiffness")
    alt = next(u for u in nut if u.settings)
    assert alt.label == "axial_stiffness.nut_position.v1 (z, supports fixed-fixed)"
    assert alt.to_dict()["settings"] == {"supports": "fixed-fixed"}
    assert un.stages(alt.effect, alt.alternative) == (
        ("nut_position", "nut_rate", "far_end_stiffness"),
    )
    # a fixed-fixed design gets the one-end arrangement instead
    from slides.model import paths

    ff = paths.with_changes(machine, {"axes.z.screw.supports": "fixed-fixed"})
    (one,) = un.alternatives(alt.effect, ff, "z")
    assert one.settings == {"supports": "fixed-supported"} and "one end" in one.text


def test_an_alternative_holds_its_settings_and_starts_at_the_design(data, machine):
    eff = registry.get("axial_stiffness", "axial_stiffness.nut_position.v1")
    (alt,) = un.alternatives(eff, machine, "z")
    spec = msp.ModelSpec.from_machine(machine)
    fields = un.stages(eff, alt)[0]
    setup = un.unit_parameters(
        spec, (), np.zeros(0), eff, "z", machine, data, dset.Options(), fields, alternative=alt
    )
    # the setting is held in the effect's z parameters, not fitted
    assert setup.model_spec.effects["axial_stiffness"][1]["z"] == {"supports": "fixed-fixed"}
    assert [p.field for p in setup.parameters] == list(fields)
    p = {q.field: q for q in setup.parameters}
    # the nut stays between the two bearings; the far bearing starts at the drive end's
    length = machine.axis("z").screw.length
    assert p["nut_position"].upper <= 0.99 * length
    chain = machine.axis("z").stiffness
    drive_end = 1 / (1 / chain.side_plate + 1 / chain.bearings)
    assert p["far_end_stiffness"].start == pytest.approx(drive_end, rel=1e-12)
    # its null (no thrust at the far end, the design's span, no travel) is the design's
    # model: the FRFs within 1e-3 (module docstring; the far end's log floor is 2e4 N/m
    # against a 1.6e8 N/m chain)
    nulls = un.EffectUnit(eff, "z", alt).null_values(machine)
    start = [min(max(nulls[q.field], q.lower), q.upper) for q in setup.parameters]
    base = rsd.Objective(spec, (), data).evaluate(())
    at_null = rsd.Objective(setup.model_spec, setup.parameters, data).evaluate(start)
    for m0, m1 in zip(base.frf_model, at_null.frf_model, strict=True):
        assert np.max(np.abs(m1 / m0 - 1)) < 1e-3
