"""Automatic P-PI tuning: maximise the position cut-off under fixed robustness limits.

A deterministic search vectorised over candidates: a speed-loop grid (kvp [N m s/rad],
Tn [s]) checked against the speed-loop margins, the largest ``kxp`` [1/s] meeting the
position-loop margins and peak limit, refined, the winner verified by Nyquist; with a
shared kxp (thesis ch. 4 assumption 7) the speed-loop steps at that kxp.
:func:`tune_machines` tunes many designs in one vectorised pass (within
:data:`MEMORY_BUDGET`), sharing the searches of axes they share (:func:`clear_cache`),
with exactly the results of :func:`tune_machine`; the search and the batches:
``slides/docs/tuning.md``.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from slides.kept import Kept, hashable
from slides.model.design import Gains, Tuning
from slides.plant.loop import LoopBlocks
from slides.stages.closed_loop import (
    clear_kept,
    closed_loop,
    closed_loops,
    cutoff_criterion,
    cutoff_frequency,
    margins,
    peak_m2,
    position_loops,
    position_stage,
    position_stage_m2,
    speed_open_loop,
    speed_stage,
    verify_stability_many,
)

KXP_MIN, KXP_MAX = 5.0, 1500.0
#: guard band of the search grid's limits: its 80 log points interpolate peaks and
#: margins slightly optimistically, and the winner must pass on the dense grid
GUARD_DEG, GUARD_DB = 0.5, 0.05
KXP_GRID_COARSE = (8, 5)  # global scan: ~10 % resolution in kxp
KXP_GRID_FINE = (8, 6, 6)  # local refinement: ~3 % resolution, then KXP_FRACTIONS
KXP_FRACTIONS = np.array([0.6, 0.75, 0.9, 1.0])
#: candidate x kxp points from which a kxp bracket is scanned one column at a time
COLUMNWISE_ROWS = 2000


@dataclass(frozen=True)
class AxisTuning:
    """Outcome of tuning one axis; ``gains`` is None with ``reason`` when none is feasible."""

    gains: Gains | None
    cutoff_hz: float | None
    kxp_limit: float | None
    reason: str
    evaluations: int
    verified: tuple[bool, bool] | None = None
    closed: object | None = None  # the verified ClosedLoopResult on the default grid


def _grid(blocks: LoopBlocks, n: int = 80):
    """Search grid [rad/s]: 0.1 Hz to half the speed clock.

    It must start below the lowest position-loop crossover the search can produce
    (about KXP_MIN / 2 pi = 0.8 Hz), or a loop with no crossover on the grid would
    read as an infinite phase margin.
    """
    fv = 1.0 / blocks.speed_period
    return 2 * np.pi * _geomspace(0.1, 0.5 * fv, n)


def rigid_inertia(blocks: LoopBlocks) -> float:
    """The rotary inertia J the loop sees [kg m^2], from T -> phi = 1 / (J s^2) at 0.05 Hz."""
    s = 1j * 2 * np.pi * 0.05
    # the real part: viscous friction adds an imaginary (damping) term at low frequency
    return float(np.real(1.0 / (blocks.plant.angle(s) * s**2)))


class Evaluator:
    """Margins, cut-offs and kxp limits of candidate gains on the search grid (single precision)."""

    def __init__(self, blocks: LoopBlocks, limits: Tuning):
        self.b = blocks
        self.lim = limits
        self.omega = _grid(blocks)
        self.s = 1j * self.omega
        # the search runs in single precision (margins and cut-offs need ~4 digits);
        # the winner is re-evaluated in double precision by closed_loop()
        self.pre = {k: v.astype(np.complex64) for k, v in blocks.precompute(self.s).items()}
        self.s = self.s.astype(np.complex64)
        self.n = 0
        #: designs whose requests can share one vectorised evaluation: same search grid
        #: (speed clock), same place of the position loop's hold (DSC), same limits
        self.key = (
            blocks.speed_period,
            blocks.dsc,
            self.omega.size,
            tuple(limits.model_dump().values()),
        )

    def _pre(self, ndim: int) -> dict:
        """The precomputed blocks shaped to broadcast against a ``ndim`` array of rows."""
        return self.pre

    def fingerprint(self):
        """What an unverified search on this evaluator depends on: the key, the rigid
        inertia (the speed grid) and every precomputed block on the search grid, bit for
        bit. Two axes with the same fingerprint get the same search."""
        blocks = tuple((k, self.pre[k].tobytes()) for k in sorted(self.pre))
        return (self.key, rigid_inertia(self.b), blocks)

    def speed_ok(self, kvp, tn):
        kvp, tn = np.asarray(kvp, np.float32), np.asarray(tn, np.float32)
        _, lv = speed_open_loop(self.b, self.pre, self.s, kvp, tn)
        pm, gm, _ = margins(lv, self.omega)
        self.n += np.size(pm)
        ok = (pm >= self.lim.speed_phase_margin_deg + GUARD_DEG) & (
            gm >= self.lim.gain_margin_db + GUARD_DB
        )
        return ok, pm, gm

    def speed_v(self, kvp, tn):
        """The speed stage's V for candidates (computed once, reused for every kxp)."""
        kvp, tn = np.asarray(kvp, np.float32), np.asarray(tn, np.float32)
        return speed_stage(self.b, self.pre, self.s, kvp, tn, with_tv=False)[2]

    def position_v(self, v, kxp, *, with_cutoff=True):
        """(feasible, cutoff, detail) for speed stages ``v`` at their own ``kxp``; the
        cut-off only where feasible (NaN elsewhere: an infeasible candidate has none)."""
        if with_cutoff:
            lp, tp = position_stage(self.b, self._pre(np.ndim(v)), v, kxp)
            a = tp.real * tp.real + tp.imag * tp.imag
        else:
            lp, a = position_stage_m2(self.b, self._pre(np.ndim(v)), v, kxp)
        peak = peak_m2(a)
        pm, gm, _ = margins(lp, self.omega)
        self.n += np.size(pm)
        ok = (
            (pm >= self.lim.position_phase_margin_deg + GUARD_DEG)
            & (gm >= self.lim.gain_margin_db + GUARD_DB)
            & (peak <= self.lim.max_peak_db - GUARD_DB)
        )
        fc = None
        if with_cutoff:
            fc = np.full(ok.shape, np.nan)
            if ok.any():
                fc[ok] = cutoff_frequency(tp[ok], self.omega, a[ok])
        return ok, fc, (pm, gm, peak)

    def position(self, kvp, tn, kxp, *, with_cutoff=True):
        return self.position_v(self.speed_v(kvp, tn), kxp, with_cutoff=with_cutoff)

    def kxp_limit(self, v, grid=KXP_GRID_FINE):
        """Largest feasible kxp per candidate (NaN where even KXP_MIN fails).

        Feasibility shrinks as kxp grows, so the limit is bracketed on a coarse log
        grid and the bracket refined on finer grids (``grid`` points per level), one
        vectorised evaluation per level.
        """
        n = v.shape[0]
        lo = np.full(n, np.log(KXP_MIN))
        hi = np.full(n, np.log(KXP_MAX))
        ok_any = np.ones(n, bool)
        all_ok = np.ones(n, bool)
        for level, npts in enumerate(grid):
            t = np.linspace(0.0, 1.0, npts)
            grid = lo[:, None] + t[None, :] * (hi - lo)[:, None]
            # first infeasible point: the limit lies just below it
            first = self._first_infeasible(v, np.exp(grid).astype(np.float32))
            if level == 0:
                ok_any = first > 0
                all_ok = first == npts
            j = np.clip(first, 1, npts - 1)
            rows = np.arange(n)
            lo, hi = grid[rows, j - 1], np.where(first == npts, grid[:, -1], grid[rows, j])
        lim = np.where(all_ok, np.log(KXP_MAX), lo)
        return np.where(ok_any, np.exp(lim), np.nan)

    def _first_infeasible(self, v, kxp):
        """Per candidate row of ``v``, the index of the first infeasible point of its
        ``kxp`` row (``kxp.shape[1]`` when all are feasible).

        Many rows (a batch): the points are taken one column at a time and a row stops
        at its first infeasible point, since the later ones cannot change the answer;
        every point that is evaluated is computed exactly as in the one-shot form (the
        same elementwise arithmetic), so the answer is the same. The evaluation count
        stays that of the whole grid.
        """
        n, npts = kxp.shape
        self.n += n * npts
        if n * npts < COLUMNWISE_ROWS:
            ok = self._position_ok(v[:, None, :], kxp)
            bad = ~ok
            return np.where(bad.any(axis=1), np.argmax(bad, axis=1), npts)
        first = np.full(n, npts)
        alive = np.arange(n)
        for j in range(npts):
            ok = self._subset(alive)._position_ok(v[alive], kxp[alive, j])
            first[alive[~ok]] = j
            alive = alive[ok]
            if not alive.size:
                break
        return first

    def _subset(self, rows) -> Evaluator:
        """This evaluator for the candidate rows ``rows`` (one design: itself)."""
        return self

    def _position_ok(self, v, kxp):
        """Feasibility of speed stages ``v`` at ``kxp`` (as :meth:`position_v`, uncounted)."""
        lp, a = position_stage_m2(self.b, self._pre(np.ndim(v)), v, kxp)
        pm, gm, _ = margins(lp, self.omega)
        peak = peak_m2(a)
        return (
            (pm >= self.lim.position_phase_margin_deg + GUARD_DEG)
            & (gm >= self.lim.gain_margin_db + GUARD_DB)
            & (peak <= self.lim.max_peak_db - GUARD_DB)
        )

    def wait(self, _rows):
        """Nothing: a search that waits for another design's identical search."""
        return None

    def _blocks(self, rows: int) -> list:
        """The loop blocks of each of ``rows`` candidate rows (one design: its own)."""
        return [self.b] * rows

    def verify(self, kvp, tn, kxp):
        """Nyquist verdicts and the closed loop on the dense grid (:func:`closed_loops`)
        of candidate gains, one row each: (speed verdicts, position verdicts, results)."""
        blocks = self._blocks(len(kvp))
        sv, sp = verify_stability_many(blocks, kvp, tn, kxp)
        gains = [
            Gains(kxp=float(x), kvp=float(k), tn=float(t))
            for k, t, x in zip(kvp, tn, kxp, strict=True)
        ]
        res = np.empty(len(gains), object)
        res[:] = closed_loops(blocks, gains, verified=list(zip(sv, sp, strict=True)))
        return sv, sp, res

    def best_kxp(self, v, limit):
        """Cut-offs at fractions of each candidate's kxp limit: (best kxp, best cut-off,
        all kxp, all cut-offs) per candidate."""
        k = (limit[:, None] * KXP_FRACTIONS[None, :]).astype(np.float32)
        ok, fc, _ = self.position_v(v[:, None, :], k)
        score = np.where(ok & np.isfinite(fc), fc, -np.inf)
        j = np.argmax(score, axis=1)
        rows = np.arange(len(limit))
        return k[rows, j], score[rows, j], k, score


class _RowBlocks(dict):
    """The precomputed blocks of each row's design, gathered when first asked for."""

    def __init__(self, stacked, owner, mid=()):
        super().__init__()
        self._stacked, self._owner, self._mid = stacked, owner, mid

    def __missing__(self, key):
        a = self._stacked[key][self._owner]
        if self._mid:
            a = a.reshape(a.shape[0], *self._mid, a.shape[-1])
        self[key] = a
        return a


class _Stacked(dict):
    """Every design's precomputed block ``key`` stacked (design x frequency), on demand."""

    def __init__(self, evs):
        super().__init__()
        self._evs = evs

    def __missing__(self, key):
        a = np.stack([e.pre[key] for e in self._evs])
        self[key] = a
        return a


class _Rows(Evaluator):
    """An :class:`Evaluator` over candidate rows of several designs that share a key.

    ``owner[i]`` is the design (index into the designs of ``stacked``) of row ``i``;
    every row is evaluated with its own design's precomputed blocks, so each row's
    arithmetic is the one its design's own evaluator would do.
    """

    def __init__(self, first: Evaluator, owner: np.ndarray, stacked: _Stacked):
        self.b, self.lim, self.omega, self.s, self.key = (
            first.b,
            first.lim,
            first.omega,
            first.s,
            first.key,
        )
        self._owner, self._stacked = owner, stacked
        self._by_ndim: dict = {}
        self.pre = self._pre(2)
        self.n = 0

    def _subset(self, rows) -> Evaluator:
        return _Rows(self, self._owner[rows], self._stacked)

    def _blocks(self, rows: int) -> list:
        evs = self._stacked._evs
        return [evs[o].b for o in self._owner[:rows]]

    def _pre(self, ndim: int) -> dict:
        if ndim not in self._by_ndim:
            mid = (1,) * max(0, ndim - 2)
            self._by_ndim[ndim] = _RowBlocks(self._stacked, self._owner, mid)
        return self._by_ndim[ndim]


# --- batches: searches as generators of requests, served vectorised across designs --------
#: default memory budget of one batch [bytes]: how many designs a batch holds
#: (:func:`batch_size`) and how many candidate rows one vectorised evaluation takes
MEMORY_BUDGET = 256 * 2**20
#: working set of one search [bytes], measured (tracemalloc) on the shipped study: the
#: stored speed stages, seeds and verification grids of a machine design's two axes
DESIGN_BYTES = 1 * 2**20
#: largest batch of designs the driver hands the tuner
MAX_BATCH = 256
#: bytes one candidate row costs per frequency point and kxp point in an evaluation
#: (complex64 loops and the temporaries of the margins, cut-off and peak)
_ROW_BYTES = 8 * 24


def batch_size(memory_budget: int = MEMORY_BUDGET) -> int:
    """Designs per tuning batch within ``memory_budget`` [bytes] (1 to :data:`MAX_BATCH`).

    Half the budget holds the designs' searches (:data:`DESIGN_BYTES` each); the other
    half bounds one vectorised evaluation (:func:`tune_machines` splits the candidate
    rows of a step into chunks that fit), so the memory of a batch never grows with
    the size of a study.
    """
    return int(min(MAX_BATCH, max(1, (memory_budget // 2) // DESIGN_BYTES)))


@dataclass(frozen=True, eq=False)
class _Req:
    """One evaluator call a search needs before it can go on."""

    kind: str  # an Evaluator method: speed_ok, speed_v, position_v, kxp_limit, best_kxp
    ev: Evaluator
    args: tuple  # arrays with one row per candidate (axis 0)
    static: tuple = ()  # further arguments, part of the batch key

    @property
    def rows(self) -> int:
        return len(self.args[0])

    def batch_key(self):
        return (self.kind, self.ev.key, self.static, self.args[0].shape[1:-1])

    def call(self, ev: Evaluator, args):
        if self.kind == "position_v":
            return ev.position_v(*args, with_cutoff=self.static[0])
        return getattr(ev, self.kind)(*args, *self.static)


def _cat(parts):
    """Concatenate results (arrays, tuples of them, None) along axis 0."""
    first = parts[0]
    if first is None:
        return None
    if isinstance(first, tuple):
        return tuple(_cat([p[i] for p in parts]) for i in range(len(first)))
    return np.concatenate(parts, axis=0)


def _take(result, a: int, b: int):
    if result is None:
        return None
    if isinstance(result, tuple):
        return tuple(_take(r, a, b) for r in result)
    return result[a:b]


def _serve(reqs: list[_Req], memory_budget: int) -> list:
    """The results of same-key requests, from one vectorised evaluation (in chunks)."""
    first = reqs[0]
    if len(reqs) == 1 or not any(r.rows for r in reqs):
        return [r.call(r.ev, r.args) for r in reqs]
    evs, index = [], {}
    for r in reqs:
        if id(r.ev) not in index:
            index[id(r.ev)] = len(evs)
            evs.append(r.ev)
    rows = np.array([r.rows for r in reqs])
    owner = np.repeat(np.array([index[id(r.ev)] for r in reqs]), rows)
    args = tuple(np.concatenate([r.args[i] for r in reqs], axis=0) for i in range(len(first.args)))
    per_row = max(1, int(np.prod(first.args[0].shape[1:])))
    if first.kind == "kxp_limit":
        per_row *= max(first.static[0])
    elif first.kind == "best_kxp":
        per_row *= KXP_FRACTIONS.size
    chunk = max(1, (memory_budget // 2) // (per_row * _ROW_BYTES))
    stacked = _Stacked(evs)
    total = int(rows.sum())
    outs, counted = [], 0
    for a in range(0, total, chunk):
        ev = _Rows(first.ev, owner[a : a + chunk], stacked)
        outs.append(first.call(ev, tuple(x[a : a + chunk] for x in args)))
        counted += ev.n
    out = _cat(outs)
    per = counted // total if total else 0  # evaluations per row: the same for every row
    res, a = [], 0
    for r, n in zip(reqs, rows.tolist(), strict=True):
        res.append(_take(out, a, a + n))
        r.ev.n += per * n
        a += n
    return res


def _drive(gens: list, *, memory_budget: int = MEMORY_BUDGET, return_exceptions=False) -> list:
    """Run search generators in lockstep: each step's requests of one key are served by
    one vectorised evaluation; a search's own decisions stay its own.

    A search that raises ends alone: with ``return_exceptions`` its exception is its
    result (a batch of designs records a failure and goes on), otherwise it is raised.
    A vectorised evaluation that raises is repeated request by request, so only the
    searches whose own rows fail see the error.
    """
    out: list = [None] * len(gens)
    pending: dict[int, _Req] = {}

    def step(i, value=None, exc=None):
        try:
            req = gens[i].throw(exc) if exc is not None else gens[i].send(value)
        except StopIteration as stop:
            out[i] = stop.value
            pending.pop(i, None)
        except Exception as e:
            if not return_exceptions:
                raise
            out[i] = e
            pending.pop(i, None)
        else:
            pending[i] = req

    for i in range(len(gens)):
        step(i)
    while pending:
        groups: dict = {}
        for i, req in pending.items():
            groups.setdefault(req.batch_key(), []).append(i)
        for idx in groups.values():
            reqs = [pending[i] for i in idx]
            try:
                results = _serve(reqs, memory_budget)
            except Exception as e:
                if len(reqs) == 1:
                    step(idx[0], exc=e)
                    continue
                results = None
            if results is None:
                for i, r in zip(idx, reqs, strict=True):
                    try:
                        value = r.call(r.ev, r.args)
                    except Exception as e:
                        step(i, exc=e)
                    else:
                        step(i, value)
                continue
            for i, value in zip(idx, results, strict=True):
                step(i, value)
    return out


@functools.lru_cache(maxsize=64)
def _geomspace(a: float, b: float, n: int) -> np.ndarray:
    """``np.geomspace`` computed once per distinct grid (read-only: it is shared)."""
    out = np.geomspace(a, b, n)
    out.flags.writeable = False
    return out


@functools.lru_cache(maxsize=64)
def _log_steps(step: float, n: int) -> np.ndarray:
    out = np.exp(np.linspace(-step, step, n))
    out.flags.writeable = False
    return out


def speed_grid(j, fv, n_fc=14, n_tn=7):
    """Speed-loop candidates (kvp, Tn) for inertia ``j`` [kg m^2] and speed clock ``fv`` [Hz]."""
    fc = _geomspace(15.0, min(0.25 * fv, 3000.0), n_fc)
    kvp = 2 * np.pi * fc * j
    tn = _geomspace(0.3e-3, 30e-3, n_tn)
    # np.meshgrid(kvp, tn, indexing="ij"), raveled
    return np.repeat(kvp, tn.size), _tile(tn, kvp.size)


def local_grid(kvp, tn, step_k, step_t, n=5):
    """An ``n`` x ``n`` log grid around (kvp, Tn), +-``step_k`` / +-``step_t`` in log."""
    fk = _log_steps(float(step_k), n)
    ft = _log_steps(float(step_t), n)
    # np.meshgrid(kvp * fk, tn * ft, indexing="ij"), raveled
    return np.repeat(kvp * fk, n), _tile(tn * ft, n)


def _tile(a: np.ndarray, n: int) -> np.ndarray:
    """``np.tile(a, n)`` of a 1-D array (without np.tile's Python-level overhead)."""
    out = np.empty((n, a.size), a.dtype)
    out[:] = a
    return out.reshape(-1)


def _why_none(ev: Evaluator, kvp, tn, ok_v, pm_v, gm_v):
    lim = ev.lim
    if not ok_v.any():
        return (
            "no stable tuning: speed loop cannot reach phase margin "
            f">= {lim.speed_phase_margin_deg:g} deg and gain margin >= {lim.gain_margin_db:g} dB "
            f"(best found {np.nanmax(pm_v):.0f} deg, {np.nanmax(np.where(np.isfinite(gm_v), gm_v, -99)):.1f} dB)"
        )
    k, t = kvp[ok_v], tn[ok_v]
    v = yield _Req("speed_v", ev, (k, t))
    _, _, (pm, gm, peak) = yield _Req("position_v", ev, (v, np.full(k.shape, KXP_MIN)), (False,))
    fails = []
    if not (pm >= lim.position_phase_margin_deg).any():
        fails.append(f"position phase margin >= {lim.position_phase_margin_deg:g} deg")
    if not (gm >= lim.gain_margin_db).any():
        fails.append(f"position gain margin >= {lim.gain_margin_db:g} dB")
    if not (peak <= lim.max_peak_db).any():
        fails.append(f"closed-loop peak <= {lim.max_peak_db:g} dB (best {np.min(peak):.1f} dB)")
    return "no stable tuning: " + ("; ".join(fails) or "no gain set meets all limits at once")


class _Search:
    """Candidate arrays of one axis search, so a coarse scan can be refined later.

    Modes: ``"free"`` maximises the cut-off over kvp, Tn and kxp; ``"fixed"``
    maximises the cut-off at the given ``kxp``. The steps that evaluate candidates
    (:meth:`start`, :meth:`refine`, :meth:`at_kxp`, :meth:`result`) are generators:
    they yield each evaluation they need as a request and go on with its result, so
    :func:`_drive` can serve the same step of many designs' searches at once.
    """

    def __init__(
        self,
        blocks: LoopBlocks,
        limits: Tuning,
        *,
        mode: str = "free",
        kxp: float | None = None,
        evaluator=None,
    ):
        self.ev = evaluator or Evaluator(blocks, limits)
        self.blocks, self.mode, self.kxp = blocks, mode, kxp
        empty = np.array([])
        self.k = self.t = self.kx = self.fc = self.lim = empty
        self.pairs: list = []  # every (kxp, cut-off) evaluated in free mode
        self.vs: list = []  # speed-stage V of every stored candidate, for at_kxp()
        self._seen: set = set()  # the (kvp, Tn) of the stored candidates
        self._pool = None
        self.refined = False

    def start(self, *, seeds=None, scan: bool = True, like=None):
        """The speed-loop grid; with ``scan`` its feasible candidates' kxp limits, and
        ``seeds`` (speed-loop candidates another search found feasible) on the fine grid.
        ``like``: a started search of the same axis on the same search grid (the same
        fingerprint), whose speed-loop grid verdicts are this one's (counted again)."""
        if like is not None:
            self.kvp0, self.tn0 = like.kvp0, like.tn0
            self.ok_v, self.pm_v, self.gm_v = like.ok_v, like.pm_v, like.gm_v
            self.ev.n += np.size(self.pm_v)
        else:
            j = rigid_inertia(self.blocks)
            self.kvp0, self.tn0 = speed_grid(j, 1.0 / self.blocks.speed_period)
            self.ok_v, self.pm_v, self.gm_v = yield _Req("speed_ok", self.ev, (self.kvp0, self.tn0))
        if scan and self.ok_v.any():
            yield from self._add(
                self.kvp0[self.ok_v], self.tn0[self.ok_v], KXP_GRID_COARSE, checked=True
            )
        if seeds is not None and len(seeds[0]):
            yield from self._add(
                np.asarray(seeds[0]), np.asarray(seeds[1]), KXP_GRID_FINE, checked=True
            )

    def _add(self, k, t, grid, checked=False):
        ev = self.ev
        if not checked:
            okv, _, _ = yield _Req("speed_ok", ev, (k, t))
            k, t = k[okv], t[okv]
        if self._seen:  # skip candidates already evaluated (refinement grids overlap)
            seen = self._seen
            new = np.array(
                [(a, b) not in seen for a, b in zip(k.tolist(), t.tolist(), strict=True)]
            )
            k, t = k[new], t[new]
        if k.size == 0:
            return
        v = yield _Req("speed_v", ev, (k, t))
        if self.mode == "fixed":
            kx = np.full(k.shape, self.kxp, dtype=np.float32)
            ok, fc, _ = yield _Req("position_v", ev, (v, kx), (True,))
            fc = np.where(ok & np.isfinite(fc), fc, -np.inf)
            lim = kx
        else:
            lim = yield _Req("kxp_limit", ev, (v,), (grid,))
            good = np.isfinite(lim)
            k, t, lim, v = k[good], t[good], lim[good], v[good]
            if k.size == 0:
                return
            kx, fc, kall, fall = yield _Req("best_kxp", ev, (v, lim))
            self.pairs.append((kall.ravel(), fall.ravel()))
        cat = np.concatenate
        self._seen.update(zip(k.tolist(), t.tolist(), strict=True))
        self.k, self.t = cat((self.k, k)), cat((self.t, t))
        self.kx, self.fc, self.lim = cat((self.kx, kx)), cat((self.fc, fc)), cat((self.lim, lim))
        self.vs.append(v)

    def _pooled(self):
        if self._pool is None or self._pool[0] != len(self.vs):
            # the AT_KXP_POOL best candidates of this search: the speed loops worth
            # trying at another kxp (the rest lost at every kxp they were tried at)
            v = np.concatenate(self.vs, axis=0)
            idx = np.argsort(-self.fc)[:AT_KXP_POOL]
            self._pool = (len(self.vs), v[idx], idx)
        return self._pool[1], self._pool[2]

    def at_kxp(self, kxp: float, top: int = 0, ev: Evaluator | None = None):
        """Best cut-off over the stored candidates at a fixed ``kxp`` (cached speed stages).

        With ``top`` > 0 also returns the (kvp, Tn) of the ``top`` best candidates. ``ev``:
        the evaluator that counts the evaluations (default this search's own).
        """
        v, idx = self._pooled()
        ok, fc, _ = yield _Req(
            "position_v", ev or self.ev, (v, np.full(v.shape[0], kxp, dtype=np.float32)), (True,)
        )
        fc = np.where(ok & np.isfinite(fc), fc, -np.inf)
        return self._best(fc, idx, top)

    def at_kxps(self, kxps, ev: Evaluator | None = None):
        """:meth:`at_kxp` at several kxp in one evaluation: the pool's scores, one
        column per kxp (-inf where infeasible), for :meth:`best_of`."""
        v, _ = self._pooled()
        kx = np.asarray(kxps, np.float32)
        v3 = np.broadcast_to(v[:, None, :], (v.shape[0], kx.size, v.shape[-1]))
        kx2 = np.broadcast_to(kx[None, :], (v.shape[0], kx.size))
        ok, fc, _ = yield _Req("position_v", ev or self.ev, (v3, kx2), (True,))
        return np.where(ok & np.isfinite(fc), fc, -np.inf)

    def best_of(self, scores, j: int, top: int = 0):
        """:meth:`at_kxp`'s answer at the ``j``-th kxp of :meth:`at_kxps`' ``scores``."""
        return self._best(scores[:, j], self._pooled()[1], top)

    def _best(self, fc, idx, top: int):
        best = float(np.max(fc)) if fc.size else -np.inf
        if not top:
            return best
        order = np.argsort(-fc)[:top]
        order = idx[order[np.isfinite(fc[order])]]
        return best, (self.k[order], self.t[order])

    def seeds_of(self, scores, j: int, top: int):
        """The ``top`` best pool candidates at the ``j``-th kxp of ``scores`` with what a
        fixed-kxp search at that kxp computes for them: (kvp, Tn, speed stages, scores)."""
        v, idx = self._pooled()
        fc = scores[:, j]
        pos = np.argsort(-fc)[:top]
        pos = pos[np.isfinite(fc[pos])]
        return self.k[idx[pos]], self.t[idx[pos]], v[pos], fc[pos]

    def adopt(self, k, t, v, fc) -> None:
        """Store candidates (fixed mode) whose speed stages and scores at this search's
        kxp are known: what :meth:`_add` would compute for them, bit for bit."""
        if k.size == 0:
            return
        kx = np.full(k.shape, self.kxp, dtype=np.float32)
        cat = np.concatenate
        self._seen.update(zip(k.tolist(), t.tolist(), strict=True))
        self.k, self.t = cat((self.k, k)), cat((self.t, t))
        self.kx, self.fc, self.lim = cat((self.kx, kx)), cat((self.fc, fc)), cat((self.lim, kx))
        self.vs.append(v)

    @property
    def found(self) -> bool:
        return self.fc.size > 0 and bool(np.isfinite(self.fc).any())

    def refine(self, rounds=None):
        """Local grids around the best few (the score surface has several ridges)."""
        if self.refined or not self.found:
            return
        self.refined = True
        for top, step in REFINEMENT if rounds is None else rounds:
            picks = [i for i in np.argsort(-self.fc)[:top] if np.isfinite(self.fc[i])]
            if not picks:
                break
            grids = [local_grid(self.k[i], self.t[i], step, step, n=3) for i in picks]
            yield from self._add(
                np.concatenate([g[0] for g in grids]),
                np.concatenate([g[1] for g in grids]),
                KXP_GRID_FINE,
            )

    def usable_kxp(self) -> float | None:
        """Highest kxp whose cut-off is within USABLE_LOSS of the best (free mode)."""
        if not self.found:
            return None
        k = np.concatenate([p[0] for p in self.pairs])
        f = np.concatenate([p[1] for p in self.pairs])
        best = np.max(f)
        return float(np.max(k[f >= (1.0 - USABLE_LOSS) * best]))

    def result(self, *, verify: bool = True):
        """The best candidate, verified: Nyquist-stable and within every limit on the
        dense grid of :func:`closed_loop` (kxp backed off in 2 % steps if the search
        grid was optimistic). ``verify=False`` returns the search's estimate."""
        ev = self.ev
        if not self.found:
            reason = yield from _why_none(ev, self.kvp0, self.tn0, self.ok_v, self.pm_v, self.gm_v)
            return AxisTuning(None, None, None, reason, ev.n)
        order = np.argsort(-self.fc)
        if not verify:
            i = order[0]
            g = Gains(kxp=float(self.kx[i]), kvp=float(self.k[i]), tn=float(self.t[i]))
            return AxisTuning(g, float(self.fc[i]), float(self.lim[i]), "estimate", ev.n)
        backoff = (1.0,) if self.mode == "fixed" else BACKOFF
        for i in order[:8]:
            if not np.isfinite(self.fc[i]):
                break
            k, t = float(self.k[i]), float(self.t[i])
            for f in backoff:
                kx = (self.kxp if self.mode == "fixed" else float(self.kx[i])) * f
                sv, sp, cl = yield _Req(
                    "verify", ev, (np.array([k]), np.array([t]), np.array([kx]))
                )
                sv, sp, cl = bool(sv[0]), bool(sp[0]), cl[0]
                if not (sv and sp):
                    break
                if within_limits(cl, ev.lim):
                    return AxisTuning(
                        cl.gains, cl.cutoff_hz, float(self.lim[i]), "tuned", ev.n, (sv, sp), cl
                    )
        return AxisTuning(
            None,
            None,
            None,
            "no stable tuning: no candidate passed the Nyquist check and the limits on the dense grid",
            ev.n,
        )


#: kxp factors tried when the dense grid finds a limit the search grid just missed
BACKOFF = (1.0, 0.98, 0.96, 0.94)


def within_limits(cl, lim: Tuning) -> bool:
    """Every robustness limit holds on the dense grid (and a cut-off exists)."""
    return (
        cl.cutoff_hz is not None
        and cl.speed_margins.phase_margin_deg >= lim.speed_phase_margin_deg
        and cl.speed_margins.gain_margin_db >= lim.gain_margin_db
        and cl.position_margins.phase_margin_deg >= lim.position_phase_margin_deg
        and cl.position_margins.gain_margin_db >= lim.gain_margin_db
        and cl.peak_db <= lim.max_peak_db
    )


#: (how many of the best candidates, log step) of each refinement round, 3 x 3 grids
REFINEMENT = ((3, np.log(1.5)), (1, np.log(1.22)), (1, np.log(1.1)))


def _axis(blocks: LoopBlocks, limits: Tuning, kxp=None, seeds=None):
    search = _Search(blocks, limits, mode="free" if kxp is None else "fixed", kxp=kxp)
    yield from search.start(seeds=seeds)
    yield from search.refine()
    return (yield from search.result())


def tune_axis(
    blocks: LoopBlocks, limits: Tuning, *, kxp: float | None = None, seeds=None
) -> AxisTuning:
    """Tune one axis for the highest cut-off; with ``kxp`` given, at that kxp.

    A batch of one of :func:`tune_axes`: the same steps and the same arithmetic.
    """
    return _drive([_axis(blocks, limits, kxp, seeds)])[0]


def tune_axes(
    axes,
    *,
    memory_budget: int = MEMORY_BUDGET,
    return_exceptions: bool = False,
) -> list:
    """Tune many axes in one vectorised pass: ``axes`` is a sequence of ``(blocks,
    limits)`` (or ``(blocks, limits, kxp)``); the result of each equals :func:`tune_axis`.

    Every search step (speed-loop grid, kxp brackets, cut-offs at the kxp fractions,
    refinements) of all the axes that share a speed clock, DSC and limits is evaluated
    as one array over (candidate x kxp point x frequency), in chunks within
    ``memory_budget`` [bytes]; each axis's decisions (which candidates are feasible,
    the best ones, which to refine) are its own. With ``return_exceptions`` an axis
    whose evaluation fails gets its exception as its result.
    """
    gens = [_axis(a[0], a[1], a[2] if len(a) > 2 else None) for a in axes]
    return _drive(gens, memory_budget=memory_budget, return_exceptions=return_exceptions)


#: an axis's usable kxp limit costs it at most this fraction of its best cut-off
USABLE_LOSS = 0.01
#: shared-kxp candidates tried between the two axes' usable limits
SHARED_POINTS = 5
#: speed-loop candidates carried from the free search into the final fixed-kxp search
SEEDS = 12
#: candidates of a free search re-scored at other kxp values by at_kxp()
AT_KXP_POOL = 48


@dataclass(frozen=True)
class MachineTuning:
    """Per-axis tuned gains with the shared kxp.

    ``own`` holds each axis's standalone best tuning, ``usable`` each axis's usable
    kxp limit [1/s]; ``limiting_axis`` is the axis with the lower usable limit, the
    one that limits kxp (the machine cut-off's axis is reported by the pipeline).
    """

    axes: dict
    own: dict
    usable: dict
    shared_kxp: float | None
    limiting_axis: str | None
    reason: str


def tune_machine(blocks: dict[str, LoopBlocks], limits: Tuning) -> MachineTuning:
    """Shared kxp (ch. 4 assumption 7), chosen for the highest machine cut-off.

    1. Each axis alone: its best tuning and its usable kxp limit, the highest kxp
       at which it keeps 99 % of its best cut-off (USABLE_LOSS).
    2. The shared kxp lies between the lower usable limit (the axis that cannot go
       higher without losing bandwidth) and the higher one (beyond which no axis
       gains); SHARED_POINTS log-spaced values there are scanned for the highest
       machine cut-off min(z, x), each axis's speed loop re-tuned at each kxp.
    3. Both axes are tuned fully at the chosen kxp and verified (Nyquist).

    The cut-off is not monotone in kxp (the -180 deg and peak limits bind), so the
    shared kxp trades one axis's bandwidth against the other's. A batch of one of
    :func:`tune_machines`.
    """
    return tune_machines([(blocks, limits)])[0]


def tune_machines(
    machines,
    *,
    memory_budget: int = MEMORY_BUDGET,
    return_exceptions: bool = False,
) -> list[MachineTuning]:
    """:func:`tune_machine` for many designs in one vectorised pass.

    ``machines`` is a sequence of ``(blocks by axis, limits)``; the result of each
    equals :func:`tune_machine` for it. The axes' searches, the shared-kxp scan and the
    final fixed-kxp searches of all the designs run in lockstep (:func:`tune_axes`);
    the memory of the pass is bounded by ``memory_budget`` [bytes] however many
    designs it holds (hand it :func:`batch_size` designs at a time).
    """
    machines = list(machines)
    # 1. with a shared kxp, each axis's own search (unverified: it locates the usable kxp
    # limit and seeds the final searches) depends only on the axis's loop on the search
    # grid and the limits: the designs of a study share axes (a study that varies x
    # leaves z alone), so each distinct axis is searched once, all in one lockstep pass
    free: list[dict | Exception | None] = []
    distinct: dict = {}
    # an axis's fingerprint follows from its identity (plant spec and loop settings)
    # and the limits: an axis met before in this call is not evaluated again for it
    fingerprints: dict = {}
    for blocks, lim in machines:
        if not (lim.shared_kxp and len(blocks) > 1):
            free.append(None)
            continue
        mine: dict | Exception = {}
        for n, b in blocks.items():
            ident = _identity(b)
            seen = None if ident is None else hashable((ident, lim))
            if seen is not None and seen in fingerprints:
                mine[n] = fingerprints[seen]
                continue
            try:
                ev = Evaluator(b, lim)
                key = (ev.fingerprint(), _SEARCH_SETTINGS)
            except Exception as e:  # the design's own pass raises it, alone
                if not return_exceptions:
                    raise
                mine = e
                break
            mine[n] = key
            if seen is not None:
                fingerprints[seen] = key
            distinct.setdefault(key, (b, lim, ev))
        free.append(mine)
    # searches done before in this process (an earlier batch of the same study) are
    # taken from the cache; the rest run now
    done = {k: hit for k in distinct if (hit := _OWN_CACHE.get(k)) is not None}
    todo = [k for k in distinct if k not in done]
    gens = [_own_search(*distinct[k], shared=True) for k in todo]
    ran = _drive(gens, memory_budget=memory_budget, return_exceptions=True)
    for k, result in zip(todo, ran, strict=True):
        done[k] = result
        if not isinstance(result, Exception):
            # kept within an eighth of the memory budget
            _OWN_CACHE.put(k, result, (memory_budget // 8) // SEARCH_BYTES)
    # 2. each design: the shared-kxp scan and the final fixed-kxp searches
    # (designs that share an axis and land on the same kxp share its final search: the
    # first computes it, the others of this call wait for it or take it from the cache)
    shared_final = _Finals(memory_budget)
    gens = []
    for (blocks, lim), f in zip(machines, free, strict=True):
        if isinstance(f, Exception):
            gens.append(_raise(f))
        elif f is None:
            gens.append(_machine(blocks, lim))
        else:
            own = {n: done[k] for n, k in f.items()}
            gens.append(_machine(blocks, lim, own, keys=f, finals=shared_final))
    return _drive(gens, memory_budget=memory_budget, return_exceptions=return_exceptions)


#: bytes one finished own search holds (its candidates' speed stages, the at-kxp pool)
SEARCH_BYTES = 128 * 2**10
#: bytes one kept final search holds (its verified closed loop on the dense grid)
FINAL_BYTES = 64 * 2**10
_OWN_CACHE = Kept(entries=True)
_FINAL_CACHE = Kept(entries=True)


def clear_cache() -> None:
    """Forget the own and final searches kept for later batches (:func:`tune_machines`),
    the binding limits and the axes' blocks kept for later calls
    (:func:`slides.stages.closed_loop.clear_kept`)."""
    _OWN_CACHE.clear()
    _FINAL_CACHE.clear()
    _BINDINGS.clear()
    clear_kept()


class _Finals:
    """The final fixed-kxp searches of one :func:`tune_machines` call, shared between
    designs whose axis is the same (the same own search and the same blocks: plant spec
    and loop settings, so the dense-grid verification is the same too) at the same kxp:
    the first design computes it, the others wait for it (``pending``) or find it kept
    from an earlier call (least recently used first out, within an eighth of the memory
    budget at :data:`FINAL_BYTES` each)."""

    def __init__(self, memory_budget: int):
        self._pending: set = set()
        self._size = (memory_budget // 8) // FINAL_BYTES

    @staticmethod
    def key(own_key, blocks, kxp: float):
        ident = _identity(blocks)
        return None if ident is None else (own_key, ident, float(kxp))

    def get(self, key):
        return _FINAL_CACHE.get(key)

    def put(self, key, value) -> None:
        _FINAL_CACHE.put(key, value, self._size)

    def pending(self, key) -> bool:
        return key in self._pending

    def start(self, key) -> None:
        self._pending.add(key)

    def done(self, key) -> None:
        self._pending.discard(key)


#: the module's search settings: part of an own search's cache key
_SEARCH_SETTINGS = (
    KXP_MIN,
    KXP_MAX,
    GUARD_DEG,
    GUARD_DB,
    KXP_GRID_COARSE,
    KXP_GRID_FINE,
    tuple(KXP_FRACTIONS.tolist()),
)


def _identity(blocks):
    """``blocks.identity()`` (:meth:`slides.plant.loop.LoopBlocks.identity`), None for
    blocks without one."""
    identity = getattr(blocks, "identity", None)
    return None if identity is None else identity()


def _raise(exc):
    raise exc
    yield  # a generator that raises ``exc`` when started


def _own_search(blocks: LoopBlocks, limits: Tuning, ev=None, *, shared: bool):
    """One axis's own (free-kxp) search: ``(search, its AxisTuning)``."""
    se = _Search(blocks, limits, mode="free", evaluator=ev)
    yield from se.start()
    # with a shared kxp these searches only locate the usable limits and seed the
    # final fixed-kxp searches, which refine again: two rounds suffice
    yield from se.refine(REFINEMENT[:2] if shared else None)
    own = yield from se.result(verify=not shared)
    return se, own


def _machine(
    blocks: dict[str, LoopBlocks],
    limits: Tuning,
    free: dict | None = None,
    *,
    keys: dict | None = None,
    finals: _Finals | None = None,
):
    """One design's tuning; ``free``: its axes' own searches (:func:`_own_search`),
    done already (shared kxp) or, when None, run here; ``keys``: their cache keys, with
    which ``finals`` shares the final fixed-kxp searches between designs."""
    shared = limits.shared_kxp and len(blocks) > 1
    if free is None:
        free = {}
        for n, b in blocks.items():
            free[n] = yield from _own_search(b, limits, shared=shared)
    for f in free.values():
        if isinstance(f, Exception):
            raise f
    searches = {n: f[0] for n, f in free.items()}
    own = {n: f[1] for n, f in free.items()}
    if not limits.shared_kxp or len(blocks) == 1:
        return MachineTuning(own, own, {}, None, None, "independent kxp")
    bad = [n for n, t in own.items() if t.gains is None]
    if bad:
        return MachineTuning(own, own, {}, None, bad[0], f"axis {bad[0]}: {own[bad[0]].reason}")
    usable = {n: max(se.usable_kxp(), own[n].gains.kxp) for n, se in searches.items()}
    lo, hi = min(usable.values()), max(usable.values())
    ks = [lo] if hi <= lo * 1.02 else list(np.geomspace(lo, hi, SHARED_POINTS))
    # this design's count of evaluations goes on from its axes' own searches (which
    # other designs may share): a copy of each search's evaluator, the same blocks
    evs = {n: copy.copy(se.ev) for n, se in searches.items()}
    for n, ev in evs.items():
        ev.b = blocks[n]  # the design's own blocks for the dense-grid verification
    # every axis's pool at every scan kxp in one evaluation (each point as at_kxp)
    scores = {}
    for n, se in searches.items():
        scores[n] = yield from se.at_kxps(ks, ev=evs[n])
    best_k, best_m, best_j = lo, -np.inf, 0
    for j, k in enumerate(ks):
        m = np.inf
        for n, se in searches.items():
            m = min(m, se.best_of(scores[n], j))
        if m > best_m + 1e-6:
            best_k, best_m, best_j = k, m, j
    for f in BACKOFF:  # the dense-grid verification may need a slightly lower kxp
        k = best_k * f
        out = {}
        for n, se in searches.items():
            key = None if finals is None or keys is None else finals.key(keys[n], blocks[n], k)
            hit = None
            if key is not None:
                hit = finals.get(key)
                while hit is None and finals.pending(key):
                    yield _Req("wait", evs[n], (np.empty(0),))
                    hit = finals.get(key)
            if hit is not None:  # the same search another design did: its count added
                tuning, count = hit
                evs[n].n += count
                out[n] = dataclasses.replace(tuning, evaluations=evs[n].n)
                continue
            if key is not None:
                finals.start(key)
            try:
                n0 = evs[n].n
                fixed = _Search(blocks[n], limits, mode="fixed", kxp=k, evaluator=evs[n])
                if f == 1.0:
                    # the scan's own kxp: the seeds, their speed stages and their scores
                    # at this kxp are the scan's; the speed-loop grid's verdicts are the
                    # own search's (the same fingerprint)
                    yield from fixed.start(scan=False, like=se)
                    fixed.adopt(*se.seeds_of(scores[n], best_j, SEEDS))
                else:
                    _, seeds = yield from se.at_kxp(k, top=SEEDS, ev=evs[n])
                    yield from fixed.start(seeds=seeds, scan=False, like=se)
                yield from fixed.refine()
                out[n] = yield from fixed.result()
                if key is not None:
                    finals.put(key, (out[n], evs[n].n - n0))
            finally:
                if key is not None:
                    finals.done(key)
        if all(t.gains is not None for t in out.values()):
            best_k = k
            break
    # the axis that limits kxp: the one that would lose bandwidth first if kxp rose
    # ties (within 0.1 %) go to the first axis in machine order (z): deterministic
    lowest = min(usable.values())
    limiting = next(n for n in blocks if usable[n] <= lowest * 1.001)
    return MachineTuning(out, own, usable, best_k, limiting, "shared kxp")


def evaluate_tuned(blocks: LoopBlocks, tuning: AxisTuning, *, omega=None):
    """The closed loop at the tuned gains (None when there are none)."""
    if tuning.gains is None:
        return None
    if tuning.closed is not None and omega is None:
        return tuning.closed
    return closed_loop(blocks, tuning.gains, omega=omega, verified=tuning.verified)


# --- which limit binds at the tuned gains (what ``slides explain`` reports) ---------------
def kxp_resolution() -> float:
    """Relative step of the tuner's finest kxp grid (about 3.3 %): the kxp limits it
    finds lie on a fixed log grid from :data:`KXP_MIN` to :data:`KXP_MAX`, so a design
    change that moves an axis's true limit by less than a step may leave kxp unchanged
    (the cut-off is a staircase in the design fields at this resolution)."""
    steps = np.prod([n - 1 for n in KXP_GRID_FINE])
    return float(np.expm1(np.log(KXP_MAX / KXP_MIN) / steps))


#: the tuner's robustness limits, in the order of :func:`within_limits`
LIMIT_NAMES = (
    "speed_phase_margin",
    "speed_gain_margin",
    "position_phase_margin",
    "position_gain_margin",
    "peak",
)
#: largest gain factor :func:`binding_limits` pushes to; its resolution (0.5 %)
PUSH_MAX, PUSH_POINTS = 2.0, 140
#: push steps evaluated at once (the tuner's kxp limit lies within a few steps)
PUSH_CHUNK = 12


@dataclass(frozen=True)
class LimitValue:
    """One robustness limit at given gains on the dense grid.

    ``value`` and ``limit`` in ``unit`` (deg or dB); ``frequency_hz`` where the value is
    read: the gain crossover of a phase margin, the phase crossover of a gain margin,
    the closed-loop maximum of the peak. ``slack`` >= 0 when the limit holds.
    """

    name: str
    loop: str
    value: float
    limit: float
    unit: str
    frequency_hz: float

    @property
    def slack(self) -> float:
        return self.limit - self.value if self.name == "peak" else self.value - self.limit

    @property
    def ok(self) -> bool:
        return self.slack >= 0.0

    @property
    def text(self) -> str:
        """``position-loop peak 0.50 dB (limit <= 0.5 dB) at 61.2 Hz``."""
        what = {
            "speed_phase_margin": "speed-loop phase margin",
            "speed_gain_margin": "speed-loop gain margin",
            "position_phase_margin": "position-loop phase margin",
            "position_gain_margin": "position-loop gain margin",
            "peak": "closed-loop peak",
        }[self.name]
        rel = "<=" if self.name == "peak" else ">="
        return (
            f"{what} {self.value:.2f} {self.unit} (limit {rel} {self.limit:g} {self.unit}) "
            f"at {self.frequency_hz:.1f} Hz"
        )


@dataclass(frozen=True)
class Binding:
    """The limit that binds an axis's tuning at its gains (:func:`binding_limits`).

    ``values``: every limit of :data:`LIMIT_NAMES` at the gains. ``kxp``: the limit that
    fails first as kxp rises (the tuner's kxp limit is the first infeasible kxp,
    :meth:`Evaluator.kxp_limit`), at the factor ``kxp_headroom`` (inf: none fails up to
    :data:`PUSH_MAX` or :data:`KXP_MAX`); ``kvp``/``kvp_headroom`` the same for the
    speed gain at this kxp. ``cutoff_criterion``: ``"-3 dB"`` or ``"-180 deg"``, the
    crossing that defines the cut-off (thesis §4.1).
    """

    values: tuple[LimitValue, ...]
    kxp: LimitValue | None
    kxp_headroom: float
    kvp: LimitValue | None
    kvp_headroom: float
    cutoff_criterion: str

    def get(self, name: str) -> LimitValue:
        return next(v for v in self.values if v.name == name)


def _crossing_frequencies(loop, omega):
    """(gain-crossover frequency of the smallest phase margin, phase-crossover frequency
    of the smallest gain margin) [Hz] of one open loop; NaN where there is none."""
    loop = np.asarray(loop)
    mag = np.abs(loop)
    above = mag >= 1.0
    i = np.flatnonzero(above[:-1] != above[1:])
    f_pm = np.nan
    if i.size:
        d = np.pi - np.abs(np.angle(loop[i]))
        f_pm = float(omega[i[np.argmin(d)]] / (2 * np.pi))
    up = loop.imag >= 0
    neg = loop.real < 0
    j = np.flatnonzero((up[:-1] != up[1:]) & neg[:-1] & neg[1:])
    f_gm = np.nan
    if j.size:
        f_gm = float(omega[j[np.argmax(mag[j])]] / (2 * np.pi))
    return f_pm, f_gm


def _limit_rows(blocks: LoopBlocks, lim: Tuning, omega, kvp, tn, kxp, pre=None):
    """(speed PM, speed GM, position PM, position GM, peak) for arrays of gains
    (``pre``: ``blocks.precompute(1j * omega)``, computed here when not given)."""
    s = 1j * omega
    pre = blocks.precompute(s) if pre is None else pre
    lv, _, lp, tp = position_loops(blocks, pre, s, kvp, tn, kxp)
    pm_v, gm_v, _ = margins(lv, omega)
    pm_p, gm_p, _ = margins(lp, omega)
    peak = peak_m2(tp.real * tp.real + tp.imag * tp.imag)  # the peak of cutoff(tp)
    return np.stack(np.broadcast_arrays(pm_v, gm_v, pm_p, gm_p, peak)), (lv, lp, tp)


def _limits_of(lim: Tuning) -> np.ndarray:
    return np.array(
        [
            lim.speed_phase_margin_deg,
            lim.gain_margin_db,
            lim.position_phase_margin_deg,
            lim.gain_margin_db,
            lim.max_peak_db,
        ]
    )


def _slack(rows, limits):
    """Slack of each limit (rows of :func:`_limit_rows`), >= 0 when met."""
    s = rows - limits[(...,) + (None,) * (rows.ndim - 1)]
    s[4] = -s[4]  # the peak is an upper limit
    return s


def binding_limits(
    blocks: LoopBlocks,
    gains: Gains,
    lim: Tuning,
    *,
    omega=None,
    push_kvp: bool = True,
    closed=None,
) -> Binding:
    """Which of the tuner's limits binds at ``gains``: each limit's value on the dense
    grid of :func:`closed_loop` (``omega`` [rad/s], default
    :func:`~slides.stages.closed_loop.default_omega`), and the first one to fail as kxp
    (then kvp) rises in 0.5 % steps up to :data:`PUSH_MAX` times its value.

    The tuner maximises the cut-off subject to these limits and takes kxp just below
    the first infeasible value (:meth:`Evaluator.kxp_limit`), so the limit that fails
    first when kxp rises is the one that set it; an axis whose kxp was set by the other
    axis (shared kxp) shows headroom. ``push_kvp=False`` skips the kvp push (``kvp``
    None, ``kvp_headroom`` NaN). ``closed``: the :class:`ClosedLoopResult` at ``gains``
    on ``omega`` when it is at hand (its loops and margins are used, not recomputed).

    The open position loop is linear in kxp, so the kxp push scales the loops at
    ``gains``: ``L(f kxp) = f L`` and ``T(f kxp) = f T (1 + L) / (1 + f L)``.
    """
    from slides.stages.closed_loop import default_omega

    omega = default_omega(blocks) if omega is None else np.asarray(omega, float)
    # the same axis (identity) at the same gains and limits on the same grid binds the
    # same way: designs that share a final search share this too
    ident = _identity(blocks)
    key = None if ident is None else (ident, gains, lim, push_kvp, omega.tobytes())
    hit = _BINDINGS.get(key)
    if hit is not None:
        return hit
    out = _binding_limits(blocks, gains, lim, omega, push_kvp, closed)
    _BINDINGS.put(key, out, KEPT_BINDINGS)
    return out


#: binding-limit answers kept for later calls (a few hundred bytes each)
KEPT_BINDINGS = 4096
_BINDINGS = Kept(entries=True)


def _binding_limits(blocks, gains, lim, omega, push_kvp, closed) -> Binding:
    limits = _limits_of(lim)
    pre = None
    if closed is not None and closed.gains == gains and np.array_equal(closed.omega, omega):
        lv, lp, tp = closed.speed_open, closed.position_open, closed.position_frf
        sm, pm = closed.speed_margins, closed.position_margins
        rows = np.array(
            [
                sm.phase_margin_deg,
                sm.gain_margin_db,
                pm.phase_margin_deg,
                pm.gain_margin_db,
                closed.peak_db,
            ]
        )
    else:
        pre = blocks.precompute(1j * omega)
        rows, (lv, lp, tp) = _limit_rows(blocks, lim, omega, gains.kvp, gains.tn, gains.kxp, pre)
    f_pm_v, f_gm_v = _crossing_frequencies(lv, omega)
    f_pm_p, f_gm_p = _crossing_frequencies(lp, omega)
    mag = np.abs(tp)
    f_peak = float(omega[np.argmax(mag)] / (2 * np.pi))
    freqs = (f_pm_v, f_gm_v, f_pm_p, f_gm_p, f_peak)
    loops = ("speed", "speed", "position", "position", "position")
    units = ("deg", "dB", "deg", "dB", "dB")
    values = tuple(
        LimitValue(n, lo, float(v), float(li), u, float(f))
        for n, lo, v, li, u, f in zip(LIMIT_NAMES, loops, rows, limits, units, freqs, strict=True)
    )
    criterion = cutoff_criterion(tp)

    # |T|^2 |1 + L|^2 at the gains, for the kxp push's closed loops:
    # |T(f kxp)|^2 = f^2 |T|^2 |1 + L|^2 / |1 + f L|^2 (real arithmetic only)
    one = 1.0 + lp
    t_m2 = (tp.real * tp.real + tp.imag * tp.imag) * (one.real * one.real + one.imag * one.imag)

    def push(kvp, kxp, which: str):
        f_all = np.geomspace(1.0, PUSH_MAX, PUSH_POINTS)
        if which == "kxp":
            f_all = f_all[kxp * f_all <= KXP_MAX]
        # the steps in order, PUSH_CHUNK at a time, until one fails: the first failing
        # step is the one a scan of all the steps finds. Pushing kxp scales the loops at
        # the gains; pushing kvp evaluates the cascade.
        for a in range(0, f_all.size, PUSH_CHUNK):
            f = f_all[a : a + PUSH_CHUNK]
            if which == "kxp":
                lp_ = f[:, None] * lp
                tp_ = None  # the closed loops' magnitudes suffice
                lv_ = lv
                pm_p, gm_p, _ = margins(lp_, omega)
                den = 1.0 + lp_
                m2 = (f * f)[:, None] * t_m2
                m2 /= den.real * den.real + den.imag * den.imag
                peak = peak_m2(m2)
                r = np.stack(np.broadcast_arrays(rows[0], rows[1], pm_p, gm_p, peak))
            else:
                r, (lv_, lp_, tp_) = _limit_rows(
                    blocks, lim, omega, kvp * f, gains.tn, np.full_like(f, kxp), pre
                )
            sl = _slack(r, limits)
            fails = (sl < 0).any(axis=0)
            if a == 0:
                fails[0] = False  # the gains themselves (verified by the tuner)
            if not fails.any():
                continue
            j = int(np.argmax(fails))
            i = int(np.argmin(sl[:, j]))
            lj = {0: lv_, 1: lv_, 2: lp_, 3: lp_}.get(i)
            if lj is not None:
                fr = _crossing_frequencies(np.broadcast_to(lj, lp_.shape)[j], omega)[i % 2]
            elif tp_ is None:
                fr = float(omega[np.argmax(m2[j])] / (2 * np.pi))
            else:
                fr = float(omega[np.argmax(np.abs(tp_[j]))] / (2 * np.pi))
            v = LimitValue(LIMIT_NAMES[i], loops[i], float(r[i, j]), float(limits[i]), units[i], fr)
            return v, float(f[j])
        return None, float("inf")

    kxp_v, kxp_h = push(gains.kvp, gains.kxp, "kxp")
    if push_kvp and pre is None:
        pre = blocks.precompute(1j * omega)
    kvp_v, kvp_h = push(gains.kvp, gains.kxp, "kvp") if push_kvp else (None, float("nan"))
    return Binding(values, kxp_v, kxp_h, kvp_v, kvp_h, criterion)
