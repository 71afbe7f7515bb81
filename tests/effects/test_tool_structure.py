"""tool_structure.tool_mode.v1: eq. 2.5 with a tool mode on the slide."""

from __future__ import annotations

import numpy as np
import pytest

from slides.effects import tool_structure as TS
from slides.effects import torsion as T
from slides.physics import drive
from slides.physics import substructure as sub
from slides.pipeline import evaluate, plant_frfs

from .conftest import hooked

W = 2 * np.pi * np.geomspace(1.0, 3000.0, 200)


def tool_plant(axes, name, **params):
    return hooked(axes, name, (TS, TS.Params(**params)))


def substructured(mech, y22b, y32b, omega):
    """Eq. 2.5 with the analytic substructure A of eq. 2.8/2.9: force on the shaft -> tool."""
    s = 1j * np.asarray(omega, float)
    n21, n22, den = drive.substructure_a(mech.m1, mech.m2a, mech.k, mech.c)
    y21a = np.polyval(n21, s) / np.polyval(den, s)
    y22a = np.polyval(n22, s) / np.polyval(den, s)
    return y32b / (y22a + y22b) * y21a


@pytest.mark.parametrize("name", ["z", "x"])
def test_massless_tool_is_the_rigid_slide(axes, name):
    # identity: eq. 2.5 with Y22B = 1/(m2b s^2) is the two-mass plant (§2.2.4: "the
    # outcome equals the transfer function from motor torque to slide position"); 1e-10:
    # the join and the matrix solve are exact up to rounding
    _, _, p0 = axes[name]
    pl = tool_plant(axes, name, mass_fraction=0.0, frequency=305.0, damping_ratio=0.03)
    s = 1j * W
    assert pl.angle(s) == pytest.approx(p0.angle(s), rel=1e-10)
    assert pl.slide(s) == pytest.approx(p0.slide(s), rel=1e-10)
    # a massless tool still has its mode relative to the slide (the frequency is
    # sqrt(k_t/m_t)): it follows the slide through the base-excitation transfer H
    w0, z0 = 2 * np.pi * 305.0, 0.03
    h = (w0**2 + 2 * z0 * w0 * s) / (s**2 + 2 * z0 * w0 * s + w0**2)
    assert pl.response(s)["tool_position"] == pytest.approx(
        h * p0.angle(s) * p0.slide(s), rel=1e-10
    )


def test_matches_the_thesis_substructuring_function(axes):
    # substructured() is eq. 2.5 with eq. 2.8/2.9 (force on the shaft in);
    # fed the same substructure B it must give the effect's tool FRF (per torque, * 2pi/l)
    ax, mech, _ = axes["z"]
    mu, f, zeta = 0.05, 305.0, 0.03
    pl = tool_plant(axes, "z", mass_fraction=mu, frequency=f, damping_ratio=zeta)
    y22b, y32b = sub.tool_mode_receptances(
        1j * W, (1 - mu) * mech.m2b, mu * mech.m2b, 2 * np.pi * f, zeta
    )
    ref = substructured(mech, y22b, y32b, W) * (2 * np.pi / mech.lead)
    assert pl.response(1j * W)["tool_position"] == pytest.approx(ref, rel=1e-8)


def test_tool_mode_seen_at_the_tool_not_at_the_motor(axes):
    # thesis §3.1: the ~305 Hz mode "can only be seen at the turning tool"
    _, _, p0 = axes["z"]
    pl = tool_plant(axes, "z", mass_fraction=0.05, frequency=305.0, damping_ratio=0.03)
    f = np.linspace(250.0, 360.0, 441)
    s = 2j * np.pi * f
    ratio = np.abs(pl.response(s)["tool_position"] / (pl.angle(s) * pl.slide(s)))  # tool / slide
    assert f[np.argmax(ratio)] == pytest.approx(305.0, rel=0.02)
    assert ratio.max() > 10  # 1 / (2 zeta) = 16.7 for a held slide
    motor = np.abs(pl.angle(s) / p0.angle(s))
    assert np.all(np.abs(20 * np.log10(motor)) < 1.5)  # < 1.5 dB on the motor side
    # low frequency: the tool follows the slide (§3.3.1: amplification -> 1.0)
    s0 = 2j * np.pi * 5.0
    assert abs(pl.response(s0)["tool_position"] / (pl.angle(s0) * pl.slide(s0))) == pytest.approx(
        1.0, abs=1e-3
    )


def test_composes_with_torsion(axes):
    pt = hooked(axes, "z", (T, T.Params(coupling_stiffness=1.65e4)))
    both = hooked(axes, "z", (T, T.Params(coupling_stiffness=1.65e4)), (TS, TS.Params()))
    assert both.spec.torsion == pt.spec.torsion and both.spec.tool is not None
    f = T.torsional_frequencies(both, above=400.0)
    assert f[0] == pytest.approx(T.torsional_frequencies(pt)[0], rel=2e-3)
    # and the tool mode is among the poles
    assert np.min(np.abs(both.modal_frequencies() - 305.0)) < 10.0


def test_yaml_switches_it_on(design_yaml, baseline_result):
    m = design_yaml(
        """
        effects:
          tool_structure:
            name: tool_structure.tool_mode.v1
            params: {axes: [z], frequency: 305 Hz, mass_fraction: 0.05, damping_ratio: 0.03}
        """
    )
    r = evaluate(m)
    assert r.stable
    assert r.axes["z"].plant.has_tool and not r.axes["x"].plant.has_tool
    # the tool mode sits well above the ~50 Hz loop: the cut-off moves by < 5 Hz
    assert r.axes["z"].cutoff_hz == pytest.approx(baseline_result.axes["z"].cutoff_hz, abs=5)
    frfs = plant_frfs(m, "z", omega=W)
    assert {"tool_position", "tool_acceleration"} <= set(frfs)
