"""cross_coupling.other_axis.v1: the other slide's axial mode in this axis (thesis fig. 3.22)."""

from __future__ import annotations

import numpy as np
import pytest

from slides.effects import cross_coupling as X
from slides.effects import registry
from slides.effects import tool_structure as TS
from slides.errors import EffectError
from slides.physics import drive
from slides.pipeline import evaluate, other_axis_params, plant_frfs
from slides.plant.mechanics import axis_mechanics

from .conftest import hooked

W = 2 * np.pi * np.geomspace(5.0, 3000.0, 300)
OTHER = {"z": "x", "x": "z"}


@pytest.fixture(scope="module")
def other(baseline):
    """{axis: the other axis's mode values} from the baseline design."""
    return {n: other_axis_params(baseline, n) for n in ("z", "x")}


def coupled(axes, other, name, base=(), **params):
    """The plant with the structure hooks ``base`` and then this effect."""
    p = X.Params(**{**other[name], **params})
    return hooked(axes, name, *base, (X, p))


def test_other_mode_from_the_other_axis_design(baseline, other):
    # eq. 2.1 (locked rotor) with the other axis's own k, m2 (Table 2.3: 1.6e8 N/m, 120 /
    # 350 kg); c / (2 sqrt(k m2)) and m1 (eq. 1.31) likewise; identity
    for name in ("z", "x"):
        mech = axis_mechanics(baseline.axis(OTHER[name]))
        o = other[name]
        assert o["other_frequency"] == pytest.approx(drive.locked_rotor_frequency(mech.k, mech.m2))
        assert o["other_damping_ratio"] == pytest.approx(mech.c / (2 * np.sqrt(mech.k * mech.m2)))
        assert (o["other_mass"], o["other_rotary_mass"]) == pytest.approx((mech.m2, mech.m1))
    assert other["z"]["other_frequency"] == pytest.approx(183.8, abs=0.1)  # the x axis


@pytest.mark.parametrize("name", ["z", "x"])
def test_zero_coupling_is_the_uncoupled_axis(axes, other, name):
    # identity: kappa = 0 leaves substructure B, hence eq. 2.5, untouched
    ax, mech, p0 = axes[name]
    base = hooked(axes, name, (TS, TS.Params()))
    pl = coupled(axes, other, name, base=[(TS, TS.Params())], coupling=0.0)
    ref, got = base.frfs(W), pl.frfs(W)
    for key in ref:
        assert got[key] == pytest.approx(ref[key], rel=1e-12), key
    assert np.all(got[f"tool_position_{OTHER[name]}"] == 0)
    assert pl.modal_frequencies() == pytest.approx(base.modal_frequencies(), rel=1e-12)
    # and on the bare two-mass plant (the structural route equals the rationals to rounding)
    bare = coupled(axes, other, name, coupling=0.0)
    s = 1j * W
    assert bare.angle(s) == pytest.approx(p0.angle(s), rel=1e-9)
    assert bare.slide(s) == pytest.approx(p0.slide(s), rel=1e-9)
    assert bare.response(s)["tool_position"] == pytest.approx(p0.angle(s) * p0.slide(s), rel=1e-9)


@pytest.mark.parametrize("name", ["z", "x"])
def test_tool_shows_the_other_axis_mode(axes, other, name):
    # exciting this axis, the tool moves along the other axis through its axial mode:
    # per slide displacement -sqrt(1 - kappa^2) mu s^2 / D(s), whose magnitude peaks at
    # f_o / sqrt(1 - 2 zeta^2), f_o the other axis's locked-rotor frequency (eq. 2.1);
    # 2e-4: the grid spacing
    o, kappa = other[name], 0.05
    pl = coupled(axes, other, name, coupling=kappa)
    f_o, zeta = o["other_frequency"], o["other_damping_ratio"]
    f = np.linspace(0.7 * f_o, 1.3 * f_o, 6001)
    s = 2j * np.pi * f
    tool = pl.response(s)[f"tool_position_{OTHER[name]}"]
    ratio = np.abs(tool / (pl.angle(s) * pl.slide(s)))
    assert f[np.argmax(ratio)] == pytest.approx(f_o / np.sqrt(1 - 2 * zeta**2), rel=2e-4)
    # per motor torque the peak sits in the other mode's half-power band f_o (1 +- zeta)
    acc = np.abs(s**2 * tool)
    assert abs(f[np.argmax(acc)] / f_o - 1) < zeta
    # linear in kappa (the slide's own response changes only to order kappa^2)
    double = coupled(axes, other, name, coupling=2 * kappa).response(s)
    double = double[f"tool_position_{OTHER[name]}"]
    assert np.max(np.abs(double / tool)) == pytest.approx(2.0, rel=0.05)


@pytest.mark.parametrize(("rotor", "eq"), [("locked", "2.1"), ("free", "1.33")])
def test_slide_sees_an_absorber_antiresonance(axes, other, rotor, eq):
    # the other mode is a vibration absorber on the z slide: with little damping the
    # encoder's FRF has a notch at the other axis's own frequency, locked-rotor (eq. 2.1)
    # or with a free rotor the two-mass resonance (eq. 1.33); 1e-3: zeta_o = 1e-3
    o = other["z"]
    pl = coupled(axes, other, "z", coupling=0.1, other_damping_ratio=1e-3, rotor=rotor)
    k = o["other_mass"] * (2 * np.pi * o["other_frequency"]) ** 2
    if rotor == "locked":
        f_o = drive.locked_rotor_frequency(k, o["other_mass"])
    else:
        f_o = drive.structural_resonance_frequency(k, o["other_rotary_mass"], o["other_mass"])
    assert pl.spec.cross.frequency_hz == pytest.approx(f_o, rel=1e-12)
    _, _, p0 = axes["z"]
    f = np.linspace(0.9 * f_o, 1.1 * f_o, 4001)
    s = 2j * np.pi * f
    rel = np.abs(pl.angle(s) * pl.slide(s) / (p0.angle(s) * p0.slide(s)))
    assert f[np.argmin(rel)] == pytest.approx(f_o, rel=1e-3)
    assert rel.min() < 0.5 and rel.max() > 1.05  # a notch (> 6 dB), a resonance beside it


@pytest.mark.parametrize("rotor", ["locked", "free"])
def test_matrices_agree_with_the_substructured_receptances(axes, other, rotor):
    # two derivations: q eliminated in substructure B (eq. 2.5) vs the assembled matrices
    # with q (and the other rotor) as degrees of freedom, tool mode last; 1e-8: a
    # direct solve of a 20-odd DOF system against the floating-mode receptances
    pl = coupled(axes, other, "z", base=[(TS, TS.Params())], coupling=0.2, rotor=rotor)
    a = pl.assembled()
    n, g = a["mass"].shape[0], pl.spec.g
    s = 1j * W[W > 2 * np.pi * 20]
    z = a["stiffness"][None] + s[:, None, None] * a["damping"][None]
    z = z + (s * s)[:, None, None] * a["mass"][None]
    rhs = np.zeros((s.size, n, 1), complex)
    rhs[:, a["motor"], 0] = 1.0
    x = np.linalg.solve(z, rhs)[..., 0]
    nut = pl.spec.substructure_a()["nut"]
    # the direct solve is only as accurate as LAPACK's bound for a backward-stable LU,
    # ||dx|| <~ cond(Z) eps ||x|| (LAPACK Users' Guide section 4.4); with the free rotor
    # cond(Z) eps reaches 2e-7 here, so a flat 1e-8 would pass or fail with the build
    solve = np.linalg.cond(z) * np.finfo(float).eps * np.linalg.norm(x, axis=1)
    for got, want, scale in (
        (x[:, a["motor"]], pl.angle(s), 1.0),
        (x[:, nut] / g, pl.angle(s) * pl.slide(s), 1 / g),
        (x[:, n - 1] / g, pl.response(s)["tool_position"], 1 / g),
    ):
        assert np.all(np.abs(got - want) <= 1e-8 * np.abs(want) + solve * scale)


def test_needs_the_other_axis(axes, baseline, other):
    with pytest.raises(EffectError, match="other_axis_params"):
        hooked(axes, "z", (X, X.Params(coupling=0.1)))
    # with the other axis's mechanics in the context (the pipeline passes them) they
    # are derived
    pl = hooked(axes, "z", (X, X.Params(coupling=0.1)), machine=baseline)
    assert pl.spec.cross == coupled(axes, other, "z", coupling=0.1).spec.cross
    frfs = plant_frfs(baseline, "z", effects=[(X.EFFECT, {"coupling": 0.1})], omega=W)
    assert np.max(np.abs(frfs["tool_acceleration_x"])) > 0
    # stacking: the lower slide carries the upper one, so its mass is the larger
    with pytest.raises(EffectError, match="must be larger"):
        hooked(axes, "z", (X, X.Params(**{**other["z"], "other_mass": 400.0})))


def test_composes_with_the_rigid_body_modes(axes, other):
    from slides.effects import hydrostatics as H

    both = coupled(axes, other, "x", base=[(H, H.Params())])
    assert both.spec.rigid_body is not None and both.spec.cross is not None


def test_registered():
    eff = registry.get("cross_coupling", "cross_coupling.other_axis.v1")
    assert eff is X.EFFECT and eff.source and eff.signature and eff.needs and eff.structure
    eff.validate_params({})


def test_yaml_switches_it_on(design_yaml, baseline_result, other):
    def mode(n):
        o = other[n]
        return (
            f"{{other_frequency: {o['other_frequency']:.3f} Hz, "
            f"other_damping_ratio: {o['other_damping_ratio']:.4f}, "
            f"other_mass: {o['other_mass']:.1f} kg}}"
        )

    m = design_yaml(
        f"""
        effects:
          cross_coupling:
            name: cross_coupling.other_axis.v1
            params:
              coupling: 0.1
              z: {mode("z")}
              x: {mode("x")}
        """
    )
    r = evaluate(m)
    assert r.stable
    for name, a in r.axes.items():
        assert a.plant.spec.cross.frequency_hz == pytest.approx(
            other[name]["other_frequency"], rel=1e-4
        )
        # a 1-2 % anti-resonance/resonance pair near 108 or 184 Hz, above the ~50 Hz loop
        assert a.cutoff_hz == pytest.approx(baseline_result.axes[name].cutoff_hz, abs=2.0)
