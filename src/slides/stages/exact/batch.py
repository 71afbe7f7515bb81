"""Tuning many designs in one vectorised pass (prototype v2)."""

from __future__ import annotations

import numpy as np

from slides.model.design import Gains
from slides.stages.closed_loop import closed_loops, default_omega
from slides.stages.exact import joint
from slides.stages.exact.bank import Bank, best_over_k
from slides.stages.exact.grid import AxisPieces, search_grid
from slides.stages.exact.polish import polish
from slides.stages.exact.problem import within_limits
from slides.stages.exact.speed import coarse_pool

#: the envelopes' common kxp grid: points over the widest box of the call
KGRID = 48


def pool_stage(bank: Bank, kgrid):
    """Each axis's coarse pool: its best free row and its envelope on ``kgrid``."""
    n = len(bank)
    ax, kvp, tn, _, _ = coarse_pool(bank, np.arange(n))
    free_fc = np.full(ax.size, -np.inf)
    grid_fc = np.full((ax.size, kgrid.size), -np.inf)
    for rows, gl in bank.passes(ax, kvp, tn):
        free_fc[rows] = best_over_k(gl, samples=16, golden=6)[0]
        r = np.repeat(np.arange(rows.size), kgrid.size)
        grid_fc[rows] = gl.score(r, np.tile(kgrid, rows.size)).reshape(rows.size, -1)
    own = np.full((n, 2), np.nan)
    env = np.full((n, kgrid.size), -np.inf)
    theta = np.full((n, kgrid.size, 2), np.nan)
    for a in range(n):
        sel = np.flatnonzero(ax == a)
        if not sel.size:
            continue
        i = sel[np.argmax(free_fc[sel])]
        if np.isfinite(free_fc[i]):
            own[a] = kvp[i], tn[i]
        j = np.argmax(grid_fc[sel], axis=0)
        env[a] = grid_fc[sel][j, np.arange(kgrid.size)]
        theta[a] = np.c_[kvp[sel][j], tn[sel][j]]
    return own, env, theta


def tune_groups(machines, memory_budget=256 * 2**20):
    """Prototype: [(blocks by axis, limits)] -> per design (gains, closed loops, fc) and own."""
    keys, pieces, tunings, designs = {}, [], [], []
    for blocks, lim in machines:
        d = {}
        for n, b in blocks.items():
            key = (b.identity(), lim)
            if key not in keys:
                keys[key] = len(pieces)
                pieces.append(AxisPieces.on(b, search_grid(b)))
                tunings.append(lim)
            d[n] = keys[key]
        designs.append(d)
    bank = Bank(pieces, tunings, memory_budget)
    lo = min(b.kxp[0] for b in bank.boxes)
    hi = max(b.kxp[1] for b in bank.boxes)
    kgrid = np.geomspace(lo, hi, KGRID)
    own, env, theta = pool_stage(bank, kgrid)
    # groups: every distinct axis alone, then every design's axes together
    ns = max(len(d) for d in designs)
    axm, th0, what = [], [], []
    for a in range(len(bank)):
        if np.isfinite(own[a, 0]):
            axm.append([a] + [-1] * (ns - 1))
            th0.append([own[a]] * ns)
            what.append(("own", a))
    for i, d in enumerate(designs):
        e = np.min(np.vstack([env[a] for a in d.values()]), axis=0)
        if not np.isfinite(e).any():
            continue
        j = int(np.argmax(e))
        axs = list(d.values())
        axm.append(axs + [-1] * (ns - len(axs)))
        th = [theta[a, j] for a in axs]
        th0.append(th + [th[0]] * (ns - len(axs)))
        what.append(("design", i))
    th0 = np.array(th0)
    state = joint.start(bank, np.array(axm), th0[..., 1], th0[..., 0])
    state, best, kbest = joint.compass(bank, state)
    # polish on the dense grid: one entry per group and slot
    return bank, state, best, kbest, what, designs, polish_groups(machines, designs, state, best, kbest, what, bank, memory_budget)


def polish_groups(machines, designs, state, best, kbest, what, bank, memory_budget):
    out = {}
    sel = [g for g, w in enumerate(what) if w[0] == "design" and np.isfinite(best[g])]
    if not sel:
        return out
    ns = state.axm.shape[1]
    eff = {}
    tn, kvp = state.tn[sel], state.kvp[sel]
    final = {}
    for _attempt in range(3):
        pcs, tns = [], []
        for g in sel:
            blocks, lim = machines[what[g][1]]
            for q, b in enumerate(blocks.values()):
                pcs.append(AxisPieces.on(b, default_omega(b)))
                tns.append(lim.model_copy(update={"max_peak_db": eff.get((g, q), lim.max_peak_db)}))
        dense = Bank(pcs, tns, memory_budget)
        axm = np.arange(len(sel) * ns).reshape(len(sel), ns)
        st, b2, k2 = polish(dense, axm, tn, kvp)
        again = False
        for r, g in enumerate(sel):
            d = what[g][1]
            blocks, lim = machines[d]
            if not np.isfinite(k2[r]):
                final[d] = None
                continue
            names = list(blocks)
            gains = [
                Gains(kxp=float(k2[r]), kvp=float(st.kvp[r, q]), tn=float(st.tn[r, q]))
                for q in range(len(names))
            ]
            cls = [closed_loops([blocks[n]], [gn])[0] for n, gn in zip(names, gains, strict=True)]
            for q, c in enumerate(cls):
                if c.peak_db > lim.max_peak_db:
                    points = 10 * np.log10(np.max(np.abs(c.position_frf) ** 2))
                    eff[(g, q)] = min(eff.get((g, q), lim.max_peak_db), lim.max_peak_db - (c.peak_db - points) - 1e-4)
                    again = True
            final[d] = (dict(zip(names, gains, strict=True)), dict(zip(names, cls, strict=True)))
        tn, kvp = st.tn, st.kvp
        if not again:
            break
    for d, f in final.items():
        if f is None:
            out[d] = None
            continue
        gains, cls = f
        lim = machines[d][1]
        ok = all(within_limits(c, lim) and c.stable for c in cls.values())
        out[d] = (gains, cls, min(c.cutoff_hz for c in cls.values()) if ok else None)
    return out
