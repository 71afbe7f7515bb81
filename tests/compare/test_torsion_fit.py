"""Thesis Table 3.3 fitted with physical, bounded parameters (slides.compare.torsion_fit).

Table 3.3 (measured torsional modes): z 912 / 1867 Hz, x 889 / 2239 Hz. Tolerance 1.5 %:
the z second mode alone spans 1852-1868 Hz (0.9 %) over the slide positions (thesis
§3.1, Appendix A) and the excitation comb is 3.9 Hz (eq. 3.1, 0.2-0.4 % of these modes),
so a model fitted to one value per mode is held to about twice the data's own spread.
"""

from __future__ import annotations

import numpy as np
import pytest

from slides.compare.torsion_fit import (
    FITTED,
    fit_coupling_stiffness,
    fit_torsional_modes,
    parameter_bounds,
)
from slides.effects import torsion as T
from slides.physics import torsion as tp
from slides.pipeline import axis_model

TABLE_3_3 = {"z": (912.0, 1867.0), "x": (889.0, 2239.0)}


@pytest.fixture(scope="module")
def fits(baseline):
    return {
        (name, hub): fit_torsional_modes(baseline, name, TABLE_3_3[name], hub=hub)
        for name in TABLE_3_3
        for hub in ("catalogue", "free")
    }


@pytest.mark.parametrize("name", ["z", "x"])
def test_table_3_3_within_1_5_percent_with_physical_parameters(fits, baseline, name):
    fit = fits[name, "catalogue"]
    assert tuple(fit.parameters) == FITTED
    assert np.all(np.abs(fit.errors) < 0.015), fit.model_hz
    assert fit.within_bounds, (fit.parameters, fit.bounds)
    # the bounds are the physical ones: the hub inertia within half a catalogue bellows
    # coupling rated for the motor's peak torque (z 24 N m: sizes 30-150, x 18 N m: 18-150,
    # RINGFEDER GWB AKN), the restraint within a 5 % rise of the axial mode (~15 N m/rad)
    axis = baseline.axis(name)
    assert fit.bounds["screw_side_inertia"] == tp.bellows_hub_inertia_range(axis.motor.peak_torque)
    assert fit.bounds["screw_side_inertia"] == pytest.approx(
        {"z": (0.055e-3, 0.435e-3), "x": (0.025e-3, 0.435e-3)}[name]
    )
    assert fit.bounds["nut_restraint"][1] == pytest.approx(15.0, rel=0.01)


@pytest.mark.parametrize("name", ["z", "x"])
def test_the_screw_geometry_is_the_design_s(fits, baseline, name):
    # G Ip(d1) twists, rho Ip(d0) L rotates, the design's length: no factor is fitted
    fit = fits[name, "catalogue"]
    assert fit.params.torsional_stiffness_factor == 1.0
    assert fit.params.screw_inertia_factor == 1.0
    assert fit.params.screw_length is None and fit.params.shear_modulus is None
    screw = baseline.axis(name).screw
    t = axis_model(baseline, name, effects=[(T.EFFECT, fit.params)]).plant.spec.torsion
    g, rho = screw.material.shear_modulus, screw.material.density
    assert t.torsional_rigidity == pytest.approx(g * tp.polar_moment(screw.root), rel=1e-12)
    assert t.inertia_per_length == pytest.approx(rho * tp.polar_moment(screw.diameter), rel=1e-12)
    assert t.length == screw.length
    # and the plant of the fitted parameters has the fitted modes
    pl = axis_model(baseline, name, effects=[(T.EFFECT, fit.params)]).plant
    assert T.torsional_frequencies(pl)[:2] == pytest.approx(fit.model_hz, rel=1e-9)


@pytest.mark.parametrize("name", ["z", "x"])
def test_the_free_hub_fallback_agrees(fits, name):
    # the two-parameter fit (hub inertia within the effect's wide bounds, no restraint)
    # lands on the same coupling and hub: the restraint adds nothing the modes can see
    cat, free = fits[name, "catalogue"], fits[name, "free"]
    assert np.all(np.abs(free.errors) < 0.015)
    assert free.parameters["nut_restraint"] == 0.0
    for k in ("coupling_stiffness", "screw_side_inertia"):
        assert cat.parameters[k] == pytest.approx(free.parameters[k], rel=0.01)
    # earlier two-parameter values, tests/effects/test_torsion.py
    expected = {"z": (19.86e3, 1.755e-4), "x": (13.00e3, 3.033e-5)}[name]
    assert free.parameters["coupling_stiffness"] == pytest.approx(expected[0], rel=2e-3)
    assert free.parameters["screw_side_inertia"] == pytest.approx(expected[1], rel=2e-3)


@pytest.mark.parametrize("name", ["z", "x"])
def test_the_nut_restraint_does_not_move_the_second_mode(fits, name):
    # over its whole physical range: the first mode by < 0.05 %, the second by < 1e-5
    # (the nut sits at mid-screw, on the second mode's node); the prior keeps it at ~0
    fit = fits[name, "catalogue"]
    d1, d2 = fit.restraint_effect
    assert 0.0 < d1 < 5e-4
    assert abs(d2) < 1e-5
    assert fit.parameters["nut_restraint"] < 0.02 * fit.bounds["nut_restraint"][1]


@pytest.mark.parametrize("name", ["z", "x"])
def test_the_hub_inertia_moves_the_second_mode(baseline, name):
    # with the first mode held by the coupling, the second falls as the hub grows: at the
    # catalogue's two ends it brackets the measured mode (so the fit is inside, not at, a
    # bound) - the hub lowers the free screw's first elastic mode, which bounds mode 2
    # from below (interlacing)
    lo, hi = tp.bellows_hub_inertia_range(baseline.axis(name).motor.peak_torque)
    f2 = []
    for jb in (lo, hi):
        kc = fit_coupling_stiffness(baseline, name, TABLE_3_3[name][0], {"screw_side_inertia": jb})
        p = T.Params(coupling_stiffness=kc, screw_side_inertia=jb)
        f2.append(
            T.torsional_frequencies(axis_model(baseline, name, effects=[(T.EFFECT, p)]).plant)[1]
        )
    assert f2[0] > TABLE_3_3[name][1] > f2[1]


@pytest.mark.parametrize("name", ["z", "x"])
def test_second_mode_is_the_screw_s_own(fits, baseline, name):
    """Thesis §3.4.1: mode 1 "a quarter of a sine wave", mode 2 "a three quarter sine wave
    ... with a node in the middle of the screw" (fig. 3.13: its amplitude at the tool is
    low with the slide near mid-screw). The fitted model: mode 1 has no node on the screw
    (the motor swings against it), mode 2 a node at 0.45-0.60 L and the motor at a third
    of the screw's amplitude or less."""
    fit = fits[name, "catalogue"]
    t = axis_model(baseline, name, effects=[(T.EFFECT, fit.params)]).plant.spec.torsion
    f, x, v = T.mode_shapes(t, elements=64)
    assert f[1:3] == pytest.approx(fit.model_hz, rel=5e-3)  # the nut moves them < 0.3 %
    for i, nodes_expected in ((1, 0), (2, 1)):
        shape = v[:, i] / np.max(np.abs(v[1:, i]))
        screw = shape[1:]
        crossings = np.flatnonzero(np.sign(screw[:-1]) != np.sign(screw[1:]))
        assert crossings.size == nodes_expected
        if i == 2:
            j = crossings[0]
            node = x[j] - screw[j] * (x[j + 1] - x[j]) / (screw[j + 1] - screw[j])
            assert 0.45 < node / t.length < 0.60
            assert abs(shape[0]) < 0.35


@pytest.mark.parametrize("name", ["z", "x"])
def test_modes_do_not_move_with_the_nut_unless_it_pins_the_screw(fits, baseline, name):
    """The measured torsional modes stay put as the slide moves (thesis §3.2: "the
    torsional modes remain at a constant frequency"; z 1852-1868 Hz, 0.9 %, Appendix A).
    The fitted model agrees (< 0.1 % over the nut's travel); a nut that pinned the screw
    (a spring to the frame of 1e6 N m/rad, 100x G Ip / L) would put the node at the nut
    and move the modes by tens of percent."""
    fit = fits[name, "catalogue"]
    length = baseline.axis(name).screw.length
    free, pinned = [], []
    for a in (0.3 * length, 0.5 * length, 0.65 * length):
        p = fit.params.model_copy(update={"nut_position": a})
        pl = axis_model(baseline, name, effects=[(T.EFFECT, p)]).plant
        free.append(T.torsional_frequencies(pl)[1])
        t = pl.spec.torsion
        h, node = tp.shaft_elements(t.length, a, 32)
        f, _ = tp.drive_modes(
            motor_inertia=t.motor_inertia,
            screw_side_inertia=t.screw_side_inertia,
            coupling_stiffness=t.coupling_stiffness,
            torsional_rigidity=t.torsional_rigidity,
            inertia_per_length=t.inertia_per_length,
            element_lengths=h,
            pin_node=node,
            pin_stiffness=1e6,
        )
        pinned.append(f[1])
    assert np.ptp(free) / np.mean(free) < 1e-3
    assert np.ptp(pinned) / np.mean(pinned) > 0.1


def test_the_restraint_bound_is_a_5_percent_axial_shift(baseline):
    # physics.torsion.nut_restraint_bound: k_r in parallel with k (l / 2 pi)^2 raises the
    # axial (two-mass) resonance by sqrt(1 + k_r / (k (l / 2 pi)^2)); with the torsional
    # screw the axial mode moves by the same 5 % within 0.1 %
    k_r = parameter_bounds(baseline, "z")["nut_restraint"][1]
    f = []
    for kr in (0.0, k_r):
        p = T.Params(coupling_stiffness=2e4, nut_restraint=kr)
        f.append(axis_model(baseline, "z", effects=[(T.EFFECT, p)]).plant.modal_frequencies()[0])
    assert f[1] / f[0] == pytest.approx(1.05, abs=1e-3)


def test_catalogue_range(baseline):
    # RINGFEDER GWB AKN: J = 0.05, 0.11, 0.29, 0.87, 0.87 1e-3 kg m^2 (sizes 18-150),
    # rated 22, 36, 75, 95, 180 N m; the screw side carries half
    assert tp.bellows_hub_inertia_range() == pytest.approx((0.025e-3, 0.435e-3))
    assert tp.bellows_hub_inertia_range(40.0) == pytest.approx((0.145e-3, 0.435e-3))
    with pytest.raises(ValueError, match="no catalogue"):
        tp.bellows_hub_inertia_range(500.0)
    with pytest.raises(ValueError, match="hub must be"):
        parameter_bounds(baseline, "z", hub="rigid")
