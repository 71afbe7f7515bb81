"""Is a fitted unit the explanation? Evidence (BIC), signature (features) and contradictions.

A unit is **accepted** when three things hold (:func:`verdict`):

1. **evidence**: ``delta_bic = BIC_before - BIC_after >= bic_threshold`` with
   ``BIC = chi^2 + k ln n`` (:func:`slides.compare.optimiser.bic`);
2. **signature**: it explains a residual feature the model-free stage found
   (:mod:`.signatures`): it leaves at most ``halving`` of that feature's excess chi^2,
   in total *and* in the signal where the feature is strongest. A tool-side mode that
   dents a resonance strongest in the collocated motor FRF does not pass: it cannot
   change the motor signal, and the report says so. (Peak-only data have no FRF
   features; there the unit must remove ``min_explained`` of the excess chi^2 where it
   acts, :func:`explained_share`.)
3. **no contradiction**: no signal (motor, slide, tool) fits worse by more than
   ``worsening`` of the total excess chi^2 (and beyond noise): an effect that trades one
   misfit for another is not the missing physics.

A parameter that ends at a far bound of its physical range is a warning (the design
field it points at is reported, :attr:`Candidate.suspects`), never a veto.
"""

from __future__ import annotations

import math

import numpy as np

from slides.compare import optimiser as opt
from slides.compare.dataset import Dataset
from slides.compare.diagnose import signatures as sg
from slides.compare.diagnose.results import DiagnoseOptions
from slides.compare.metrics import octave_bands
from slides.compare.residuals import Evaluation


def explained_share(before: Evaluation, after: Evaluation, *, changed: float = 1.0) -> float:
    """Share of the excess chi^2 that a unit removes where it acts.

    The residuals the unit changes by more than ``changed`` sigma are where it acts; their
    excess over the noise floor is ``sum(r_before^2) - n_changed`` (a right model leaves
    about one sigma^2 per residual). The share is the drop of ``sum(r^2)`` there over that
    excess (0 when there is none).
    """
    if after.failed or before.failed or after.residuals.size != before.residuals.size:
        return -math.inf
    r0, r1 = before.residuals, after.residuals
    sel = np.abs(r1 - r0) > changed
    if not sel.any():
        return 0.0
    excess = float(np.sum(r0[sel] ** 2)) - int(sel.sum())
    if excess <= 0:
        return 0.0
    return float(np.sum(r0[sel] ** 2) - np.sum(r1[sel] ** 2)) / excess


def signal_excess(data: Dataset, ev: Evaluation) -> dict[str, tuple[float, int]]:
    """``{signal: (excess chi^2, points)}`` over every FRF point of each signal."""
    out: dict[str, list] = {s: [0.0, 0] for s in sg.SIGNALS}
    for i, item in enumerate(data.frfs):
        s = sg.signal_of(item.frf.output)
        if s not in out:
            continue
        exc, n = sg.excess(item, ev.frf_error[i], -math.inf, math.inf)
        out[s][0] += exc
        out[s][1] += n
    return {k: (v[0], v[1]) for k, v in out.items()}


def explains(feature: sg.Feature, data: Dataset, before: Evaluation, after: Evaluation, halving):
    """``(True, "")`` when ``after`` removes ``feature`` (module docstring), else
    ``(False, why)``."""
    b = sg.feature_excess(feature, data, before)
    a = sg.feature_excess(feature, data, after)
    tot_b, tot_a = sum(b.values()), sum(a.values())
    if tot_b <= 0:
        return False, "nothing left there"
    dom = max(b, key=b.get)
    if tot_a > halving * tot_b:
        return False, f"leaves {100 * tot_a / tot_b:.0f} % of it"
    if b[dom] > 0 and a[dom] > halving * b[dom]:
        return False, (
            f"leaves {100 * a[dom] / b[dom]:.0f} % of it in the {dom} signal, where it is strongest"
        )
    return True, ""


def contradictions(
    data: Dataset, before: Evaluation, after: Evaluation, opts: DiagnoseOptions
) -> list[str]:
    """Signals that fit worse with the unit than without it (module docstring)."""
    if after.failed:
        return [f"the model cannot be evaluated ({after.failed})"]
    b, a = signal_excess(data, before), signal_excess(data, after)
    total = sum(max(v[0], 0.0) for v in b.values())
    out = []
    for s in sg.SIGNALS:
        (eb, n), (ea, _) = b[s], a[s]
        if n == 0:
            continue
        rise = ea - eb
        if rise > opts.worsening * total and rise > sg.BAND_SIGMAS * math.sqrt(4 * n):
            out.append(f"fits the {s} FRFs worse (excess chi2 {max(eb, 0):.0f} -> {ea:.0f})")
    return out


def help_band(before: Evaluation, after: Evaluation) -> tuple[tuple[float, float] | None, str]:
    """Where the residuals fall most from ``before`` to ``after`` (1/3 octave)."""
    data = before.data
    if before.failed or after.failed or not data.frfs:
        return None, ""
    f_all = np.concatenate([i.frequency for i in data.frfs])
    best, best_drop, where = None, 0.0, ""
    for band in octave_bands(f_all.min(), f_all.max(), 3):
        drop, pairs = 0.0, {}
        for i, item in enumerate(data.frfs):
            eb, _ = sg.excess(item, before.frf_error[i], band.lo, band.hi)
            ea, _ = sg.excess(item, after.frf_error[i], band.lo, band.hi)
            d = eb - ea
            drop += d
            if d > 0:
                key = f"{item.frf.input} -> {item.frf.output}"
                pairs[key] = pairs.get(key, 0.0) + d
        if drop > best_drop:
            top = max(pairs.values()) if pairs else 0.0
            best = (band.lo, band.hi)
            best_drop = drop
            where = ", ".join(k for k, v in pairs.items() if v >= 0.25 * top)
    return best, where


def undetermined(r: opt.FitResult) -> list[int]:
    """Indices of parameters the data do not determine: a one-sigma uncertainty beyond a
    factor e (log scale) or a quarter of the range (linear scale)."""
    out = []
    for i, (p, v, sgm) in enumerate(zip(r.free, r.values, r.sigma, strict=True)):
        if not np.isfinite(sgm):
            out.append(i)
        elif p.scale == "log" and sgm > abs(v):
            out.append(i)
        elif p.scale == "linear" and sgm > 0.25 * (p.upper - p.lower):
            out.append(i)
    return out


def relative_sigma(r: opt.FitResult, i: int) -> float:
    p, v, sgm = r.free[i], r.values[i], r.sigma[i]
    if not np.isfinite(sgm):
        return math.inf
    return sgm / abs(v) if p.scale == "log" else 4 * sgm / (p.upper - p.lower)
