"""Prototype orchestration: own searches, envelopes, shared kxp (to be split)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slides.stages.exact.bank import Bank, best_over_k
from slides.stages.exact.grid import AxisPieces, search_grid
from slides.stages.exact.speed import coarse_pool, compass

#: the common kxp grid of the envelopes: points over the box
KGRID = 64
#: seeds refined per axis for its own optimum
OWN_SEEDS = 3
LEVELS_OWN, LEVELS_LADDER, LEVELS_FINAL = 5, 4, 4
#: the ladder covers kxp from this fraction of the axis's own best kxp to its largest
LADDER_FROM = 0.4


@dataclass
class AxisSearch:
    """What the axis stage found for one distinct axis."""

    own: tuple  # (kvp, tn, kxp, cut-off)
    kgrid: np.ndarray
    env: np.ndarray  # best cut-off at each kxp of kgrid
    theta: np.ndarray  # (len(kgrid), 2): its speed loop (kvp, tn)


def _top_distinct(ax, kvp, tn, score, axis, count, sep=0.15):
    """Indices of the ``count`` best rows of ``axis``, at least ``sep`` apart in ln kvp
    or 3 sep in ln Tn."""
    idx = np.flatnonzero((ax == axis) & np.isfinite(score))
    idx = idx[np.argsort(-score[idx], kind="stable")]
    out = []
    for i in idx:
        if all(
            abs(np.log(kvp[i] / kvp[j])) > sep or abs(np.log(tn[i] / tn[j])) > 3 * sep for j in out
        ):
            out.append(i)
            if len(out) == count:
                break
    return out


def axis_stage(bank: Bank, kgrid: np.ndarray) -> list[AxisSearch]:
    n_axes = len(bank)
    ax, kvp, tn = coarse_pool(bank, np.arange(n_axes))
    # one pass: each pool row's best over kxp and its scores on the kxp grid
    free_fc = np.full(ax.size, -np.inf)
    free_k = np.full(ax.size, np.nan)
    grid_fc = np.full((ax.size, kgrid.size), -np.inf)
    for rows, gl in bank.passes(ax, kvp, tn):
        free_fc[rows], free_k[rows] = best_over_k(gl)
        r = np.repeat(np.arange(rows.size), kgrid.size)
        grid_fc[rows] = gl.score(r, np.tile(kgrid, rows.size)).reshape(rows.size, -1)
    # own optimum: compass on the free score from the best few
    seeds = [i for a in range(n_axes) for i in _top_distinct(ax, kvp, tn, free_fc, a, OWN_SEEDS)]
    seeds = np.array(seeds, int)
    extra = []  # rows tried, with their scores on the kxp grid

    def free_score(a, k, t, seed):
        fc, kk = bank.free(a, k, t)
        return fc

    own = {}
    if seeds.size:
        k2, t2, b2, tried = compass(
            bank, ax[seeds], kvp[seeds], tn[seeds], free_fc[seeds], free_score, levels=LEVELS_OWN
        )
        for i, s in enumerate(seeds):
            a = ax[s]
            if a not in own or b2[i] > own[a][3]:
                own[a] = (k2[i], t2[i], np.nan, b2[i])
        # the own optimum's kxp
        axs = np.array(sorted(own))
        fc, kk = bank.free(axs, np.array([own[a][0] for a in axs]), np.array([own[a][1] for a in axs]))
        for a, f, k in zip(axs, fc, kk, strict=True):
            own[a] = (own[a][0], own[a][1], k, f)
    # envelopes on the kxp grid from the pool
    out = []
    for a in range(n_axes):
        sel = np.flatnonzero(ax == a)
        env = np.full(kgrid.size, -np.inf)
        theta = np.full((kgrid.size, 2), np.nan)
        if sel.size:
            j = np.argmax(grid_fc[sel], axis=0)
            env = grid_fc[sel][j, np.arange(kgrid.size)]
            theta = np.c_[kvp[sel][j], tn[sel][j]]
        out.append(AxisSearch(own.get(a, (np.nan, np.nan, np.nan, -np.inf)), kgrid, env, theta))
    # the ladder: fixed-kxp refinement at the grid points from LADDER_FROM x own kxp up
    la, lk, lkv, ltn, lfc, lj = [], [], [], [], [], []
    for a, s in enumerate(out):
        if not np.isfinite(s.own[3]):
            continue
        feasible = np.isfinite(s.env)
        top = kgrid[feasible].max(initial=0.0)
        use = np.flatnonzero(feasible & (kgrid >= LADDER_FROM * s.own[2]) & (kgrid <= top))
        for j in use:
            la.append(a), lk.append(kgrid[j]), lkv.append(s.theta[j, 0]), ltn.append(s.theta[j, 1])
            lfc.append(s.env[j]), lj.append(j)
    if la:
        la, lk, lkv, ltn, lfc, lj = (np.array(x) for x in (la, lk, lkv, ltn, lfc, lj))

        def fixed_score(a, k, t, seed):
            return bank.at(a, k, t, lk[seed])

        k2, t2, b2, _ = compass(bank, la, lkv, ltn, lfc, fixed_score, levels=LEVELS_LADDER)
        for i in range(la.size):
            s = out[la[i]]
            if b2[i] > s.env[lj[i]]:
                s.env[lj[i]] = b2[i]
                s.theta[lj[i]] = (k2[i], t2[i])
    return out


@dataclass
class Choice:
    kxp: float
    cutoff: float
    theta: dict  # axis name -> (kvp, tn)
    fc: dict


#: levels of the joint compass over both axes' speed loops (kxp exact for each pair)
LEVELS_JOINT = 6


def _bracket(parts):
    lo = np.max(np.vstack([rows.kmin[idx] for rows, idx in parts]), axis=0)
    hi = np.min(np.vstack([rows.kup[idx] for rows, idx in parts]), axis=0)
    return lo, hi


def joint(bank: Bank, axes_of: list[list[int]], theta0: list[np.ndarray], *, levels=LEVELS_JOINT, step=0.5):
    """Joint compass for groups (designs): ``axes_of[g]`` the bank axes of group g (one
    per machine axis, in order), ``theta0[q]`` (groups, 2) the start (kvp, tn) of the
    q-th axis. Score of a state: max over kxp of the smallest cut-off (``max_min``)."""
    from slides.stages.exact.bank import max_min
    from slides.stages.exact.speed import MOVES, SHRINK, STEP_KVP, STEP_TN

    ng = len(axes_of)
    nq = len(theta0)
    axm = np.array(axes_of)  # (groups, nq)
    th = [np.array(t, float).copy() for t in theta0]
    cur = [bank.rows(axm[:, q], th[q][:, 0], th[q][:, 1]) for q in range(nq)]
    gi = np.arange(ng)
    parts = [(cur[q], gi) for q in range(nq)]
    best, kbest = max_min(parts, *_bracket(parts))
    hk, ht = STEP_KVP * step, STEP_TN * step
    m = MOVES.shape[0]
    for _ in range(levels):
        movers = []
        for q in range(nq):
            a = axm[:, q]
            lk = np.log(th[q][:, 0])[:, None] + hk * MOVES[:, 0]
            lt = np.log(th[q][:, 1])[:, None] + ht * MOVES[:, 1]
            lk = np.clip(lk, np.log(bank.kvp_box[a, 0])[:, None], np.log(bank.kvp_box[a, 1])[:, None])
            lt = np.clip(lt, np.log(bank.tn_box[a, 0])[:, None], np.log(bank.tn_box[a, 1])[:, None])
            kv, tt = np.exp(lk).ravel(), np.exp(lt).ravel()
            rows = bank.rows(np.repeat(a, m), kv, tt)
            grp = np.repeat(gi, m)
            parts = [(rows, np.arange(ng * m))] + [
                (cur[p], grp) for p in range(nq) if p != q
            ]
            sc, kk = max_min(parts, *_bracket(parts))
            sc = sc.reshape(ng, m)
            j = np.argmax(sc, axis=1)
            movers.append((rows, kv.reshape(ng, m)[gi, j], tt.reshape(ng, m)[gi, j], sc[gi, j], gi * m + j))
        # the best single move, or all axes' best moves together
        comb_parts = [(mv[0], mv[4]) for mv in movers]
        comb, kcomb = max_min(comb_parts, *_bracket(comb_parts))
        singles = np.vstack([mv[3] for mv in movers])  # (nq, groups)
        qbest = np.argmax(singles, axis=0)
        sbest = singles[qbest, gi]
        use_comb = comb >= sbest
        new_best = np.where(use_comb, comb, sbest)
        improve = new_best > best
        for q in range(nq):
            rows_q, kv_q, tt_q, _, idx_q = movers[q]
            take = improve & (use_comb | (qbest == q))
            if take.any():
                th[q][take, 0], th[q][take, 1] = kv_q[take], tt_q[take]
        # rebuild the current rows where a state moved
        moved = improve
        if moved.any():
            for q in range(nq):
                cur[q] = bank.rows(axm[:, q], th[q][:, 0], th[q][:, 1])
            parts = [(cur[q], gi) for q in range(nq)]
            best2, kbest2 = max_min(parts, *_bracket(parts))
            best, kbest = best2, kbest2
        hk, ht = hk * SHRINK, ht * SHRINK
    return th, best, kbest


def machine_stage(bank: Bank, designs: list[dict], searches: list[AxisSearch], kgrid):
    """``designs``: per design {axis name: bank index}. Shared kxp per design."""
    groups, names, starts, where = [], [], None, []
    for d, axes in enumerate(designs):
        env = np.min(np.vstack([searches[a].env for a in axes.values()]), axis=0)
        if not np.isfinite(env).any():
            continue
        j = int(np.argmax(env))
        # the seeds: each axis's ladder speed loop at the best kxp and its neighbours
        for jj in (j, j - 1, j + 1):
            if not 0 <= jj < kgrid.size:
                continue
            th = [searches[a].theta[jj] for a in axes.values()]
            if any(not np.isfinite(t[0]) for t in th):
                continue
            groups.append(list(axes.values()))
            names.append(list(axes))
            where.append(d)
            starts = [[t] for t in th] if starts is None else [s + [t] for s, t in zip(starts, th)]
    out = [None] * len(designs)
    if not groups:
        return out
    th, best, kbest = joint(bank, groups, [np.array(s) for s in starts])
    for g, d in enumerate(where):
        if not np.isfinite(best[g]):
            continue
        if out[d] is None or best[g] > out[d].cutoff:
            out[d] = Choice(float(kbest[g]), float(best[g]), {n: tuple(th[q][g]) for q, n in enumerate(names[g])}, {})
    return out


def tune(machines, memory_budget=256 * 2**20):
    """Prototype: ``machines`` is [(blocks by axis, limits)] -> list of Choice."""
    keys, index, pieces, lims = {}, [], [], []
    designs = []
    for blocks, lim in machines:
        d = {}
        for n, b in blocks.items():
            key = (b.identity(), lim)
            if key not in keys:
                keys[key] = len(pieces)
                pieces.append(AxisPieces.on(b, search_grid(b)))
                lims.append(lim)
            d[n] = keys[key]
        designs.append(d)
    bank = Bank(pieces, lims, memory_budget)
    lo = min(b.kxp[0] for b in bank.boxes)
    hi = max(b.kxp[1] for b in bank.boxes)
    kgrid = np.geomspace(lo, hi, KGRID)
    searches = axis_stage(bank, kgrid)
    return machine_stage(bank, designs, searches, kgrid), searches, bank


def tune_dense(machines, memory_budget=256 * 2**20):
    """Prototype: search, then polish on the dense grid and verify."""
    from slides.model.design import Gains
    from slides.stages.closed_loop import closed_loops, default_omega
    from slides.stages.exact.polish import line_searches
    from slides.stages.exact.problem import within_limits

    choices, searches, bank = tune(machines, memory_budget)
    ok = [d for d, c in enumerate(choices) if c is not None]
    res = [None] * len(machines)
    if not ok:
        return res
    names = list(machines[ok[0]][0])
    # one dense entry per (design, axis): its own peak limit for the parabola's excess
    theta = [np.array([choices[d].theta[n] for d in ok]) for n in names]
    k0 = np.array([choices[d].kxp for d in ok])
    eff = {(d, n): machines[d][1].max_peak_db for d in ok for n in names}
    final = {}
    for attempt in range(3):
        pieces, tunings = [], []
        for d in ok:
            for n in names:
                b = machines[d][0][n]
                pieces.append(AxisPieces.on(b, default_omega(b)))
                tunings.append(machines[d][1].model_copy(update={"max_peak_db": eff[(d, n)]}))
        dense = Bank(pieces, tunings, memory_budget)
        axm = np.arange(len(ok) * len(names)).reshape(len(ok), len(names))
        th, best, kbest, cur = line_searches(dense, axm, theta, k0)
        again = False
        for g, d in enumerate(ok):
            blocks, lim = machines[d]
            k = kbest[g]
            if not np.isfinite(k):
                final[d] = (None, None, {}, best[g])
                continue
            gains = {n: Gains(kxp=float(k), kvp=float(th[q][g, 0]), tn=float(th[q][g, 1])) for q, n in enumerate(names)}
            cls = {n: closed_loops([blocks[n]], [gains[n]])[0] for n in names}
            for n, c in cls.items():
                if c.peak_db > lim.max_peak_db:
                    points = 10 * np.log10(np.max(np.abs(c.position_frf) ** 2))
                    eff[(d, n)] = min(eff[(d, n)], lim.max_peak_db - (c.peak_db - points) - 1e-4)
                    again = True
            final[d] = (gains, cls, best[g])
        theta = th
        k0 = kbest
        if not again:
            break
    for d in ok:
        gains, cls, b = final[d][0], final[d][1], final[d][-1]
        if gains is None:
            res[d] = (d, None, None, {}, b, choices[d].cutoff)
            continue
        blocks, lim = machines[d]
        ok_all = all(within_limits(c, lim) and c.stable for c in cls.values())
        fc = min(c.cutoff_hz for c in cls.values()) if ok_all else None
        res[d] = (d, fc, gains, cls, b, choices[d].cutoff)
    return res


def _axis_index(bank, blocks, lim):
    ident = blocks.identity()
    for i, p in enumerate(bank.pieces):
        if p.blocks.identity() == ident:
            return i
    raise KeyError
