"""The guaranteed cut-off: what a design delivers once its parts vary within their tolerances.

A builder buys the parts of a nominal design; the machine he gets has other stiffnesses,
masses, damping and delays, each somewhere in its band (:mod:`slides.model.tolerances`).
Two figures answer what the design guarantees over that box of machines:

* **retuned** -- the machine is tuned on site (as a drive's automatic servo tuning
  does): the worst machine cut-off over the box, every machine re-tuned by the tuner of
  the nominal evaluation (:func:`slides.pipeline.batch.evaluate_many`). A machine
  with no stable tuning counts as a cut-off of 0 Hz.
* **nominal gains** -- the gains tuned for the nominal design, run on every machine of
  the box: are they safe to commission? Each tuning limit (phase and gain margins of
  both loops, the closed-loop peak) is minimised over the box on its own, not the
  cut-off; the verdict is *stable* when every machine searched is Nyquist-stable; the
  worst cut-off among the stable machines is reported, and each limit's worst value
  with where it occurs, a violation where it crosses the design's limit.

The search (both figures, each objective on its own): the box in coordinates
``u in [0, 1]^n`` (``low + u (high - low)`` per field); the design itself and the two
ends of every field alone, the others at their design values (``2 n`` machines: what
each band costs on its own, re-tuned); then every
corner of the :data:`CORNER_FIELDS` most influential fields, the others at their worse
end (all corners when ``n <= CORNER_FIELDS``); then a bounded pattern search from the
:data:`STARTS` worst points found (each step tries +-h along every field, h halving
from 1/2 to :data:`MIN_STEP`). The minimum need not lie at a corner, and each figure
names the values where it occurs. ``tests/analyses/test_robust.py`` holds the search
against a reference minimum of 2000 machines drawn uniformly in the box plus every
corner plus a multistart local search.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from slides.analyses.explain import limit_label, with_fields
from slides.model.design import Machine
from slides.model.tolerances import Toleranced
from slides.pipeline.batch import evaluate_many
from slides.pipeline.results import MachineResult
from slides.stages import tuning

#: Fields whose every corner is searched (2^6 = 64 machines); more fields: the most
#: influential by their one-sided effects, the others at their worse end
CORNER_FIELDS = 6
#: Worst points the pattern search starts from
STARTS = 2
#: Smallest pattern-search step, as a share of each field's band
MIN_STEP = 1.0 / 16.0
#: A field moves the objective when its ends alone (or its corners) differ by more than
#: this share of the objective's size: the pattern search moves only those
ACTIVE = 1e-6
#: A guaranteed cut-off below this share of the nominal one: the design is "on a cliff"
CLIFF = 0.9


@dataclass(frozen=True)
class WorstCase:
    """The minimum of one objective over the tolerance box.

    Attributes
    ----------
    value : float
        The worst value found (a cut-off [Hz], a margin [deg or dB], minus a peak [dB]).
    worst_at : dict
        ``{field: SI value}`` of the machine where it occurs.
    evaluations : int
        Machines evaluated for it (shared points counted once per objective).
    alone : dict
        ``{field: (value at its low end, at its high end)}``, the other fields at their
        design values: what each band costs on its own.
    limited_by : str, optional
        What binds the worst machine's cut-off (:func:`slides.analyses.explain.limit_label`).
    """

    value: float
    worst_at: dict
    evaluations: int
    alone: dict = field(default_factory=dict)
    limited_by: str | None = None

    @property
    def cause(self) -> str | None:
        """The field whose band alone costs the most (its worse end, from :attr:`alone`)."""
        if not self.alone:
            return None
        return min(self.alone, key=lambda f: min(self.alone[f]))


@dataclass(frozen=True)
class LimitCheck:
    """One tuning limit under the nominal gains, at its worst machine of the box.

    ``name``: ``"z.speed_phase_margin_deg"`` and so on; ``required``: the design's limit;
    ``worst``: the worst value over the box (for the peak, its largest); ``violated``:
    the worst crosses the limit (``by`` how much, in the limit's unit).
    """

    name: str
    unit: str
    required: float
    nominal: float
    worst: float
    worst_at: dict
    violated: bool
    by: float

    def as_dict(self) -> dict:
        return {
            "limit": self.name,
            "unit": self.unit,
            "required": self.required,
            "nominal": self.nominal,
            "worst": self.worst,
            "violated": self.violated,
            "by": self.by,
            "worst_at": dict(self.worst_at),
        }


@dataclass(frozen=True)
class NominalGains:
    """The nominal design's gains run on the box (module docstring)."""

    gains: dict
    stable: bool
    unstable_at: dict | None
    cutoff_hz: float | None
    worst_at: dict
    limits: tuple[LimitCheck, ...]
    evaluations: int

    @property
    def violations(self) -> tuple[LimitCheck, ...]:
        return tuple(c for c in self.limits if c.violated)

    def as_dict(self) -> dict:
        return {
            "gains": {k: dict(v) for k, v in self.gains.items()},
            "stable": self.stable,
            "unstable_at": self.unstable_at,
            "cutoff_hz": self.cutoff_hz,
            "worst_at": dict(self.worst_at),
            "violations": [c.as_dict() for c in self.violations],
            "limits": [c.as_dict() for c in self.limits],
            "evaluations": self.evaluations,
        }


@dataclass(frozen=True)
class Robust:
    """:func:`robust`'s result: the nominal cut-off, the box and the two guarantees."""

    nominal_cutoff_hz: float | None
    tolerances: tuple[Toleranced, ...]
    retuned: WorstCase
    nominal_gains: NominalGains

    @property
    def on_cliff(self) -> bool:
        """The retuned guarantee is below :data:`CLIFF` of the nominal cut-off."""
        fc = self.nominal_cutoff_hz
        return fc is not None and self.retuned.value < CLIFF * fc

    def as_dict(self) -> dict:
        return {
            "nominal_cutoff_hz": self.nominal_cutoff_hz,
            "tolerances": [t.as_dict() for t in self.tolerances],
            "retuned": {
                "cutoff_hz": self.retuned.value,
                "worst_at": dict(self.retuned.worst_at),
                "limited_by": self.retuned.limited_by,
                "alone": {f: list(v) for f, v in self.retuned.alone.items()},
                "cause": self.retuned.cause,
                "evaluations": self.retuned.evaluations,
            },
            "nominal_gains": self.nominal_gains.as_dict(),
            "on_cliff": self.on_cliff,
        }


# --------------------------------------------------------------------------- the box
def machines_at(machine: Machine, box: Sequence[Toleranced], points, extra=None) -> list:
    """The machines of ``box`` at coordinates ``points`` (rows of ``u in [0, 1]^n``),
    each with ``extra`` changes (path -> value) too."""
    return [
        with_fields(machine, {**_at(box, u), **(extra or {})})
        for u in np.atleast_2d(np.asarray(points, float))
    ]


def design_point(box: Sequence[Toleranced]) -> np.ndarray:
    """The design's own values in box coordinates."""
    return np.array([(t.value - t.low) / (t.high - t.low) for t in box], float)


def _at(box: Sequence[Toleranced], u) -> dict:
    return {t.field: t.low + float(x) * (t.high - t.low) for t, x in zip(box, u, strict=True)}


def search_min(
    objectives: Callable[[np.ndarray], np.ndarray], n: int, count: int = 1, centre=None
) -> tuple[list[tuple[float, np.ndarray]], int, np.ndarray]:
    """The minimum of each of ``count`` objectives over ``[0, 1]^n`` (module docstring).

    ``objectives(points)`` returns an array ``(len(points), count)``; every point is
    evaluated once for all objectives. Returns per objective ``(value, u)``, the points
    evaluated, and the objectives at each field's two ends alone (``(n, 2, count)``,
    the others at ``centre``: the design's values, default the middle of the box).
    """
    cache: dict[tuple, np.ndarray] = {}

    def ask(points) -> np.ndarray:
        keys = [tuple(np.round(np.asarray(p, float), 12)) for p in points]
        todo = [k for k in dict.fromkeys(keys) if k not in cache]
        if todo:
            vals = np.asarray(objectives(np.array(todo, float)), float).reshape(len(todo), count)
            for k, v in zip(todo, vals, strict=True):
                cache[k] = v
        return np.array([cache[k] for k in keys]).reshape(len(keys), count)

    centre = np.full(n, 0.5) if centre is None else np.clip(np.asarray(centre, float), 0, 1)
    ends = []
    for i in range(n):
        for side in (0.0, 1.0):
            u = centre.copy()
            u[i] = side
            ends.append(u)
    v_ends = ask(ends) if n else np.zeros((0, count))
    results = []
    for j in range(count):
        effect = v_ends[1::2, j] - v_ends[0::2, j] if n else np.zeros(0)
        worse = (effect < 0).astype(float)  # the end where the objective is lower
        order = np.argsort(-np.abs(effect), kind="stable")
        top = sorted(order[:CORNER_FIELDS].tolist())
        corners = []
        for bits in itertools.product((0.0, 1.0), repeat=len(top)):
            u = worse.copy()
            u[top] = bits
            corners.append(u)
        pts = [centre, *ends, *corners]
        vals = ask(pts)[:, j]
        best = np.argsort(vals, kind="stable")
        starts, seen = [], []
        for i in best:
            if any(np.array_equal(pts[i], s) for s in seen):
                continue
            seen.append(pts[i])
            starts.append((float(vals[i]), pts[i]))
            if len(starts) == STARTS:
                break
        found = min(starts, key=lambda t: t[0])
        # the pattern moves the fields whose band changes the objective at all
        scale = max(float(np.max(np.abs(v_ends[:, j]), initial=0.0)), 1e-300)
        active = [i for i in range(n) if abs(effect[i]) > ACTIVE * scale] if n else []
        if len(active) < n:
            # a field with no effect at either end alone still moves where the others
            # meet it (a valley along a diagonal): the corners showed whether it does
            cv = vals[1 + 2 * n :]
            for i in range(n):
                if i in active or not corners:
                    continue
                lo_ = [c for c, u in zip(cv, corners, strict=True) if u[i] == 0.0]
                hi_ = [c for c, u in zip(cv, corners, strict=True) if u[i] == 1.0]
                if lo_ and hi_ and abs(min(lo_) - min(hi_)) > ACTIVE * scale:
                    active.append(i)
        for v0, u0 in starts:
            v, u = _pattern(lambda p, j=j: ask(p)[:, j], u0, v0, active=sorted(active))
            if v < found[0]:
                found = (v, u)
        results.append(found)
    return results, len(cache), v_ends.reshape(n, 2, count)


def _pattern(f, u, v, step: float = 0.5, active=None):
    """A bounded compass search from ``u`` (value ``v``): +-step along every coordinate
    of ``active`` (default all), the best move taken, the step halved when none
    improves."""
    u = np.asarray(u, float)
    coords = list(range(u.size)) if active is None else list(active)
    while step >= MIN_STEP and coords:
        trial = []
        for i in coords:
            for s in (-step, step):
                w = u.copy()
                w[i] = min(max(w[i] + s, 0.0), 1.0)
                if w[i] != u[i]:
                    trial.append(w)
        if not trial:
            break
        vals = f(trial)
        k = int(np.argmin(vals))
        if vals[k] < v - 1e-12 * max(abs(v), 1.0):
            u, v = trial[k], float(vals[k])
        else:
            step /= 2.0
    return v, u


# --------------------------------------------------------------------------- the figures
def _cutoffs(results) -> np.ndarray:
    out = []
    for r in results:
        c = None if isinstance(r, Exception) else r.cutoff_hz
        out.append(0.0 if c is None else float(c))
    return np.array(out)


def retuned(
    machine: Machine, box: Sequence[Toleranced], *, memory_budget: int = tuning.MEMORY_BUDGET
) -> WorstCase:
    """The worst machine cut-off over ``box``, every machine re-tuned [Hz]."""
    size = tuning.batch_size(memory_budget)

    def f(points):
        ms = machines_at(machine, box, points)
        res = []
        for a in range(0, len(ms), size):
            res.extend(evaluate_many(ms[a : a + size], memory_budget=memory_budget))
        return _cutoffs(res)[:, None]

    [(v, u)], n_eval, ends = search_min(f, len(box), centre=design_point(box))
    alone = {t.field: (float(ends[i, 0, 0]), float(ends[i, 1, 0])) for i, t in enumerate(box)}
    worst = evaluate_many(machines_at(machine, box, u[None]), memory_budget=memory_budget)[0]
    label = None if isinstance(worst, Exception) else limit_label(worst)
    return WorstCase(float(v), _at(box, u), n_eval + 1, alone, label)


#: The tuning limits checked under the nominal gains: (name, unit, value of an axis
#: result, the design's limit from ``machine.tuning``, sense: +1 a lower bound)
def _limits(machine: Machine):
    t = machine.tuning
    return (
        ("speed_phase_margin_deg", "deg", lambda cl: cl.speed_margins.phase_margin_deg,
         t.speed_phase_margin_deg, 1),
        ("position_phase_margin_deg", "deg", lambda cl: cl.position_margins.phase_margin_deg,
         t.position_phase_margin_deg, 1),
        ("speed_gain_margin_db", "dB", lambda cl: cl.speed_margins.gain_margin_db,
         t.gain_margin_db, 1),
        ("position_gain_margin_db", "dB", lambda cl: cl.position_margins.gain_margin_db,
         t.gain_margin_db, 1),
        ("peak_db", "dB", lambda cl: cl.peak_db, t.max_peak_db, -1),
    )


def gains_of(result: MachineResult) -> dict:
    """``{axis: {kxp, kvp, tn}}`` [SI] of an evaluated design's closed loops."""
    out = {}
    for n, a in result.axes.items():
        if a.closed_loop is None:
            continue
        g = a.closed_loop.gains
        out[n] = {"kxp": float(g.kxp), "kvp": float(g.kvp), "tn": float(g.tn)}
    return out


def nominal_gains(
    machine: Machine, box: Sequence[Toleranced], gains: dict
) -> NominalGains:
    """The nominal gains ``gains`` run on every machine of ``box`` (module docstring)."""
    fixed = {f"axes.{n}.controller": dict(g) for n, g in gains.items()}
    limits = _limits(machine)
    axes = tuple(gains)
    # objectives: [-unstable, cut-off (stable only), each axis's limits (lower-is-worse)]
    count = 2 + len(axes) * len(limits)

    def f(points):
        ms = machines_at(machine, box, points, extra=fixed)
        rows = []
        for r in evaluate_many(ms):
            row = np.full(count, -1e9)
            if isinstance(r, Exception):
                row[0] = -1.0
                rows.append(row)
                continue
            stable = all(a.closed_loop is not None and a.closed_loop.stable for a in r.axes.values())
            row[0] = 0.0 if stable else -1.0
            row[1] = float(r.cutoff_hz) if stable and r.cutoff_hz is not None else math.inf
            k = 2
            for n in axes:
                cl = r.axes[n].closed_loop
                for _, _, get, _, sense in limits:
                    v = float(get(cl)) if cl is not None else -math.inf * sense
                    row[k] = sense * (v if math.isfinite(v) else (math.inf if v > 0 else -math.inf))
                    k += 1
            rows.append(row)
        return np.array(rows)

    found, n_eval, _ = search_min(f, len(box), count, centre=design_point(box))
    base = evaluate_many(machines_at(machine, (), np.zeros((1, 0)), extra=fixed))[0]
    stable = found[0][0] >= 0.0
    unstable_at = None if stable else _at(box, found[0][1])
    cut_v, cut_u = found[1]
    checks = []
    k = 2
    for n in axes:
        cl0 = None if isinstance(base, Exception) else base.axes[n].closed_loop
        for name, unit, get, required, sense in limits:
            v, u = found[k]
            worst = sense * v
            nominal_v = float(get(cl0)) if cl0 is not None else math.nan
            violated = (worst < required) if sense > 0 else (worst > required)
            by = (required - worst) if sense > 0 else (worst - required)
            checks.append(
                LimitCheck(f"{n}.{name}", unit, float(required), nominal_v, float(worst),
                           _at(box, u), bool(violated), float(max(by, 0.0)))
            )
            k += 1
    return NominalGains(
        gains={n: dict(g) for n, g in gains.items()},
        stable=bool(stable),
        unstable_at=unstable_at,
        cutoff_hz=float(cut_v) if math.isfinite(cut_v) else None,
        worst_at=_at(box, cut_u),
        limits=tuple(checks),
        evaluations=n_eval,
    )


def robust(
    machine: Machine,
    box: Sequence[Toleranced],
    *,
    base: MachineResult | None = None,
    memory_budget: int = tuning.MEMORY_BUDGET,
) -> Robust:
    """Both guarantees of ``machine`` over the tolerance ``box`` (module docstring)."""
    base = base if base is not None else evaluate_many([machine], memory_budget=memory_budget)[0]
    if isinstance(base, Exception):
        raise base
    box = tuple(box)
    return Robust(
        base.cutoff_hz,
        box,
        retuned(machine, box, memory_budget=memory_budget),
        nominal_gains(machine, box, gains_of(base)),
    )


__all__ = [
    "CLIFF",
    "LimitCheck",
    "NominalGains",
    "Robust",
    "WorstCase",
    "gains_of",
    "machines_at",
    "nominal_gains",
    "retuned",
    "robust",
    "search_min",
]
