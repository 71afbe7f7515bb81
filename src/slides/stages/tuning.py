"""Automatic P-PI tuning: maximise the position cut-off under fixed robustness limits.

Search (deterministic, vectorised over candidates):

1. a log grid of speed-loop gains, kvp from the rigid-body crossover
   kvp = 2 pi f_c J (f_c 15 Hz .. a quarter of the speed clock) times Tn (0.3-30 ms),
   all evaluated at once; candidates violating the speed-loop phase or gain margin
   are dropped;
2. for every surviving candidate at once, the largest kxp meeting the position-loop
   margins and the closed-loop peak limit, by bisection in log kxp (feasibility
   shrinks as kxp grows); the cut-off is taken at 0.6-1.0 of that limit;
3. a finer grid around the best candidate, then the same again;
4. the winner is re-evaluated on the dense grid with a Nyquist verdict; if it fails,
   the next best is taken.

Limits (``Tuning`` in the design) are the same for every configuration, so cut-offs
compare fairly. With ``kxp`` fixed (shared kxp, thesis ch. 4 assumption 7) only
steps 1, 3 and 4 run, at that kxp.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slides.model.design import Gains, Tuning
from slides.stages.closed_loop import (
    LoopBlocks,
    closed_loop,
    cutoff,
    margins,
    position_stage,
    speed_open_loop,
    speed_stage,
    verify_stability,
)

KXP_MIN, KXP_MAX = 5.0, 1500.0
BISECTIONS = 8
KXP_FRACTIONS = np.array([0.6, 0.75, 0.9, 1.0])


@dataclass(frozen=True)
class AxisTuning:
    """Outcome of tuning one axis; ``gains`` is None with ``reason`` when none is feasible."""

    gains: Gains | None
    cutoff_hz: float | None
    kxp_limit: float | None
    reason: str
    evaluations: int
    verified: tuple[bool, bool] | None = None


def _grid(blocks: LoopBlocks, n: int = 130):
    fv = 1.0 / blocks.speed_period
    return 2 * np.pi * np.geomspace(1.0, 0.5 * fv, n)


def _inertia(blocks: LoopBlocks) -> float:
    # T -> phi at low frequency is 1 / (J s^2): read J off the plant at a low frequency
    s = 1j * 2 * np.pi * 0.05
    return float(np.abs(1.0 / (blocks.plant.angle(s) * s**2)))


class _Evaluator:
    def __init__(self, blocks: LoopBlocks, limits: Tuning):
        self.b = blocks
        self.lim = limits
        self.omega = _grid(blocks)
        self.s = 1j * self.omega
        self.pre = blocks.precompute(self.s)
        self.n = 0

    def speed_ok(self, kvp, tn):
        _, lv = speed_open_loop(self.b, self.pre, self.s, kvp, tn)
        pm, gm, _ = margins(lv, self.omega)
        self.n += np.size(pm)
        return (pm >= self.lim.speed_phase_margin_deg) & (gm >= self.lim.gain_margin_db), pm, gm

    def speed_v(self, kvp, tn):
        """The speed stage's V for candidates (computed once, reused for every kxp)."""
        return speed_stage(self.b, self.pre, self.s, kvp, tn)[2]

    def position_v(self, v, kxp, *, with_cutoff=True):
        """(feasible, cutoff, detail) for speed stages ``v`` at their own ``kxp``."""
        lp, tp = position_stage(self.b, self.pre, v, kxp)
        pm, gm, _ = margins(lp, self.omega)
        if with_cutoff:
            fc, peak = cutoff(tp, self.omega)
        else:
            a = tp.real * tp.real + tp.imag * tp.imag
            fc, peak = None, 10 * np.log10(a.max(axis=-1))
        self.n += np.size(pm)
        ok = (
            (pm >= self.lim.position_phase_margin_deg)
            & (gm >= self.lim.gain_margin_db)
            & (peak <= self.lim.max_peak_db)
        )
        return ok, fc, (pm, gm, peak)

    def position(self, kvp, tn, kxp, *, with_cutoff=True):
        return self.position_v(self.speed_v(kvp, tn), kxp, with_cutoff=with_cutoff)

    def kxp_limit(self, v):
        """Largest feasible kxp per candidate (NaN where even KXP_MIN fails)."""
        n = v.shape[:-1]
        lo = np.full(n, np.log(KXP_MIN))
        hi = np.full(n, np.log(KXP_MAX))
        ok_lo, _, _ = self.position_v(v, np.exp(lo), with_cutoff=False)
        ok_hi, _, _ = self.position_v(v, np.exp(hi), with_cutoff=False)
        for _ in range(BISECTIONS):
            mid = 0.5 * (lo + hi)
            ok, _, _ = self.position_v(v, np.exp(mid), with_cutoff=False)
            lo = np.where(ok, mid, lo)
            hi = np.where(ok, hi, mid)
        lim = np.where(ok_hi, np.log(KXP_MAX), lo)
        return np.where(ok_lo, np.exp(lim), np.nan)

    def best_kxp(self, v, limit):
        """Best cut-off over fractions of each candidate's kxp limit."""
        k = limit[:, None] * KXP_FRACTIONS[None, :]
        ok, fc, _ = self.position_v(v[:, None, :], k)
        score = np.where(ok & np.isfinite(fc), fc, -np.inf)
        j = np.argmax(score, axis=1)
        rows = np.arange(len(limit))
        return k[rows, j], score[rows, j]


def _speed_grid(j, fv, n_fc=16, n_tn=8):
    fc = np.geomspace(15.0, min(0.25 * fv, 3000.0), n_fc)
    kvp = 2 * np.pi * fc * j
    tn = np.geomspace(0.3e-3, 30e-3, n_tn)
    kk, tt = np.meshgrid(kvp, tn, indexing="ij")
    return kk.ravel(), tt.ravel()


def _local_grid(kvp, tn, step_k, step_t, n=5):
    fk = np.exp(np.linspace(-step_k, step_k, n))
    ft = np.exp(np.linspace(-step_t, step_t, n))
    kk, tt = np.meshgrid(kvp * fk, tn * ft, indexing="ij")
    return kk.ravel(), tt.ravel()


def _why_none(ev: _Evaluator, kvp, tn, ok_v, pm_v, gm_v) -> str:
    lim = ev.lim
    if not ok_v.any():
        return (
            "no stable tuning: speed loop cannot reach phase margin "
            f">= {lim.speed_phase_margin_deg:g} deg and gain margin >= {lim.gain_margin_db:g} dB "
            f"(best found {np.nanmax(pm_v):.0f} deg, {np.nanmax(np.where(np.isfinite(gm_v), gm_v, -99)):.1f} dB)"
        )
    k, t = kvp[ok_v], tn[ok_v]
    _, _, (pm, gm, peak) = ev.position(k, t, np.full(k.shape, KXP_MIN), with_cutoff=False)
    fails = []
    if not (pm >= lim.position_phase_margin_deg).any():
        fails.append(f"position phase margin >= {lim.position_phase_margin_deg:g} deg")
    if not (gm >= lim.gain_margin_db).any():
        fails.append(f"position gain margin >= {lim.gain_margin_db:g} dB")
    if not (peak <= lim.max_peak_db).any():
        fails.append(f"closed-loop peak <= {lim.max_peak_db:g} dB (best {np.min(peak):.1f} dB)")
    return "no stable tuning: " + ("; ".join(fails) or "no gain set meets all limits at once")


def tune_axis(blocks: LoopBlocks, limits: Tuning, *, kxp: float | None = None) -> AxisTuning:
    """Tune one axis; with ``kxp`` given, only the speed loop is tuned at that kxp."""
    ev = _Evaluator(blocks, limits)
    j = _inertia(blocks)
    fv = 1.0 / blocks.speed_period
    kvp, tn = _speed_grid(j, fv)
    ok_v, pm_v, gm_v = ev.speed_ok(kvp, tn)
    if not ok_v.any():
        return AxisTuning(None, None, None, _why_none(ev, kvp, tn, ok_v, pm_v, gm_v), ev.n)

    def score(k, t):
        okv, _, _ = ev.speed_ok(k, t)
        k, t = k[okv], t[okv]
        if k.size == 0:
            return k, t, np.array([]), np.array([]), np.array([])
        v = ev.speed_v(k, t)
        if kxp is None:
            lim = ev.kxp_limit(v)
            good = np.isfinite(lim)
            k, t, lim, v = k[good], t[good], lim[good], v[good]
            if k.size == 0:
                return k, t, lim, lim, lim
            kx, fc = ev.best_kxp(v, lim)
        else:
            kx = np.full(k.shape, kxp)
            ok, fc, _ = ev.position_v(v, kx)
            fc = np.where(ok & np.isfinite(fc), fc, -np.inf)
            lim = kx
        return k, t, kx, fc, lim

    k, t, kx, fc, lim = score(kvp, tn)
    if k.size == 0 or not np.isfinite(fc).any() or np.nanmax(fc) == -np.inf:
        return AxisTuning(None, None, None, _why_none(ev, kvp, tn, ok_v, pm_v, gm_v), ev.n)
    # refine around the best few (the cut-off surface has several ridges), then the best
    for top, step in ((3, np.log(1.6)), (1, np.log(1.25))):
        picks = np.argsort(-fc)[:top]
        grids = [_local_grid(k[i], t[i], step, step) for i in picks if np.isfinite(fc[i])]
        if not grids:
            break
        k2, t2, kx2, fc2, lim2 = score(
            np.concatenate([g[0] for g in grids]), np.concatenate([g[1] for g in grids])
        )
        if k2.size:
            k, t, kx, fc, lim = (
                np.r_[k, k2],
                np.r_[t, t2],
                np.r_[kx, kx2],
                np.r_[fc, fc2],
                np.r_[lim, lim2],
            )
    order = np.argsort(-fc)
    for i in order[:8]:
        if not np.isfinite(fc[i]):
            break
        sv, sp = verify_stability(blocks, k[i], t[i], kx[i])
        if sv and sp:
            g = Gains(kxp=float(kx[i]), kvp=float(k[i]), tn=float(t[i]))
            return AxisTuning(g, float(fc[i]), float(lim[i]), "tuned", ev.n, (sv, sp))
    return AxisTuning(
        None, None, None, "no stable tuning: no candidate passed the Nyquist check", ev.n
    )


@dataclass(frozen=True)
class MachineTuning:
    """Per-axis tuned gains with the shared kxp; ``limiting_axis`` sets kxp."""

    axes: dict
    own: dict
    shared_kxp: float | None
    limiting_axis: str | None
    reason: str


def tune_machine(blocks: dict[str, LoopBlocks], limits: Tuning) -> MachineTuning:
    """Tune each axis alone, share the lower kxp (assumption 7), re-tune the other axis."""
    own = {name: tune_axis(b, limits) for name, b in blocks.items()}
    if not limits.shared_kxp:
        return MachineTuning(own, own, None, None, "independent kxp")
    bad = [n for n, t in own.items() if t.gains is None]
    if bad:
        return MachineTuning(own, own, None, bad[0], f"axis {bad[0]}: {own[bad[0]].reason}")
    limiting = min(own, key=lambda n: own[n].gains.kxp)
    kxp = own[limiting].gains.kxp
    out = {}
    for name, b in blocks.items():
        out[name] = own[name] if name == limiting else tune_axis(b, limits, kxp=kxp)
    return MachineTuning(out, own, kxp, limiting, "shared kxp")


def evaluate_tuned(blocks: LoopBlocks, tuning: AxisTuning, *, omega=None):
    """The closed loop at the tuned gains (None when there are none)."""
    if tuning.gains is None:
        return None
    return closed_loop(blocks, tuning.gains, omega=omega, verified=tuning.verified)
