"""hydrostatics.rigid_body.v1: the slide as a rigid body on its pads (thesis §1.2, §1.3).

The thesis keeps the Hembrug's pad stiffnesses and positions confidential (§2.1), so
nothing here compares with a thesis value: the checks are a hand calculation of eq.
1.1-1.8, textbook rigid-body frequencies, closed forms and identities.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from slides.effects import hydrostatics as H
from slides.effects import registry
from slides.effects import tool_structure as TS
from slides.effects import torsion as T
from slides.errors import EffectError
from slides.pipeline import evaluate, plant_frfs

from .conftest import hooked

W = 2 * np.pi * np.geomspace(10.0, 3000.0, 300)


def two_pad_params(feed, a=0.25, lam=2e8, m=100.0, j=(3.0, 4.0, 5.0), **kw):
    """Two pads acting along y on the centre line, at +-a along the feed."""
    pads = [{feed: -a, "direction": "y"}, {feed: a, "direction": "y"}]
    return H.Params(
        pads=pads,
        pad_stiffness=lam,
        mass=m,
        inertia={"x": j[0], "y": j[1], "z": j[2]},
        **kw,
    )


def test_eq_1_1_to_1_8_by_hand():
    # hand calculation (4 digits) for a 0.1 x 0.1 m pad, 10 mm walls (fig. 1.6 sizes),
    # 25 um gap, 40 bar, beta 0.5, ISO VG 46 at 40 degC (0.04 Pa s):
    # A_e = 0.09^2 = 8.100e-3 m^2 (1.1); F = 2e6 * 8.1e-3 = 1.620e4 N (1.2);
    # L_of = 0.36 m (1.3); R = 12 * 0.04 * 0.01 / (0.36 * 25e-6^3) = 8.533e11 Pa s/m^3 (1.4);
    # q = 2e6 / R = 2.344e-6 m^3/s (1.5); lambda = 3 F / t * 0.5 = 9.720e8 N/m (1.6);
    # C_oop = A_e^2 * 4e6 / q * 0.25 = 2.799e7 N s/m (1.7)
    geo = {"width": "100 mm", "length": "100 mm", "wall": "10 mm", "gap": "25 um"}
    oil = {"pump_pressure": "40 bar", "pressure_ratio": 0.5, "viscosity": "0.04 Pa*s"}
    p = H.EFFECT.validate_params({"pad": {**geo, **oil}, "damping": "pads"})
    lam, coop = H.pad_values(p)
    assert lam == pytest.approx(9.720e8, rel=5e-4)  # 4 printed digits
    assert coop == pytest.approx(2.799e7, rel=5e-4)


def test_eq_1_7_damping_is_beyond_critical_for_real_gaps(axes):
    # why damping: modal is the default: with eq. 1.7 a 20 um film damps every rigid-body
    # mode of the z slide beyond critical (no resonance would show at all)
    _, mech, _ = axes["z"]
    p = H.Params(pad=H.PadGeometry(), damping="pads")
    spec = H.rigid_body_spec(p, mech, "z")
    zeta = np.diag(np.array(spec.damping)) / (2 * np.array(spec.frequencies))
    assert np.all(zeta > 1.0)


@pytest.mark.parametrize(("feed", "rot"), [("z", 0), ("x", 2)])
def test_symmetric_two_pad_slide_textbook_frequencies(axes, feed, rot):
    # two pads 2a apart: bounce sqrt(2 lambda / m), pitch sqrt(2 lambda a^2 / J) about the
    # lateral axis (x for the z slide, z for the x slide); the other out-of-feed motions
    # are not held and are not modes. Identity (eq. 1.11/1.12): 1e-9.
    _, mech, _ = axes[feed]
    a, lam, m, j = 0.25, 2e8, 100.0, (3.0, 4.0, 5.0)
    spec = H.rigid_body_spec(two_pad_params(feed, a, lam, m, j), mech, feed)
    want = sorted([np.sqrt(2 * lam / m), np.sqrt(2 * lam * a**2 / j[rot])])
    assert spec.frequencies_hz * 2 * np.pi == pytest.approx(want, rel=1e-9)
    # mode shapes (eq. 1.12, mass-normalised eq. 1.13): pure y with 1/sqrt(m), pure rotation
    # with 1/sqrt(J)
    q = np.abs(np.array(spec.shapes))
    bounce, pitch = (0, 1) if want[0] == np.sqrt(2 * lam / m) else (1, 0)
    assert q[1, bounce] == pytest.approx(1 / np.sqrt(m), rel=1e-9)
    assert q[3 + rot, pitch] == pytest.approx(1 / np.sqrt(j[rot]), rel=1e-9)
    assert np.sum(q > 1e-9) == 2


def test_pitch_mode_at_the_tool_closed_form(axes):
    # free body of the z slide on two pads: the nut force F at depth h below the centre of
    # mass pitches it, J th'' + 2 zeta w J th' + 2 lambda a^2 th = -h F (moment about x);
    # the tool z_t ahead and h_t above moves by -z_t th in y and by h_t th in z. F is the
    # force of eq. 2.5 at the interface, m2b s^2 x2 for the rigid slide. Identity: 1e-9.
    ax, mech, p0 = axes["z"]
    a, lam, j, h, zt, ht, zeta = 0.25, 2e8, 5.0, 0.12, 0.2, 0.3, 0.04
    p = two_pad_params(
        "z", a, lam, j=(j, 4.0, 5.0), nut={"y": -h}, tool={"y": ht, "z": zt}, damping_ratio=zeta
    )
    pl = hooked(axes, "z", (H, p))
    s = 1j * W
    x2 = p0.angle(s) * p0.slide(s)
    f_nut = mech.m2b * s**2 * x2
    assert pl.response(s)["nut_force"] == pytest.approx(f_nut, rel=1e-9)
    w = np.sqrt(2 * lam * a**2 / j)
    theta = -h * f_nut / (j * (s**2 + 2 * zeta * w * s + w**2))
    r = pl.response(s)
    tool = {d: r[f"tool_position_{d}"] for d in "xyz"}
    assert tool["y"] == pytest.approx(-zt * theta, rel=1e-9)
    assert tool["z"] - x2 == pytest.approx(ht * theta, rel=1e-9)
    assert np.all(tool["x"] == 0)


@pytest.mark.parametrize("name", ["z", "x"])
def test_motor_and_slide_unchanged_modes_at_the_tool(axes, name):
    # the signature: resonances at the tool, none at the motor or the linear encoder
    # (one-way coupling; the structural route equals the two-mass rationals to rounding)
    ax, mech, p0 = axes[name]
    pl = hooked(axes, name, (H, H.Params()))
    s = 1j * W
    assert pl.angle(s) == pytest.approx(p0.angle(s), rel=1e-9)
    assert pl.slide(s) == pytest.approx(p0.slide(s), rel=1e-9)
    # the nut force's pitching mode shows at the tool along the feed (tool height x
    # rotation): the tool/slide ratio peaks at a rigid-body frequency
    f_modes = pl.spec.rigid_body.frequencies_hz
    f = np.geomspace(300.0, 2000.0, 4001)
    sf = 2j * np.pi * f
    ratio = np.abs(pl.response(sf)["tool_position"] / (pl.angle(sf) * pl.slide(sf)))
    f_peak = f[np.argmax(ratio)]
    assert np.min(np.abs(f_modes - f_peak) / f_modes) < 0.01  # zeta = 0.05: peak within 1 %
    assert ratio.max() > 1.5
    # and the modes are listed with the plant's
    assert set(np.round(f_modes, 6)) <= set(np.round(pl.modal_frequencies(), 6))


def test_nut_on_the_centre_of_mass_excites_no_rigid_body_mode(axes):
    # the nut force through the centre of mass has no moment: the tool moves with the
    # slide along the feed and not at all across it (identity)
    ax, mech, p0 = axes["x"]
    pl = hooked(axes, "x", (H, H.Params(nut={})))
    s = 1j * W
    r = pl.response(s)
    tool = {d: r[f"tool_position_{d}"] for d in "xyz"}
    assert tool["x"] == pytest.approx(p0.angle(s) * p0.slide(s), rel=1e-9)
    assert np.max(np.abs(tool["y"])) == 0 and np.max(np.abs(tool["z"])) == 0


def test_composes_with_torsion_and_the_tool_mode(axes):
    base = hooked(axes, "z", (T, T.Params()), (TS, TS.Params()))
    pl = hooked(axes, "z", (T, T.Params()), (TS, TS.Params()), (H, H.Params()))
    assert replace(pl.spec, rigid_body=None) == base.spec
    s = 1j * W
    assert pl.angle(s) == pytest.approx(base.angle(s), rel=1e-9)
    assert pl.slide(s) == pytest.approx(base.slide(s), rel=1e-9)
    # along the feed the tool is the tool mode's plus the rigid-body part
    extra = pl.spec.rigid_body.tool_per_nut_force(s)[:, 2] * pl.response(s)["nut_force"]
    assert pl.response(s)["tool_position"] == pytest.approx(
        base.response(s)["tool_position"] + extra, rel=1e-9
    )


def test_bad_pads_are_refused(axes):
    _, mech, _ = axes["z"]
    with pytest.raises(EffectError, match="feed"):
        H.rigid_body_spec(H.Params(pads=[{"direction": "z"}]), mech, "z")
    with pytest.raises(EffectError, match="not both"):
        H.EFFECT.validate_params({"pad": {}, "pad_stiffness": "1 GN/m"})
    with pytest.raises(EffectError, match="damping"):
        H.EFFECT.validate_params({"damping": "pads"})


def test_registered():
    eff = registry.get("hydrostatics", "hydrostatics.rigid_body.v1")
    assert eff is H.EFFECT and eff.source and eff.signature and eff.needs and eff.structure
    eff.validate_params({})


def test_yaml_switches_it_on(design_yaml, baseline_result):
    m = design_yaml(
        """
        effects:
          hydrostatics:
            name: hydrostatics.rigid_body.v1
            params:
              pad_stiffness: 600 MN/m
              damping_ratio: 0.05
              tool: {x: 300 mm, y: 250 mm, z: 150 mm}
              x: {mass: 119 kg, pad_spacing: 300 mm}
        """
    )
    r = evaluate(m)
    assert r.stable
    assert all(a.plant.spec.rigid_body is not None for a in r.axes.values())
    # motor and slide unchanged: the loop and its cut-off are the baseline's
    for name, a in r.axes.items():
        assert a.cutoff_hz == pytest.approx(baseline_result.axes[name].cutoff_hz, abs=0.5)
    frfs = plant_frfs(m, "z", omega=W)
    assert {"tool_acceleration_x", "tool_acceleration_y", "tool_acceleration_z"} <= set(frfs)
    # the tool 150 mm ahead of the z slide's centre of mass: its pitch shows in y
    assert np.max(np.abs(frfs["tool_acceleration_y"])) > 0
