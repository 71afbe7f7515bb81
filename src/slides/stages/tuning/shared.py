"""The shared kxp (thesis ch. 4 assumption 7): one kxp for a machine's axes.

Each axis's coarse pool gives its envelope ``fc_a(kxp)``, its best cut-off over the
pool's speed loops at each kxp of a common grid, and the speed loop that reaches it.
The machine's cut-off is ``max over kxp of min over axes of fc_a(kxp)``, which cannot
exceed the weakest axis's own optimum (its best cut-off with kxp free). So:

1. *Own-limited*: the weakest axis's own optimum, with each other axis's speed loop
   refined at that kxp (kxp fixed). If every other axis reaches at least the weakest
   one's cut-off there, that is the machine's optimum, exactly.
2. Otherwise the axes are searched together (:func:`slides.stages.tuning.compass.descend`
   on groups of the machine's axes, the kxp exact for every state) from two starts: the
   kxp of the grid where the envelopes' minimum is best (every feasible interval of
   kxp is on the grid: the cut-off is not monotone in kxp) with the pool's speed loops
   there, and the own-limited attempt.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slides.stages.tuning.bank import Bank
from slides.stages.tuning.speed import coarse_pool

#: the envelopes' common kxp grid: points over the widest box of the call
KGRID = 48
#: starts of an axis's own search: the pool's best speed loops in this many basins of
#: Tn, a basin at least a factor BASIN in Tn from the others (an axis can have a short-
#: and a long-Tn optimum a few per cent apart, and the pool cannot tell which is better)
OWN_STARTS, BASIN = 2, 2.0
#: a further basin starts only when its pool score is within this part of the best's (0:
#: always; 0.9 lost 0.2-0.5 % on Table 4.1 cells for 10 % of the own searches' time)
OWN_WITHIN = 0.0
#: pool rows per axis kept as starts of the search for its largest admissible kxp
TOP_SEEDS = 4


@dataclass(frozen=True)
class Pool:
    """Each axis's coarse pool on the kxp grid (:func:`pool_envelopes`).

    ``own[a, s]``: the pool's best ``(kvp, tn)`` in each of :data:`OWN_STARTS` basins
    (the best, then the best whose Tn lies a factor :data:`BASIN` or more from every
    earlier one, if its score is within :data:`OWN_WITHIN` of the best's; NaN: none);
    ``env[a, j]``: the best cut-off at ``kgrid[j]``, ``theta[a, j]`` its ``(kvp, tn)``;
    ``count[a]``: the pool's rows; ``top[a]``: the largest kxp any pool row admits, and
    ``top_seeds[a]`` the ``(kvp, tn)`` of the :data:`TOP_SEEDS` rows that admit the
    largest (the starts of the search for the axis's kxp limit); ``theta_alt[a, j]``: the
    best row at ``kgrid[j]`` whose Tn lies a factor :data:`BASIN` or more from
    ``theta[a, j]``'s (NaN: none), a start in the other basin of Tn.
    """

    kgrid: np.ndarray
    own: np.ndarray
    env: np.ndarray
    theta: np.ndarray
    count: np.ndarray
    top: np.ndarray
    top_seeds: np.ndarray
    theta_alt: np.ndarray


def pool_envelopes(bank: Bank) -> Pool:
    """Each axis's coarse pool on the kxp grid (:class:`Pool`)."""
    n = len(bank)
    kgrid = np.geomspace(bank.kxp_box[:, 0].min(), bank.kxp_box[:, 1].max(), KGRID)
    ax, kvp, tn, _, _ = coarse_pool(bank, np.arange(n))
    scores = np.full((ax.size, kgrid.size), -np.inf)
    row_top = np.full(ax.size, -np.inf)
    for rows, gl in bank.passes(ax, kvp, tn):
        # only the grid's gains each row admits
        r, j = np.nonzero((kgrid >= gl.kmin[:, None]) & (kgrid <= gl.kup[:, None]))
        sc = np.full((rows.size, kgrid.size), -np.inf)
        sc[r, j] = gl.score(r, kgrid[j])
        scores[rows] = sc
        valid = np.arange(gl.iv_hi.shape[1]) < gl.iv_count[:, None]
        row_top[rows] = np.max(np.where(valid, gl.iv_hi, -np.inf), axis=1)
    best_row = scores.max(axis=1)
    own = np.full((n, OWN_STARTS, 2), np.nan)
    env = np.full((n, kgrid.size), -np.inf)
    theta = np.full((n, kgrid.size, 2), np.nan)
    theta_alt = np.full((n, kgrid.size, 2), np.nan)
    count = np.bincount(ax, minlength=n)
    top = np.full(n, -np.inf)
    top_seeds = np.full((n, TOP_SEEDS, 2), np.nan)
    for a in range(n):
        sel = np.flatnonzero(ax == a)
        if not sel.size:
            continue
        by_top = sel[np.argsort(-row_top[sel], kind="stable")][:TOP_SEEDS]
        by_top = by_top[np.isfinite(row_top[by_top])]
        if by_top.size:
            top[a] = row_top[by_top[0]]
            top_seeds[a, : by_top.size] = np.c_[kvp[by_top], tn[by_top]]
        picked: list = []
        for i in sel[np.argsort(-best_row[sel], kind="stable")]:
            if len(picked) == OWN_STARTS or not np.isfinite(best_row[i]):
                break
            if picked and best_row[i] < OWN_WITHIN * best_row[picked[0]]:
                break
            if all(abs(np.log(tn[i] / tn[p])) >= np.log(BASIN) for p in picked):
                own[a, len(picked)] = kvp[i], tn[i]
                picked.append(i)
        j = np.argmax(scores[sel], axis=0)
        env[a] = scores[sel][j, np.arange(kgrid.size)]
        theta[a] = np.c_[kvp[sel][j], tn[sel][j]]
        # the best row of another basin of Tn at each kxp (a factor BASIN from the best's)
        far = np.abs(np.log(tn[sel][:, None] / tn[sel][j][None, :])) >= np.log(BASIN)
        sc2 = np.where(far, scores[sel], -np.inf)
        j2 = np.argmax(sc2, axis=0)
        ok = np.isfinite(sc2[j2, np.arange(kgrid.size)])
        theta_alt[a, ok] = np.c_[kvp[sel][j2], tn[sel][j2]][ok]
    return Pool(kgrid, own, env, theta, count, top, top_seeds, theta_alt)


def nearest(kgrid, k) -> np.ndarray:
    """Index of the grid point nearest to each ``k`` (in ln)."""
    k = np.atleast_1d(np.asarray(k, float))
    return np.argmin(np.abs(np.log(kgrid)[None, :] - np.log(k)[:, None]), axis=1)


def envelope_starts(kgrid, env, theta, axes, n: int = 3, within: float = 0.0):
    """Up to ``n`` starts of the joint search: the grid kxp where the smallest envelope of
    ``axes`` is best, best first, with each axis's pool speed loop there (``(j, kvp,
    tn)``; none when no kxp is feasible for all). Two basins of an axis's speed loops
    (a short and a long Tn) can give nearly equal envelopes at neighbouring kxp, and the
    better one after refinement need not be the better one on the pool, so the next
    best kxp start too; a kxp whose speed loops equal a better one's adds nothing, and
    one whose smallest envelope is below ``within`` times the best's starts nothing."""
    e = np.min(env[axes], axis=0)
    f = np.where(np.isfinite(e), e, -np.inf)
    out, seen = [], []
    for j in np.argsort(-f, kind="stable"):
        if not np.isfinite(f[j]) or len(out) == n or (out and f[j] < within * f[out[0][0]]):
            break
        key = (tuple(theta[axes, j, 0]), tuple(theta[axes, j, 1]))
        if key in seen:
            continue
        seen.append(key)
        out.append((int(j), theta[axes, j, 0], theta[axes, j, 1]))
    return out
