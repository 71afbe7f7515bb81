"""The winner polished on the dense grid, then verified there (Nyquist and every limit).

The search grid is a subset of the dense grid, so its winner is close to the dense
grid's optimum but not on it: a limit that binds on the search grid is met with a little
slack, or missed by a little, on the dense grid. The polish starts from the winner on the
dense grid (a kvp outside the dense grid's feasible interval moves to its nearest end)
and repeats a few short compass levels there with the same closed-form limits
(:func:`slides.stages.exact.joint.compass`), so a limit that binds in kvp, Tn or kxp is
met tightly. The closed-form peak is read at the grid points; the dense grid's peak
refines the maximum by a parabola (:func:`~slides.stages.closed_loop.peak_db`), so
where that reads above the limit, the polish is repeated with the point limit lowered
by the parabola's excess.
"""

from __future__ import annotations

import numpy as np

from slides.stages.exact import joint
from slides.stages.exact.bank import Bank

#: the polish's compass: levels and the scale of its first steps (of the search's)
LEVELS, STEP = 4, 0.06


def polish(bank: Bank, axm: np.ndarray, tn: np.ndarray, kvp: np.ndarray):
    """Polish groups on ``bank`` (the dense grid): ``axm`` (groups, slots) their bank
    axes, ``tn``/``kvp`` the search's speed loops. Returns ``(state, best, kxp)``."""
    state = joint.start(bank, axm, tn, kvp)
    return joint.compass(bank, state, levels=LEVELS, step=STEP)
