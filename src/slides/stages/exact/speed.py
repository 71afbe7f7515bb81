"""The speed-loop search: a coarse pool over the admissible box, then local refinement.

The speed loop is linear in kvp at a fixed Tn, so for each Tn of a log grid over the box
the kvp that meet the speed-loop margins are a union of intervals in closed form
(:func:`~slides.stages.exact.limits.gain_intervals`); the coarse pool samples each
interval on a log grid. Refinement is a bounded compass search on (ln kvp, ln Tn): each
level tries steps of one and two units along each axis from every seed at once (one
vectorised pass for all seeds of all designs), moves each seed to its best, and
shrinks the unit. The score is a row's cut-off at a fixed kxp, or its best cut-off
over kxp (:meth:`Bank.free`).
"""

from __future__ import annotations

import numpy as np

from slides.stages.exact.bank import Bank
from slides.stages.exact.limits import gain_intervals

#: Tn points of the coarse pool (log, over the box) and kvp points per feasible interval
POOL_TN, POOL_KVP = 14, 7
#: the compass's first steps in ln kvp and ln Tn, its shrink factor per level
STEP_KVP, STEP_TN, SHRINK = 0.16, 0.5, 0.4
#: the moves of one level, in units of the step: +-1 and +-2 along each axis
MOVES = np.array([[1, 0], [-1, 0], [2, 0], [-2, 0], [0, 1], [0, -1], [0, 2], [0, -2]], float)


def coarse_pool(bank: Bank, axes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``(axis, kvp, tn)`` of the coarse pool of each axis in ``axes``."""
    out = []
    for a in np.asarray(axes):
        tn = np.geomspace(*bank.tn_box[a], POOL_TN)
        unit = (1.0 + (bank.tv[a] / tn)[:, None] * bank.w[a]) * bank.apm[a]
        lim = bank.limits.take(np.array([a]))
        rows, lo, hi = gain_intervals(
            unit, lim.gain_margin_db[0], lim.speed_phase_margin_deg[0], *bank.kvp_box[a]
        )
        if not rows.size:
            continue
        t = np.linspace(0.0, 1.0, POOL_KVP)
        llo, lhi = np.log(lo) + 1e-9, np.log(hi) - 1e-9
        kvp = np.exp(llo[:, None] + t * (lhi - llo)[:, None]).ravel()
        out.append((np.full(kvp.size, a), kvp, np.repeat(tn[rows], POOL_KVP)))
    if not out:
        return np.zeros(0, int), np.zeros(0), np.zeros(0)
    return tuple(np.concatenate(x) for x in zip(*out, strict=True))


def compass(bank: Bank, ax, kvp, tn, best, score, *, levels: int, step=1.0):
    """Refine seeds ``(ax, kvp, tn)`` with scores ``best`` by the compass search.

    ``score(ax, kvp, tn, seed)`` scores candidate rows (``seed``: the index of the seed
    each row came from). ``step`` scales the first steps (:data:`STEP_KVP`,
    :data:`STEP_TN`). Returns the refined ``(kvp, tn, best)`` and every row tried
    ``(ax, kvp, tn, scores, seed)``.
    """
    lk, lt = np.log(kvp), np.log(tn)
    best = np.asarray(best, float).copy()
    ax = np.asarray(ax)
    n, m = ax.size, MOVES.shape[0]
    lo_k, hi_k = np.log(bank.kvp_box[ax, 0]), np.log(bank.kvp_box[ax, 1])
    lo_t, hi_t = np.log(bank.tn_box[ax, 0]), np.log(bank.tn_box[ax, 1])
    hk, ht = STEP_KVP * step, STEP_TN * step
    tried = []
    seed = np.repeat(np.arange(n), m)
    for _ in range(levels):
        ck = np.clip(lk[:, None] + hk * MOVES[:, 0], lo_k[:, None], hi_k[:, None])
        ct = np.clip(lt[:, None] + ht * MOVES[:, 1], lo_t[:, None], hi_t[:, None])
        rows_ax = np.repeat(ax, m)
        s = score(rows_ax, np.exp(ck).ravel(), np.exp(ct).ravel(), seed).reshape(n, m)
        tried.append((rows_ax, np.exp(ck).ravel(), np.exp(ct).ravel(), s.ravel(), seed))
        j = np.argmax(s, axis=1)
        i = np.arange(n)
        up = s[i, j] > best
        lk, lt = np.where(up, ck[i, j], lk), np.where(up, ct[i, j], lt)
        best = np.where(up, s[i, j], best)
        hk, ht = hk * SHRINK, ht * SHRINK
    return np.exp(lk), np.exp(lt), best, tried
