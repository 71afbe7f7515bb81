"""Diagnosis: which library effect, switched on and fitted, explains the misfit -- and what none does.

Forward selection in rounds: a model-free signature (:mod:`.signatures`), the candidate
units (:mod:`.units`), a coarse scan of each from its null, full fits of the best stage by
stage (:func:`fit_unit`), verdicts by BIC, explained features, removed misfit and
contradictions (:mod:`.scoring`), the best switched on and the model refitted jointly;
then what is left (:mod:`.unexplained`) and the held-out validation (:mod:`.validation`).
The procedure, its thresholds and the campaign that tests it: slides/docs/diagnose.md.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from slides.compare import dataset as ds
from slides.compare import optimiser as opt
from slides.compare import residuals as rsd
from slides.compare.dataset import Dataset, Options
from slides.compare.diagnose import scoring as sc
from slides.compare.diagnose import signatures as sg
from slides.compare.diagnose import units as un
from slides.compare.diagnose.results import (
    Candidate,
    DiagnoseOptions,
    Diagnosis,
    HeldOut,
    Skipped,
    Suspect,
)
from slides.compare.diagnose.unexplained import unexplained as find_unexplained
from slides.compare.diagnose.validation import validate
from slides.compare.parameters import FreeParameter
from slides.compare.spec import ModelSpec
from slides.effects import registry
from slides.effects.base import Effect
from slides.errors import ValidationError
from slides.model.design import Machine
from slides.model.effects import SLOTS


@dataclass(frozen=True, eq=False)
class Trial:
    """One unit fitted (or scanned): the model with it on and how well it does."""

    effect: Effect
    axis: str
    spec: ModelSpec
    kept: tuple[FreeParameter, ...]
    kept_values: np.ndarray
    fit: opt.FitResult
    bic: float
    scanned_only: bool = False
    starts: tuple = ()
    dropped: tuple[str, ...] = ()

    @property
    def evaluation(self) -> rsd.Evaluation:
        return self.fit.evaluation


def _roots(objective: rsd.Objective, values) -> dict:
    """``{setting: model pole and zero frequencies [Hz]}`` at ``values``."""
    out = {}
    try:
        for s, model in objective.models(values).items():
            out[s] = np.asarray(model.plant.resonances(), float) / (2 * np.pi)
    except Exception:  # a model that cannot be built has no roots to report
        return {}
    return out


def signature_of(
    spec: ModelSpec, free, values, data: Dataset, options: Options, ev, *, sparse: bool
) -> sg.Signature:
    """The model-free signature of ``ev`` (the model ``spec`` at ``values``)."""
    obj = rsd.Objective(spec, free, data, options)
    return sg.analyse(data, ev, _roots(obj, values), sparse=sparse)


def _extra_points(new: tuple[FreeParameter, ...], features, base=None) -> list[np.ndarray]:
    """Scan points informed by the signature: a frequency parameter at each residual
    mode's frequency, a delay parameter at each dead time the phase slopes show."""
    out = []
    base = np.array([q.start for q in new], float) if base is None else np.asarray(base, float)
    for j, p in enumerate(new):
        targets = []
        if p.unit == "Hz":
            targets = [f.frequency for f in features if f.kind == "mode"]
        elif p.unit == "s":
            targets = [abs(t) for f in features if f.kind == "delay" for t in f.delay.values()]
        for t in targets:
            if p.lower <= t <= p.upper:
                v = base.copy()
                v[j] = t
                out.append(v)
    return out


def _stage_grid(new, stage, base, per_axis: int = 6) -> list[np.ndarray]:
    """A full grid over the parameters a later stage adds (at most two; the others at
    ``base``): a nut position and the way it moves with the slide interact (a span of
    0.64 m falling with z is not found along lines through a span of 0.36 m that stays)."""
    idx = [j for j, p in enumerate(new) if p.field in stage]
    if not idx or len(idx) > 2:
        return []
    axes = []
    for j in idx:
        p = new[j]
        u = np.linspace(p.to_u(p.lower), p.to_u(p.upper), per_axis + 2)[1:-1]
        axes.append(p.from_u(u))
    out = []
    for combo in itertools.product(*axes):
        v = np.asarray(base, float).copy()
        v[idx] = combo
        out.append(v)
    return out


def _held(spec: ModelSpec, r: opt.FitResult, drop: list[int], values) -> ModelSpec:
    """``spec`` with the parameters ``drop`` of ``r`` set to ``values`` (held there)."""
    return spec.with_values(tuple(r.free[i] for i in drop), [values[i] for i in drop])


def _refit(spec, free, start, data, options) -> opt.FitResult:
    return opt.local(rsd.Objective(spec, free, data, options), [np.asarray(start, float)])


def _null_vector(new, nulls):
    vals = [min(max(nulls[p.field], p.lower), p.upper) for p in new if p.field in nulls]
    return np.asarray(vals, float) if len(vals) == len(new) else None


def scan_unit(effect, axis, spec, free, values, machine, data, options, current, features) -> Trial:
    """The coarse look at a unit's core stage (module docstring, step 2)."""
    stage = un.stages(effect)[0]
    spec1, kept, kv, new = un.unit_parameters(
        spec, free, values, effect, axis, machine, data, options, stage
    )
    fixed = spec1.with_values(kept, kv)
    obj = rsd.Objective(fixed, new, data, options)
    null = _null_vector(new, effect.null_values(machine.axis(axis)))
    extra = _extra_points(new, features) + ([null] if null is not None else [])
    best, _, nfev = opt.coarse(obj, extra=extra)
    ev = obj.evaluate(best[0])
    if null is not None:  # the scan on thinned data may pick a point worse than the null
        ev0 = obj.evaluate(null)
        if not ev0.failed and (ev.failed or ev0.chi2 < ev.chi2):
            ev = ev0
            best = [null, *best]
    r = opt.FitResult(new, best[0], np.full(len(new), np.inf), ev, nfev, "scan")
    bic1 = opt.bic(ev.chi2, current.n, len(kept) + len(new)) if not ev.failed else math.inf
    return Trial(effect, axis, fixed, kept, kv, r, bic1, scanned_only=True, starts=tuple(best))


def fit_unit(
    effect: Effect,
    axis: str,
    spec: ModelSpec,
    free: tuple[FreeParameter, ...],
    values: np.ndarray,
    machine: Machine,
    data: Dataset,
    options: Options,
    current: rsd.Evaluation,
    features,
    *,
    starts=(),
    progress: Callable[[str], None] | None = None,
) -> Trial:
    """Fit one unit stage by stage (module docstring, step 3); ``starts`` are the core
    stage's best scan points (:func:`scan_unit`)."""
    n = current.n
    best: Trial | None = None
    fields: tuple[str, ...] = ()
    prev: dict[str, float] = {}
    nulls = effect.null_values(machine.axis(axis))
    for number, stage in enumerate(un.stages(effect)):
        fields = fields + stage
        spec1, kept, kv, new = un.unit_parameters(
            spec, free, values, effect, axis, machine, data, options, fields
        )
        new = tuple(
            replace(p, start=min(max(prev[p.field], p.lower), p.upper)) if p.field in prev else p
            for p in new
        )
        fixed = spec1.with_values(kept, kv)
        obj = rsd.Objective(fixed, new, data, options)
        null = _null_vector(new, nulls)
        if progress is not None:
            progress(f"least squares on {', '.join(p.field for p in new)}")
        if number == 0:
            points = list(starts) or opt.coarse(obj, extra=_extra_points(new, features))[0]
            r = opt.local(obj, points[:2], thin_iterations=12, full_iterations=6)
        else:  # a later stage: a scan around the earlier stage's values, then all together
            base = np.array([p.start for p in new], float)
            extra = _extra_points(new, features, base) + _stage_grid(new, stage, base)
            pts, _, _ = opt.coarse(obj, extra=extra, keep=2)
            r = opt.local(obj, pts, thin_iterations=10, full_iterations=5)
        # never worse than the effect's null (the model without the unit)
        if null is not None:
            null_ev = obj.evaluate(null)
            if not null_ev.failed and (r.evaluation.failed or r.chi2 > null_ev.chi2):
                r = opt.FitResult(new, null, np.full(len(new), np.inf), null_ev, r.nfev, "null")
        spec_r = fixed
        dropped: tuple[str, ...] = ()
        # parameters back at their null: drop them (held at the null) and refit the rest
        at_null = [
            i
            for i, p in enumerate(r.free)
            if p.field in nulls and un.at_null(p, r.values[i], nulls[p.field])
        ]
        if at_null and len(at_null) < len(r.free):
            keep = [i for i in range(len(r.free)) if i not in at_null]
            held_vals = [
                min(max(nulls.get(q.field, v), q.lower), q.upper)
                for q, v in zip(r.free, r.values, strict=True)
            ]
            spec_h = _held(fixed, r, at_null, held_vals)
            r2 = _refit(spec_h, tuple(r.free[i] for i in keep), r.values[keep], data, options)
            if opt.bic(r2.chi2, n, len(kept) + r2.k) <= opt.bic(r.chi2, n, len(kept) + r.k):
                dropped = tuple(r.free[i].field for i in at_null)
                r, spec_r = r2, spec_h
        # parameters the data do not determine: held at their fitted value, not counted
        while len(r.free) > 1 and sc.undetermined(r):
            worst = max(range(len(r.free)), key=lambda i: sc.relative_sigma(r, i))
            spec_r = _held(spec_r, r, [worst], r.values)
            keep = [i for i in range(len(r.free)) if i != worst]
            r = _refit(spec_r, tuple(r.free[i] for i in keep), r.values[keep], data, options)
        k = len(kept) + r.k
        bic1 = opt.bic(r.chi2, n, k) if not r.evaluation.failed else math.inf
        trial = Trial(effect, axis, spec_r, kept, kv, r, bic1, dropped=dropped)
        if best is not None and not (bic1 < best.bic):
            # the stage's parameters are not supported by the data: left at their
            # defaults, the next stage is tried on the best so far
            fields = tuple(f for f in fields if f not in stage)
            continue
        best = trial
        prev.update({p.field: float(v) for p, v in zip(r.free, r.values, strict=True)})
    return best


#: The design fields a "the nominal values are off" alternative refits per axis: the
#: axial chain's softest member (the nut) and the moving mass -- what moves an existing
#: mode or mass line by a few per cent, which a flexible effect can also do.
DESIGN_ALTERNATIVE = ("stiffness.nut.stiffness", "masses.slide")


def design_alternative(spec, free, values, axis, machine, data, options, current):
    """The model with the design's axial stiffness and slide mass of ``axis`` refitted
    (no effect added): ``(FitResult, bic)``, or ``(None, inf)`` when it cannot be fitted."""
    from slides.compare.parameters import design_parameter

    try:
        new = tuple(design_parameter(spec.machine, f"axes.{axis}.{p}") for p in DESIGN_ALTERNATIVE)
    except ValidationError:  # a design without these fields: no alternative to test
        return None, math.inf
    fixed = spec.with_values(free, values)
    obj = rsd.Objective(fixed, new, data, options)
    r = opt.local(obj, [np.array([p.start for p in new])], thin_iterations=10, full_iterations=5)
    if r.evaluation.failed:
        return None, math.inf
    return r, opt.bic(r.chi2, current.n, len(free) + len(new))


def _design_suspects(r) -> tuple[Suspect, ...]:
    out = []
    for q, p in zip(r.parameters(), r.free, strict=True):
        ratio = q["value"] / p.start
        if abs(ratio - 1) < 0.01:
            continue
        out.append(
            Suspect(
                p.key,
                f"the data want {p.key} {100 * (ratio - 1):+.1f} % off the design's "
                f"({p.start:.4g} -> {q['value']:.4g}): the nominal values, not a missing "
                "effect, explain this misfit as well; check the axial chain (nut, bearings, "
                "side plate) and the moving mass",
            )
        )
    return tuple(out)


def _explained_features(features, data, before, after, halving):
    yes, why = [], []
    for f in features:
        ok, reason = sc.explains(f, data, before, after, halving)
        (yes if ok else why).append((f, reason))
    return yes, why


def _zero_floor(effect: Effect, p: FreeParameter) -> bool:
    """Whether ``p``'s lower bound is the log-fit floor of a field bounded by 0."""
    from slides.compare.parameters import fit_fields

    spec = next((f for f in fit_fields(effect) if f.name == p.field), None)
    return spec is not None and spec.lower == 0.0


def _suspects(trial: Trial, machine: Machine, data: Dataset) -> tuple[Suspect, ...]:
    eff = trial.effect
    out = []
    params = {p.field: float(v) for p, v in zip(trial.fit.free, trial.fit.values, strict=True)}
    hook = getattr(eff, "suspects", None)
    if hook is not None:
        for field, message in hook(
            machine.axis(trial.axis), params, un.positions_of(data, trial.axis)
        ):
            out.append(
                Suspect(
                    f"axes.{trial.axis}.{field}" if not field.startswith("effects.") else field,
                    message,
                )
            )
    nulls = eff.null_values(machine.axis(trial.axis))
    for q in trial.fit.parameters():
        if not q["at_bound"]:
            continue
        null = nulls.get(q["field"])
        p = next(p for p in trial.fit.free if p.key == q["name"])
        if null is not None and un.at_null(p, q["value"], null):
            continue
        if p.position or (
            p.scale == "log" and q["value"] <= p.lower * 1.05 and _zero_floor(eff, p)
        ):
            continue  # a span is the effect's own check; a floor of 0 means "none of it"
        out.append(
            Suspect(
                f"effects.{eff.slot}.{trial.axis}.{q['field']}",
                f"{q['field']} = {q['value']:.4g} {q['unit']} is at the end of its physical range "
                f"({q['lower']:.3g}-{q['upper']:.3g}): the data want more than the effect can give "
                "with the design's values; check the design fields it reads "
                f"({', '.join(eff.needs[:4])})",
            )
        )
    return tuple(out)


def diagnose(
    machine: Machine,
    measurements,
    *,
    options: DiagnoseOptions = DiagnoseOptions(),
    fit_options: Options = Options(),
    validate_positions: bool = False,
    data: Dataset | None = None,
    only=None,
    progress: Callable[[str], None] | None = None,
) -> Diagnosis:
    """Name the library effect(s) the measurements say are missing (module docstring).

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
        Also run the leave-one-position-out validation for the model after each
        accepted unit.
    data : Dataset, optional
        Already prepared data.
    only : iterable of str, optional
        Consider only these slots or effect names (default every registered effect).
    progress : callable, optional
        ``progress(line)`` per round and per candidate (the CLI prints it on stderr).

    Returns
    -------
    Diagnosis

    Raises
    ------
    ValidationError
        No measurement the model can be compared with.
    """
    say = progress or (lambda line: None)
    if only:
        only = {o.strip() for o in only if o.strip()}
        known = set(SLOTS) | {n for s in SLOTS for n in registry.known(s)[s]}
        bad = sorted(only - known)
        if bad:
            raise ValidationError(
                f"unknown effect or slot {bad[0]!r}; known slots: {', '.join(SLOTS)}",
                field="--only",
            )
    data = data or ds.build_dataset(measurements, machine, fit_options)
    data = data.thinned(options.max_points)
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
    say("diagnose: signature of the misfit (phase slopes, sparse modal fit)")
    sig = signature_of(spec, free, values, data, fit_options, current, sparse=options.sparse)
    base_features = sig.features
    for f in base_features:
        say(f"diagnose: feature: {f.describe()}")
    rounds, accepted, steps = [], [], []
    skipped_all: dict = {}
    last_round: list = []
    design_eval = None  # the design alternative of the last round, when it won
    for rnd in range(1, options.max_rounds + 1):
        units, skipped = un.candidate_units(spec, data, only)
        for s in skipped:
            skipped_all.setdefault((s.effect, s.axis), s)
        if not units:
            break
        bic0 = opt.bic(current.chi2, n, len(free))
        features = sig.features
        # 2. the coarse look at every unit
        scans = []
        for j, (eff, axis) in enumerate(units, 1):
            say(f"diagnose: round {rnd}: scan {eff.name} ({axis}) {j}/{len(units)}")
            t = scan_unit(
                eff, axis, spec, free, values, machine, data, fit_options, current, features
            )
            if t.evaluation.failed or np.allclose(
                t.evaluation.residuals, current.residuals, rtol=1e-9, atol=1e-9
            ):
                pass
            scans.append(t)
        order = sorted(range(len(scans)), key=lambda i: scans[i].bic)
        chosen = list(order[: options.full_fits])
        total = _total_excess(data, current)
        for i in order[options.full_fits :]:
            t = scans[i]
            yes, _ = _explained_features(features, data, current, t.evaluation, options.halving)
            if yes and _removed(data, current, t.evaluation, total) >= options.significant:
                chosen.append(i)
                break  # one more at most: the scan ranks the rest
        # 3. full fits
        trials = []
        for j, i in enumerate(chosen, 1):
            t0 = scans[i]
            say(f"diagnose: round {rnd}: {t0.effect.name} ({t0.axis}) {j}/{len(chosen)}")
            t = fit_unit(
                t0.effect,
                t0.axis,
                spec,
                free,
                values,
                machine,
                data,
                fit_options,
                current,
                features,
                starts=t0.starts,
            )
            trials.append(t)
        trials += [scans[i] for i in range(len(scans)) if i not in chosen]
        # 4. verdicts
        scored = []
        for t in trials:
            ev = t.evaluation
            d = bic0 - t.bic
            if ev.failed:
                yes, why, contra, expl = [], [], [f"cannot be evaluated: {ev.failed}"], -math.inf
            else:
                yes, why = _explained_features(features, data, current, ev, options.halving)
                contra = sc.contradictions(data, current, ev, options)
                expl = sc.explained_share(current, ev)
            share = _removed(data, current, ev, total)
            if data.frfs:  # FRF data: a unit must explain a feature of the signature
                supported = bool(yes) and share >= options.significant
            else:  # peak tables only: no signature, the share of the excess it removes
                supported = expl >= options.min_explained
            lost = [f for f in getattr(t.effect, "essential", ()) if f in t.dropped]
            if lost and not t.scanned_only:
                contra = [
                    *contra,
                    f"without {', '.join(lost)} (back at its null) it is not this effect: "
                    "a design value is off instead (see suspect fields)",
                ]
            ok = (not t.scanned_only) and d >= options.bic_threshold and supported and not contra
            scored.append((t, d, yes, why, contra, expl, ok, share))
        scored.sort(key=lambda s: (not s[6], s[0].bic))
        # an effect that only moves an existing mode could be a wrong design value: the
        # best unit must beat the design's nominal values refitted by the BIC threshold
        design_note = {}
        design_eval = None
        if scored and scored[0][6]:
            axis = scored[0][0].axis
            say(f"diagnose: round {rnd}: the design's nominal values on {axis}, refitted")
            alt, alt_bic = design_alternative(
                spec, free, values, axis, machine, data, fit_options, current
            )
            if alt is not None:
                for i, row in enumerate(scored):
                    t = row[0]
                    if row[6] and t.axis == axis and not (t.bic < alt_bic - options.bic_threshold):
                        why_d = (
                            f"the design's nominal values refitted explain the data as well "
                            f"(BIC {t.bic - alt_bic:+.0f} against them; "
                            + ", ".join(
                                f"{p.field} x{v / p.start:.3f}"
                                for p, v in zip(alt.free, alt.values, strict=True)
                            )
                            + "): a design value is off, not an effect missing"
                        )
                        scored[i] = (*row[:4], [*row[4], why_d], row[5], False, row[7])
                        design_note[id(t)] = _design_suspects(alt)
                        design_eval = alt.evaluation
            scored.sort(key=lambda s: (not s[6], s[0].bic))
        cands, evs = [], []
        pick = None
        for rank, (t, d, yes, why, contra, expl, ok, share) in enumerate(scored, 1):
            first = ok and pick is None
            note = _note(t, d, yes, why, contra, expl, ok, first, options, bool(data.frfs), share)
            band, where = sc.help_band(current, t.evaluation) if d > 0 else (None, "")
            c = Candidate(
                effect=t.effect.name,
                slot=t.effect.slot,
                axis=t.axis,
                round=rnd,
                rank=rank,
                error_before=current.summary().value,
                error_after=t.evaluation.summary().value if not t.evaluation.failed else math.inf,
                unit=before.unit,
                parameters=t.fit.parameters(),
                fields=tuple(p.field for p in t.fit.free),
                bic_before=bic0,
                bic_after=t.bic,
                delta_bic=d,
                explained=expl,
                explains=tuple(f.describe() for f, _ in yes),
                contradicts=tuple(contra)
                + tuple(f"{f.describe()}: {r}" for f, r in why if r and f.strength > 0)[:3],
                band=band,
                where=where,
                accepted=first,
                signature=t.effect.signature,
                note=note,
                suspects=(_suspects(t, machine, data) if not t.scanned_only else ())
                + design_note.get(id(t), ()),
                scanned_only=t.scanned_only,
                fit=t.fit,
            )
            cands.append(c)
            evs.append((c, t.evaluation))
            if first:
                pick = (c, t)
        rounds.append(tuple(cands))
        last_round = evs
        if pick is None:
            say(f"diagnose: round {rnd}: nothing accepted")
            break
        c, t = pick
        say(
            f"diagnose: round {rnd}: accepted {c.label} ({c.error_before:.2f} -> {c.error_after:.2f} {c.unit})"
        )
        accepted.append(c)
        spec = t.spec
        free = t.kept + t.fit.free
        start = np.r_[t.kept_values, t.fit.values]
        on = [i for i, p in enumerate(free) if p.axis in (c.axis, None)]
        off = [i for i in range(len(free)) if i not in on]
        fixed = spec.with_values(tuple(free[i] for i in off), start[off])
        jobj = rsd.Objective(fixed, tuple(free[i] for i in on), data, fit_options)
        joint = opt.local(jobj, [start[on]], thin_iterations=15, full_iterations=10)
        values = start.copy()
        if joint.chi2 <= t.fit.chi2:
            values[on] = joint.values
            current = joint.evaluation
        else:
            current = t.evaluation
        steps.append((c.label, spec, free, values))
        if not _misfit_left(data, current):
            say("diagnose: nothing significant left to explain")
            sig = sg.Signature((), (), ())
            break
        sig = signature_of(spec, free, values, data, fit_options, current, sparse=options.sparse)
    after = current.summary()
    say("diagnose: what is left unexplained")
    unexplained = find_unexplained(data, current, sig, last_round, options, design_eval)
    validation: list[HeldOut] = []
    if validate_positions:
        for label, sp, fr, vals in steps:
            validation.extend(
                validate(sp, fr, vals, data, fit_options, label=f"+ {label}", base=base_spec)
            )
    suspects = tuple(s for c in accepted for s in c.suspects)
    if last_round:  # the last round's "a design value is off" findings
        seen = {s.field for s in suspects}
        for c, _ in last_round:
            for s in c.suspects:
                if s.field.startswith("axes.") and "nominal values" in s.message:
                    if s.field not in seen:
                        suspects += (s,)
                        seen.add(s.field)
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
        features=base_features,
        suspects=suspects,
    )


def _misfit_left(data: Dataset, ev) -> bool:
    """Whether any FRF still has a band (1/6 octave) beyond noise, or a peak is off."""
    if ev.failed:
        return True
    if data.peaks or data.modes:
        return True
    for i, item in enumerate(data.frfs):
        f = item.frequency
        edges = np.geomspace(f[0], f[-1] * 1.0001, max(2, int(6 * np.log2(f[-1] / f[0])) + 1))
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            exc, n = sg.excess(item, ev.frf_error[i], lo, hi)
            if sg.significant(exc, n):
                return True
    return False


def _total_excess(data: Dataset, ev) -> float:
    return sum(max(v[0], 0.0) for v in sc.signal_excess(data, ev).values())


def _removed(data: Dataset, current, ev, total: float) -> float:
    """Share of the model's total excess chi^2 that ``ev`` removes."""
    if total <= 0 or ev.failed:
        return 0.0
    return (total - _total_excess(data, ev)) / total


def _note(t, d, yes, why, contra, expl, ok, first, options, have_features, share=0.0) -> str:
    if t.scanned_only:
        return (
            f"scanned only (delta BIC {d:.0f} at its best scan point): not among the round's "
            f"{options.full_fits} best units"
        )
    if ok and first:
        what = (
            f"explains {len(yes)} residual feature(s), removes {100 * share:.0f} % of the misfit"
            if have_features
            else f"removes {100 * expl:.0f} % of the excess chi2"
        )
        return f"accepted: delta BIC {d:.0f} >= {options.bic_threshold:g}, {what}"
    if ok:
        return "supported, but a better unit was switched on this round"
    if contra:
        return "not accepted: " + "; ".join(contra)
    if d < options.bic_threshold:
        return f"not supported: delta BIC {d:.1f} < {options.bic_threshold:g}"
    if have_features and yes:
        return (
            f"not accepted: it removes {100 * share:.0f} % of the misfit "
            f"(< {100 * options.significant:g} %), the main misfit stays"
        )
    if have_features and not why:
        return "not accepted: the signature shows no misfit beyond noise to explain"
    if have_features:
        reasons = "; ".join(f"{f.describe().split(',')[0]}: {r}" for f, r in why[:2])
        return f"not accepted: explains no residual feature ({reasons})"
    return (
        f"not supported: removes only {100 * expl:.0f} % of the excess chi2 "
        f"(< {100 * options.min_explained:g} %)"
    )


__all__ = ["DiagnoseOptions", "Diagnosis", "Skipped", "diagnose", "fit_unit", "validate"]
