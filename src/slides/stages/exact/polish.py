"""The winner polished on the dense grid, then verified there (Nyquist and every limit).

The search grid is a subset of the dense grid, so its winner is close to the dense
grid's optimum but not on it: a limit that binds on the search grid is met with a little
slack, or missed by a little, on the dense grid. The polish repeats the last steps on
the dense grid with the same closed-form limits: a line search in ln kvp, then in ln Tn,
of each axis (the others held), each point scored by the best kxp for all axes at once
(:func:`~slides.stages.exact.bank.max_min`), so a limit that binds in kvp or Tn is met
as tightly as one in kxp (golden sections to 1e-6). The closed-form peak is read at the
grid points; the dense grid's peak refines the maximum by a parabola
(:func:`~slides.stages.closed_loop.peak_db`), so where that reads above the limit kxp
comes down by bisection until it holds (within :data:`PEAK_TOL_DB`). The result is
then checked by :func:`~slides.stages.closed_loop.closed_loops` with its own Nyquist
verdicts and :func:`~slides.stages.exact.problem.within_limits`.
"""

from __future__ import annotations

import numpy as np

from slides.stages.exact.bank import Bank, max_min

#: the line searches' half-widths in ln kvp and ln Tn, samples per round, rounds
SPAN_KVP, SPAN_TN = 0.04, 0.08
LINE_SAMPLES, LINE_ROUNDS = 9, 3
#: the peak met within this below its limit [dB] after the bisection in kxp
PEAK_TOL_DB = 0.005


def _bracket(parts):
    lo = np.max(np.vstack([rows.kmin[idx] for rows, idx in parts]), axis=0)
    hi = np.min(np.vstack([rows.kup[idx] for rows, idx in parts]), axis=0)
    return lo, hi


def snap_speed(bank: Bank, ax, kvp, tn) -> np.ndarray:
    """``kvp`` moved into the speed loop's feasible kvp on ``bank``'s grid at its Tn (the
    nearest end of the nearest feasible interval, just inside), per row; unchanged
    where it is feasible or where no kvp is."""
    from slides.stages.exact.limits import gain_intervals

    ax, kvp, tn = np.asarray(ax), np.asarray(kvp, float), np.asarray(tn, float)
    unit = (1.0 + (bank.tv[ax] / tn)[:, None] * bank.w[ax]) * bank.apm[ax]
    lim = bank.limits.take(ax)
    rows, lo, hi = gain_intervals(
        unit, lim.gain_margin_db, lim.speed_phase_margin_deg, bank.kvp_box[ax, 0], bank.kvp_box[ax, 1]
    )
    out = kvp.copy()
    if not rows.size:
        return out
    lo_in, hi_in = lo * (1 + 1e-9), hi * (1 - 1e-9)
    inside = (kvp[rows] >= lo) & (kvp[rows] <= hi)
    near = np.clip(kvp[rows], lo_in, hi_in)
    dist = np.abs(np.log(near / kvp[rows]))
    dist[inside] = 0.0
    order = np.lexsort((dist, rows))
    r, nr = rows[order], near[order]
    first = np.r_[True, r[1:] != r[:-1]]
    out[r[first]] = np.where(dist[order][first] == 0.0, kvp[r[first]], nr[first])
    return out


def line_searches(bank: Bank, axm: np.ndarray, theta: list[np.ndarray], k0: np.ndarray):
    """Polish groups (designs) on ``bank`` (the dense grid): ``axm`` (groups, axes) the
    bank axis of each machine axis, ``theta[q]`` (groups, 2) its (kvp, tn), ``k0`` the
    search's kxp. Returns the polished ``theta``, the best smallest cut-off and kxp."""
    ng, nq = axm.shape
    gi = np.arange(ng)
    th = [t.copy() for t in theta]
    for q in range(nq):  # each speed loop within its margins on this grid first
        th[q][:, 0] = snap_speed(bank, axm[:, q], th[q][:, 0], th[q][:, 1])
    cur = [bank.rows(axm[:, q], th[q][:, 0], th[q][:, 1]) for q in range(nq)]
    parts = [(c, gi) for c in cur]
    best, kbest = max_min(parts, *_bracket(parts))
    for coord, span in ((0, SPAN_KVP), (1, SPAN_TN)):
        box = bank.kvp_box if coord == 0 else bank.tn_box
        for q in range(nq):
            a = axm[:, q]
            centre = np.log(th[q][:, coord])
            half = np.full(ng, span)
            for _ in range(LINE_ROUNDS):
                t = np.linspace(-1.0, 1.0, LINE_SAMPLES)
                lx = np.clip(
                    centre[:, None] + half[:, None] * t,
                    np.log(box[a, 0])[:, None],
                    np.log(box[a, 1])[:, None],
                )
                kv = np.repeat(th[q][:, 0], LINE_SAMPLES)
                tt = np.repeat(th[q][:, 1], LINE_SAMPLES)
                if coord == 0:
                    kv = np.exp(lx).ravel()
                else:
                    tt = np.exp(lx).ravel()
                rows = bank.rows(np.repeat(a, LINE_SAMPLES), kv, tt)
                grp = np.repeat(gi, LINE_SAMPLES)
                pp = [(rows, np.arange(ng * LINE_SAMPLES))] + [
                    (cur[p], grp) for p in range(nq) if p != q
                ]
                sc, kk = max_min(pp, *_bracket(pp))
                sc = sc.reshape(ng, LINE_SAMPLES)
                j = np.argmax(sc, axis=1)
                up = sc[gi, j] > best
                if up.any():
                    th[q][up, coord] = np.exp(lx[gi, j])[up]
                    best = np.where(up, sc[gi, j], best)
                    kbest = np.where(up, kk.reshape(ng, LINE_SAMPLES)[gi, j], kbest)
                centre = np.log(th[q][:, coord])
                half = half * 2.0 / (LINE_SAMPLES - 1)
            cur[q] = bank.rows(a, th[q][:, 0], th[q][:, 1])
    parts = [(c, gi) for c in cur]
    best, kbest = max_min(parts, *_bracket(parts), samples=24, rounds=6)
    return th, best, kbest, cur
