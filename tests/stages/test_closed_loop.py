"""Closed-loop stage: margins, cut-off, Nyquist verdict, filters and the tuner."""

import control
import numpy as np
import pytest

from slides.model.design import Machine, Tuning
from slides.physics import control_blocks as cb
from slides.stages import tuning as tn
from slides.stages.closed_loop import cutoff, margins, nyquist_stable, smoothly_declining

W = 2 * np.pi * np.geomspace(0.01, 100, 4000)


@pytest.mark.parametrize("k", [0.5, 1.0, 3.0])
def test_margins_match_python_control(k):
    # a delay-free loop where control.stability_margins is exact (textbook check);
    # our crossing interpolation on a 4000-point log grid is good to ~0.1 deg / 0.05 dB
    sys = control.tf([k], [1, 3, 2, 0])
    gm_ref, pm_ref = control.stability_margins(sys)[:2]
    loop = sys(1j * W)
    pm, gm, _ = margins(loop, W)
    assert pm == pytest.approx(pm_ref, abs=0.1)
    assert gm == pytest.approx(20 * np.log10(gm_ref), abs=0.05)


def test_margins_vectorised_over_gains():
    ks = np.array([0.5, 1.0, 3.0])
    loop = ks[:, None] * control.tf([1], [1, 3, 2, 0])(1j * W)[None, :]
    pm, gm, _ = margins(loop, W)
    for i in range(len(ks)):
        p1, g1, _ = margins(loop[i], W)
        assert pm[i] == pytest.approx(p1) and gm[i] == pytest.approx(g1)
    assert np.all(np.diff(gm) < 0)  # more gain, less margin


def test_cutoff_minus_3db_of_first_order():
    # T = 1 / (s/wc + 1) crosses -3.01 dB at wc: -3 dB lies just below wc
    wc = 2 * np.pi * 10.0
    t = 1.0 / (1j * W / wc + 1)
    fc, peak = cutoff(t, W)
    assert fc == pytest.approx(10.0 * np.sqrt(10**0.3 - 1), rel=1e-3)
    assert peak == pytest.approx(0.0, abs=1e-3)


def test_cutoff_minus_180_deg_first():
    # a pure delay keeps |T| = 1 and reaches -180 deg at f = 1 / (2 tau) (thesis §4.1)
    tau = 0.01
    fc, _ = cutoff(np.exp(-1j * W * tau), W)
    assert fc == pytest.approx(1 / (2 * tau), rel=1e-3)


def test_nyquist_verdict_against_critical_gain():
    # L = K e^{-sT} / (s (tau s + 1)): stable iff K below the gain at the phase crossover
    t, tau = 0.01, 0.02

    def loop(k):
        return lambda s: k * np.exp(-s * t) / (s * (tau * s + 1))

    from scipy.optimize import brentq

    w180 = brentq(lambda w: -np.pi / 2 - w * t - np.arctan(w * tau) + np.pi, 1, 1e3)
    k_crit = w180 * np.sqrt(1 + (w180 * tau) ** 2)
    assert nyquist_stable(loop(0.95 * k_crit), omega_max=1e5, origin_poles=1)[0]
    stable, n = nyquist_stable(loop(1.05 * k_crit), omega_max=1e5, origin_poles=1)
    assert not stable and n != 0


def test_notch_depth_and_width():
    f, bw, depth = 900.0, 200.0, -20.0
    s = 1j * 2 * np.pi * np.array([f, f - bw / 2, f + bw / 2, 10.0])
    n = np.abs(cb.notch(s, f, bw, depth))
    assert 20 * np.log10(n[0]) == pytest.approx(depth, abs=1e-9)
    assert np.all(20 * np.log10(n[1:3]) > -3.5) and n[3] == pytest.approx(1.0, abs=1e-3)


def test_zoh_and_backward_difference_limits():
    s = 1j * 2 * np.pi * np.array([1e-6, 1.0])
    assert cb.zoh(s, 1e-3)[0] == pytest.approx(1.0)
    assert cb.backward_difference(s, 1e-3)[1] / s[1] == pytest.approx(1.0, rel=1e-2)


def test_smoothness_definition():
    bump = 1.0 / (1j * W / 20 + 1) * (1 + 0.5 / (1 + ((W - 2 * np.pi * 40) / 20) ** 2))
    assert not smoothly_declining(bump, W, 100)
    assert smoothly_declining(1.0 / (1j * W / 20 + 1), W, 100)


def test_no_stable_tuning_names_binding_limit(baseline_result):
    blocks = baseline_result.axes["z"].blocks
    t = tn.tune_axis(blocks, Tuning(speed_phase_margin_deg=89.0))
    assert t.gains is None
    assert t.reason.startswith("no stable tuning: speed loop cannot reach phase margin >= 89 deg")


def test_unreachable_position_limit(baseline):
    data = baseline.model_dump()
    # a P position loop with dead time cannot reach 89.9 deg phase margin at any kxp
    data["tuning"]["position_phase_margin_deg"] = 89.9
    from slides.pipeline import evaluate

    r = evaluate(Machine.model_validate(data))
    assert r.axes["z"].cutoff_hz is None and r.cutoff_hz is None
    assert "position phase margin >= 89.9 deg" in " ".join(r.problems())


@pytest.mark.slow
def test_tuner_near_brute_force_optimum(baseline_result):
    # the tuner's coarse-to-fine search against a dense brute-force grid of the same
    # objective (40 kvp x 20 Tn x 60 kxp): it must reach 98 % of the dense optimum
    blocks = baseline_result.axes["z"].blocks
    lim = Tuning()
    ev = tn.Evaluator(blocks, lim)
    j = tn.rigid_inertia(blocks)
    kvp = 2 * np.pi * np.geomspace(15, 2000, 40) * j
    tnn = np.geomspace(0.3e-3, 30e-3, 20)
    kk, tt = [a.ravel() for a in np.meshgrid(kvp, tnn, indexing="ij")]
    okv, _, _ = ev.speed_ok(kk, tt)
    v = ev.speed_v(kk[okv], tt[okv])
    kxp = np.geomspace(5, 1500, 60).astype(np.float32)
    best = -np.inf
    for chunk in np.array_split(np.arange(v.shape[0]), 8):
        ok, fc, _ = ev.position_v(v[chunk][:, None, :], np.broadcast_to(kxp, (len(chunk), 60)))
        best = max(best, float(np.max(np.where(ok & np.isfinite(fc), fc, -np.inf))))
    tuned = tn.tune_axis(blocks, lim)
    assert tuned.cutoff_hz >= 0.98 * best
