"""Tuning many designs in one vectorised pass, and the tuner's entry points.

:func:`tune_machines` takes the designs of a batch together: their distinct axes (an
axis of the same plant spec, loop settings and limits is one axis, explicitly, within
the call) get one coarse pool and one own search each; every design then takes the
shared kxp (:mod:`slides.stages.tuning.shared`), and everything is polished and verified
on the dense grid (:mod:`slides.stages.tuning.polish`). Every step is one vectorised
pass over all rows of all designs, and a row's arithmetic is its own: a batch gives
exactly what each design alone gives (:func:`tune_machine` is a batch of one). Nothing
is kept between calls.
"""

from __future__ import annotations

import numpy as np

from slides.model.design import Tuning
from slides.plant.loop import LoopBlocks
from slides.stages.closed_loop import closed_loop, default_omega
from slides.stages.tuning import compass, shared
from slides.stages.tuning.bank import Bank
from slides.stages.tuning.grid import AxisPieces, gain_grid
from slides.stages.tuning.polish import SHORT, Group, Polished, polish
from slides.stages.tuning.problem import AxisTuning, MachineTuning
from slides.stages.tuning.speed import coarse_pool

#: default memory budget of one batch [bytes]: how many designs a batch holds
#: (:func:`batch_size`) and how many candidate rows one vectorised pass takes
MEMORY_BUDGET = 256 * 2**20
#: working set of one design [bytes], measured (tracemalloc) on the shipped study: its
#: share of the pools, the compass's moves and the polish
DESIGN_BYTES = 1 * 2**20
#: largest batch of designs the driver hands the tuner
MAX_BATCH = 256
#: a relative shortfall this small still counts as reaching a cut-off (rounding)
REACH = 1e-9
#: the rise of kxp that tells which axis limits it (:func:`_set_limiting`)
RISE = 1e-3
#: the joint search's starts: the envelopes' best kxp and the limiting axis's kxp limit
#: (:func:`_edges`; the own-limited attempt where neither gives one)
JOINT_STARTS = ("envelope", "edge")
#: an axis's kxp limit starts a joint search where it lies within this factor above the
#: kxp where the envelopes' minimum is best (the machine's optimum may then sit on it)
EDGE_NEAR = 1.15
#: how many of the best kxp of the smallest envelope start a joint search, each within
#: START_WITHIN of the best one's envelope (near the study's best design the winning
#: basin started at 0.94 of it)
ENVELOPE_STARTS, START_WITHIN = 3, 0.9
#: the own-limited attempt is made where every other axis's pool envelope reaches this
#: part of the weakest axis's own cut-off at its kxp (the refined speed loop gains a few
#: per cent on the pool's)
OWN_LIMITED_REACH = 0.9
#: levels and first step (of the search's) of each axis's refinement at the shared kxp
REFINE_LEVELS, REFINE_STEP = 4, 0.5
#: the profile search's first step and last step in ln kxp, and the gain a step must
#: make to be kept (relative)
PROFILE_STEP, PROFILE_END, PROFILE_GAIN = 0.02, 0.005, 1e-6
#: pool rows refined per axis for its largest kxp (:func:`max_kxp`)
MAX_KXP_SEEDS = 4


def batch_size(memory_budget: int = MEMORY_BUDGET) -> int:
    """Designs per tuning batch within ``memory_budget`` [bytes] (1 to :data:`MAX_BATCH`).

    Half the budget holds the designs of a batch (:data:`DESIGN_BYTES` each); the other
    half bounds one vectorised pass (:class:`~slides.stages.tuning.bank.Bank` splits its
    rows into chunks that fit), so the memory of a batch never grows with the size of a
    study.
    """
    return int(min(MAX_BATCH, max(1, (memory_budget // 2) // DESIGN_BYTES)))


def _key(blocks: LoopBlocks, problem: Tuning):
    ident = blocks.identity()
    return (id(blocks),) if ident is None else (ident, problem)


def _no_tuning(bank: Bank, a: int, problem: Tuning, pool_ok: bool) -> str:
    """Why axis ``a`` of ``bank`` has no tuning: the speed loop, or the position-loop
    limits that alone admit no kxp with any speed loop of the pool."""
    box = bank.boxes[a]
    if box.empty:
        return (
            "no stable tuning: the admissible kvp is empty (speed bandwidth "
            f"{problem.speed_bandwidth_min:g} Hz above {problem.speed_bandwidth_max_fraction:g} of the speed clock)"
        )
    if not pool_ok:
        return (
            "no stable tuning: no kvp of the admissible box meets the speed-loop phase margin "
            f">= {problem.speed_phase_margin_deg:g} deg and gain margin >= {problem.gain_margin_db:g} dB "
            f"at any Tn in {box.tn[0] * 1e3:g}-{box.tn[1] * 1e3:g} ms"
        )
    ax, kvp, tn, _, _ = coarse_pool(bank, np.array([a]))
    texts = {
        "position_phase_margin_deg": f"position-loop phase margin >= {problem.position_phase_margin_deg:g} deg",
        "gain_margin_db": f"position-loop gain margin >= {problem.gain_margin_db:g} dB",
        "max_peak_db": f"closed-loop peak <= {problem.max_peak_db:g} dB",
    }
    # each limit alone (the others made trivial): does any pool speed loop admit a kxp?
    loose = {"position_phase_margin_deg": 1e-3, "gain_margin_db": 1e-3, "max_peak_db": 19.9}
    alone = []
    for name in texts:
        one = problem.model_copy(update={k: v for k, v in loose.items() if k != name})
        b = Bank([bank.pieces[a]], [one], 2**26, speed=[bank.speed_pieces[a]])
        gl = b.rows(np.zeros(ax.size, int), kvp, tn)
        if not gl.iv_count.any():
            alone.append(texts[name])
    what = "; ".join(alone) if alone else "no gain set meets all position-loop limits at once"
    return f"no stable tuning: {what} (no kxp in {box.kxp[0]:g}-{box.kxp[1]:g} 1/s)"


NOT_VERIFIED = (
    "no stable tuning: no gain set passed the Nyquist check and the limits on the dense grid"
)


def tune_machines(machines, *, memory_budget: int = MEMORY_BUDGET, return_exceptions: bool = False):
    """:func:`tune_machine` for many designs in one vectorised pass.

    ``machines`` is a sequence of ``(blocks by axis, problem)``; the result of each equals
    :func:`tune_machine` for it. With ``return_exceptions`` a design whose evaluation
    raises gets its exception as its result (the batch is then tuned design by design, to
    find it; the others' results are the same).
    """
    machines = list(machines)
    if not machines:
        return []
    try:
        return _tune(machines, memory_budget)
    except Exception as exc:
        if not return_exceptions:
            raise
        if len(machines) == 1:
            return [exc]
    out = []
    for m in machines:
        try:
            out.append(_tune([m], memory_budget)[0])
        except Exception as exc:
            if not return_exceptions:
                raise
            out.append(exc)
    return out


def gain_bank(machines, memory_budget: int = MEMORY_BUDGET):
    """The distinct axes of ``machines`` (:func:`_key`: the same plant spec, loop
    settings and limits is one axis) stacked on their gain grids, the speed loop's
    pieces on the dense grid: ``(bank, designs)`` with ``designs[i]`` the ``(name, bank
    axis)`` of each axis of machine ``i``."""
    index, pieces, speed, tunings, designs = {}, [], [], [], []
    for blocks, problem in machines:
        d = []
        for n, b in blocks.items():
            key = _key(b, problem)
            if key not in index:
                index[key] = len(pieces)
                pieces.append(AxisPieces.on(b, gain_grid(b)))
                speed.append(AxisPieces.on(b, default_omega(b)))
                tunings.append(problem)
            d.append((n, index[key]))
        designs.append(d)
    return Bank(pieces, tunings, memory_budget, speed=speed), designs


def _tune(machines, memory_budget: int) -> list[MachineTuning]:
    # 1. the distinct axes of the call, each on its gain grid
    bank, designs = gain_bank(machines, memory_budget)
    n_axes = len(bank)
    pool = shared.pool_envelopes(bank)
    pool_own, pool_rows = pool.own, pool.count
    # 2. every axis's own optimum (kxp free)
    has_pool = np.isfinite(pool_own[:, 0, 0])
    own_axes = np.flatnonzero(has_pool)
    ns = max(len(d) for d in designs)
    own_fc = np.full(n_axes, -np.inf)
    own_k = np.full(n_axes, np.nan)
    own_tn = np.full(n_axes, np.nan)
    own_kvp = np.full(n_axes, np.nan)
    own_rows = np.zeros(n_axes, np.int64)
    # every axis's own search from each of its pool basins; the best end is its optimum
    own_ends: dict = {}
    ax_s, s_s = np.nonzero(np.isfinite(pool_own[:, :, 0]))
    if ax_s.size:
        axm = np.full((ax_s.size, ns), -1)
        axm[:, 0] = ax_s
        st = compass.start(
            bank, axm, _pad(pool_own[ax_s, s_s, 1], ns), _pad(pool_own[ax_s, s_s, 0], ns)
        )
        st, fc, k, rows = compass.descend(bank, st)
        for r, a in enumerate(ax_s.tolist()):  # starts in order: a tie keeps the first
            own_rows[a] += rows[r, 0]
            if np.isfinite(fc[r]):
                own_ends.setdefault(a, []).append((float(fc[r]), st.tn[r, 0], st.kvp[r, 0]))
            if fc[r] > own_fc[a]:
                own_fc[a], own_k[a] = fc[r], k[r]
                own_tn[a], own_kvp[a] = st.tn[r, 0], st.kvp[r, 0]
    own_ok = np.isfinite(own_fc)
    # 3. the shared kxp of every design whose axes all have an own optimum
    shared_designs = [
        i
        for i, (d, (_, problem)) in enumerate(zip(designs, machines, strict=True))
        if problem.shared_kxp and len(d) > 1 and all(own_ok[a] for _, a in d)
    ]
    # the axis of each shared design whose pool admits the smallest kxp: its kxp limit
    edges = _edges(
        bank,
        pool,
        sorted(
            {min((a for _, a in designs[i]), key=lambda a: pool.top[a]) for i in shared_designs}
        ),
    )
    plans = _shared_search(
        bank, designs, shared_designs, own_fc, own_k, own_tn, own_kvp, pool, edges
    )
    # 4. the dense polish: own optima and the joint designs (kxp free), then every axis of
    # a design at its design's polished kxp (the own-limited ones at their weakest axis's)
    slot = {a: (machines[i][0][n], machines[i][1]) for i, d in enumerate(designs) for n, a in d}
    groups = [Group([slot[a]], own_tn[[a]], own_kvp[[a]]) for a in own_axes]
    joint_ids = [i for i in shared_designs if plans[i]["kind"] == "joint"]
    for i in joint_ids:
        p = plans[i]
        groups.append(Group([slot[a] for _, a in designs[i]], p["tn"], p["kvp"]))
    done = polish(groups, memory_budget) if groups else []
    own_dense = dict(zip(own_axes.tolist(), done[: own_axes.size], strict=True))
    joint_dense = dict(zip(joint_ids, done[own_axes.size :], strict=True))
    _other_ends(own_dense, own_ends, own_fc, own_tn, slot, memory_budget)
    _other_joint_ends(joint_dense, plans, joint_ids, designs, slot, memory_budget)
    fixed = _fixed_polish(
        designs, plans, shared_designs, own_dense, joint_dense, slot, memory_budget
    )
    # an own-limited design whose other axes fall short of the weakest on the dense grid:
    # its axes together after all
    retry = [
        i
        for i in shared_designs
        if plans[i]["kind"] == "own" and not _reaches(plans[i], fixed.get(i), own_dense)
    ]
    if retry:
        groups = [
            Group([slot[a] for _, a in designs[i]], plans[i]["tn"], plans[i]["kvp"]) for i in retry
        ]
        for i, r in zip(retry, polish(groups, memory_budget), strict=True):
            joint_dense[i] = r
            plans[i]["kind"] = "joint"
        fixed.update(
            _fixed_polish(designs, plans, retry, own_dense, joint_dense, slot, memory_budget)
        )
    # 5. the results
    out = []
    for i, (d, (_, problem)) in enumerate(zip(designs, machines, strict=True)):
        own = {}
        for n, a in d:
            own[n] = _axis_tuning(
                bank, a, problem, pool_rows[a] > 0, own_dense.get(a), 0, pool_rows[a] + own_rows[a]
            )
        base = {n: int(pool_rows[a] + own_rows[a]) for n, a in d}
        usable = {n: t.gains.kxp for n, t in own.items() if t.gains is not None}
        if not (problem.shared_kxp and len(d) > 1):
            out.append(MachineTuning(own, own, usable, None, None, "independent kxp"))
            continue
        bad = [n for n, t in own.items() if t.gains is None]
        if bad:
            out.append(
                MachineTuning(
                    own, own, usable, None, bad[0], f"axis {bad[0]}: {own[bad[0]].reason}"
                )
            )
            continue
        p = plans[i]
        names = [n for n, _ in d]
        f = fixed.get(i)
        if f is None:
            axes = {
                n: AxisTuning(None, None, None, NOT_VERIFIED, base[n] + p["rows"][q])
                for q, n in enumerate(names)
            }
        else:
            slots = iter(range(len(f.gains)))
            axes = {}
            for q, n in enumerate(names):
                if p["kind"] == "own" and q == p["w"]:
                    axes[n] = own[n]
                else:
                    extra = joint_dense[i].rows[q] if p["kind"] == "joint" else 0
                    axes[n] = _from_polished(
                        f, next(slots), base[n] + p["rows"][q] + extra, problem
                    )
        if any(t.gains is None for t in axes.values()):
            n = next(n for n, t in axes.items() if t.gains is None)
            out.append(MachineTuning(axes, own, usable, None, n, f"axis {n}: {axes[n].reason}"))
            continue
        k = next(iter(axes.values())).gains.kxp
        out.append(MachineTuning(axes, own, usable, k, None, "shared kxp"))
    return _set_limiting(out, machines, memory_budget)


def _set_limiting(out, machines, memory_budget):
    """The axis that limits the shared kxp (thesis §4.1.1: "limited in the z-axis"): the
    one whose cut-off falls most, or which leaves its limits, when kxp rises by
    :data:`RISE` with the speed loops held (exact, on the dense grid); ties go to the
    first axis in machine order."""
    todo = [i for i, t in enumerate(out) if t.shared_kxp is not None]
    if not todo:
        return out
    pieces, tunings, gains, where = [], [], [], []
    for i in todo:
        blocks, problem = machines[i]
        for n, t in out[i].axes.items():
            pieces.append(AxisPieces.on(blocks[n], default_omega(blocks[n])))
            tunings.append(problem)
            gains.append(t.gains)
            where.append((i, n))
    bank = Bank(pieces, tunings, memory_budget, dtype=complex)
    idx = np.arange(len(pieces))
    gl = bank.rows(idx, np.array([g.kvp for g in gains]), np.array([g.tn for g in gains]))
    k = np.array([g.kxp for g in gains])
    now, up = gl.score(idx, k), gl.score(idx, k * (1.0 + RISE))
    drop = np.where(np.isfinite(up), (up - now) / now, -np.inf)
    by: dict = {}
    for (i, n), dr in zip(where, drop, strict=True):
        by.setdefault(i, []).append((dr, n))
    for i, rows in by.items():
        lowest = min(dr for dr, _ in rows)
        name = next(n for dr, n in rows if dr <= lowest)
        t = out[i]
        out[i] = MachineTuning(t.axes, t.own, t.usable, t.shared_kxp, name, t.reason)
    return out


def _fixed_polish(designs, plans, ids, own_dense, joint_dense, slot, memory_budget):
    """Every axis of the designs ``ids`` refined on the dense grid at the design's kxp (the
    weakest axis's own one if own-limited: that axis is its own optimum): each axis alone
    at that kxp, for its own best cut-off there. Returns per design a
    :class:`Polished` of its refined axes in order (None if one fails the check)."""
    groups, owners = [], []
    for i in ids:
        p = plans[i]
        n = len(designs[i])
        if p["kind"] == "own":
            weak = own_dense[p["weak"]]
            if weak.cutoff_hz is None:
                continue
            k, qs = weak.gains[0].kxp, [q for q in range(n) if q != p["w"]]
            tn, kvp = p["tn"][qs], p["kvp"][qs]
        else:
            j = joint_dense[i]
            if j.cutoff_hz is None:
                continue
            k, qs = j.gains[0].kxp, list(range(n))
            tn = np.array([g.tn for g in j.gains])
            kvp = np.array([g.kvp for g in j.gains])
        for q, t, v in zip(qs, tn, kvp, strict=True):
            groups.append(Group([slot[designs[i][q][1]]], np.array([t]), np.array([v]), kfix=k))
            owners.append(i)
    out = {}
    for i, r in zip(owners, polish(groups, memory_budget) if groups else [], strict=True):
        q = len(out.get(i, []))
        if r.cutoff_hz is None and plans[i]["kind"] == "joint":
            # the joint polish's own verified speed loop at this kxp: never worse
            j = joint_dense[i]
            r = Polished(
                [j.gains[q]], [j.closed[q]], j.closed[q].cutoff_hz, [r.rows[0]], [j.kup[q]]
            )
        out.setdefault(i, []).append(r)
    # one Polished per design, its slots in order
    joined = {}
    for i, parts in out.items():
        if any(r.cutoff_hz is None for r in parts):
            joined[i] = None
            continue
        joined[i] = Polished(
            [r.gains[0] for r in parts],
            [r.closed[0] for r in parts],
            min(r.cutoff_hz for r in parts),
            [r.rows[0] for r in parts],
            [r.kup[0] for r in parts],
        )
    return joined


def _other_ends(own_dense, own_ends, own_fc, own_tn, slot, memory_budget) -> None:
    """An axis whose polished own optimum falls short of its search score (a knife edge
    of the cut-off criterion the dense grid does not hold: |T| resting on -3 dB over a
    band) gets its other basins' ends polished too; the best verified one is its own."""
    short = [
        a
        for a, p in own_dense.items()
        if len(own_ends.get(a, ())) > 1
        and (p.cutoff_hz is None or p.cutoff_hz < own_fc[a] * (1.0 - SHORT))
    ]
    groups, owner = [], []
    for a in short:
        for _, t, k in own_ends[a]:
            if t != own_tn[a]:
                groups.append(Group([slot[a]], np.array([t]), np.array([k])))
                owner.append(a)
    for a, p in zip(owner, polish(groups, memory_budget) if groups else [], strict=True):
        best = own_dense[a]
        if p.cutoff_hz is not None and (best.cutoff_hz is None or p.cutoff_hz > best.cutoff_hz):
            own_dense[a] = p


def _other_joint_ends(joint_dense, plans, ids, designs, slot, memory_budget) -> None:
    """A joint design whose polished optimum falls short of its search score (a knife
    edge, as in :func:`_other_ends`) gets its other starts' ends polished too; the best
    verified one is its joint optimum."""
    groups, owner = [], []
    for i in ids:
        p, jd = plans[i], joint_dense[i]
        short = jd.cutoff_hz is None or jd.cutoff_hz < p.get("score", -np.inf) * (1.0 - SHORT)
        if not (short and p.get("ends")):
            continue
        for tn, kvp in p["ends"]:
            groups.append(Group([slot[a] for _, a in designs[i]], tn, kvp))
            owner.append(i)
    for i, r in zip(owner, polish(groups, memory_budget) if groups else [], strict=True):
        best = joint_dense[i]
        if r.cutoff_hz is not None and (best.cutoff_hz is None or r.cutoff_hz > best.cutoff_hz):
            joint_dense[i] = r


def _reaches(plan, fixed, own_dense) -> bool:
    """The other axes of an own-limited design reach its weakest axis's own cut-off."""
    weak = own_dense[plan["weak"]].cutoff_hz
    return weak is not None and fixed is not None and fixed.cutoff_hz >= weak * (1.0 - REACH)


def _pad(x, ns):
    out = np.full((np.size(x), ns), np.nan)
    out[:, 0] = x
    return out


def _largest_kxp(bank, axes, tn, kvp):
    """The compass on the largest admissible kxp from the speed loops ``(tn, kvp)`` of
    bank axes ``axes`` (one start each): ``(state, found, best)``, ``best[a]`` the row
    of axis ``a``'s largest ``found`` (its first start where none is finite)."""
    st = compass.start(bank, axes[:, None], tn[:, None], kvp[:, None])
    st, found, _, _ = compass.descend(bank, st, kfix="max")
    best: dict = {}
    for r, a in enumerate(axes.tolist()):
        if a not in best or found[r] > found[best[a]]:
            best[a] = r
    return st, found, best


def _edges(bank, pool, axes) -> dict:
    """Per bank axis of ``axes``: ``(K, tn, kvp)``, the largest kxp it admits with any
    speed loop and that speed loop (the compass on the largest admissible kxp from the
    pool rows that admit the largest, as :func:`max_kxp`). The machine's kxp cannot
    exceed its axes' smallest such limit, and where that limit binds (thesis §4.1.1: "the
    maximum value for the proportional gain in the position control ... is limited in
    the z-axis") the machine's optimum sits on it, with the limiting axis's speed loop
    traded for a higher kxp; a joint search starts there."""
    seeds = [(a, s) for a in axes for s in range(pool.top_seeds.shape[1])]
    seeds = [(a, s) for a, s in seeds if np.isfinite(pool.top_seeds[a, s, 0])]
    if not seeds:
        return {}
    sa = np.array([a for a, _ in seeds])
    ss = np.array([s for _, s in seeds])
    st, found, best = _largest_kxp(bank, sa, pool.top_seeds[sa, ss, 1], pool.top_seeds[sa, ss, 0])
    return {
        a: (float(found[r]), float(st.tn[r, 0]), float(st.kvp[r, 0]))
        for a, r in best.items()
        if np.isfinite(found[r])
    }


def _shared_search(bank, designs, ids, own_fc, own_k, own_tn, own_kvp, pool, edges):
    """Per design of ``ids``: its plan on the gain grid (:mod:`shared` steps 1-2, then
    each axis refined at the design's kxp and the kxp moved along the profile)."""
    kgrid, env, theta = pool.kgrid, pool.env, pool.theta
    plans = {}
    if not ids:
        return plans
    ns = max(len(d) for d in designs)
    # 1. own-limited: the other axes at the weakest axis's own kxp, for the designs whose
    # other axes' envelopes come near the weakest axis's own cut-off there
    fx_axm, fx_tn, fx_kvp, fx_k, fx_of = [], [], [], [], []
    for i in ids:
        axes = np.array([a for _, a in designs[i]])
        w = int(np.argmin(own_fc[axes]))
        kw = own_k[axes[w]]
        j = shared.nearest(kgrid, kw)[0]
        plans[i] = {"w": w, "weak": int(axes[w]), "kw": kw}
        others = [q for q in range(axes.size) if q != w]
        plans[i]["try"] = all(
            env[axes[q], j] >= OWN_LIMITED_REACH * own_fc[axes[w]] for q in others
        )
        plans[i]["tn"] = np.array([own_tn[a] for a in axes])
        plans[i]["kvp"] = np.array([own_kvp[a] for a in axes])
        plans[i]["rows"] = [0] * axes.size
        for q in others:
            a = axes[q]
            t = theta[a, j] if np.isfinite(theta[a, j, 0]) else (own_kvp[a], own_tn[a])
            plans[i]["tn"][q], plans[i]["kvp"][q] = t[1], t[0]
            if plans[i]["try"]:
                (
                    fx_axm.append(a),
                    fx_tn.append(t[1]),
                    fx_kvp.append(t[0]),
                    fx_k.append(kw),
                    fx_of.append((i, q)),
                )
    reached = {}
    if fx_axm:
        axm = np.full((len(fx_axm), ns), -1)
        axm[:, 0] = fx_axm
        st = compass.start(bank, axm, _pad(fx_tn, ns), _pad(fx_kvp, ns))
        st, fc, _, rows = compass.descend(bank, st, kfix=np.array(fx_k))
        for r, (i, q) in enumerate(fx_of):
            p = plans[i]
            p["tn"][q], p["kvp"][q], p["rows"][q] = st.tn[r, 0], st.kvp[r, 0], int(rows[r, 0])
            ok = fc[r] >= own_fc[designs[i][p["w"]][1]] * (1.0 - REACH)
            reached[i] = reached.get(i, True) and bool(ok)
    joint = []
    for i in ids:
        p = plans[i]
        p["kind"] = "own" if reached.get(i, False) else "joint"
        if p["kind"] == "joint":
            joint.append(i)
    if not joint:
        return plans
    # 2. the axes together, from the envelopes' best kxp
    starts_axm, starts_tn, starts_kvp, owner = [], [], [], []
    for i in joint:
        axes = np.array([a for _, a in designs[i]])
        p = plans[i]
        found = shared.envelope_starts(kgrid, env, theta, axes, ENVELOPE_STARTS, START_WITHIN)
        starts = [[t, k] for _, k, t in found]
        cands = {"envelope": starts, "own": [[p["tn"], p["kvp"]]], "edge": []}
        for q, a in enumerate(axes):
            if a not in (edges or {}) or not found:
                continue
            top, t_e, k_e = edges[a]
            if top > EDGE_NEAR * kgrid[found[0][0]]:
                continue  # the envelopes peak well below the limit
            below = np.flatnonzero(kgrid <= top)
            if not below.size:
                continue
            j = below[-1]
            tn_s, kvp_s = theta[axes, j, 1].copy(), theta[axes, j, 0].copy()
            tn_s[q], kvp_s[q] = t_e, k_e
            cands["edge"].append([tn_s, kvp_s])
        use = [c for w in JOINT_STARTS for c in cands[w] if np.isfinite(c[0]).all()]
        for cand in use or cands["own"]:
            row = np.full(ns, -1)
            row[: axes.size] = axes
            starts_axm.append(row)
            starts_tn.append(np.r_[cand[0], np.full(ns - axes.size, np.nan)])
            starts_kvp.append(np.r_[cand[1], np.full(ns - axes.size, np.nan)])
            owner.append(i)
    if not owner:
        return plans
    # every start refined in full: a knife edge of the cut-off criterion makes the early
    # levels' scores a poor guide to which basin ends best
    st = compass.start(bank, np.array(starts_axm), np.array(starts_tn), np.array(starts_kvp))
    st, fc, kbest, rows = compass.descend(bank, st)
    best = {}
    for r, i in enumerate(owner):
        if i not in best or fc[r] > best[i][0]:
            best[i] = (fc[r], r)
    for i in joint:
        n = len(designs[i])
        fc_i, r = best.get(i, (-np.inf, None))
        p = plans[i]
        if r is not None and np.isfinite(fc_i):
            p["tn"], p["kvp"], p["k"] = st.tn[r, :n], st.kvp[r, :n], kbest[r]
            p["score"] = float(fc_i)
            p["ends"] = [
                (st.tn[rr, :n].copy(), st.kvp[rr, :n].copy())
                for rr, o in enumerate(owner)
                if o == i and rr != r and np.isfinite(fc[rr])
            ]
        total = sum(int(rows[rr, :n].sum()) for rr, o in enumerate(owner) if o == i)
        p["rows"] = [pr + total // n for pr in p["rows"]]
    # 3. each axis of a joint design refined alone at the design's kxp (the one whose
    # cut-off is the machine's gains a little more than the joint search's steps give),
    # from its joint speed loop and from its own optimum's (the joint search can end in
    # another basin of Tn than the axis's own; the pool's two basins at each kxp are the
    # profile step's starts)
    fx = [
        (i, q, src)
        for i in joint
        if np.isfinite(plans[i].get("k", np.nan))
        for q in range(len(designs[i]))
        for src in ("joint", "own")
    ]
    fx = [f for f in fx if f[2] == "joint" or np.isfinite(own_tn[designs[f[0]][f[1]][1]])]
    if fx:

        def seed(i, q, src):
            a = designs[i][q][1]
            return (
                (plans[i]["tn"][q], plans[i]["kvp"][q])
                if src == "joint"
                else (own_tn[a], own_kvp[a])
            )

        axm = np.full((len(fx), ns), -1)
        axm[:, 0] = [designs[i][q][1] for i, q, _ in fx]
        tn0 = _pad([seed(*f)[0] for f in fx], ns)
        kvp0 = _pad([seed(*f)[1] for f in fx], ns)
        st, fc, _, rows = compass.descend(
            bank,
            compass.start(bank, axm, tn0, kvp0),
            kfix=np.array([plans[i]["k"] for i, _, _ in fx]),
            levels=REFINE_LEVELS,
            step=REFINE_STEP,
        )
        best: dict = {}
        for r, (i, q, _) in enumerate(fx):
            plans[i]["rows"][q] += int(rows[r, 0])
            if (i, q) not in best or fc[r] > fc[best[(i, q)]]:
                best[(i, q)] = r
        value = {}
        for (i, q), r in best.items():
            plans[i]["tn"][q], plans[i]["kvp"][q] = st.tn[r, 0], st.kvp[r, 0]
            value[i] = min(value.get(i, np.inf), float(fc[r]))
        _profile(bank, designs, plans, value, ns, pool)
    return plans


def _profile(bank, designs, plans, value, ns, pool) -> None:
    """4. The shared kxp moved along the machine's profile ``min_a F_a(kxp)``, each axis's
    ``F_a`` its own best cut-off at that kxp (every axis refined alone there, from its
    speed loop at the current kxp): steps of :data:`PROFILE_STEP` in ln kxp both ways, a
    step kept while it gains and halved when it does not, down to :data:`PROFILE_END`.
    Given the kxp the axes are independent, so this is the exact coordinate the joint
    compass moves only through the speed loops; where two axes' cut-offs cross (or one's
    kxp limit binds) the joint compass stopped up to 0.7 % short of it."""
    step = {i: PROFILE_STEP for i, v in value.items() if np.isfinite(v)}
    while step:
        reqs, seeds = [], []
        for i in step:
            for sign in (-1.0, 1.0):
                k_new = plans[i]["k"] * np.exp(sign * step[i])
                j = shared.nearest(pool.kgrid, k_new)[0]
                for q, (_, a) in enumerate(designs[i]):
                    here = (plans[i]["tn"][q], plans[i]["kvp"][q])
                    for t, v in (here, pool.theta[a, j, ::-1], pool.theta_alt[a, j, ::-1]):
                        if np.isfinite(t):
                            reqs.append((i, sign, q))
                            seeds.append((t, v, k_new))
        # the seeds read at the new kxp as they are; the best of each axis is refined
        axm = np.full((len(reqs), ns), -1)
        axm[:, 0] = [designs[i][q][1] for i, _, q in reqs]
        tn0 = _pad([t for t, _, _ in seeds], ns)
        kvp0 = _pad([v for _, v, _ in seeds], ns)
        k = np.array([kk for _, _, kk in seeds])
        first, _ = compass.start(bank, axm, tn0, kvp0).score(k)
        pick: dict = {}
        for r, key in enumerate(reqs):
            plans[key[0]]["rows"][key[2]] += 1
            if key not in pick or first[r] > first[pick[key]]:
                pick[key] = r
        keys = list(pick)
        sel = np.array([pick[key] for key in keys])
        st, fc, _, rows = compass.descend(
            bank,
            compass.start(bank, axm[sel], tn0[sel], kvp0[sel]),
            kfix=k[sel],
            levels=REFINE_LEVELS,
            step=REFINE_STEP,
        )
        k = k[sel]
        per: dict = {}  # (i, sign, q): its row
        for r, (i, sign, q) in enumerate(keys):
            plans[i]["rows"][q] += int(rows[r, 0])
            per[(i, sign, q)] = r
        got: dict = {}
        for i in step:
            for sign in (-1.0, 1.0):
                at = [per.get((i, sign, q)) for q in range(len(designs[i]))]
                v = -np.inf if None in at else min(float(fc[r]) for r in at)
                got[(i, sign)] = (v, at)
        for i in list(step):
            sign = max((-1.0, 1.0), key=lambda sg: got[(i, sg)][0])
            v, at = got[(i, sign)]
            if v > value[i] * (1.0 + PROFILE_GAIN):
                value[i] = v
                plans[i]["k"] = float(k[at[0]])
                plans[i]["tn"] = np.array([st.tn[r, 0] for r in at])
                plans[i]["kvp"] = np.array([st.kvp[r, 0] for r in at])
            else:
                step[i] *= 0.5
                if step[i] < PROFILE_END:
                    del step[i]


def _axis_tuning(bank, a, problem, pool_ok, dense, q, rows) -> AxisTuning:
    if dense is None:
        return AxisTuning(None, None, None, _no_tuning(bank, a, problem, pool_ok), int(rows))
    return _from_polished(dense, q, int(rows), problem)


def _from_polished(p, q, rows, problem) -> AxisTuning:
    rows = int(rows) + int(p.rows[q])
    if p.cutoff_hz is None or p.gains[q] is None:
        return AxisTuning(None, None, None, NOT_VERIFIED, rows)
    c = p.closed[q]
    return AxisTuning(
        c.gains, c.cutoff_hz, p.kup[q], "tuned", rows, (c.stable_speed, c.stable_position), c
    )


def tune_machine(blocks: dict[str, LoopBlocks], problem: Tuning) -> MachineTuning:
    """The best machine cut-off with one kxp for its axes (thesis ch. 4 assumption 7; each
    axis its own with ``shared_kxp: false``): a batch of one of :func:`tune_machines`."""
    return tune_machines([(blocks, problem)])[0]


def tune_axis(blocks: LoopBlocks, problem: Tuning, *, kxp: float | None = None) -> AxisTuning:
    """Tune one axis for the highest cut-off; with ``kxp`` given, at that kxp."""
    return tune_axes([(blocks, problem) if kxp is None else (blocks, problem, kxp)])[0]


def tune_axes(axes, *, memory_budget: int = MEMORY_BUDGET) -> list[AxisTuning]:
    """:func:`tune_axis` for many axes: ``(blocks, problem)`` or ``(blocks, problem, kxp)``."""
    axes = list(axes)
    free = [i for i, a in enumerate(axes) if len(a) == 2 or a[2] is None]
    out: list = [None] * len(axes)
    if free:
        res = tune_machines(
            [({"axis": axes[i][0]}, axes[i][1]) for i in free], memory_budget=memory_budget
        )
        for i, r in zip(free, res, strict=True):
            out[i] = r.axes["axis"]
    rest = [i for i in range(len(axes)) if out[i] is None]
    if rest:
        for i, r in zip(rest, _at_kxp([axes[i] for i in rest], memory_budget), strict=True):
            out[i] = r
    return out


def _at_kxp(axes, memory_budget) -> list[AxisTuning]:
    """Axes tuned at a given kxp each: the pool's speed loop nearest to it, refined at it."""
    bank, designs = gain_bank([({"axis": b}, problem) for b, problem, _ in axes], memory_budget)
    which = [d[0][1] for d in designs]
    pool = shared.pool_envelopes(bank)
    kgrid, theta, pool_rows = pool.kgrid, pool.theta, pool.count
    k = np.array([float(a[2]) for a in axes])
    j = shared.nearest(kgrid, k)
    which = np.array(which)
    out: list = [None] * len(axes)
    ok = np.isfinite(theta[which, j, 0])
    idx = np.flatnonzero(ok)
    for i in np.flatnonzero(~ok):
        out[i] = AxisTuning(
            None,
            None,
            None,
            _no_tuning(bank, which[i], axes[i][1], pool_rows[which[i]] > 0),
            int(pool_rows[which[i]]),
        )
    if idx.size:
        axm = which[idx][:, None]
        st = compass.start(
            bank, axm, theta[which[idx], j[idx], 1][:, None], theta[which[idx], j[idx], 0][:, None]
        )
        st, fc, _, rows = compass.descend(bank, st, kfix=k[idx])
        groups = [
            Group([(axes[i][0], axes[i][1])], st.tn[r], st.kvp[r], kfix=k[i])
            for r, i in enumerate(idx)
        ]
        for r, (i, p) in enumerate(zip(idx, polish(groups, memory_budget), strict=True)):
            out[i] = _from_polished(p, 0, pool_rows[which[i]] + rows[r, 0], axes[i][1])
    return out


def max_kxp(axes, *, memory_budget: int = MEMORY_BUDGET) -> list:
    """The largest kxp at which each axis ``(blocks, problem)`` meets every limit with some
    speed loop, verified on the dense grid (None: none): what an axis allows another
    that shares its kxp (thesis §4.1.1, "the maximum value for the proportional gain in
    the position control ... is limited in the z-axis"). The speed loop is searched for
    it (the compass on the largest admissible kxp instead of the cut-off)."""
    axes = list(axes)
    bank, designs = gain_bank([({"axis": b}, problem) for b, problem in axes], memory_budget)
    which = np.array([d[0][1] for d in designs])
    ax, kvp, tn, _, _ = coarse_pool(bank, np.arange(len(bank)))
    out: list = [None] * len(axes)
    if not ax.size:
        return out
    gl = bank.rows(ax, kvp, tn)
    valid = np.arange(gl.iv_hi.shape[1]) < gl.iv_count[:, None]
    top = np.max(np.where(valid, gl.iv_hi, -np.inf), axis=1)
    # the pool's best few per axis (the largest kxp has several local maxima in the
    # speed loop), each refined; the best of them polished
    seeds = []
    for a in range(len(bank)):
        r = np.flatnonzero((ax == a) & np.isfinite(top))
        seeds += [(a, i) for i in r[np.argsort(-top[r], kind="stable")][:MAX_KXP_SEEDS]]
    if not seeds:
        return out
    sa = np.array([a for a, _ in seeds])
    sr = np.array([i for _, i in seeds])
    st, _, pick = _largest_kxp(bank, sa, tn[sr], kvp[sr])
    axes_ok = np.array(sorted(pick))
    st_rows = np.array([pick[a] for a in axes_ok])
    slot = {a: (b, problem) for (b, problem), a in zip(axes, which, strict=True)}
    groups = [
        Group([slot[a]], st.tn[r], st.kvp[r], kfix="max")
        for r, a in zip(st_rows, axes_ok, strict=True)
    ]
    done = dict(zip(axes_ok.tolist(), polish(groups, memory_budget), strict=True))
    for i, a in enumerate(which):
        p = done.get(int(a))
        if p is not None and p.cutoff_hz is not None:
            out[i] = p.gains[0].kxp
    return out


def evaluate_tuned(blocks: LoopBlocks, tuning: AxisTuning, *, omega=None):
    """The closed loop at the tuned gains (None when there are none)."""
    if tuning.gains is None:
        return None
    if tuning.closed is not None and omega is None:
        return tuning.closed
    return closed_loop(blocks, tuning.gains, omega=omega, verified=tuning.verified)
