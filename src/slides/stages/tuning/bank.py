"""The axes of one tuning call, stacked, and the evaluation of candidate speed loops on them.

A candidate is a row ``(axis, kvp, Tn)``: its speed loop on the axis's grid and its
closed-form position-loop limits and cut-off in kxp
(:class:`~slides.stages.tuning.limits.GainLimits`). Rows of many axes (of many designs,
any clocks) are evaluated in one vectorised pass: every axis's grid is padded to the
longest by repeating its last point, which reads the same. A pass is split into chunks
of rows within the memory budget; every row's arithmetic is its own, so a row gives the
same answer in any batch. :func:`max_min` then finds, for groups of rows that share one
kxp (a machine's axes), the kxp with the best smallest cut-off.
"""

from __future__ import annotations

import numpy as np

from slides.stages.tuning.grid import AxisPieces
from slides.stages.tuning.limits import GainLimits, RowLimits
from slides.stages.tuning.problem import Box
from slides.stages.tuning.speed import INSIDE

#: bytes one candidate row costs per grid point while its pass runs (the loops and the
#: limits' temporaries; the kept tables are about a third of it), in single precision
ROW_POINT_BYTES = 240


class Bank:
    """Distinct axes ``(pieces, limits)`` stacked for row-wise evaluation.

    ``dtype`` is the precision of the loops (single for the search, whose winner is
    polished and verified in double precision); ``evaluations[a]`` counts the candidate
    speed loops evaluated on axis ``a``.
    """

    def __init__(
        self,
        pieces: list[AxisPieces],
        limits: list,
        memory_budget: int,
        *,
        dtype=np.complex64,
        speed=None,
    ):
        def stack(name, dt=dtype, of=pieces):
            n = max(p.omega.size for p in of)
            rows = []
            for p in of:
                a = np.asarray(getattr(p, name))
                rows.append(np.concatenate((a, np.repeat(a[-1:], n - a.size))))
            return np.stack(rows).astype(dt)

        n = max(p.omega.size for p in pieces)
        #: the speed loop's pieces for its closed-form margins (``speed``: the axes on
        #: the dense grid, so that the speed loop's feasible kvp is the dense grid's)
        speed = pieces if speed is None else speed
        self.speed_pieces = speed
        self.speed_w = stack("w", complex, speed)  # double: the speed limits bind exactly
        self.speed_apm = stack("apm", complex, speed)
        self.pieces = pieces
        self.npts = n
        self.omega = stack("omega", float)
        self.log_omega = np.log(self.omega)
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

    def _limits(self, ax, kvp, tn, window=None) -> GainLimits:
        """The limits of rows ``(ax, kvp, tn)`` (one chunk). Every candidate the searches
        make meets the speed-loop margins by construction (its kvp lies in the closed-form
        feasible interval at its Tn, :mod:`slides.stages.tuning.speed`); a NaN kvp (no
        feasible one) gets no admissible kxp."""
        bad = ~(np.isfinite(kvp) & np.isfinite(tn))
        kvp, tn = np.where(bad, 1.0, kvp), np.where(bad, 1.0, tn)
        real = self.w.real.dtype  # the loops' precision throughout
        rho = (self.tv[ax] / tn).astype(real)[:, None]
        # every complex product as np.multiply(left, right): numpy's complex product is
        # not bitwise commutative (its SIMD loops fuse one of the two products), and an
        # operator whose right operand is a large temporary reuses it with the operands
        # swapped; a row must read the same in a chunk of one row or of many
        c = kvp.astype(real)[:, None] * (1.0 + rho * self.w[ax])
        one = 1.0 + np.multiply(c, self.apm[ax])
        v = np.multiply(c, self.aps[ax])
        v *= one.conj()
        v *= 1.0 / (one.real * one.real + one.imag * one.imag)
        lim = self.limits.take(ax)
        kmin, kmax = self.kxp_box[ax, 0], self.kxp_box[ax, 1]
        if window is not None:  # only these gains are asked for: fewer bands to find
            kmin, kmax = np.maximum(kmin, window[0]), np.minimum(kmax, window[1])
        kmax = np.where(bad, 0.0, kmax)
        np.add.at(self.evaluations, ax[~bad], 1)
        return GainLimits(
            np.multiply(v, self.g_hold[ax]),
            np.multiply(v, self.h_hold[ax]),
            self.log_omega,
            lim,
            kmin,
            kmax,
            grid=ax,
        )

    def passes(self, ax, kvp, tn, window=None):
        """``(rows, GainLimits)`` per chunk of the candidate rows; ``window``: ``(lo,
        hi)`` per row, the only gains that will be asked for (default the box)."""
        ax, kvp, tn = np.asarray(ax), np.asarray(kvp, float), np.asarray(tn, float)
        for a in range(0, ax.size, self.chunk):
            sl = slice(a, a + self.chunk)
            w = None if window is None else (window[0][sl], window[1][sl])
            yield (
                np.arange(a, min(a + self.chunk, ax.size)),
                self._limits(ax[sl], kvp[sl], tn[sl], w),
            )

    def rows(self, ax, kvp, tn, window=None) -> GainLimits:
        """The limits of candidate rows, kept for queries (built in chunks, then joined)."""
        return GainLimits.concat([gl for _, gl in self.passes(ax, kvp, tn, window)])


def bracket(gl: GainLimits, idx):
    """``[lo, hi]`` of the gains all rows ``idx[q][g]`` of a group admit."""
    lo = np.max(np.vstack([gl.kmin[i] for i in idx]), axis=0)
    hi = np.min(np.vstack([gl.kup[i] for i in idx]), axis=0)
    return lo, hi


def max_min(gl: GainLimits, idx, lo, hi, *, samples: int = 16, rounds: int = 3):
    """For each group ``g``, the gain in ``[lo[g], hi[g]]`` that maximises the smallest
    cut-off of its rows ``idx[q][g]`` of ``gl`` (one per axis ``q``). Returns ``(best,
    k)``; ``-inf``/NaN where nothing is feasible.

    The bracket (its ends :data:`~slides.stages.tuning.speed.INSIDE` inside) is sampled
    at ``samples`` log points; each further round samples the span between the best
    sample's neighbours again, so ``rounds`` rounds resolve ``(samples - 1)^-1 (2 /
    (samples - 1))^(rounds - 1)`` of the bracket. Every round is one query of ``gl``.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    n = lo.size
    nq = len(idx)
    ok = hi > lo * np.exp(2 * INSIDE)
    rows = np.concatenate([np.asarray(i) for i in idx])  # (nq * n,)
    a = np.log(np.where(ok, lo, 1.0)) + INSIDE
    b = np.log(np.where(ok, hi, 2.0)) - INSIDE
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


def at_gain(gl: GainLimits, idx, k):
    """The smallest cut-off of each group's rows at its gain ``k`` (``-inf``: a limit
    fails)."""
    nq = len(idx)
    rows = np.concatenate([np.asarray(i) for i in idx])
    k = np.asarray(k, float)
    sc = gl.score(rows, np.tile(k, nq)).reshape(nq, -1)
    return np.where(np.isfinite(k), sc.min(axis=0), -np.inf)
