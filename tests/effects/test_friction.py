"""friction.viscous.v1: b1, b2 of thesis fig. 1.18."""

from __future__ import annotations

import numpy as np
import pytest

from slides.effects import friction as F
from slides.effects import torsion as T
from slides.physics import drive
from slides.pipeline import evaluate, plant_frfs

from .conftest import hooked

W = 2 * np.pi * np.geomspace(0.1, 3000.0, 200)


def test_zero_friction_is_eq_1_32(axes):
    # identity: with b1 = b2 = 0 the polynomials are eq. 1.32 / 1.37 coefficient by
    # coefficient, and the effect's plant is the base plant (rounding only)
    _, mech, p0 = axes["z"]
    n1, n2, den = drive.two_mass_polynomials(mech.m1, mech.m2, mech.k, mech.c, 0.0, 0.0)
    n32, d32 = drive.force_to_shaft_position(mech.m1, mech.m2, mech.k, mech.c)
    assert np.array_equal(n1, n32) and np.array_equal(den, d32)
    assert np.array_equal(n2, drive.shaft_to_slide_position(mech.m2, mech.k, mech.c)[0])
    pl = hooked(axes, "z", (F, F.Params()))
    s = 1j * W
    assert pl.angle(s) == pytest.approx(p0.angle(s), rel=1e-10)
    assert pl.slide(s) == pytest.approx(p0.slide(s), rel=1e-10)


def test_structural_model_matches_the_polynomials(axes):
    # two independent routes to fig. 1.18 with friction: eq. 2.5 joined matrices vs the
    # closed-form polynomials; 1e-9 is rounding
    _, mech, p0 = axes["x"]
    pl = hooked(axes, "x", (F, F.Params(b1=3e3, b2=800.0)))
    s = 1j * W
    g = 2 * np.pi / mech.lead
    n1, n2, den = drive.two_mass_polynomials(mech.m1, mech.m2, mech.k, mech.c, 3e3, 800.0)
    assert pl.angle(s) == pytest.approx(np.polyval(n1, s) / np.polyval(den, s) * g * g, rel=1e-9)
    assert pl.angle(s) * pl.slide(s) == pytest.approx(
        np.polyval(n2, s) / np.polyval(den, s) * g, rel=1e-9
    )
    assert pl.two_mass.torque_to_angle(s) == pytest.approx(pl.angle(s), rel=1e-9)


def test_friction_bounds_the_low_frequency_speed(axes):
    # signature: torque -> motor speed tends to g^2 / (b1 + b2) instead of rising as 1/f
    _, mech, p0 = axes["z"]
    b1, b2 = 2e4, 5e3
    pl = hooked(axes, "z", (F, F.Params(b1=b1, b2=b2)))
    g = 2 * np.pi / mech.lead
    s = 2j * np.pi * 1e-3
    # the pole (b1 + b2)/(m1 + m2) sits at 2 Hz: at 1 mHz the speed FRF is 1e-6 off DC
    assert abs(s * pl.angle(s)) == pytest.approx(g * g / (b1 + b2), rel=1e-5)
    assert abs(s * p0.angle(s)) > 100 * g * g / (b1 + b2)


def test_composes_with_torsion(axes):
    ax, mech, p0 = axes["z"]
    pt = hooked(axes, "z", (T, T.Params()))
    both = hooked(axes, "z", (T, T.Params()), (F, F.Params(b1=1e3)))
    assert both.spec.torsion == pt.spec.torsion and both.spec.b1 == 1e3
    # b1 damps the rigid-body mode: a real pole at -b1 / (m1 + m2)
    p = both.poles()
    m12 = mech.m1 + mech.m2
    assert np.min(np.abs(p + 1e3 / m12)) < 1e-6 * 1e3 / m12


def test_yaml_switches_it_on(design_yaml):
    m = design_yaml(
        """
        effects:
          friction: {name: friction.viscous.v1, params: {b1: 2 kN*s/m, b2: 500 N*s/m}}
        """
    )
    r = evaluate(m)
    assert r.stable
    assert r.axes["z"].plant.spec.b1 == 2000.0
    frfs = plant_frfs(m, "z", omega=W)
    assert np.all(np.isfinite(frfs["motor_speed"]))
