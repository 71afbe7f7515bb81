"""The axes of one tuning call, stacked, and the evaluation of candidate speed loops on them.

A candidate is a row ``(axis, kvp, Tn)``: its speed loop on the axis's grid, checked
against the speed-loop margins, and its closed-form position-loop limits and cut-off in
kxp (:class:`~slides.stages.exact.limits.GainLimits`). Rows of many axes (of many
designs, any clocks) are evaluated in one vectorised pass: every axis's grid is padded
to the longest by repeating its last point, which reads the same. Passes are split into
chunks of rows within the memory budget, and every row's arithmetic is its own, so a
row gives the same answer in any batch.
"""

from __future__ import annotations

import numpy as np

from slides.stages.exact.grid import AxisPieces
from slides.stages.exact.limits import GainLimits, RowLimits
from slides.stages.exact.problem import Box

#: bytes one candidate row costs per grid point in a pass (the loops, the limits'
#: temporaries and the tables a pass keeps for its queries), measured with tracemalloc
ROW_POINT_BYTES = 400


class Bank:
    """Distinct axes ``(pieces, limits)`` stacked for row-wise evaluation.

    ``evaluations[a]`` counts the candidate speed loops evaluated on axis ``a``.
    """

    def __init__(self, pieces: list[AxisPieces], limits: list, memory_budget: int):
        n = max(p.omega.size for p in pieces)

        def stack(name):
            rows = []
            for p in pieces:
                a = np.asarray(getattr(p, name))
                rows.append(np.concatenate((a, np.repeat(a[-1:], n - a.size))))
            return np.stack(rows)

        self.pieces = pieces
        self.npts = n
        self.omega = stack("omega")
        self.w, self.apm, self.aps = stack("w"), stack("apm"), stack("aps")
        self.g_hold, self.h_hold = stack("g_hold"), stack("h_hold")
        self.tv = np.array([p.speed_period for p in pieces])
        self.tunings = list(limits)
        self.limits = RowLimits(limits)
        self.boxes = [Box.of(p.blocks, lim) for p, lim in zip(pieces, limits, strict=True)]
        self.kxp_box = np.array([b.kxp for b in self.boxes])
        self.kvp_box = np.array([b.kvp for b in self.boxes])
        self.tn_box = np.array([b.tn for b in self.boxes])
        self.evaluations = np.zeros(len(pieces), np.int64)
        self.chunk = max(16, int(memory_budget // (2 * ROW_POINT_BYTES * n)))

    def __len__(self) -> int:
        return len(self.pieces)

    # --- one pass over candidate rows ----------------------------------------------------
    def _limits(self, ax, kvp, tn) -> GainLimits:
        """The limits of rows ``(ax, kvp, tn)`` (one chunk). Every candidate the searches
        make meets the speed-loop margins by construction (its kvp lies in the closed-form
        feasible interval at its Tn, :mod:`slides.stages.exact.speed`); a NaN kvp (no
        feasible one) gets no admissible kxp."""
        bad = ~(np.isfinite(kvp) & np.isfinite(tn))
        kvp, tn = np.where(bad, 1.0, kvp), np.where(bad, 1.0, tn)
        c = kvp[:, None] * (1.0 + (self.tv[ax] / tn)[:, None] * self.w[ax])
        one = 1.0 + c * self.apm[ax]
        v = c * self.aps[ax]
        v *= one.conj()
        v *= 1.0 / (one.real * one.real + one.imag * one.imag)
        lim = self.limits.take(ax)
        kmin, kmax = self.kxp_box[ax, 0], np.where(bad, 0.0, self.kxp_box[ax, 1])
        np.add.at(self.evaluations, ax, 1)
        return GainLimits(v * self.g_hold[ax], v * self.h_hold[ax], self.omega[ax], lim, kmin, kmax)

    def passes(self, ax, kvp, tn):
        """``(rows, GainLimits)`` per chunk of the candidate rows."""
        ax, kvp, tn = np.asarray(ax), np.asarray(kvp, float), np.asarray(tn, float)
        for a in range(0, ax.size, self.chunk):
            sl = slice(a, a + self.chunk)
            yield np.arange(a, min(a + self.chunk, ax.size)), self._limits(ax[sl], kvp[sl], tn[sl])

    def rows(self, ax, kvp, tn) -> GainLimits:
        """The limits of candidate rows, kept for queries (built in chunks, then joined)."""
        return GainLimits.concat([gl for _, gl in self.passes(ax, kvp, tn)])

    # --- what the searches ask -------------------------------------------------------------
    def at(self, ax, kvp, tn, k) -> np.ndarray:
        """The cut-off [Hz] of each row at its gain ``k`` (``-inf``: a limit fails)."""
        k = np.broadcast_to(np.asarray(k, float), np.shape(ax))
        out = np.full(np.shape(ax), -np.inf)
        for rows, gl in self.passes(ax, kvp, tn):
            out[rows] = gl.score(np.arange(rows.size), k[rows])
        return out

    def on_grid(self, ax, kvp, tn, kgrid) -> np.ndarray:
        """Scores (rows x kxp) of each row at every gain of ``kgrid`` (``-inf``: fails)."""
        kgrid = np.asarray(kgrid, float)
        out = np.full((np.size(ax), kgrid.size), -np.inf)
        for rows, gl in self.passes(ax, kvp, tn):
            r = np.repeat(np.arange(rows.size), kgrid.size)
            out[rows] = gl.score(r, np.tile(kgrid, rows.size)).reshape(rows.size, -1)
        return out

    def free(self, ax, kvp, tn, *, samples: int = 24, golden: int = 10):
        """Each row's best cut-off over all its feasible kxp: ``(cut-off, kxp)``.

        Every feasible interval is sampled at ``samples`` log points (its ends included),
        then the best sample's bracket is narrowed by ``golden`` golden-section steps.
        """
        fc_out = np.full(np.shape(ax), -np.inf)
        k_out = np.full(np.shape(ax), np.nan)
        for rows, gl in self.passes(ax, kvp, tn):
            fc, k = best_over_k(gl, samples=samples, golden=golden)
            fc_out[rows], k_out[rows] = fc, k
        return fc_out, k_out


def best_over_k(gl: GainLimits, *, samples: int = 24, golden: int = 10):
    """Per row of ``gl`` the best cut-off over its feasible kxp and the kxp: ``-inf``, NaN
    where none is feasible."""
    r, lo, hi = gl.interval_list()
    best = np.full(gl.n, -np.inf)
    kbest = np.full(gl.n, np.nan)
    if not r.size:
        return best, kbest
    t = np.linspace(0.0, 1.0, samples)
    # just inside the ends: a limit that binds there is met
    llo, lhi = np.log(lo) + 1e-10, np.log(hi) - 1e-10
    lk = llo[:, None] + t[None, :] * (lhi - llo)[:, None]
    fc = gl.score(np.repeat(r, samples), np.exp(lk).ravel()).reshape(-1, samples)
    j = np.argmax(fc, axis=1)
    i = np.arange(r.size)
    fb, xb = fc[i, j], lk[i, j]
    a, b = lk[i, np.maximum(j - 1, 0)], lk[i, np.minimum(j + 1, samples - 1)]
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = b - ratio * (b - a), a + ratio * (b - a)
    f1, f2 = gl.score(r, np.exp(x1)), gl.score(r, np.exp(x2))
    for _ in range(golden):
        for x, f in ((x1, f1), (x2, f2)):
            up = f > fb
            fb, xb = np.where(up, f, fb), np.where(up, x, xb)
        left = f1 >= f2  # the maximum lies in [a, x2]
        a, b = np.where(left, a, x1), np.where(left, x2, b)
        x1, x2, f1, f2 = (
            np.where(left, b - ratio * (b - a), x2),
            np.where(left, x1, a + ratio * (b - a)),
            np.where(left, np.nan, f2),
            np.where(left, f1, np.nan),
        )
        need1, need2 = np.isnan(f1), np.isnan(f2)
        if need1.any():
            f1[need1] = gl.score(r[need1], np.exp(x1[need1]))
        if need2.any():
            f2[need2] = gl.score(r[need2], np.exp(x2[need2]))
    for x, f in ((x1, f1), (x2, f2)):
        up = f > fb
        fb, xb = np.where(up, f, fb), np.where(up, x, xb)
    # the best interval of each row
    order = np.lexsort((-fb, r))
    r, fb, xb = r[order], fb[order], xb[order]
    first = np.r_[True, r[1:] != r[:-1]]
    best[r[first]] = fb[first]
    kbest[r[first]] = np.exp(xb[first])
    kbest[~np.isfinite(best)] = np.nan
    return best, kbest


def max_min(gl: GainLimits, idx, lo, hi, *, samples: int = 16, rounds: int = 3):
    """For each group ``g``, the gain in ``[lo[g], hi[g]]`` that maximises the smallest
    cut-off of its rows ``idx[q][g]`` of ``gl`` (one per axis ``q``). Returns ``(best,
    k)``; ``-inf``/NaN where nothing is feasible.

    The bracket is sampled at ``samples`` log points (its ends just inside); each further
    round samples the span between the best sample's neighbours again, so ``rounds``
    rounds resolve ``(samples - 1)^-1 (2 / (samples - 1))^(rounds - 1)`` of the bracket.
    Every round is one query of ``gl`` for all groups and axes.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    n = lo.size
    nq = len(idx)
    ok = hi > lo
    rows = np.concatenate([np.asarray(i) for i in idx])  # (nq * n,)
    a = np.log(np.where(ok, lo, 1.0)) + 1e-10
    b = np.log(np.where(ok, hi, 2.0)) - 1e-10
    t = np.linspace(0.0, 1.0, samples)
    i = np.arange(n)
    fb = np.full(n, -np.inf)
    xb = a.copy()
    for _ in range(rounds):
        lk = a[:, None] + t * (b - a)[:, None]  # (n, samples)
        k = np.tile(np.exp(lk), (nq, 1))
        sc = gl.score(np.repeat(rows, samples), k.ravel()).reshape(nq, n, samples)
        fs = np.where(ok[:, None], sc.min(axis=0), -np.inf)
        j = np.argmax(fs, axis=1)
        up = fs[i, j] > fb
        fb, xb = np.where(up, fs[i, j], fb), np.where(up, lk[i, j], xb)
        step = (b - a) / (samples - 1)  # the next round: between the best's neighbours
        a, b = np.maximum(a, xb - step), np.minimum(b, xb + step)
    return fb, np.where(np.isfinite(fb), np.exp(xb), np.nan)


def bracket(gl: GainLimits, idx):
    """``[lo, hi]`` of the gains all rows ``idx[q][g]`` of a group admit."""
    lo = np.max(np.vstack([gl.kmin[i] for i in idx]), axis=0)
    hi = np.min(np.vstack([gl.kup[i] for i in idx]), axis=0)
    return lo, hi
