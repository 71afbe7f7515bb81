"""The rigid slide pitching on its guideways (slides.physics.rocking; Lagrange, thesis eq. 1.9-1.11)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from slides.physics import rocking as rk

# a slide of Table 2.3's z-axis mass with a 0.2 m radius of gyration, pitching at 800 Hz
MASS, RHO = 349.0, 0.2
J = MASS * RHO**2
W = 2 * np.pi * 800.0
K_THETA = J * W**2
C_THETA = 2 * 0.04 * J * W
S = 2j * np.pi * np.geomspace(1.0, 4000.0, 120)


def test_inertia_stiffness_and_damping_of_the_held_pitch_mode():
    # sqrt(k_theta / J) is the pitch frequency with the translation held and c_theta / (2 J w)
    # its damping ratio (definitions)
    assert rk.pitch_inertia(MASS, RHO) == pytest.approx(13.96, rel=1e-12)
    k = rk.pitch_stiffness(J, W)
    assert np.sqrt(k / J) == pytest.approx(W, rel=1e-12)
    assert rk.pitch_damping(J, W, 0.04) / (2 * J * W) == pytest.approx(0.04, rel=1e-12)


@pytest.mark.parametrize("h_d", [-0.15, 0.0, 0.3])
def test_the_matrices_hold_the_kinetic_and_potential_energy(h_d):
    # identity: with x = x_c - h_d theta, T = (m x'^2 + J theta'^2) / 2 and
    # V = (k_g x^2 + k_theta theta^2) / 2 for any state (the Lagrangian of the module doc)
    k_g, c_g = 3e6, 200.0
    m, c, k = rk.slide_matrices(
        MASS, J, K_THETA, C_THETA, h_d, translational_stiffness=k_g, translational_damping=c_g
    )
    for a in (m, c, k):
        assert np.array_equal(a, a.T)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, v = rng.normal(size=2), rng.normal(size=2)  # (x_c, theta) and its rates
        x, xd = q[0] - h_d * q[1], v[0] - h_d * v[1]
        assert 0.5 * v @ m @ v == pytest.approx(0.5 * MASS * xd**2 + 0.5 * J * v[1] ** 2)
        assert 0.5 * q @ k @ q == pytest.approx(0.5 * k_g * x**2 + 0.5 * K_THETA * q[1] ** 2)
        assert v @ c @ v == pytest.approx(c_g * xd**2 + C_THETA * v[1] ** 2)


def test_receptances_solve_the_matrices():
    # identity: a force F on the drive line does the work F dx_c (generalised load [1, 0] in
    # (x_c, theta)); a point at h reads point_row(h) = [1, h - h_d]
    h_d, offsets = -0.12, [-0.12, -0.05, 0.0, 0.3]
    m, c, k = rk.slide_matrices(MASS, J, K_THETA, C_THETA, h_d)
    z = m[None] * (S * S)[:, None, None] + c[None] * S[:, None, None] + k[None]
    x = np.linalg.solve(z, np.broadcast_to([1.0, 0.0], (S.size, 2))[..., None])[..., 0]
    got = rk.slide_receptances(S, MASS, J, K_THETA, C_THETA, h_d, offsets)
    for i, h in enumerate(offsets):
        assert np.allclose(got[i], x @ rk.point_row(h, h_d), rtol=1e-10, atol=0)


def test_reciprocity_between_points():
    # Maxwell-Betti: the receptance from a force at a to the motion at b equals b to a; with
    # the generalised load of a force at point a, point_row(a) (virtual work)
    h_d, a, b = -0.1, 0.25, -0.05
    m, c, k = rk.slide_matrices(MASS, J, K_THETA, C_THETA, h_d)
    z = m[None] * (S * S)[:, None, None] + c[None] * S[:, None, None] + k[None]
    ra, rb = rk.point_row(a, h_d), rk.point_row(b, h_d)
    ab = np.linalg.solve(z, np.broadcast_to(ra, (S.size, 2))[..., None])[..., 0] @ rb
    ba = np.linalg.solve(z, np.broadcast_to(rb, (S.size, 2))[..., None])[..., 0] @ ra
    assert np.allclose(ab, ba, rtol=1e-10, atol=0)


def test_drive_line_through_the_centre_of_mass_leaves_no_pitch():
    # h_d = 0: the nut force has no moment, every point moves as the centre of mass
    y = rk.slide_receptances(S, MASS, J, K_THETA, C_THETA, 0.0, [0.0, 0.3, -0.2])
    assert np.array_equal(y[0], y[1]) and np.array_equal(y[0], y[2])
    assert np.allclose(y[0], 1.0 / (MASS * S * S), rtol=1e-12, atol=0)


def test_signs_of_the_pitch():
    # statics of the pitch alone: a forward push below the centre of mass (h_d < 0) has the
    # moment h_d F < 0; the slide's top tips back, theta = h_d F / k_theta. A point above
    # the centre of mass then moves less than it, a point below more (the pitch part of the
    # receptance, h h_d / k_theta at s -> 0)
    h_d = -0.1
    s0 = np.array([1e-3j])
    pitch = rk.slide_receptances(s0, MASS, J, K_THETA, 0.0, h_d, [0.3, -0.3])
    pitch = pitch - 1.0 / (MASS * s0 * s0)
    assert pitch[0].real == pytest.approx(0.3 * h_d / K_THETA, rel=1e-9)
    assert pitch[0].real < 0 < pitch[1].real
    # and the drive line is always made softer by the pitch: + h_d^2 / k_theta
    own = rk.slide_receptances(s0, MASS, J, K_THETA, 0.0, h_d, [h_d])[0] - 1 / (MASS * s0 * s0)
    assert own.real == pytest.approx(h_d**2 / K_THETA, rel=1e-9) and own.real > 0


def _held_modes(h_d, k_theta, nut_mass=1.0, chain=1.6e8):
    """Undamped frequencies [rad/s] of nut and slide on the chain with the motor held."""
    m, _, k = rk.slide_matrices(MASS, J, k_theta, 0.0, h_d)
    m = m + np.diag([nut_mass, 0.0])
    k = k + np.diag([chain, 0.0])
    return np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(m, k)).real))


@settings(max_examples=40, deadline=None)
@given(
    h_d=st.floats(-1.0, 1.0),
    k_theta=st.floats(1e5, 1e10),
    factor=st.floats(1.0, 10.0),
)
@example(h_d=0.0, k_theta=1e8, factor=2.0)
def test_more_pitch_stiffness_never_lowers_a_mode(h_d, k_theta, factor):
    # Rayleigh: a stiffer guideway (K grows by a positive semi-definite term) raises or
    # keeps every eigenfrequency; with h_d = 0 the pitch mode is sqrt(k_theta / J) and the
    # nut-and-slide mode sqrt(k / (m2a + m)) apart
    a, b = _held_modes(h_d, k_theta), _held_modes(h_d, factor * k_theta)
    assert np.all(b >= a * (1 - 1e-9))
    if h_d == 0.0:
        want = np.sort([np.sqrt(k_theta / J), np.sqrt(1.6e8 / (1.0 + MASS))])
        assert a == pytest.approx(want, rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(h=st.floats(-1.0, 1.0), h_d=st.floats(-1.0, 1.0), scale=st.floats(0.1, 10.0))
def test_only_the_heights_over_the_gyration_radius_matter(h, h_d, scale):
    # every height and the radius of gyration scaled together (J by scale^2, k_theta and
    # c_theta with it, the held frequency kept): the receptances do not change; this is why
    # a fit holds the radius and fits the heights
    y = rk.slide_receptances(S, MASS, J, K_THETA, C_THETA, h_d, [h])
    f = scale**2
    z = rk.slide_receptances(S, MASS, f * J, f * K_THETA, f * C_THETA, scale * h_d, [scale * h])
    assert np.allclose(y, z, rtol=1e-9, atol=0)
