"""torsion.coupled_screw.v1 and the torsion physics (textbook shaft, exact solution, limits)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import eigh

from slides.compare.torsion_fit import fit_coupling_stiffness
from slides.effects import torsion as T
from slides.effects.base import AxisContext
from slides.errors import EffectError
from slides.physics import torsion as tp
from slides.pipeline import evaluate, plant_frfs
from slides.plant.structural import Plant

from .conftest import hooked

G, RHO, D = 80e9, 7850.0, 0.032  # steel and the 32 mm screws, thesis §2.1.3 / Table 2.3
IP = float(tp.polar_moment(D))
# the shaft twists on its thread root: d1 = d0 - 0.8 Dw, Dw = 0.62 x 6 mm
IP_ROOT = float(tp.polar_moment(D - 0.8 * 0.62 * 0.006))

# thesis Table 3.3 (measured torsional modes, Hz)
TABLE_3_3 = {"z": (912.0, 1867.0), "x": (889.0, 2239.0)}


def torsion_plant(axes, name, **params):
    return hooked(axes, name, (T, T.Params(**params)))


# --- physics ---------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [8, 16])
def test_clamped_free_shaft_is_textbook(n):
    # f_i = (2i - 1)/(4L) sqrt(G/rho) (any text on shaft torsion). The mixed-inertia FE
    # error is the dispersion -(beta h)^4/480 (physics.torsion.shaft_matrices): checked
    # to 5 % of itself, which also proves the h^4 convergence.
    length = 0.72
    k, m = tp.shaft_matrices(G * IP, RHO * IP, np.full(n, length / n))
    f = np.sqrt(eigh(k[1:, 1:], m[1:, 1:], eigvals_only=True)[:3]) / (2 * np.pi)
    exact = tp.clamped_free_frequencies(G, RHO, length, [1, 2, 3])
    bh = (2 * np.arange(1, 4) - 1) * np.pi / (2 * n)
    assert f / exact - 1 == pytest.approx(-(bh**4) / 480, rel=0.05)
    assert exact[0] == pytest.approx(3192.5 / (4 * length), rel=1e-4)


def test_exact_solution_limits():
    # rigid motor + rigid coupling: clamped-free; no motor, no hub: free-free c/(2L)
    c, length = float(tp.torsional_wave_speed(G, RHO)), 0.64
    f = tp.coupled_shaft_frequencies(1e9, 1e20, 0.0, G * IP, c, length, modes=2)
    assert f == pytest.approx(tp.clamped_free_frequencies(G, RHO, length, [1, 2]), rel=1e-9)
    f = tp.coupled_shaft_frequencies(0.0, 2e4, 0.0, G * IP, c, length, modes=2)
    assert f == pytest.approx([c / (2 * length), c / length], rel=1e-9)


@pytest.mark.parametrize("name", ["z", "x"])
def test_fe_drive_matches_continuous_solution(axes, name):
    pl = torsion_plant(axes, name, coupling_stiffness=2e4)
    t = pl.spec.torsion
    args = (t.motor_inertia, t.coupling_stiffness, t.screw_side_inertia, t.torsional_rigidity)
    c = np.sqrt(t.torsional_rigidity / t.inertia_per_length)
    exact = tp.coupled_shaft_frequencies(*args, c, t.length, modes=2)
    # without the nut chain the FE model is the continuous one up to discretisation: the
    # inertia-loaded driven end converges as h^2 (3.7e-4 for mode 2 at 16 elements with
    # the root-diameter rigidity, 4x less at 32), the uniform shaft as h^4
    errors = []
    for n in (16, 32):
        t_n = replace(t, elements=n)
        free = Plant(replace(pl.spec, k=1e-6, c=0.0, torsion=t_n))
        errors.append(T.torsional_frequencies(free, above=300.0)[:2] / exact - 1)
    assert np.all(np.abs(errors[0]) < 5e-4)
    assert np.all(np.abs(errors[1]) < 0.3 * np.abs(errors[0]))
    # the nut loads the screw with k (l/2pi)^2 = 146 N m/rad, ~1 % of the screw's
    # G Ip / L: the first mode rises by 0.1-0.3 %, not more
    shift = T.torsional_frequencies(pl)[:2] / exact - 1
    assert np.all((shift > 0) & (shift < 3e-3))


@pytest.mark.parametrize("name", ["z", "x"])
def test_rigid_coupling_and_screw_is_the_two_mass_plant(axes, name):
    # limit identity: the torsional modes go to ~1e8 Hz, so below 300 Hz the deviation is
    # (f / f_t)^2 < 1e-11; 1e-9 leaves room for rounding, nothing physical
    ax, mech, p0 = axes[name]
    pl = torsion_plant(axes, name, coupling_stiffness=1e8)
    t = replace(pl.spec.torsion, coupling_stiffness=1e16, torsional_rigidity=1e16)
    pl = Plant(replace(pl.spec, torsion=t))
    w = 2 * np.pi * np.geomspace(1.0, 300.0, 50)
    s = np.r_[1j * w, 2 * np.pi * 1e-3 * np.exp(1j * np.linspace(0, np.pi / 2, 8))]
    assert pl.angle(s) == pytest.approx(p0.angle(s), rel=1e-9)
    assert pl.slide(s) == pytest.approx(p0.slide(s), rel=1e-9)
    # and the low-frequency Rationals other code reads are the two-mass ones
    assert pl.two_mass.torque_to_angle.den == pytest.approx(
        p0.two_mass.torque_to_angle.den, rel=1e-12
    )


# --- the effect on the Hembrug axes ----------------------------------------------------------
@pytest.mark.parametrize("name", ["z", "x"])
def test_motor_frf_has_axial_and_torsional_modes(axes, name):
    ax, mech, p0 = axes[name]
    pl = torsion_plant(axes, name, coupling_stiffness=2e4, damping_ratio=0.02)
    f_t = T.torsional_frequencies(pl)
    # the axial two-mass behaviour is kept: same structural resonance (eq. 1.33) within
    # the 0.5 % the slightly lighter motor side moves it
    f_axial = pl.modal_frequencies()[0]
    p0_poles = np.abs(p0.two_mass.torque_to_angle.poles())
    assert f_axial == pytest.approx(p0_poles.max() / (2 * np.pi), rel=5e-3)
    # a lightly damped resonance in the motor FRF at each torsional mode
    f = np.linspace(0.9, 1.1, 801) * f_t[0]
    mag = np.abs(pl.angle(2j * np.pi * f) / p0.angle(2j * np.pi * f))
    assert f[np.argmax(mag)] == pytest.approx(f_t[0], rel=2e-3)
    assert 20 * np.log10(mag.max()) > 15  # zeta = 0.02: a sharp peak over the rigid plant
    # phi -> slide: 1/g at low frequency, and the torsional mode shows in it too
    g = 2 * np.pi / mech.lead
    assert abs(pl.slide(2j * np.pi * 1.0)) == pytest.approx(1 / g, rel=1e-4)


@pytest.mark.parametrize("name", ["z", "x"])
def test_table_3_3_with_one_parameter(axes, baseline, name):
    """Fit the coupling stiffness to the first mode; the second is predicted.

    Thesis Table 3.3: z 912 / 1867 Hz, x 889 / 2239 Hz. The consistent model (the whole
    screw as the shaft, twisting on its thread root d1, half the coupling inertia on the
    screw side) fits the first mode exactly and predicts the second at 2171 Hz (z,
    +16 %) and 2170 Hz (x, -3 %): the 5 % goal is met for x, not for z. Interlacing
    bounds mode 2 of motor + coupling + screw from below by the first elastic mode of the
    free screw with its hub: 1682 Hz for z with d1 (2045 Hz with d0, which put the
    measured 1867 Hz out of reach). The predicted values are our model's, pinned as a
    regression guard (0.5 %; they were 16.5e3 / 2354 Hz and 10.7e3 / 2484 Hz with d0 in
    G Ip).
    """
    ax, mech, p0 = axes[name]
    f1, f2 = TABLE_3_3[name]
    kc = fit_coupling_stiffness(baseline, name, f1)
    pl = torsion_plant(axes, name, coupling_stiffness=kc)
    f = T.torsional_frequencies(pl)
    assert f[0] == pytest.approx(f1, rel=1e-6)
    t = pl.spec.torsion
    c = np.sqrt(t.torsional_rigidity / t.inertia_per_length)
    free_screw = tp.coupled_shaft_frequencies(
        0.0, kc, t.screw_side_inertia, t.torsional_rigidity, c, t.length, modes=1
    )[0]
    assert f[1] > free_screw
    expected = {"z": (23.89e3, 2171.1), "x": (12.67e3, 2169.6)}[name]
    assert kc == pytest.approx(expected[0], rel=0.01)
    assert f[1] == pytest.approx(expected[1], rel=5e-3)


@pytest.mark.parametrize(
    ("name", "kc", "j_b"),
    # two parameters per axis (least squares on both modes, see the report; refitted for
    # the root-diameter rigidity; with d0 they were z 13.70e3 / 2.406e-4, x 9.98e3 /
    # 1.175e-4)
    [("z", 19.86e3, 1.755e-4), ("x", 13.00e3, 3.033e-5)],
)
def test_both_modes_fit_with_screw_side_inertia(axes, name, kc, j_b):
    # the missing ingredient: inertia at the screw's driven end (hub, bearing inner rings,
    # locknut; taken from the motor side so m1 is unchanged) as a second parameter fits
    # both modes; the printed 4 digits of the parameters hold the modes to 0.1 %
    pl = torsion_plant(axes, name, coupling_stiffness=kc, screw_side_inertia=j_b)
    assert T.torsional_frequencies(pl)[:2] == pytest.approx(TABLE_3_3[name], rel=1e-3)
    assert pl.two_mass.torque_to_angle.den == pytest.approx(
        axes[name][2].two_mass.torque_to_angle.den, rel=1e-12
    )


def test_nut_position_comes_from_the_axial_effect(axes):
    from slides.effects import axial_stiffness as A

    ax, mech, p0 = axes["z"]
    m2 = A.mechanics(AxisContext("z", ax), mech, A.Params(nut_position=0.2))
    pl = hooked(axes, "z", (T, T.Params()), mech=m2)
    assert pl.spec.torsion.nut_position == 0.2
    with pytest.raises(EffectError, match="differs"):
        hooked(axes, "z", (T, T.Params(nut_position=0.3)), mech=m2)


def test_without_the_axis_the_screw_length_is_required(axes):
    with pytest.raises(EffectError, match="screw length"):
        hooked(axes, "z", (T, T.Params()), design=False)
    # given in params, the screw's polar moment follows from the design's screw inertia
    # (the nominal d0: without the design there is no root diameter to twist on)
    pl = hooked(axes, "z", (T, T.Params(screw_length=0.72)), design=False)
    ref = hooked(axes, "z", (T, T.Params()))
    assert pl.spec.torsion.torsional_rigidity == pytest.approx(G * IP, rel=1e-12)
    assert pl.spec.torsion.inertia_per_length == pytest.approx(RHO * IP, rel=1e-12)
    # with the design: G Ip(d1) twists, rho Ip(d0) rotates
    assert ref.spec.torsion.torsional_rigidity == pytest.approx(G * IP_ROOT, rel=1e-12)
    assert ref.spec.torsion.inertia_per_length == pytest.approx(RHO * IP, rel=1e-12)


def test_frf_api(baseline):
    w = 2 * np.pi * np.geomspace(10.0, 3000.0, 50)
    r = plant_frfs(
        baseline, "x", effects=[(T.EFFECT, {"coupling_stiffness": "12 kN*m/rad"})], omega=w
    )
    assert set(r) >= {"motor_angle", "motor_speed", "slide_position", "slide_acceleration"}
    assert r["motor_speed"] == pytest.approx(1j * w * r["motor_angle"], rel=1e-12)
    assert r["slide_acceleration"] == pytest.approx(-(w**2) * r["slide_position"], rel=1e-12)


def test_yaml_switches_it_on(design_yaml):
    # thesis §2.3.1: the real drives filter the torsional modes with current-setpoint
    # notches; without them the tuner (coarse grid) finds no Nyquist-stable x tuning
    m = design_yaml(
        """
        axes:
          z: {drive: {filters: {notches: [{frequency: 912 Hz, bandwidth: 400 Hz, depth_db: -25}]}}}
          x: {drive: {filters: {notches: [{frequency: 889 Hz, bandwidth: 400 Hz, depth_db: -25}]}}}
        effects:
          torsion:
            name: torsion.coupled_screw.v1
            params:
              damping_ratio: 0.02
              # the one-parameter fits of Table 3.3 (test_table_3_3_with_one_parameter)
              z: {coupling_stiffness: 23.9 kN*m/rad, screw_length: 720 mm}
              x: {coupling_stiffness: 12.7 kN*m/rad, screw_length: 640 mm}
        """
    )
    r = evaluate(m)
    assert r.stable
    assert ("torsion", "torsion.coupled_screw.v1") in [(s, n) for s, n, _ in r.effects]
    assert r.axes["z"].plant.spec.torsion is not None
    # reported cut-offs (Table 4.1 baseline without torsion: z 50, x 40 Hz): ~46 / ~42 Hz
    assert 35 < r.axes["z"].cutoff_hz < 55
    assert 35 < r.axes["x"].cutoff_hz < 50


# --- the screw as a multi-element shaft; the nut restraint; the null ----------------------
@pytest.mark.parametrize("name", ["z", "x"])
@pytest.mark.parametrize("n", [8, 16])
def test_second_mode_converges_with_elements(axes, name, n):
    # the fitted drive of Table 3.3 (coupling and hub as test_both_modes_fit_with_screw_side_inertia)
    # meshed with N and 2N elements: mode 2 agrees within 0.5 % (the brief's criterion; the
    # mixed-inertia elements converge as h^2 at the hub-loaded end, h^4 along the shaft)
    kc, jb = {"z": (19.86e3, 1.755e-4), "x": (13.00e3, 3.033e-5)}[name]
    f = [
        T.torsional_frequencies(
            torsion_plant(axes, name, coupling_stiffness=kc, screw_side_inertia=jb, elements=m)
        )[:2]
        for m in (n, 2 * n)
    ]
    assert f[0][1] / f[1][1] - 1 == pytest.approx(0.0, abs=5e-3)
    # and the error falls at least 3x per halving of h (h^2 or better: 4x)
    f4 = T.torsional_frequencies(
        torsion_plant(axes, name, coupling_stiffness=kc, screw_side_inertia=jb, elements=4 * n)
    )[:2]
    assert abs(f[1][1] - f4[1]) < 0.3 * abs(f[0][1] - f4[1])


def test_nut_restraint_keeps_the_drive_floating():
    # the restraint sits between the screw node at the nut and the nut, in parallel with
    # k (l / 2 pi)^2: K e = 0 still (the screw turns freely), and 0 changes no bit
    h, i = tp.shaft_elements(0.72, 0.36, 8)
    kw = dict(
        motor_inertia=7e-4,
        screw_side_inertia=5e-5,
        coupling_stiffness=2e4,
        torsional_rigidity=5568.0,
        inertia_per_length=8.08e-4,
        element_lengths=h,
        nut_node=i,
        nut_mass=1.0,
        axial_stiffness=1.6e8,
        axial_damping=1.5e4,
        lead=0.006,
        damping_ratio=0.02,
    )
    d0, dz = tp.coupled_drive_matrices(**kw), tp.coupled_drive_matrices(**kw, nut_restraint=0.0)
    for key in ("mass", "stiffness", "damping_relative", "damping_absolute"):
        assert np.array_equal(d0[key], dz[key])
    d = tp.coupled_drive_matrices(**kw, nut_restraint=50.0)
    assert np.allclose(d["stiffness"] @ np.ones(d["stiffness"].shape[0]), 0.0, atol=1e-9)
    a, b = 1 + i, d["nut"]
    assert d["stiffness"][a, b] - d0["stiffness"][a, b] == pytest.approx(-50.0, rel=1e-12)


@pytest.mark.parametrize("name", ["z", "x"])
def test_default_restraint_leaves_the_plant_unchanged(axes, name):
    # nut_restraint defaults to 0: the same plant, bit for bit, as the restraint set to 0
    w = 2 * np.pi * np.geomspace(10.0, 5000.0, 200)
    p1 = torsion_plant(axes, name)
    p2 = torsion_plant(axes, name, nut_restraint=0.0)
    assert p1.spec == p2.spec
    assert np.array_equal(p1.angle(1j * w), p2.angle(1j * w))


@pytest.mark.parametrize("name", ["z", "x"])
def test_null_is_the_two_mass_plant(axes, name):
    # the effect's null (rigid coupling and screw, no restraint) is the two-mass plant of
    # eq. 1.32 to 1e-3 up to 300 Hz (the criterion of tests/compare/diagnose/test_units.py)
    ax, mech, p0 = axes[name]
    pl = torsion_plant(axes, name, **T.EFFECT.null_values(ax))
    s = 2j * np.pi * np.geomspace(1.0, 300.0, 60)
    assert np.max(np.abs(pl.angle(s) / p0.angle(s) - 1)) < 1e-3
    assert np.max(np.abs(pl.slide(s) / p0.slide(s) - 1)) < 1e-3
