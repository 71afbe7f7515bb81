"""Diagnosis: which library effect, switched on and fitted, explains the misfit -- and what none does.

Forward selection in rounds: a model-free signature (:mod:`.signatures`), the candidate
units (:mod:`.units`), a coarse scan of each from its null and full fits of the best
(:mod:`.fit`: one unit on the round's model), verdicts by BIC, explained features, removed
misfit and contradictions (:mod:`.scoring`), the best switched on and the model refitted
jointly; then what is left (:mod:`.unexplained`) and the held-out validation
(:mod:`.validation`).
The procedure, its thresholds and the campaign that tests it: docs/diagnose.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from slides.compare import dataset as ds
from slides.compare import optimiser as opt
from slides.compare import residuals as rsd
from slides.compare.dataset import Dataset, Options
from slides.compare.diagnose import held_out as ho
from slides.compare.diagnose import scoring as sc
from slides.compare.diagnose import signatures as sg
from slides.compare.diagnose import units as un
from slides.compare.diagnose.fit import FitContext, fit_unit, rescan_unit, scan_unit
from slides.compare.diagnose.held_out import worse_errors
from slides.compare.diagnose.parallel import map_trials
from slides.compare.diagnose.results import (
    Candidate,
    DiagnoseOptions,
    Diagnosis,
    EffectUnit,
    FittedModel,
    HeldOut,
    Round,
    Scored,
    Skipped,
    Step,
    Suspect,
    Trial,
    Verdict,
)
from slides.compare.diagnose.unexplained import unexplained as find_unexplained
from slides.compare.diagnose.validation import validate
from slides.compare.model_spec import ModelSpec
from slides.compare.parameters import FreeParameter
from slides.effects import registry
from slides.effects.base import Effect
from slides.errors import ValidationError
from slides.model.design import Machine
from slides.model.effects import SLOTS


@dataclass(frozen=True, eq=False)
class _Inputs:
    """What every step of one diagnosis reads: the design, the data, the settings."""

    machine: Machine
    data: Dataset
    options: DiagnoseOptions
    fit_options: Options
    design: FittedModel  # the design as it is, before any unit
    before: rsd.ErrorSummary  # its error
    say: Callable[[str], None]


@dataclass(frozen=True, eq=False)
class _RoundOutcome:
    """A round, the trial it accepted (None: none) and, when the design's nominal values
    refitted beat the best unit, their evaluation."""

    round: Round
    accepted_trial: Trial | None
    design_refit: rsd.Evaluation | None
    scans: tuple[Trial, ...] = ()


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
    only = _checked_only(only)
    data = _prepared_data(measurements, machine, data, options, fit_options)
    design = _design_model(machine, data, fit_options)
    inputs = _Inputs(machine, data, options, fit_options, design, design.evaluation.summary(), say)
    say("diagnose: signature of the misfit (phase slopes, sparse modal fit)")
    signature = _signature(inputs, design)
    design_features = signature.features
    for feature in design_features:
        say(f"diagnose: feature: {feature.describe()}")
    model, rounds, steps, skipped = design, [], [], {}
    design_refit = None  # the last round's design values refitted, when they won
    reusable: dict[str, Trial] = {}  # scans a new round need not redo (fit.rescan_unit)
    for number in range(1, options.max_rounds + 1):
        units, skipped_now = un.candidate_units(model.model_spec, data, only)
        for skip in skipped_now:
            skipped.setdefault((skip.effect, skip.axis), skip)
        if not units:
            break
        outcome = _run_round(inputs, number, units, model, signature.features, reusable)
        rounds.append(outcome.round)
        design_refit = outcome.design_refit
        if outcome.accepted_trial is None:
            say(f"diagnose: round {number}: nothing accepted")
            break
        accepted = outcome.round.accepted
        say(
            f"diagnose: round {number}: accepted {accepted.label} "
            f"({accepted.error_before:.2f} -> {accepted.error_after:.2f} {accepted.unit})"
        )
        model = _switched_on(inputs, outcome.accepted_trial)
        reusable = _untouched_scans(data, outcome.scans, outcome.accepted_trial)
        steps.append(Step(accepted.label, model))
        if not _misfit_left(data, model.evaluation):
            say("diagnose: nothing significant left to explain")
            signature = sg.Signature((), (), ())
            break
        signature = _signature(inputs, model)
    return _diagnosis(
        inputs,
        model,
        rounds=tuple(rounds),
        steps=tuple(steps),
        skipped=tuple(skipped.values()),
        signature=signature,
        design_features=design_features,
        design_refit=design_refit,
        validate_positions=validate_positions,
    )


# --------------------------------------------------------------------------- before the rounds


def _checked_only(only) -> set[str] | None:
    """``only`` as a set of slots and effect names (None: every effect); an unknown one
    raises with the known slots."""
    if not only:
        return only
    only = {o.strip() for o in only if o.strip()}
    known = set(SLOTS) | {name for slot in SLOTS for name in registry.known(slot)[slot]}
    bad = sorted(only - known)
    if bad:
        raise ValidationError(
            f"unknown effect or slot {bad[0]!r}; known slots: {', '.join(SLOTS)}",
            field="--only",
        )
    return only


def _prepared_data(measurements, machine, data, options, fit_options) -> Dataset:
    """The data set thinned to ``options.max_points`` per FRF; none left raises."""
    data = data or ds.build_dataset(measurements, machine, fit_options)
    data = data.thinned(options.max_points)
    if data.empty:
        reasons = "; ".join(f"{i}: {r}" for i, r in data.skipped[:3])
        raise ValidationError(
            "no measurement the model can be compared with" + (f" ({reasons})" if reasons else "")
        )
    return data


def _design_model(machine: Machine, data: Dataset, fit_options: Options) -> FittedModel:
    """The design as it is, evaluated against the data; one that cannot be raises."""
    spec = ModelSpec.from_machine(machine)
    evaluation = rsd.Objective(spec, (), data, fit_options).evaluate(())
    if evaluation.failed:
        raise ValidationError(
            f"the design cannot be evaluated against the data: {evaluation.failed}"
        )
    return FittedModel(spec, (), np.zeros(0), evaluation)


def _signature(inputs: _Inputs, model: FittedModel) -> sg.Signature:
    return signature_of(
        model.model_spec,
        model.free,
        model.values,
        inputs.data,
        inputs.fit_options,
        model.evaluation,
        sparse=inputs.options.sparse,
        workers=inputs.options.workers,
    )


# --------------------------------------------------------------------------- one round


def _untouched_scans(data: Dataset, scans, accepted: Trial) -> dict[str, Trial]:
    """The round's scans the next round can reuse (:func:`.fit.rescan_unit`): peak-table
    data only, units on an axis the accepted unit (switched on, its axis refitted) did
    not touch, of effects that read no other axis. By unit label."""
    if data.frfs or accepted is None:
        return {}
    touched = {accepted.axis}
    if any(p.axis is None for p in (*accepted.earlier, *accepted.fit.free)):
        touched |= set(data.axes)  # a shared parameter moves every axis
    return {
        t.unit.label: t
        for t in scans
        if t.axis not in touched and not getattr(t.effect, "reads_other_axis", False)
    }


def _run_round(
    inputs: _Inputs,
    number: int,
    units: list[EffectUnit],
    model: FittedModel,
    features,
    reusable: dict | None = None,
) -> _RoundOutcome:
    """Scan every unit, fit the best in full, judge each, test the best against the
    design's own values refitted, and accept the best that passes. When none passes,
    the next best scans of multi-stage effects that improve the model are fitted in full
    too (a second chance: a scan of an effect's core stage ranks a multi-stage effect, a
    torsional mode that needs the screw's own rigidity, below what its full fit gives)
    and the round is judged again."""
    bic_before = opt.bic(model.evaluation.chi2, inputs.design.evaluation.n, len(model.free))
    total = _total_excess(inputs.data, model.evaluation)
    context = FitContext(inputs.machine, inputs.data, inputs.fit_options, features)
    scans = _scans(inputs, number, units, model, context, reusable or {})
    chosen = _chosen_for_full_fits(inputs, scans, model, features, total)
    fitted = dict(
        zip(
            chosen,
            _full_fits(inputs, number, [scans[i] for i in chosen], model, context),
            strict=True,
        )
    )
    outcome = _judged(inputs, number, scans, fitted, model, features, bic_before, total)
    if outcome.accepted_trial is None:
        threshold = inputs.options.bic_threshold
        more = [
            i
            for i in sorted(range(len(scans)), key=lambda i: scans[i].bic)
            if i not in fitted
            and scans[i].bic < bic_before - threshold
            and len(un.stages(scans[i].effect, scans[i].alternative)) > 1
        ][: inputs.options.full_fits]
        if more:
            inputs.say(f"diagnose: round {number}: none passes; fitting the next best in full")
            fitted.update(
                zip(
                    more,
                    _full_fits(inputs, number, [scans[i] for i in more], model, context),
                    strict=True,
                )
            )
            outcome = _judged(inputs, number, scans, fitted, model, features, bic_before, total)
    return outcome


def _judged(
    inputs: _Inputs, number: int, scans, fitted: dict, model, features, bic_before, total
) -> _RoundOutcome:
    """The round's verdicts on its trials: the full fits ``fitted`` (by scan index), the
    other units on their scans."""
    trials = [fitted[i] for i in sorted(fitted)]
    trials += [scans[i] for i in range(len(scans)) if i not in fitted]
    scored = [_scored(inputs, trial, model, features, bic_before, total) for trial in trials]
    scored.sort(key=lambda row: row.rank_key)
    scored = un.against_design_arrangement(scored, inputs.options.bic_threshold, model.evaluation.n)
    scored, design_refit = _against_design_values(inputs, number, scored, model)
    scored = _held_out_checked(inputs, number, scored, model)
    scored = _simpler_if_tied(inputs, number, scored, model)
    candidates = _candidates(inputs, number, scored, model, bic_before)
    accepted_trial = next(
        (row.trial for row, c in zip(scored, candidates, strict=True) if c.accepted), None
    )
    return _RoundOutcome(
        Round(number, bic_before, candidates), accepted_trial, design_refit, tuple(scans)
    )


def _scans(
    inputs: _Inputs, number: int, units, model: FittedModel, context: FitContext, reusable
) -> list[Trial]:
    """The coarse scan of every unit from its null (:func:`.fit.scan_unit`), or from an
    earlier round's best points where that scan still holds (:func:`.fit.rescan_unit`)."""
    finished = []

    def done(i):
        finished.append(i)
        inputs.say(
            f"diagnose: round {number}: scanned {units[i].label} {len(finished)}/{len(units)}"
        )

    jobs = [
        (unit, model, context, getattr(reusable.get(unit.label), "scan_points", None))
        for unit in units
    ]
    return map_trials(_scan_from, jobs, units, workers=inputs.options.workers, done=done)


def _scan_from(unit: EffectUnit, model: FittedModel, context: FitContext, points) -> Trial:
    """A scan, or a rescan from ``points`` (a job of :func:`.parallel.map_trials`)."""
    if points:
        return rescan_unit(unit, model, context, points)
    return scan_unit(unit, model, context)


def _chosen_for_full_fits(inputs: _Inputs, scans, model: FittedModel, features, total):
    """Indices of the scans fitted in full: the ``full_fits`` best by BIC, and at most one
    more whose scan already explains a feature and removes a significant share. A
    discrete alternative (another screw arrangement) whose scan does worse than its
    effect in the design's own arrangement is not fitted in full: to be accepted it must
    beat that one by the BIC threshold."""
    options, data, current = inputs.options, inputs.data, model.evaluation
    own = {(t.effect.name, t.axis): t.bic for t in scans if getattr(t, "alternative", None) is None}
    order = sorted(
        (
            i
            for i, t in enumerate(scans)
            if getattr(t, "alternative", None) is None
            or not t.bic > own.get((t.effect.name, t.axis), math.inf)
        ),
        key=lambda i: scans[i].bic,
    )
    chosen = list(order[: options.full_fits])
    for i in order[options.full_fits :]:
        ev = scans[i].evaluation
        explains, _ = _explained_features(features, data, current, ev, options.halving)
        if explains and _removed(data, current, ev, total) >= options.significant:
            chosen.append(i)
            break  # one more at most: the scan ranks the rest
    return chosen


def _full_fits(
    inputs: _Inputs, number: int, scans, model: FittedModel, context: FitContext
) -> list[Trial]:
    """The chosen units fitted stage by stage from their scans (:func:`.fit.fit_unit`)."""
    finished = []

    def done(i):
        finished.append(i)
        inputs.say(
            f"diagnose: round {number}: fitted {scans[i].unit.label} {len(finished)}/{len(scans)}"
        )

    units = [scan.unit for scan in scans]
    jobs = [(scan.unit, model, context, scan.scan_points) for scan in scans]
    return map_trials(_fit_from, jobs, units, workers=inputs.options.workers, done=done)


def _fit_from(unit: EffectUnit, model: FittedModel, context: FitContext, starts) -> Trial:
    """:func:`.fit.fit_unit` from the scan's best points (a job of :func:`.parallel.map_trials`)."""
    return fit_unit(unit, model, context, starts=starts)


def _scored(
    inputs: _Inputs, trial: Trial, model: FittedModel, features, bic_before, total
) -> Scored:
    """The verdict on one trial: evidence, signature, contradictions (:mod:`.scoring`)."""
    options, data, current = inputs.options, inputs.data, model.evaluation
    ev = trial.evaluation
    if ev.failed:
        explains, misses = [], []
        contradictions = [f"cannot be evaluated: {ev.failed}"]
        explained = -math.inf
    else:
        explains, misses = _explained_features(features, data, current, ev, options.halving)
        contradictions = sc.contradictions(data, current, ev, options)
        explained = sc.explained_share(current, ev)
    removed = _removed(data, current, ev, total)
    if data.frfs:  # FRF data: a unit must explain a feature of the signature
        supported = bool(explains) and removed >= options.significant
    else:  # peak tables only: no signature, the share of the excess it removes
        supported = explained >= options.min_explained
    lost = [f for f in getattr(trial.effect, "essential", ()) if f in trial.dropped]
    if lost and not trial.scanned_only:
        contradictions = [
            *contradictions,
            f"without {', '.join(lost)} (back at its null) it is not this effect: "
            "a design value is off instead (see suspect fields)",
        ]
    why_not = _not_this(trial, inputs.machine, data)
    if why_not:
        contradictions = [*contradictions, why_not]
    improves = bic_before - trial.bic > 0 and not ev.failed
    worse = worse_errors(current.summary(), ev.summary()) if improves else ""
    if worse:
        contradictions = [
            *contradictions,
            f"the shown error rises ({worse}) although the likelihood improves: an effect "
            "that makes a reported error worse is never accepted",
        ]
    delta_bic = bic_before - trial.bic
    passes = (
        (not trial.scanned_only)
        and delta_bic >= options.bic_threshold
        and supported
        and not contradictions
    )
    verdict = Verdict(
        delta_bic,
        tuple(explains),
        tuple(misses),
        tuple(contradictions),
        explained,
        removed,
        passes,
        not_this=why_not,
    )
    return Scored(trial, verdict)


def _not_this(trial: Trial, machine: Machine, data: Dataset) -> str:
    """The effect's own test that its fitted values are its physics
    (:attr:`~slides.effects.base.Effect.not_this`; "" without one)."""
    hook = getattr(trial.effect, "not_this", None)
    if hook is None or trial.fit.evaluation.failed:
        return ""
    spec = trial.spec.with_values(trial.fit.free, trial.fit.values)
    here = un.moved(spec, machine, trial.axis).get(trial.effect.slot)
    if here is None:
        return ""
    return hook(here[1], data.outputs())


def _held_out_checked(inputs: _Inputs, number: int, scored: list[Scored], model) -> list[Scored]:
    """The units that pass, best first, refitted without part of the data and judged
    there (:mod:`.held_out`) until one passes: a unit that does not predict what it was
    not fitted on is not accepted. ``scored`` ranked again."""
    out = list(scored)
    for i, row in enumerate(out):
        if not row.verdict.passes:
            continue
        inputs.say(f"diagnose: round {number}: {row.trial.unit.label} on held-out data")
        check = ho.check(row.trial, model, inputs.data, inputs.fit_options)
        verdict = replace(row.verdict, held_out=check)
        if check is not None and not check.passes:
            verdict = replace(
                verdict, passes=False, contradictions=(*verdict.contradictions, check.why)
            )
        out[i] = Scored(row.trial, verdict)
        if verdict.passes:
            break
    out.sort(key=lambda row: row.rank_key)
    return out


#: Two units whose chi^2 differ by less than this share of the misfit left beyond noise
#: (chi^2 - n of the better) are tied: a model that still misses something else (a
#: delay not yet on) cannot rank them by that difference, which is the misfit's, not the
#: noise's (a tool mode and a slide pitching with the tool 0.45 m above its centre of mass
#: both fit a 350 Hz tool resonance to within 0.2 % of a 3.4e6 chi^2).
TIE_SHARE = 0.01


def _tie(row: Scored, threshold: float) -> float:
    """The BIC difference within which another unit is tied with ``row``."""
    ev = row.trial.evaluation
    return max(threshold, TIE_SHARE * max(ev.chi2 - ev.n, 0.0))


def _simpler_if_tied(inputs: _Inputs, number: int, scored: list[Scored], model) -> list[Scored]:
    """Of units tied with the best that passes (:data:`TIE_SHARE`), the one with the fewest
    parameters first (it must pass held out too); both are reported as ambiguous."""
    best = next((r for r in scored if r.verdict.passes), None)
    if best is None:
        return scored
    tie = _tie(best, inputs.options.bic_threshold)
    k = len(best.trial.fit.free)
    simpler = sorted(
        (
            r
            for r in scored
            if r is not best
            and r.verdict.passes
            and len(r.trial.fit.free) < k
            and r.trial.bic - best.trial.bic < tie
        ),
        key=lambda r: (len(r.trial.fit.free), r.trial.bic),
    )
    for row in simpler:
        check = row.verdict.held_out
        if check is None:
            inputs.say(f"diagnose: round {number}: {row.trial.unit.label} on held-out data")
            check = ho.check(row.trial, model, inputs.data, inputs.fit_options)
        if check is not None and not check.passes:
            continue
        chosen = Scored(row.trial, replace(row.verdict, held_out=check))
        return [chosen, *(r for r in scored if r is not row)]
    return scored


def _ambiguous(row: Scored, scored: list[Scored], threshold: float) -> tuple[str, ...]:
    """The other units that pass as well, explain a feature ``row`` explains (any, for
    peak tables) and are tied with it (:func:`_tie`)."""
    mine = {f.describe() for f, _ in row.verdict.explains}
    tie = _tie(row, threshold)
    out = []
    for other in scored:
        if other is row or not other.verdict.passes:
            continue
        if abs(other.trial.bic - row.trial.bic) >= tie:
            continue
        theirs = {f.describe() for f, _ in other.verdict.explains}
        if (mine & theirs) or not (mine or theirs):
            out.append(other.trial.unit.label)
    return tuple(out)


def _against_design_values(inputs: _Inputs, number: int, scored: list[Scored], model):
    """An effect that only moves an existing mode could be a wrong design value: the best
    unit must beat the design's nominal values refitted by the BIC threshold.
    ``(scored, ranked again; the alternative's evaluation when it won, else None)``."""
    if not scored or not scored[0].verdict.passes:
        return scored, None
    axis = scored[0].trial.axis
    inputs.say(f"diagnose: round {number}: the design's nominal values on {axis}, refitted")
    alternative, alternative_bic = design_alternative(
        model.model_spec,
        model.free,
        model.values,
        axis,
        inputs.machine,
        inputs.data,
        inputs.fit_options,
        model.evaluation,
    )
    if alternative is None:
        return scored, None
    threshold = inputs.options.bic_threshold
    design_refit = None
    out = []
    for row in scored:
        trial, verdict = row.trial, row.verdict
        if verdict.passes and trial.axis == axis and not (trial.bic < alternative_bic - threshold):
            why = (
                f"the design's nominal values refitted explain the data as well "
                f"(BIC {trial.bic - alternative_bic:+.0f} against them; "
                + ", ".join(
                    f"{p.field} x{v / p.start:.3f}"
                    for p, v in zip(alternative.free, alternative.values, strict=True)
                )
                + "): a design value is off, not an effect missing"
            )
            verdict = replace(
                verdict,
                contradictions=(*verdict.contradictions, why),
                passes=False,
                design_suspects=_design_suspects(alternative),
            )
            row = Scored(trial, verdict)
            design_refit = alternative.evaluation
        out.append(row)
    out.sort(key=lambda row: row.rank_key)
    return out, design_refit


def _candidates(
    inputs: _Inputs, number: int, scored: list[Scored], model: FittedModel, bic_before
) -> tuple[Candidate, ...]:
    """The round's report rows, best first; the first that passes is accepted."""
    out = []
    accepted_one = False
    for rank, row in enumerate(scored, 1):
        accepted = row.verdict.passes and not accepted_one
        accepted_one = accepted_one or accepted
        ambiguous = _ambiguous(row, scored, inputs.options.bic_threshold) if accepted else ()
        out.append(
            _candidate(inputs, number, rank, row, model.evaluation, bic_before, accepted, ambiguous)
        )
    return tuple(out)


def _candidate(
    inputs: _Inputs,
    number: int,
    rank: int,
    row: Scored,
    current,
    bic_before,
    accepted: bool,
    ambiguous: tuple[str, ...] = (),
) -> Candidate:
    trial, verdict = row.trial, row.verdict
    ev = trial.evaluation
    note = _note(row, accepted, inputs.options, bool(inputs.data.frfs))
    if accepted and verdict.held_out is not None:
        h = verdict.held_out
        note += f"; on held-out data ({h.by}) {h.error_before:.3g} -> {h.error_after:.3g} {h.unit}"
    if ambiguous:
        note += (
            f"; ambiguous: {', '.join(ambiguous)} explain(s) the same feature about as well "
            f"(BIC within {100 * TIE_SHARE:g} % of the misfit left, or the threshold): the "
            "data do not tell them apart"
        )
    band, where = sc.help_band(current, ev) if verdict.delta_bic > 0 else (None, "")
    misses = tuple(f"{f.describe()}: {r}" for f, r in verdict.misses if r and f.strength > 0)
    own_suspects = _suspects(trial, inputs.machine, inputs.data) if not trial.scanned_only else ()
    return Candidate(
        effect=trial.effect.name,
        slot=trial.effect.slot,
        axis=trial.axis,
        round=number,
        rank=rank,
        error_before=current.summary().value,
        error_after=ev.summary().value if not ev.failed else math.inf,
        unit=inputs.before.unit,
        parameters=trial.fit.parameters(),
        fields=tuple(p.field for p in trial.fit.free),
        bic_before=bic_before,
        bic_after=trial.bic,
        delta_bic=verdict.delta_bic,
        explained=verdict.explained,
        explains=tuple(f.describe() for f, _ in verdict.explains),
        contradicts=verdict.contradictions + misses[:3],
        band=band,
        where=where,
        accepted=accepted,
        signature=trial.effect.signature,
        note=note,
        suspects=own_suspects + verdict.design_suspects,
        scanned_only=trial.scanned_only,
        fit=trial.fit,
        settings=trial.unit.settings,
        arrangement="" if trial.alternative is None else trial.alternative.text,
        held_out=verdict.held_out,
        ambiguous_with=ambiguous,
        not_this=verdict.not_this,
    )


def _switched_on(inputs: _Inputs, trial: Trial) -> FittedModel:
    """The model with the accepted unit on, refitted jointly with the earlier units'
    parameters of its axis (kept as fitted alone when the joint fit is not better)."""
    spec = trial.spec
    free = trial.earlier + trial.fit.free
    start = np.r_[trial.earlier_values, trial.fit.values]
    on = [i for i, p in enumerate(free) if p.axis in (trial.axis, None)]
    off = [i for i in range(len(free)) if i not in on]
    held = spec.with_values(tuple(free[i] for i in off), start[off])
    objective = rsd.Objective(held, tuple(free[i] for i in on), inputs.data, inputs.fit_options)
    joint = opt.local(objective, [start[on]], thin_iterations=15, full_iterations=10)
    values = start.copy()
    if joint.chi2 <= trial.fit.chi2:
        values[on] = joint.values
        evaluation = joint.evaluation
    else:
        evaluation = trial.evaluation
    return FittedModel(spec, free, values, evaluation)


# --------------------------------------------------------------------------- after the rounds


def _diagnosis(
    inputs: _Inputs,
    model: FittedModel,
    *,
    rounds: tuple[Round, ...],
    steps: tuple[Step, ...],
    skipped: tuple[Skipped, ...],
    signature: sg.Signature,
    design_features,
    design_refit,
    validate_positions: bool,
) -> Diagnosis:
    """What is left unexplained, the held-out validation and the suspects, gathered."""
    data = inputs.data
    after = model.evaluation.summary()
    inputs.say("diagnose: what is left unexplained")
    last_round = rounds[-1] if rounds else ()
    unexplained = find_unexplained(
        data, model.evaluation, signature, last_round, inputs.options, design_refit
    )
    validation: list[HeldOut] = []
    if validate_positions:
        for step in steps:
            m = step.model
            validation.extend(
                validate(
                    m.model_spec,
                    m.free,
                    m.values,
                    data,
                    inputs.fit_options,
                    label=f"+ {step.label}",
                    base=inputs.design.model_spec,
                )
            )
    accepted = tuple(r.accepted for r in rounds if r.accepted is not None)
    return Diagnosis(
        design=inputs.machine.name,
        data=data.name,
        before=inputs.before,
        after=after,
        rounds=rounds,
        accepted=accepted,
        skipped=skipped,
        unexplained=unexplained,
        spec=model.model_spec,
        free=model.free,
        values=np.asarray(model.values, float),
        options=inputs.options,
        fit_options=inputs.fit_options,
        n=inputs.design.evaluation.n,
        validation=tuple(validation),
        skipped_data=data.skipped,
        steps=steps,
        features=design_features,
        suspects=_suspect_fields(accepted, last_round),
    )


def _suspect_fields(accepted, last_round) -> tuple[Suspect, ...]:
    """The accepted units' suspects, then the last round's "a design value is off" ones."""
    suspects = tuple(s for c in accepted for s in c.suspects)
    seen = {s.field for s in suspects}
    for c in last_round:
        for s in c.suspects:
            if s.field.startswith("axes.") and "nominal values" in s.message:
                if s.field not in seen:
                    suspects += (s,)
                    seen.add(s.field)
    return suspects


# --------------------------------------------------------------------------- design values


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


# --------------------------------------------------------------------------- evidence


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


def _note(row: Scored, accepted: bool, options: DiagnoseOptions, have_features: bool) -> str:
    """Why the trial was accepted or not, in one sentence."""
    trial, verdict = row.trial, row.verdict
    if trial.scanned_only:
        return (
            f"scanned only (delta BIC {verdict.delta_bic:.0f} at its best scan point): not "
            f"among the round's {options.full_fits} best units"
        )
    if verdict.passes and accepted:
        what = (
            f"explains {len(verdict.explains)} residual feature(s), removes "
            f"{100 * verdict.removed:.0f} % of the misfit"
            if have_features
            else f"removes {100 * verdict.explained:.0f} % of the excess chi2"
        )
        return f"accepted: delta BIC {verdict.delta_bic:.0f} >= {options.bic_threshold:g}, {what}"
    if verdict.passes:
        return "supported, but a better unit was switched on this round"
    if verdict.contradictions:
        return "not accepted: " + "; ".join(verdict.contradictions)
    if verdict.delta_bic < options.bic_threshold:
        return f"not supported: delta BIC {verdict.delta_bic:.1f} < {options.bic_threshold:g}"
    if have_features and verdict.explains:
        return (
            f"not accepted: it removes {100 * verdict.removed:.0f} % of the misfit "
            f"(< {100 * options.significant:g} %), the main misfit stays"
        )
    if have_features and not verdict.misses:
        return "not accepted: the signature shows no misfit beyond noise to explain"
    if have_features:
        reasons = "; ".join(f"{f.describe().split(',')[0]}: {r}" for f, r in verdict.misses[:2])
        return f"not accepted: explains no residual feature ({reasons})"
    return (
        f"not supported: removes only {100 * verdict.explained:.0f} % of the excess chi2 "
        f"(< {100 * options.min_explained:g} %)"
    )


# --------------------------------------------------------------------------- signature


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
    spec: ModelSpec,
    free,
    values,
    data: Dataset,
    options: Options,
    ev,
    *,
    sparse: bool,
    workers: int | None = None,
) -> sg.Signature:
    """The model-free signature of ``ev`` (the model ``spec`` at ``values``)."""
    obj = rsd.Objective(spec, free, data, options)
    return sg.analyse(data, ev, _roots(obj, values), sparse=sparse, workers=workers)


__all__ = ["DiagnoseOptions", "Diagnosis", "Skipped", "diagnose", "validate", "worse_errors"]
