"""The speed loop's feasible set, and the coordinates the search moves in.

The speed loop is linear in kvp at a fixed Tn (``L_v = kvp (1 + Tv/Tn w) apm``), so at
each Tn the kvp that meet the speed-loop phase and gain margins are a union of
intervals in closed form (:func:`~slides.stages.exact.limits.gain_intervals`), cut to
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

from slides.stages.exact.limits import gain_intervals

#: Tn points of the closed-form scan over the box; Tn and u points of the coarse pool
SCAN_TN, POOL_TN, POOL_U = 64, 12, 7
#: a place this close to an interval's end is its end (just inside)
EDGE = 1e-9


def intervals(bank, ax, tn):
    """Feasible kvp intervals of rows ``(ax, tn)``: flat ``(row, lo, hi)``."""
    ax, tn = np.asarray(ax), np.asarray(tn, float)
    unit = (1.0 + (bank.tv[ax] / tn)[:, None] * bank.w[ax]) * bank.apm[ax]
    lim = bank.limits.take(ax)
    return gain_intervals(
        unit, lim.gain_margin_db, lim.speed_phase_margin_deg, bank.kvp_box[ax, 0], bank.kvp_box[ax, 1]
    )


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
    dist = np.where(lx < np.log(lo), np.log(lo) - lx, np.where(lx > np.log(hi), lx - np.log(hi), 0.0))
    dist = np.where(np.isfinite(x), dist, -np.log(hi / lo))  # no hint: the widest first
    order = np.lexsort((dist, rows))
    r = rows[order]
    first = np.r_[True, r[1:] != r[:-1]]
    out_lo[r[first]], out_hi[r[first]] = lo[order][first], hi[order][first]
    return out_lo, out_hi


def kvp_at(lo, hi, u):
    """kvp at place ``u`` in [lo, hi] (log), just inside the ends."""
    u = np.clip(u, EDGE, 1.0 - EDGE)
    return np.exp(np.log(lo) + u * np.log(hi / lo))


def place(lo, hi, kvp):
    """The place ``u`` of ``kvp`` in [lo, hi] (log), clipped to [0, 1]."""
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.log(kvp / lo) / np.log(hi / lo)
    return np.clip(np.where(np.isfinite(u), u, 0.5), 0.0, 1.0)


def coarse_pool(bank, axes):
    """Rows ``(axis, kvp, tn, lo, hi)`` of the coarse pool of each axis in ``axes`` (``lo``,
    ``hi``: the feasible kvp interval each row lies in)."""
    axes = np.asarray(axes)
    if not axes.size:
        return tuple(np.zeros(0, t) for t in (int, float, float, float, float))
    scan = np.stack([np.geomspace(*bank.tn_box[a], SCAN_TN) for a in axes])  # (axes, scan)
    sa = np.repeat(axes, SCAN_TN)
    rows, lo, hi = intervals(bank, sa, scan.ravel())
    feasible = np.zeros(sa.size, bool)
    feasible[rows] = True
    feasible = feasible.reshape(axes.size, SCAN_TN)
    out = []
    for i, a in enumerate(axes):
        idx = np.flatnonzero(feasible[i])
        if not idx.size:
            continue
        if idx.size > POOL_TN:  # spread over the feasible scan points
            idx = idx[np.unique(np.round(np.linspace(0, idx.size - 1, POOL_TN)).astype(int))]
        flat = i * SCAN_TN + idx
        sel = np.isin(rows, flat)
        r, l, h = rows[sel], lo[sel], hi[sel]
        u = np.linspace(0.0, 1.0, POOL_U)
        kv = kvp_at(np.repeat(l, POOL_U), np.repeat(h, POOL_U), np.tile(u, r.size))
        out.append(
            (
                np.full(kv.size, a),
                kv,
                np.repeat(scan.ravel()[r], POOL_U),
                np.repeat(l, POOL_U),
                np.repeat(h, POOL_U),
            )
        )
    if not out:
        return tuple(np.zeros(0, t) for t in (int, float, float, float, float))
    return tuple(np.concatenate(x) for x in zip(*out, strict=True))
