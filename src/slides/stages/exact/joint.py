"""The joint search: groups of axes (a machine, or one axis alone) that share one kxp.

A state is one speed loop per axis slot of a group, held as ``(Tn, u)`` with ``u`` its
place in the feasible kvp interval at that Tn (:mod:`slides.stages.exact.speed`). Its
score is the best, over kxp, of the smallest cut-off of the group's axes
(:func:`~slides.stages.exact.bank.max_min`, exact in kxp through the closed-form
limits). A level of the compass tries, for every group at once, steps of one and two
units in ``u`` and in ``ln Tn`` for each slot with the other slots held, keeps the best
single move or every slot's best move together, and shrinks the units. One level is one
vectorised pass over all moves of all groups; the state's limits are taken from the
moves, never computed again.
"""

from __future__ import annotations

import numpy as np

from slides.stages.exact import speed
from slides.stages.exact.bank import Bank, bracket, max_min
from slides.stages.exact.limits import GainLimits

#: levels of the compass, its first units in u and ln Tn, its shrink factor per level
LEVELS = 6
STEP_U, STEP_TN, SHRINK = 0.25, 0.4, 0.45
#: the moves of one level: (du, dln Tn) in units
MOVES = np.array([[1, 0], [-1, 0], [2, 0], [-2, 0], [0, 1], [0, -1], [0, 2], [0, -2]], float)
#: kxp samples and rounds of a move's score, and of the final score
MOVE_SCORE = {"samples": 16, "rounds": 2}
FINAL_SCORE = {"samples": 24, "rounds": 5}


class State:
    """Per group and slot: its bank axis, Tn, place ``u`` and the kvp interval ``[lo,
    hi]``; ``limits`` holds the state's rows, row ``g * slots + q``."""

    def __init__(self, axm, tn, u, lo, hi, limits: GainLimits):
        self.axm, self.tn, self.u, self.lo, self.hi = axm, tn, u, lo, hi
        self.limits = limits

    @property
    def kvp(self) -> np.ndarray:
        return speed.kvp_at(self.lo, self.hi, self.u)

    @property
    def idx(self) -> list[np.ndarray]:
        ng, ns = self.axm.shape
        return [np.arange(ng) * ns + q for q in range(ns)]

    def score(self, **kw):
        return max_min(self.limits, self.idx, *bracket(self.limits, self.idx), **kw)


def start(bank: Bank, axm: np.ndarray, tn: np.ndarray, kvp: np.ndarray) -> State:
    """The state at ``(tn, kvp)`` (groups, slots); an unused slot (``axm < 0``) repeats
    slot 0. A kvp outside the feasible intervals at its Tn starts at the nearest end."""
    used = axm >= 0
    axm = np.where(used, axm, axm[:, :1])
    tn = np.where(used, tn, tn[:, :1])
    kvp = np.where(used, kvp, kvp[:, :1])
    lo, hi = speed.pick(speed.intervals(bank, axm.ravel(), tn.ravel()), axm.size, kvp.ravel())
    u = speed.place(lo, hi, kvp.ravel())
    shape = axm.shape
    lo, hi, u = lo.reshape(shape), hi.reshape(shape), u.reshape(shape)
    limits = bank.rows(axm.ravel(), speed.kvp_at(lo, hi, u).ravel(), tn.ravel())
    return State(axm, tn, u, lo, hi, limits)


def compass(bank: Bank, state: State, *, levels: int = LEVELS, step: float = 1.0):
    """Refine every group's state; returns ``(state, best smallest cut-off, its kxp)``."""
    ng, ns = state.axm.shape
    m = MOVES.shape[0]
    gi = np.arange(ng)
    best, _ = state.score(**MOVE_SCORE)
    hu, ht = STEP_U * step, STEP_TN * step
    ltn_lo = np.log(bank.tn_box[state.axm, 0])[..., None]
    ltn_hi = np.log(bank.tn_box[state.axm, 1])[..., None]
    tmove = MOVES[:, 1] != 0
    for _ in range(levels):
        u = np.clip(state.u[..., None] + hu * MOVES[:, 0], 0.0, 1.0)  # (g, s, m)
        tn = np.exp(np.clip(np.log(state.tn)[..., None] + ht * MOVES[:, 1], ltn_lo, ltn_hi))
        lo = np.repeat(state.lo[..., None], m, axis=2)
        hi = np.repeat(state.hi[..., None], m, axis=2)
        # a move in Tn takes the feasible interval there nearest to the current kvp
        near = np.repeat(state.kvp[..., None], int(tmove.sum()), axis=2)
        ax_t = np.repeat(state.axm[..., None], int(tmove.sum()), axis=2)
        flat = speed.intervals(bank, ax_t.ravel(), tn[..., tmove].ravel())
        nl, nh = speed.pick(flat, near.size, near.ravel())
        lo[..., tmove], hi[..., tmove] = nl.reshape(near.shape), nh.reshape(near.shape)
        ax = np.repeat(state.axm[..., None], m, axis=2)
        moves = bank.rows(ax.ravel(), speed.kvp_at(lo, hi, u).ravel(), tn.ravel())
        both = GainLimits.concat([state.limits, moves])
        off = state.limits.n
        first = off + (gi[:, None] * ns + np.arange(ns)) * m  # (g, s): a slot's first move
        single = np.full((ng, ns), -np.inf)
        jbest = np.zeros((ng, ns), int)
        cur = state.idx
        for q in range(ns):
            idx = [
                (first[:, q, None] + np.arange(m)).ravel() if p == q else np.repeat(cur[p], m)
                for p in range(ns)
            ]
            sc = max_min(both, idx, *bracket(both, idx), **MOVE_SCORE)[0].reshape(ng, m)
            jbest[:, q] = np.argmax(sc, axis=1)
            single[:, q] = sc[gi, jbest[:, q]]
        together_idx = [first[:, q] + jbest[:, q] for q in range(ns)]
        together = max_min(both, together_idx, *bracket(both, together_idx), **MOVE_SCORE)[0]
        qbest = np.argmax(single, axis=1)
        one = single[gi, qbest]
        use_all = together >= one
        new = np.where(use_all, together, one)
        up = new > best
        if up.any():
            tn_s, u_s, lo_s, hi_s = (x.copy() for x in (state.tn, state.u, state.lo, state.hi))
            take = np.stack(cur, axis=1)  # (g, s): rows of ``both`` the state reads
            for q in range(ns):
                mv = up & (use_all | (qbest == q))
                j = jbest[mv, q]
                tn_s[mv, q], u_s[mv, q] = tn[mv, q, j], u[mv, q, j]
                lo_s[mv, q], hi_s[mv, q] = lo[mv, q, j], hi[mv, q, j]
                take[mv, q] = first[mv, q] + j
            state = State(state.axm, tn_s, u_s, lo_s, hi_s, both.take(take.ravel()))
            best = np.where(up, new, best)
        hu, ht = hu * SHRINK, ht * SHRINK
    best, kbest = state.score(**FINAL_SCORE)
    return state, best, kbest
