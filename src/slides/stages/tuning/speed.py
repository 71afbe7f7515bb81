"""The speed loop's feasible set, and the coordinates the search moves in.

The speed loop is linear in kvp at a fixed Tn (``L_v = kvp (1 + Tv/Tn w) apm``), so at
each Tn the kvp that meet the speed-loop phase and gain margins are a union of
intervals in closed form (:func:`~slides.stages.tuning.limits.gain_intervals`), cut to
the admissible box. The search moves in ``(ln Tn, u)``: ``u`` in [0, 1] is the place
of ln kvp within the feasible interval at that Tn (the one holding the start, or the
nearest), so every candidate meets the speed-loop margins by construction, and a thin
feasible region (a lightly damped torsion mode leaves a narrow band of kvp, and only
for Tn above a threshold) is searched at the resolution it needs.

The coarse pool scans Tn finely over the box with the closed form alone, keeps the Tn
where some kvp is feasible, and samples the intervals of :data:`POOL_TN` of them
(spread in ln Tn) at :data:`POOL_U` places each.
"""

from __future__ import annotations

import numpy as np

from slides.stages.tuning.limits import gain_intervals

#: Tn points of the closed-form scan over the box, bisections of the feasible range's
#: start, Tn and u points of the coarse pool
SCAN_TN, ONSET_STEPS, POOL_TN, POOL_U = 24, 6, 12, 11
#: a move in Tn looks for its kvp interval within this factor of the current kvp
NEAR = 4.0
#: a kvp (or kxp) is kept this far inside an end of its feasible interval [ln], so that a
#: limit that binds there holds when the loop is evaluated again in double precision
INSIDE = 1e-5


def intervals(bank, ax, tn, near=None):
    """Feasible kvp intervals of rows ``(ax, tn)``: flat ``(row, lo, hi)``; ``near``: a
    kvp per row, the intervals wanted lie within :data:`NEAR` of it (fewer bands)."""
    ax, tn = np.asarray(ax), np.asarray(tn, float)
    real = bank.speed_w.real.dtype
    rho = (bank.tv[ax] / tn).astype(real)[:, None]
    # np.multiply, not an operator: a row reads the same in any batch (bank.Bank._limits)
    unit = np.multiply(1.0 + rho * bank.speed_w[ax], bank.speed_apm[ax])
    lim = bank.limits.take(ax)
    lo, hi = bank.kvp_box[ax, 0], bank.kvp_box[ax, 1]
    if near is not None:
        near = np.asarray(near, float)
        lo, hi = np.maximum(lo, near / NEAR), np.minimum(hi, near * NEAR)
    return gain_intervals(unit, lim.gain_margin_db, lim.speed_phase_margin_deg, lo, hi)


def pick(flat, n: int, near):
    """Per row, the interval of ``flat`` that holds ``near`` (a kvp), else the nearest in
    ln kvp: ``(lo, hi)``, NaN where the row has none. ``near`` NaN: the widest."""
    rows, lo, hi = flat
    out_lo = np.full(n, np.nan)
    out_hi = np.full(n, np.nan)
    if not rows.size:
        return out_lo, out_hi
    x = np.asarray(near, float)[rows]
    lx = np.log(np.where(np.isfinite(x), x, 1.0))
    dist = np.where(
        lx < np.log(lo), np.log(lo) - lx, np.where(lx > np.log(hi), lx - np.log(hi), 0.0)
    )
    dist = np.where(np.isfinite(x), dist, -np.log(hi / lo))  # no hint: the widest first
    order = np.lexsort((dist, rows))
    r = rows[order]
    first = np.r_[True, r[1:] != r[:-1]]
    out_lo[r[first]], out_hi[r[first]] = lo[order][first], hi[order][first]
    return out_lo, out_hi


def kvp_at(lo, hi, u):
    """kvp at place ``u`` in [lo, hi] (log), :data:`INSIDE` inside the ends (the middle of
    an interval narrower than that)."""
    llo, lhi = np.log(lo), np.log(hi)
    inside = np.minimum(INSIDE, 0.5 * (lhi - llo))
    return np.exp(np.clip(llo + u * (lhi - llo), llo + inside, lhi - inside))


def place(lo, hi, kvp):
    """The place ``u`` of ``kvp`` in [lo, hi] (log), clipped to [0, 1]."""
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.log(kvp / lo) / np.log(hi / lo)
    return np.clip(np.where(np.isfinite(u), u, 0.5), 0.0, 1.0)


def coarse_pool(bank, axes):
    """Rows ``(axis, kvp, tn, lo, hi)`` of the coarse pool of each axis in ``axes`` (``lo``,
    ``hi``: the feasible kvp interval each row lies in).

    Tn is scanned at :data:`SCAN_TN` log points over the box with the closed form; where
    the feasible range starts inside the box, its start is found by :data:`ONSET_STEPS`
    bisections (a torsion mode leaves a narrow band of kvp only above some Tn, and the
    best speed loop often sits just above it). The pool takes :data:`POOL_TN` of the
    feasible Tn (the start first, then spread in ln Tn) and :data:`POOL_U` places in
    each feasible interval there.
    """
    axes = np.asarray(axes)
    empty = tuple(np.zeros(0, t) for t in (int, float, float, float, float))
    if not axes.size:
        return empty
    scan = np.exp(
        np.linspace(np.log(bank.tn_box[axes, 0]), np.log(bank.tn_box[axes, 1]), SCAN_TN).T
    )
    feasible = _feasible(bank, np.repeat(axes, SCAN_TN), scan.ravel()).reshape(scan.shape)
    # the start of the feasible range, where it lies inside the box: bisection in ln Tn
    first = np.argmax(feasible, axis=1)
    inner = feasible.any(axis=1) & (first > 0)
    lo_t = np.log(scan[np.arange(axes.size), np.maximum(first - 1, 0)])
    hi_t = np.log(scan[np.arange(axes.size), first])
    for _ in range(ONSET_STEPS):
        mid = 0.5 * (lo_t + hi_t)
        ok = _feasible(bank, axes, np.exp(mid))
        hi_t, lo_t = np.where(ok, mid, hi_t), np.where(ok, lo_t, mid)
    onset = np.exp(hi_t)
    out_a, out_t = [], []
    for i, a in enumerate(axes):
        tns = scan[i, feasible[i]]
        if not tns.size:
            continue
        if inner[i]:
            tns = np.r_[onset[i], tns]
        if tns.size > POOL_TN:
            tns = tns[np.unique(np.round(np.linspace(0, tns.size - 1, POOL_TN)).astype(int))]
        out_a.append(np.full(tns.size, a))
        out_t.append(tns)
    if not out_a:
        return empty
    pa, pt = np.concatenate(out_a), np.concatenate(out_t)
    rows, lo, hi = intervals(bank, pa, pt)
    u = np.linspace(0.0, 1.0, POOL_U)
    kv = kvp_at(np.repeat(lo, POOL_U), np.repeat(hi, POOL_U), np.tile(u, rows.size))
    return (
        np.repeat(pa[rows], POOL_U),
        kv,
        np.repeat(pt[rows], POOL_U),
        np.repeat(lo, POOL_U),
        np.repeat(hi, POOL_U),
    )


def _feasible(bank, ax, tn) -> np.ndarray:
    """Some kvp of the box meets the speed-loop margins at ``tn``, per row."""
    rows, _, _ = intervals(bank, ax, tn)
    out = np.zeros(np.size(ax), bool)
    out[rows] = True
    return out
