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


def _eigenvalue_error_bound(a: np.ndarray, target: complex) -> tuple[complex, float]:
    """The eigenvalue of ``a`` nearest ``target`` and LAPACK's error bound for it.

    LAPACK Users' Guide, 3rd ed., section 4.8 ("Error bounds for the nonsymmetric
    eigenproblem"): an eigenvalue computed by the backward-stable QR algorithm (dgeev,
    behind ``np.linalg.eigvals``) is within ``eps * ||A_b||_1 / s`` of the exact one, where
    ``A_b`` is the balanced matrix dgeev works on and ``s = |y^H x|`` (unit left and right
    eigenvectors) is the eigenvalue's reciprocal condition number. Which bits below that
    bound come out depends on the LAPACK/BLAS build, so nothing tighter may be asserted.
    """
    import scipy.linalg as sl

    ab, _ = sl.matrix_balance(a, permute=True, scale=True)
    w, vl, vr = sl.eig(ab, left=True, right=True)
    i = int(np.argmin(np.abs(w - target)))
    s = abs(vl[:, i].conj() @ vr[:, i]) / (np.linalg.norm(vl[:, i]) * np.linalg.norm(vr[:, i]))
    return w[i], np.finfo(float).eps * np.linalg.norm(ab, 1) / s


def test_composes_with_torsion(axes):
    ax, mech, p0 = axes["z"]
    pt = hooked(axes, "z", (T, T.Params()))
    b1 = 1e3
    both = hooked(axes, "z", (T, T.Params()), (F, F.Params(b1=b1)))
    assert both.spec.torsion == pt.spec.torsion and both.spec.b1 == b1
    # b1 damps the rigid-body mode: a real pole near -b1 / (m1 + m2), the first-order
    # value; the two-mass closed form with b1 shows how far the exact root lies from it
    m12 = mech.m1 + mech.m2
    target = -b1 / m12
    _, _, den = drive.two_mass_polynomials(mech.m1, mech.m2, mech.k, mech.c, b1, 0.0)
    roots = np.roots(den)
    model = abs(roots[np.argmin(np.abs(roots - target))] - target)
    assert model < 1e-6 * abs(target)  # the first-order value is good to 1e-6 here
    # the pole comes from eigvals of the state-space matrix of a stiff FE chain
    # (|A| ~ 3e10 against a pole of 0.54 rad/s): its accuracy is LAPACK's error bound
    # (about 1e-5 rad/s, 2e-5 relative), not a relative 1e-6 (numpy 2.4 / scipy 1.17
    # gave 4.4e-6 relative). A pole at 0 (b1 ignored) is 0.54 rad/s away: still caught.
    a = both.assembled()
    mass, damping, stiffness = a["mass"], a["damping"], a["stiffness"]
    n = mass.shape[0]
    ss = np.zeros((2 * n, 2 * n))
    ss[:n, n:] = np.eye(n)
    ss[n:, :n] = -np.linalg.solve(mass, stiffness)
    ss[n:, n:] = -np.linalg.solve(mass, damping)
    _, numerics = _eigenvalue_error_bound(ss, target)
    assert numerics < 1e-3 * abs(target)  # the bound itself is far below the pole
    p = both.poles()
    assert np.min(np.abs(p - target)) <= model + numerics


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
