"""The joint search: groups of axes (a machine, or one axis alone) that share one kxp.

A state is one speed loop per axis slot of a group, held as ``(Tn, u)`` with ``u`` its
place in the feasible kvp interval at that Tn (:mod:`slides.stages.exact.speed`). Its
score is the best, over kxp, of the smallest cut-off of the group's axes
(:func:`~slides.stages.exact.bank.max_min`, exact in kxp through the closed-form
limits). A level of the compass tries, for every group at once, steps of one and two
units in ``u`` and in ``ln Tn`` for each slot with the other slots held, keeps the best
single move or every slot's best move together, and shrinks the units.
"""

from __future__ import annotations

import numpy as np

from slides.stages.exact import speed
from slides.stages.exact.bank import Bank, max_min

#: levels of the compass, its first units in u and ln Tn, its shrink factor per level
LEVELS = 6
STEP_U, STEP_TN, SHRINK = 0.25, 0.4, 0.45
#: the moves of one level: (du, dln Tn) in units
MOVES = np.array([[1, 0], [-1, 0], [2, 0], [-2, 0], [0, 1], [0, -1], [0, 2], [0, -2]], float)


def bracket(parts):
    """``[lo, hi]`` of the gains every part of a group admits: (largest kmin, smallest kup)."""
    lo = np.max(np.vstack([rows.kmin[idx] for rows, idx in parts]), axis=0)
    hi = np.min(np.vstack([rows.kup[idx] for rows, idx in parts]), axis=0)
    return lo, hi


class State:
    """Per group and slot: its bank axis, Tn, place u and the kvp interval; the limits of
    the state's rows (one ``Rows`` for all slots, row ``g * slots + q``)."""

    def __init__(self, bank: Bank, axm, tn, u, lo, hi):
        self.axm, self.tn, self.u, self.lo, self.hi = axm, tn, u, lo, hi
        ng, ns = axm.shape
        self.rows = bank.rows(axm.ravel(), self.kvp.ravel(), tn.ravel())
        self.idx = [np.arange(ng) * ns + q for q in range(ns)]

    @property
    def kvp(self) -> np.ndarray:
        return speed.kvp_at(self.lo, self.hi, self.u)

    def parts(self):
        return [(self.rows, i) for i in self.idx]


def start(bank: Bank, axm: np.ndarray, tn: np.ndarray, kvp: np.ndarray) -> State:
    """The state at ``(tn, kvp)`` (groups, slots); an unused slot (``axm < 0``) repeats
    slot 0. A kvp outside the feasible intervals at its Tn starts at the nearest end."""
    used = axm >= 0
    axm = np.where(used, axm, axm[:, :1])
    tn = np.where(used, tn, tn[:, :1])
    kvp = np.where(used, kvp, kvp[:, :1])
    n = axm.size
    lo, hi = speed.pick(speed.intervals(bank, axm.ravel(), tn.ravel()), n, kvp.ravel())
    u = speed.place(lo, hi, kvp.ravel())
    shape = axm.shape
    return State(bank, axm, tn, u.reshape(shape), lo.reshape(shape), hi.reshape(shape))


def score(state: State, **kw):
    parts = state.parts()
    return max_min(parts, *bracket(parts), **kw)


def compass(bank: Bank, state: State, *, levels: int = LEVELS, step: float = 1.0):
    """Refine every group's state; returns (state, best smallest cut-off, its kxp)."""
    ng, ns = state.axm.shape
    m = MOVES.shape[0]
    gi = np.arange(ng)
    best, kbest = score(state)
    hu, ht = STEP_U * step, STEP_TN * step
    ltn_lo = np.log(bank.tn_box[state.axm, 0])
    ltn_hi = np.log(bank.tn_box[state.axm, 1])
    for _ in range(levels):
        u = np.clip(state.u[..., None] + hu * MOVES[:, 0], 0.0, 1.0)  # (g, s, m)
        ltn = np.clip(
            np.log(state.tn)[..., None] + ht * MOVES[:, 1], ltn_lo[..., None], ltn_hi[..., None]
        )
        tn = np.exp(ltn)
        lo = np.repeat(state.lo[..., None], m, axis=2)
        hi = np.repeat(state.hi[..., None], m, axis=2)
        # a move in Tn takes the feasible interval there nearest to the current kvp
        tmove = MOVES[:, 1] != 0
        near = np.repeat(state.kvp[..., None], tmove.sum(), axis=2)
        ax_t = np.repeat(state.axm[..., None], tmove.sum(), axis=2)
        nl, nh = speed.pick(speed.intervals(bank, ax_t.ravel(), tn[..., tmove].ravel()), near.size, near.ravel())
        lo[..., tmove] = nl.reshape(near.shape)
        hi[..., tmove] = nh.reshape(near.shape)
        kvp = speed.kvp_at(lo, hi, u)
        ax = np.repeat(state.axm[..., None], m, axis=2)
        moves = bank.rows(ax.ravel(), kvp.ravel(), tn.ravel())
        first = (gi[:, None] * ns + np.arange(ns)) * m  # (g, s): a slot's first move
        single = np.full((ng, ns), -np.inf)
        jbest = np.zeros((ng, ns), int)
        for q in range(ns):
            parts = [
                (moves, (first[:, q, None] + np.arange(m)).ravel())
                if p == q
                else (state.rows, np.repeat(state.idx[p], m))
                for p in range(ns)
            ]
            sc = max_min(parts, *bracket(parts), samples=16, rounds=2)[0].reshape(ng, m)
            jbest[:, q] = np.argmax(sc, axis=1)
            single[:, q] = sc[gi, jbest[:, q]]
        # every slot's best move together
        parts = [(moves, first[:, q] + jbest[:, q]) for q in range(ns)]
        together = max_min(parts, *bracket(parts), samples=16, rounds=2)[0]
        qbest = np.argmax(single, axis=1)
        one = single[gi, qbest]
        use_all = together >= one
        up = np.where(use_all, together, one) > best
        if up.any():
            tn_new, u_new, lo_new, hi_new = (x.copy() for x in (state.tn, state.u, state.lo, state.hi))
            for q in range(ns):
                take = up & (use_all | (qbest == q))
                j = jbest[take, q]
                tn_new[take, q] = tn[take, q, j]
                u_new[take, q] = u[take, q, j]
                lo_new[take, q] = lo[take, q, j]
                hi_new[take, q] = hi[take, q, j]
            state = State(bank, state.axm, tn_new, u_new, lo_new, hi_new)
            best, kbest = score(state, samples=16, rounds=3)
        hu, ht = hu * SHRINK, ht * SHRINK
    best, kbest = score(state, samples=24, rounds=5)
    return state, best, kbest
