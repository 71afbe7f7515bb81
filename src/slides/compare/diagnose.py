"""Diagnosis: which library effect, switched on and fitted, explains the residuals best.

Procedure (greedy forward selection, every choice recorded):

1. **Candidates.** Every registered effect (any slot, any version) not yet on, per axis
   the data cover: an ``(effect, axis)`` unit. An effect is skipped, with the reason,
   when it cannot act on the data (:data:`DATA_NEEDS`: a tool-side mode without a tool
   FRF or tool peaks, a current-loop model without a setpoint FRF, measurement delays
   without a drive-sensor signal), when its slot already holds another effect, when it
   has no bounded parameter to fit, or when switching it on changes none of the model's
   responses to the data.
2. **Fit.** The unit's parameters (:func:`~slides.compare.parameters.fit_fields`; one nut
   position per axis, carried by the effect in the earliest slot) are fitted jointly
   across every position by :func:`~slides.compare.optimiser.fit` (log parameters within
   the Params bounds, coarse scan, then ``scipy.optimize.least_squares``), the effects
   already accepted held at their values. Parameters the data do not determine
   (:func:`undetermined`: one-sigma uncertainty beyond a factor e) are then held at the
   effect's defaults and the rest refitted, so that they are not counted in BIC. A unit
   tried in an earlier round is also started from its earlier values.
3. **Score.** ``BIC = chi^2 + k ln n`` (:func:`~slides.compare.optimiser.bic`;
   ``n`` residuals, ``k`` parameters fitted by the diagnosis so far; residual model in
   :mod:`.residuals`). ``delta_bic = BIC_before - BIC_after``. A unit is **accepted** when
   ``delta_bic >= bic_threshold`` (10: "very strong" evidence, Kass & Raftery 1995)
   **and** it removes at least ``min_explained`` (20 %) of the excess ``chi^2 - n_c``
   of the ``n_c`` residuals it changes by more than one sigma (:func:`explained_share`:
   the misfit above the noise where the unit acts; a right model leaves about one
   sigma^2 per residual). The second test keeps a flexible effect from being credited
   with a residual it only dents: with thousands of residuals BIC alone accepts any
   few-per-cent improvement of a systematic misfit.
   A unit whose fitted parameter ends at a bound of its range is not accepted: the
   data want more than the effect can physically give.
4. **Rounds.** The best accepted unit is switched on, the parameters the diagnosis has
   fitted on its axis are refitted jointly, and the next round starts; the rounds stop
   when no unit is accepted. The axes are independent in the model, so a unit on an
   axis where nothing changed keeps its fitted values (re-evaluated, not refitted).
5. **Unexplained.** What is left: 1/3-octave bands of an FRF pair where the RMS
   residual exceeds ``unexplained_sigma`` (3) sigmas and ``unexplained_db`` (1 dB), and
   measured peaks without a model partner or more than ``peak_tolerance_pct`` (5 %)
   away; each with the candidate of the last round that reduces it most, if any.

Held-out validation (:func:`validate`): for the model after each accepted unit, refit
its parameters without one slide position at a time and report the error at that
position.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from slides.compare import dataset as ds
from slides.compare import model_frf as mf
from slides.compare import modes as md
from slides.compare import optimiser as opt
from slides.compare import parameters as prm
from slides.compare import residuals as rsd
from slides.compare.dataset import Dataset, Options
from slides.compare.metrics import octave_bands
from slides.compare.parameters import FreeParameter
from slides.compare.residuals import NEPER_DB, Evaluation
from slides.compare.spec import ModelSpec
from slides.effects import registry
from slides.effects.base import Effect
from slides.errors import ValidationError
from slides.model.design import Machine
from slides.model.effects import SLOTS

_SETPOINTS = {"current_setpoint", "speed_setpoint", "position_setpoint"}


def _needs_tool(data: Dataset) -> str | None:
    if data.has_tool():
        return None
    return (
        "no tool FRF or tool peak in the data: a tool-side mode shows mainly at the tool "
        "(its signature), so the data cannot tell it"
    )


def _needs_setpoint(data: Dataset) -> str | None:
    if data.inputs() & _SETPOINTS:
        return None
    return (
        "no FRF from a current, speed or position setpoint: the current loop is outside "
        "the motor-torque plant these data measure"
    )


def _needs_drive_sensor(data: Dataset) -> str | None:
    seen = {o for o in data.outputs() if o in mf.SENSOR} | ({"motor_angle"} & data.inputs())
    if seen or data.inputs() & _SETPOINTS:
        return None
    return (
        "no signal of the drive's encoders in the data: measurement delays do not move "
        "peak frequencies or accelerometer signals"
    )


#: What an effect needs in the data to be diagnosable, per slot (None: anything).
DATA_NEEDS: dict[str, Callable[[Dataset], str | None]] = {
    "tool_structure": _needs_tool,
    "current_loop": _needs_setpoint,
    "sensors": _needs_drive_sensor,
}


@dataclass(frozen=True)
class DiagnoseOptions:
    """Thresholds of the diagnosis (module docstring).

    Attributes
    ----------
    bic_threshold : float
        Smallest BIC improvement that accepts a unit [-].
    min_explained : float
        Smallest share of the excess chi^2 it must remove [-].
    max_rounds : int
    unexplained_sigma, unexplained_db : float
        A band is unexplained above both (RMS residual [sigma], weighted error [dB]).
    peak_tolerance_pct : float
        A paired peak further off than this is unexplained [%].
    reduces : float
        A candidate "reduces" an unexplained residual when it removes this share [-].
    """

    bic_threshold: float = 10.0
    min_explained: float = 0.2
    max_rounds: int = 10
    unexplained_sigma: float = 3.0
    unexplained_db: float = 1.0
    peak_tolerance_pct: float = 5.0
    reduces: float = 0.25


@dataclass(frozen=True, eq=False)
class Candidate:
    """One ``(effect, axis)`` unit tried in one round.

    Attributes
    ----------
    effect, slot, axis : str
    round, rank : int
        Round (1-based) and rank in it (1 = best).
    error_before, error_after : float
        Headline error (:attr:`ErrorSummary.value`) before and with the unit [``unit``].
    unit : str
        ``"dB"`` (FRFs) or ``"%"`` (peaks).
    parameters : list of dict
        Fitted values with their one-sigma uncertainty (:meth:`FitResult.parameters`).
    bic_before, bic_after, delta_bic : float
    explained : float
        Share of the excess chi^2 removed where the unit acts [-] (:func:`explained_share`).
    band : tuple of float or None
        ``(lo, hi)`` [Hz] where the unit lowers the residuals most.
    where : str
        Which measurements improve there.
    accepted : bool
    signature : str
        The residual the effect explains, from its registration.
    note : str
        Why it was accepted or not.
    """

    effect: str
    slot: str
    axis: str
    round: int
    rank: int
    error_before: float
    error_after: float
    unit: str
    parameters: list
    bic_before: float
    bic_after: float
    delta_bic: float
    explained: float
    band: tuple[float, float] | None
    where: str
    accepted: bool
    signature: str
    note: str
    fit: opt.FitResult = field(repr=False, default=None)

    @property
    def label(self) -> str:
        return f"{self.effect} ({self.axis})"

    @property
    def k(self) -> int:
        return len(self.parameters)

    def to_dict(self) -> dict:
        return {
            "effect": self.effect,
            "slot": self.slot,
            "axis": self.axis,
            "round": self.round,
            "rank": self.rank,
            "accepted": self.accepted,
            "error_before": self.error_before,
            "error_after": self.error_after,
            "unit": self.unit,
            "parameters_added": self.k,
            "parameters": self.parameters,
            "bic_before": self.bic_before,
            "bic_after": self.bic_after,
            "delta_bic": self.delta_bic,
            "explained": self.explained,
            "band": None if self.band is None else list(self.band),
            "where": self.where,
            "signature": self.signature,
            "note": self.note,
        }


@dataclass(frozen=True)
class Skipped:
    """An effect (or unit) not tried, and why."""

    effect: str
    axis: str | None
    reason: str

    def to_dict(self) -> dict:
        return {"effect": self.effect, "axis": self.axis, "reason": self.reason}


@dataclass(frozen=True)
class Unexplained:
    """A residual no accepted effect explains.

    Attributes
    ----------
    kind : {"frf", "peak"}
    frequency : float
        Where it is largest [Hz].
    band : (float, float)
        [Hz].
    where : str
        The FRF pair and ids, or the peaks' axis and series.
    error : float
        RMS error there (dB for FRFs, % for peaks).
    reduced_by : str or None
        The last round's candidate that lowers it most, if it lowers it by at least
        ``reduces``.
    text : str
        One sentence.
    """

    kind: str
    frequency: float
    band: tuple[float, float]
    where: str
    error: float
    reduced_by: str | None
    text: str

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "frequency": self.frequency,
            "band": list(self.band),
            "where": self.where,
            "error": self.error,
            "reduced_by": self.reduced_by,
            "text": self.text,
        }


@dataclass(frozen=True)
class HeldOut:
    """Error at one slide position: base model, fitted on all data, fitted without it."""

    model: str
    position: str
    base: float
    fitted: float
    held_out: float
    unit: str

    def to_dict(self) -> dict:
        return {
            "model": self.model,
            "position": self.position,
            "base": self.base,
            "fitted_all": self.fitted,
            "held_out": self.held_out,
            "unit": self.unit,
        }


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """Outcome of :func:`diagnose` (frozen).

    ``rounds`` holds every candidate of every round, best first; ``accepted`` the units
    switched on, in order; ``spec``, ``free`` and ``values`` the final model.
    """

    design: str
    data: str
    before: rsd.ErrorSummary
    after: rsd.ErrorSummary
    rounds: tuple[tuple[Candidate, ...], ...]
    accepted: tuple[Candidate, ...]
    skipped: tuple[Skipped, ...]
    unexplained: tuple[Unexplained, ...]
    spec: ModelSpec
    free: tuple[FreeParameter, ...]
    values: np.ndarray
    options: DiagnoseOptions
    fit_options: Options
    n: int
    validation: tuple[HeldOut, ...] = ()
    skipped_data: tuple[tuple[str, str], ...] = ()
    steps: tuple = field(default=(), repr=False)

    @property
    def candidates(self) -> tuple[Candidate, ...]:
        return tuple(c for r in self.rounds for c in r)

    def to_dict(self) -> dict:
        return {
            "design": self.design,
            "data": self.data,
            "n": self.n,
            "residual_model": (
                "ln(M/H) real and imaginary parts per FRF point over sigma (noise level from "
                "the second difference of ln H, shaped by the coherence); ln(f_model/f) per "
                "peak over (line spacing / sqrt 12) / f; unpaired peaks at ln 1.2"
            ),
            "criterion": (
                f"BIC = chi2 + k ln n (sigma from the data); accept when delta_bic >= "
                f"{self.options.bic_threshold:g} and the unit removes >= "
                f"{100 * self.options.min_explained:g} % of the excess chi2 where it acts"
            ),
            "nut_direction": self.fit_options.nut_direction,
            "error_before": self.before.value,
            "error_after": self.after.value,
            "unit": self.before.unit,
            "before": self.before.to_dict(),
            "after": self.after.to_dict(),
            "candidates": [c.to_dict() for c in self.candidates],
            "accepted": [c.label for c in self.accepted],
            "skipped": [s.to_dict() for s in self.skipped],
            "unexplained": [u.to_dict() for u in self.unexplained],
            "validation": [v.to_dict() for v in self.validation],
            "effects": self.spec.with_values(self.free, self.values).effects_section(),
            "skipped_data": [{"id": i, "reason": r} for i, r in self.skipped_data],
        }


# --------------------------------------------------------------------------- pieces


def _position_fields(effect: Effect) -> set[str]:
    return {f.name for f in prm.fit_fields(effect) if f.position}


def candidate_units(spec: ModelSpec, data: Dataset, only=None):
    """``([(effect, axis), ...], [Skipped, ...])`` of the next round.

    ``only``: slots or effect names to consider (default every registered effect).
    """
    units, skipped = [], []
    for slot in SLOTS:
        for name in registry.known(slot)[slot]:
            if name == "none":
                continue
            if only and slot not in only and name not in only:
                continue
            eff = registry.get(slot, name)
            need = DATA_NEEDS.get(slot)
            why = need(data) if need else None
            if why:
                skipped.append(Skipped(name, None, why))
                continue
            if not prm.fit_fields(eff):
                skipped.append(Skipped(name, None, "no parameter with numeric bounds to fit"))
                continue
            for axis in data.axes:
                if slot in spec.effects and spec.effects[slot][0] != name:
                    skipped.append(
                        Skipped(name, axis, f"slot {slot} already holds {spec.effects[slot][0]}")
                    )
                    continue
                if spec.acts_on(slot, axis):
                    continue
                units.append((eff, axis))
    return units, skipped


def _drop_field(spec: ModelSpec, slot: str, axis: str, name: str) -> ModelSpec:
    eff = {k: (n, dict(p)) for k, (n, p) in spec.effects.items()}
    n, params = eff[slot]
    params.pop(name, None) if params.get("axes") == [axis] else None
    if axis in params:
        params[axis] = {k: v for k, v in params[axis].items() if k != name}
    eff[slot] = (n, params)
    return replace(spec, effects=eff)


def _unit_parameters(
    spec: ModelSpec,
    free: tuple[FreeParameter, ...],
    values: np.ndarray,
    effect: Effect,
    axis: str,
    machine: Machine,
    data: Dataset,
    options: Options,
):
    """(spec with the unit on, kept free params, their values, the unit's params, start)."""
    spec = spec.switched_on(effect, axis, data.axes)
    fields = [f.name for f in prm.fit_fields(effect)]
    start = {}
    keep = list(range(len(free)))
    for name in _position_fields(effect):
        # one nut position per axis: the effect in the earliest slot carries it
        carriers = [
            s
            for s in spec.effects
            if s != effect.slot
            and name in _position_fields(registry.get(s, spec.effects[s][0]))
            and spec.acts_on(s, axis)
        ]
        earlier = [s for s in carriers if SLOTS.index(s) < SLOTS.index(effect.slot)]
        if earlier:
            fields.remove(name)
            continue
        for s in carriers:  # later slots hand their nut position over
            for i, p in enumerate(free):
                if p.slot == s and p.field == name and p.axis in (axis, None):
                    start[name] = float(values[i])
                    keep.remove(i)
            spec = _drop_field(spec, s, axis, name)
    kept = tuple(free[i] for i in keep)
    kept_values = np.asarray([values[i] for i in keep], float)
    new = prm.effect_parameters(
        effect, axis, machine=machine, data=data, options=options, fields=fields
    )
    new = tuple(
        replace(p, start=min(max(start[p.field], p.lower), p.upper)) if p.field in start else p
        for p in new
    )
    return spec, kept, kept_values, new


def _item_chi2(ev: Evaluation) -> tuple[list[np.ndarray], np.ndarray]:
    """Per FRF item: squared normalised residual per point; per peak/mode item: squared."""
    frf = [
        (np.abs(e) / item.sigma) ** 2 for e, item in zip(ev.frf_error, ev.data.frfs, strict=True)
    ]
    return frf, ev.peak_residuals() ** 2


def _pair(frf) -> str:
    return f"{frf.input} -> {frf.output}"


def _help_band(before: Evaluation, after: Evaluation) -> tuple[tuple[float, float] | None, str]:
    """Where the residuals fall most from ``before`` to ``after``."""
    data = before.data
    if before.failed or after.failed:
        return None, ""
    fb, pb = _item_chi2(before)
    fa, pa = _item_chi2(after)
    best, best_drop, where = None, 0.0, ""
    if data.frfs:
        f_all = np.concatenate([i.frequency for i in data.frfs])
        for band in octave_bands(f_all.min(), f_all.max(), 3):
            drop, pairs = 0.0, {}
            for item, b, a in zip(data.frfs, fb, fa, strict=True):
                sel = (item.frequency >= band.lo) & (item.frequency < band.hi)
                d = float(np.sum(b[sel]) - np.sum(a[sel]))
                drop += d
                if d > 0:
                    pairs[_pair(item.frf)] = pairs.get(_pair(item.frf), 0.0) + d
            if drop > best_drop:
                top = max(pairs.values()) if pairs else 0.0
                names = [k for k, v in pairs.items() if v >= 0.25 * top]
                best, best_drop, where = (band.lo, band.hi), drop, ", ".join(names)
    drops = pb - pa
    if drops.size and drops.max() > best_drop:
        items = [*data.peaks, *data.modes]
        big = [i for i, d in enumerate(drops) if d >= 0.1 * drops.max()]
        f = [items[i].frequency for i in big]
        best = (min(f), max(f))
        series = sorted({items[i].source.split(":")[-1].rstrip("ABCDEFGHI") for i in big})
        axes = sorted({items[i].axis for i in big})
        where = f"peaks of axis {'/'.join(axes)} ({len(big)}: {', '.join(series)})"
    return best, where


def validate(
    spec: ModelSpec,
    free: tuple[FreeParameter, ...],
    values: np.ndarray,
    data: Dataset,
    options: Options,
    *,
    label: str = "",
    base: ModelSpec | None = None,
) -> tuple[HeldOut, ...]:
    """Leave one slide position out: refit ``free`` without it, report the error there.

    Parameters
    ----------
    spec, free, values : ModelSpec, tuple, ndarray
        The model and its fitted parameters (start of every refit).
    data : Dataset
    options : Options
    label : str
        Name of the model in the rows.
    base : ModelSpec, optional
        The model without the fitted effects (for the ``base`` column).

    Returns
    -------
    tuple of HeldOut
        One row per position group (skipped when only one position exists).
    """
    groups = data.groups()
    if len(groups) < 2 or not free:
        return ()
    out = []
    for name, pos in groups.items():
        here = data.select(lambda p, pos=pos: p == pos)
        rest = data.select(lambda p, pos=pos: p != pos)
        rest = replace(rest, modes=data.modes)
        if rest.empty or here.empty:
            continue
        obj = rsd.Objective(spec, free, rest, options)
        r = opt.fit(obj, start=values, scan=False, starts=1)
        at = rsd.Objective(spec, free, here, options)
        held = at.evaluate(r.values).summary()
        fitted = at.evaluate(values).summary()
        b = rsd.Objective(base or spec, () if base else free, here, options)
        b0 = b.evaluate(() if base else values).summary()
        out.append(HeldOut(label, name, b0.value, fitted.value, held.value, held.unit))
    return tuple(out)


def _unexplained(
    final: Evaluation, last_round: list[tuple[Candidate, Evaluation]], opts: DiagnoseOptions
) -> tuple[Unexplained, ...]:
    data = final.data
    out: list[Unexplained] = []
    if final.failed:
        return ()
    fa, pa = _item_chi2(final)
    # FRFs: 1/3-octave bands per quantity pair
    if data.frfs:
        f_all = np.concatenate([i.frequency for i in data.frfs])
        bands = octave_bands(f_all.min(), f_all.max(), 3)
        pairs: dict[str, list[int]] = {}
        for i, item in enumerate(data.frfs):
            pairs.setdefault(_pair(item.frf), []).append(i)
        for pair, idx in pairs.items():
            flagged = []
            for band in bands:
                chi, n, e2, w = 0.0, 0, 0.0, 0.0
                for i in idx:
                    item = data.frfs[i]
                    sel = (item.frequency >= band.lo) & (item.frequency < band.hi)
                    chi += float(np.sum(fa[i][sel]))
                    n += int(sel.sum())
                    e2 += float(np.sum(item.weight[sel] * np.abs(final.frf_error[i][sel]) ** 2))
                    w += float(np.sum(item.weight[sel]))
                if n == 0:
                    continue
                rms_sigma = math.sqrt(chi / n)
                db = NEPER_DB * math.sqrt(e2 / w) if w > 0 else 0.0
                if rms_sigma > opts.unexplained_sigma and db > opts.unexplained_db:
                    flagged.append((band, chi, db))
            # merge adjacent flagged bands
            groups: list[list] = []
            for g in flagged:
                if groups and abs(groups[-1][-1][0].hi - g[0].lo) < 1e-6 * g[0].lo:
                    groups[-1].append(g)
                else:
                    groups.append([g])
            for grp in groups:
                lo, hi = grp[0][0].lo, grp[-1][0].hi
                ids = [data.frfs[i].frf.id for i in idx]
                # frequency of the largest mean residual
                fs, es = [], []
                for i in idx:
                    item = data.frfs[i]
                    sel = (item.frequency >= lo) & (item.frequency < hi)
                    fs.append(item.frequency[sel])
                    es.append(np.abs(final.frf_error[i][sel]))
                fcat, ecat = np.concatenate(fs), np.concatenate(es)
                f0 = float(fcat[int(np.argmax(ecat))])
                db = max(g[2] for g in grp)
                kind = _feature(data, idx, lo, hi)
                chi_here = sum(g[1] for g in grp)
                reduced = _reducer(
                    last_round,
                    lambda ev, idx=idx, lo=lo, hi=hi: sum(
                        float(
                            np.sum(
                                (np.abs(ev.frf_error[i]) / data.frfs[i].sigma)[
                                    (data.frfs[i].frequency >= lo) & (data.frfs[i].frequency < hi)
                                ]
                                ** 2
                            )
                        )
                        for i in idx
                    ),
                    chi_here,
                    opts,
                )
                where = f"{pair} ({', '.join(ids)})"
                tail = (
                    "no library effect reduces it"
                    if reduced is None
                    else f"{reduced} reduces it but is not supported by the data as a whole"
                )
                text = (
                    f"unexplained {kind} near {f0:.0f} Hz in the {pair} FRF "
                    f"({len(ids)} measurement{'s' if len(ids) > 1 else ''}, up to {db:.1f} dB "
                    f"RMS in {lo:.0f}-{hi:.0f} Hz); {tail}"
                )
                out.append(Unexplained("frf", f0, (lo, hi), where, db, reduced, text))
    # peaks and mode rows
    items = [*data.peaks, *data.modes]
    bad = []
    for i, (m, item) in enumerate(zip(final.matches, items, strict=True)):
        err = None if not m.partner else abs(m.error_pct)
        if err is None or err > opts.peak_tolerance_pct:
            bad.append((i, item, m, err))
    bad.sort(key=lambda t: (t[1].axis, t[1].frequency))
    clusters: list[list] = []
    for b in bad:
        if (
            clusters
            and clusters[-1][0][1].axis == b[1].axis
            and b[1].frequency <= clusters[-1][0][1].frequency * 1.08
        ):
            clusters[-1].append(b)
        else:
            clusters.append([b])
    for cl in clusters:
        f = [b[1].frequency for b in cl]
        axis = cl[0][1].axis
        srcs = sorted({b[1].source.split(":")[-1] for b in cl})
        idx = [b[0] for b in cl]
        chi_here = float(np.sum(pa[idx]))
        reduced = _reducer(
            last_round,
            lambda ev, idx=idx: float(np.sum(ev.peak_residuals()[idx] ** 2)),
            chi_here,
            opts,
        )
        unpaired = sum(b[3] is None for b in cl)
        f0 = float(np.median(f))
        errs = [b[3] for b in cl if b[3] is not None]
        what = (
            f"no model mode within {100 * (md.PARTNER_RANGE - 1):.0f} %"
            if unpaired == len(cl)
            else f"model modes {min(errs):.1f}-{max(errs):.1f} % away"
            if not unpaired
            else f"{unpaired} without a model mode, others up to {max(errs):.1f} % away"
        )
        tail = (
            "no library effect reduces it"
            if reduced is None
            else f"{reduced} reduces it but is not supported by the data as a whole"
        )
        where = f"axis {axis}: {len(cl)} peak{'s' if len(cl) > 1 else ''} ({', '.join(srcs[:6])}{' ...' if len(srcs) > 6 else ''})"
        text = (
            f"unexplained peak{'s' if len(cl) > 1 else ''} near {f0:.0f} Hz on the {axis} axis "
            f"({min(f):.0f}-{max(f):.0f} Hz, {len(cl)} measured, {what}); {tail}"
        )
        cap = 100 * math.log(md.PARTNER_RANGE)
        err = float(np.sqrt(np.mean([(e if e is not None else cap) ** 2 for *_, e in cl])))
        out.append(Unexplained("peak", f0, (min(f), max(f)), where, err, reduced, text))
    return tuple(out)


def _feature(data: Dataset, idx, lo, hi) -> str:
    """ "resonance" if a measured FRF has a peak or dip in [lo, hi), else "residual"."""
    for i in idx:
        item = data.frfs[i]
        f, h = item.frequency, np.exp(item.log_h)
        for sign in (1, -1):
            for fp, _ in md.pick_peaks(f, np.abs(h) ** sign, prominence_db=2.0):
                if lo <= fp < hi:
                    return "resonance"
    return "residual"


def _reducer(last_round, chi_of, chi_here, opts) -> str | None:
    best, best_share = None, 0.0
    for cand, ev in last_round:
        if ev is None or ev.failed or chi_here <= 0:
            continue
        share = 1.0 - chi_of(ev) / chi_here
        if share > best_share:
            best, best_share = cand.label, share
    return best if best_share >= opts.reduces else None


def explained_share(before: Evaluation, after: Evaluation, *, changed: float = 1.0) -> float:
    """Share of the excess chi^2 that a unit removes where it acts.

    The residuals the unit changes by more than ``changed`` sigma are where it acts; their
    excess over the noise floor is ``sum(r_before^2) - n_changed`` (a right model leaves
    about one sigma^2 per residual). The share is the drop of ``sum(r^2)`` there over that
    excess (0 when there is none). Measured locally so that data with several independent
    misfits do not dilute a unit that explains one of them completely.
    """
    if after.failed or before.failed or after.residuals.size != before.residuals.size:
        return -math.inf
    r0, r1 = before.residuals, after.residuals
    sel = np.abs(r1 - r0) > changed
    if not sel.any():
        return 0.0
    excess = float(np.sum(r0[sel] ** 2)) - int(sel.sum())
    if excess <= 0:
        return 0.0
    return float(np.sum(r0[sel] ** 2) - np.sum(r1[sel] ** 2)) / excess


def undetermined(r: opt.FitResult) -> list[int]:
    """Indices of parameters the data do not determine: a one-sigma uncertainty beyond a
    factor e (log scale) or a quarter of the range (linear scale)."""
    out = []
    for i, (p, v, sg) in enumerate(zip(r.free, r.values, r.sigma, strict=True)):
        if not np.isfinite(sg):
            out.append(i)
        elif p.scale == "log" and sg > abs(v):
            out.append(i)
        elif p.scale == "linear" and sg > 0.25 * (p.upper - p.lower):
            out.append(i)
    return out


def _relative_sigma(r: opt.FitResult, i: int) -> float:
    p, v, sg = r.free[i], r.values[i], r.sigma[i]
    if not np.isfinite(sg):
        return math.inf
    return sg / abs(v) if p.scale == "log" else 4 * sg / (p.upper - p.lower)


def _determined(
    r: opt.FitResult, spec: ModelSpec, data: Dataset, options: Options
) -> opt.FitResult:
    """Refit without the parameters the data do not determine (held at the effect's
    defaults, not counted in BIC), dropping the least determined one at a time while more
    than one is left."""
    while len(r.free) > 1 and undetermined(r):
        worst = max(range(len(r.free)), key=lambda i: _relative_sigma(r, i))
        keep = [i for i in range(len(r.free)) if i != worst]
        obj = rsd.Objective(spec, tuple(r.free[i] for i in keep), data, options)
        r = opt.fit(obj, start=r.values[keep], scan=False, starts=1)
    return r


# --------------------------------------------------------------------------- the diagnosis


def diagnose(
    machine: Machine,
    measurements,
    *,
    options: DiagnoseOptions = DiagnoseOptions(),
    fit_options: Options = Options(),
    validate_positions: bool = False,
    data: Dataset | None = None,
    only=None,
    progress=None,
) -> Diagnosis:
    """Rank the library effects by how well they explain the misfit (module docstring).

    Parameters
    ----------
    machine : Machine
        The design; its own effects stay on and are not refitted.
    measurements : MeasurementSet
    options : DiagnoseOptions
        Acceptance thresholds.
    fit_options : Options
        Data preparation and nut direction.
    validate_positions : bool
        Also run the leave-one-position-out validation (:func:`validate`) for the model
        after each accepted unit.
    data : Dataset, optional
        Already prepared data.
    only : iterable of str, optional
        Consider only these slots or effect names (default every registered effect).
    progress : callable, optional
        ``progress(line)`` before each candidate's fit and after each round, e.g.
        ``diagnose: round 1: torsion.coupled_screw.v1 (z) 3/9`` (the CLI prints the
        lines on stderr; nothing is printed here).

    Returns
    -------
    Diagnosis

    Raises
    ------
    ValidationError
        No measurement the model can be compared with.
    """
    if only:
        only = {o.strip() for o in only if o.strip()}
        known = {s for s in SLOTS} | {n for s in SLOTS for n in registry.known(s)[s]}
        bad = sorted(only - known)
        if bad:
            raise ValidationError(
                f"unknown effect or slot {bad[0]!r}; known slots: {', '.join(SLOTS)}",
                field="--only",
            )
    data = data or ds.build_dataset(measurements, machine, fit_options)
    if data.empty:
        reasons = "; ".join(f"{i}: {r}" for i, r in data.skipped[:3])
        raise ValidationError(
            "no measurement the model can be compared with" + (f" ({reasons})" if reasons else "")
        )
    base_spec = ModelSpec.from_machine(machine)
    spec, free, values = base_spec, (), np.zeros(0)
    current = rsd.Objective(spec, (), data, fit_options).evaluate(())
    if current.failed:
        raise ValidationError(f"the design cannot be evaluated against the data: {current.failed}")
    before = current.summary()
    n = current.n
    rounds, accepted, steps = [], [], []
    previous: dict = {}
    version = dict.fromkeys(("z", "x"), 0)
    skipped_all: dict = {}
    last_round: list = []
    for rnd in range(1, options.max_rounds + 1):
        units, skipped = candidate_units(spec, data, only)
        for s in skipped:
            skipped_all.setdefault((s.effect, s.axis), s)
        if not units:
            break
        bic0 = opt.bic(current.chi2, n, len(free))
        thin = data.thinned(fit_options.fast_points)
        reference = (
            rsd.Objective(spec.with_values(free, values), (), thin, fit_options).evaluate(()).chi2
        )
        tried = []
        for i_unit, (eff, axis) in enumerate(units, 1):
            if progress is not None:
                progress(f"diagnose: round {rnd}: {eff.name} ({axis}) {i_unit}/{len(units)}")
            spec1, kept, kept_values, new = _unit_parameters(
                spec, free, values, eff, axis, machine, data, fit_options
            )
            fixed = spec1.with_values(kept, kept_values)
            obj = rsd.Objective(fixed, new, data, fit_options)
            probe = [obj.evaluate([p.lower for p in new]), obj.evaluate([p.upper for p in new])]
            if all(
                not ev.failed
                and ev.residuals.size == current.residuals.size
                and np.allclose(ev.residuals, current.residuals, rtol=1e-9, atol=1e-12)
                for ev in probe
            ):
                skipped_all.setdefault(
                    (eff.name, axis),
                    Skipped(
                        eff.name,
                        axis,
                        "switching it on changes none of the model's responses to these data",
                    ),
                )
                continue
            prev = previous.get((eff.name, axis))
            if (
                prev is not None
                and prev[0] == version[axis]
                and not any(p.axis is None for p in (*kept, *new))
            ):
                # nothing changed on this axis since the last fit (the axes are
                # independent in the model): the same values, evaluated with the rest now
                names = [p.field for p in prev[1].free]
                held = tuple(p for p in new if p.field in names)
                obj = rsd.Objective(fixed, held, data, fit_options)
                ev0 = obj.evaluate(prev[1].values)
                r = replace(prev[1], free=held, evaluation=ev0)
            else:
                warm = (
                    None
                    if prev is None
                    else dict(
                        zip([p.field for p in prev[1].free], prev[1].values.tolist(), strict=True)
                    )
                )
                r = opt.fit(obj, also=warm, reference=reference)
                r = _determined(r, fixed, data, fit_options)
            previous[(eff.name, axis)] = (version[axis], r)
            ev = r.evaluation
            k_total = len(kept) + len(r.free)
            bic1 = opt.bic(ev.chi2, n, k_total) if not ev.failed else math.inf
            explained = explained_share(current, ev)
            band, where = _help_band(current, ev) if explained > 0 else (None, "")
            tried.append((eff, axis, spec1, kept, kept_values, r, bic1, explained, band, where))
        if not tried:
            break
        tried.sort(key=lambda t: t[6])
        cands, evs = [], []
        chosen = None
        for rank, (eff, axis, spec1, kept, kv, r, bic1, expl, band, where) in enumerate(tried, 1):
            d = bic0 - bic1
            pinned = [q["name"] for q in r.parameters() if q["at_bound"]]
            ok = d >= options.bic_threshold and expl >= options.min_explained and not pinned
            if ok and chosen is None:
                note = (
                    f"accepted: delta BIC {d:.0f} >= {options.bic_threshold:g}, removes "
                    f"{100 * expl:.0f} % of the excess chi2"
                )
            elif ok:
                note = "supported, but a better unit was switched on this round"
            elif pinned and d >= options.bic_threshold:
                note = (
                    f"not accepted: {', '.join(pinned)} at the bound of its physical range "
                    "(the data want more than the effect can give)"
                )
            elif d < options.bic_threshold:
                note = f"not supported: delta BIC {d:.1f} < {options.bic_threshold:g}"
            else:
                note = (
                    f"not supported: removes only {100 * expl:.0f} % of the excess chi2 "
                    f"(< {100 * options.min_explained:g} %)"
                )
            ev = r.evaluation
            c = Candidate(
                effect=eff.name,
                slot=eff.slot,
                axis=axis,
                round=rnd,
                rank=rank,
                error_before=before.value if rnd == 1 else current.summary().value,
                error_after=ev.summary().value if not ev.failed else math.inf,
                unit=before.unit,
                parameters=r.parameters(),
                bic_before=bic0,
                bic_after=bic1,
                delta_bic=d,
                explained=expl,
                band=band,
                where=where,
                accepted=bool(ok and chosen is None),
                signature=eff.signature,
                note=note,
                fit=r,
            )
            cands.append(c)
            evs.append((c, ev))
            if c.accepted:
                chosen = (c, spec1, kept, kv, r)
        rounds.append(tuple(cands))
        last_round = evs
        if progress is not None:
            progress(
                f"diagnose: round {rnd}: "
                + ("nothing accepted" if chosen is None else f"accepted {chosen[0].label}")
            )
        if chosen is None:
            break
        c, spec1, kept, kv, r = chosen
        accepted.append(c)
        spec = spec1
        free = kept + r.free
        start = np.r_[kv, r.values]
        # joint refit of everything the diagnosis fitted on this axis (the others are
        # independent of it)
        on = [i for i, p in enumerate(free) if p.axis in (c.axis, None)]
        off = [i for i in range(len(free)) if i not in on]
        fixed = spec.with_values(tuple(free[i] for i in off), start[off])
        jobj = rsd.Objective(fixed, tuple(free[i] for i in on), data, fit_options)
        joint = opt.fit(jobj, start=start[on], scan=False, starts=1)
        values = start.copy()
        if joint.chi2 <= r.chi2:
            values[on] = joint.values
            current = joint.evaluation
        else:
            current = r.evaluation
        version[c.axis] += 1
        steps.append((c.label, spec, free, values))
    after = current.summary()
    unexplained = _unexplained(current, last_round, options)
    validation: list[HeldOut] = []
    if validate_positions:
        for i_step, (label, sp, fr, vals) in enumerate(steps, 1):
            if progress is not None:
                progress(f"diagnose: held-out validation {i_step}/{len(steps)}: + {label}")
            validation.extend(
                validate(sp, fr, vals, data, fit_options, label=f"+ {label}", base=base_spec)
            )
    return Diagnosis(
        design=machine.name,
        data=data.name,
        before=before,
        after=after,
        rounds=tuple(rounds),
        accepted=tuple(accepted),
        skipped=tuple(skipped_all.values()),
        unexplained=unexplained,
        spec=spec,
        free=free,
        values=np.asarray(values, float),
        options=options,
        fit_options=fit_options,
        n=n,
        validation=tuple(validation),
        skipped_data=data.skipped,
        steps=tuple(steps),
    )
