"""One effect unit fitted on a fitted model: scanned from its null, then fitted stage by stage.

A round of the diagnosis (:mod:`.run`) tries many units on the same model; this module
fits one. :func:`scan_unit` is the coarse look: the unit's core stage scanned from the
effect's null and from points the signature suggests (a residual mode's frequency, a
dead time). :func:`fit_unit` is the full fit: least squares stage by stage (the stages
of :func:`.units.stages`), a later stage kept only when the BIC prefers it. In every
stage the fit is never worse than the null (the model without the unit), parameters the
fit puts back at their null are held there when the BIC prefers the smaller unit, and
parameters the data do not determine are held at their fitted value. The procedure:
docs/diagnose.md, steps 2 and 3.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from slides.compare import optimiser as opt
from slides.compare import residuals as rsd
from slides.compare.dataset import Dataset, Options
from slides.compare.diagnose import scoring as sc
from slides.compare.diagnose import units as un
from slides.compare.diagnose.results import EffectUnit, FittedModel, Trial
from slides.compare.diagnose.signatures import Feature
from slides.compare.model_spec import ModelSpec
from slides.compare.parameters import FreeParameter
from slides.model.design import Machine


@dataclass(frozen=True, eq=False)
class FitContext:
    """What every unit fitted on one model shares: the design, the data, the settings
    and the signature of the model's misfit.

    Attributes
    ----------
    machine : Machine
        The design (the effects' nulls and ranges read its axes).
    data : Dataset
        The data the units are fitted to.
    fit_options : Options
        Data preparation and nut direction.
    features : tuple of Feature
        The residual features of the model's signature: where a scan looks first (a
        frequency parameter at a residual mode, a delay at a dead time).
    """

    machine: Machine
    data: Dataset
    fit_options: Options
    features: tuple[Feature, ...] = ()


def _setup(unit: EffectUnit, model: FittedModel, context: FitContext, fields):
    """``unit`` switched on over ``model`` with ``fields`` free (:func:`.units.unit_parameters`)."""
    return un.unit_parameters(
        model.model_spec,
        model.free,
        model.values,
        unit.effect,
        unit.axis,
        context.machine,
        context.data,
        context.fit_options,
        fields,
        alternative=unit.alternative,
    )


def scan_unit(unit: EffectUnit, model: FittedModel, context: FitContext) -> Trial:
    """The coarse scan of ``unit``'s core stage on ``model`` from its null (a
    :class:`Trial` scored on its best scan point, ``scanned_only``)."""
    effect, axis = unit.effect, unit.axis
    machine, data, options = context.machine, context.data, context.fit_options
    setup = _setup(unit, model, context, un.stages(unit.effect, unit.alternative)[0])
    held = setup.held_spec
    new = setup.parameters
    objective = rsd.Objective(held, new, data, options)
    null = _null_vector(new, unit.null_values(machine))
    extra = _extra_points(new, context.features, seeds=effect.scan_seeds)
    extra += _mode_points(new, context.features, effect, machine.axis(axis))
    extra += [null] if null is not None else []
    best, _, nfev = opt.coarse(objective, extra=extra)
    ev = objective.evaluate(best[0])
    if null is not None:  # the scan on thinned data may pick a point worse than the null
        ev0 = objective.evaluate(null)
        if not ev0.failed and (ev.failed or ev0.chi2 < ev.chi2):
            ev = ev0
            best = [null, *best]
    return _scanned(unit, setup, model, best, ev, nfev)


def _scanned(unit: EffectUnit, setup, model: FittedModel, points, ev, nfev: int) -> Trial:
    """The scan's :class:`Trial`: the unit at its best scan point ``points[0]``."""
    new = setup.parameters
    fit = opt.FitResult(
        new, np.asarray(points[0], float), np.full(len(new), np.inf), ev, nfev, "scan"
    )
    k = len(setup.earlier) + len(new)
    bic = opt.bic(ev.chi2, model.evaluation.n, k) if not ev.failed else math.inf
    return Trial(
        unit.effect,
        unit.axis,
        setup.held_spec,
        setup.earlier,
        setup.earlier_values,
        fit,
        bic,
        scanned_only=True,
        scan_points=tuple(points),
        alternative=unit.alternative,
    )


def rescan_unit(unit: EffectUnit, model: FittedModel, context: FitContext, points) -> Trial:
    """The scan of ``unit`` on ``model`` from an earlier round's best scan ``points``.

    For peak-table data (no signature features, so the same scan points every round), a
    unit whose axis the rounds since its scan have not touched, and whose effect reads no
    other axis, has the same scan: its chi^2 at every scan point is the earlier one plus
    one constant (the other axis's change), so the same points win. Only the best is
    evaluated again, on the new model (one evaluation instead of the scan's hundred).
    """
    setup = _setup(unit, model, context, un.stages(unit.effect, unit.alternative)[0])
    objective = rsd.Objective(setup.held_spec, setup.parameters, context.data, context.fit_options)
    ev = objective.evaluate(np.asarray(points[0], float))
    return _scanned(unit, setup, model, points, ev, 1)


def fit_unit(
    unit: EffectUnit,
    model: FittedModel,
    context: FitContext,
    *,
    starts=(),
    progress: Callable[[str], None] | None = None,
) -> Trial:
    """Fit ``unit`` on ``model`` stage by stage, a later stage kept only when the BIC
    prefers it.

    Parameters
    ----------
    unit : EffectUnit
        The effect and the axis it is switched on.
    model : FittedModel
        The model it is added to; its units' parameters are held and counted in the BIC.
    context : FitContext
        The design, the data, the fit options and the model's residual features.
    starts : sequence of ndarray
        The core stage's best scan points (:attr:`Trial.scan_points` of
        :func:`scan_unit`); empty: scanned here.
    progress : callable, optional
        ``progress(line)`` before each stage's least squares.

    Returns
    -------
    Trial
        The best stage's fit; its ``dropped`` fields are held at their null.
    """
    effect, axis = unit.effect, unit.axis
    machine, data, options = context.machine, context.data, context.fit_options
    n = model.evaluation.n
    best: Trial | None = None
    fields: tuple[str, ...] = ()
    earlier_stages: dict[str, float] = {}  # field -> value the best stage so far fitted
    nulls = unit.null_values(machine)
    for number, stage in enumerate(un.stages(effect, unit.alternative)):
        fields = fields + stage
        setup = _setup(unit, model, context, fields)
        new = tuple(
            replace(p, start=min(max(earlier_stages[p.field], p.lower), p.upper))
            if p.field in earlier_stages
            else p
            for p in setup.parameters
        )
        held = setup.held_spec
        objective = rsd.Objective(held, new, data, options)
        if progress is not None:
            progress(f"least squares on {', '.join(p.field for p in new)}")
        fit = _fit_stage(
            objective, new, stage, first=number == 0, starts=starts, features=context.features
        )
        fit = _not_worse_than_null(objective, new, fit, _null_vector(new, nulls))
        n_earlier = len(setup.earlier)
        fit, held, dropped = _drop_nulls(fit, held, nulls, n_earlier, n, context)
        fit, held = _hold_undetermined(fit, held, context)
        bic = opt.bic(fit.chi2, n, n_earlier + fit.k) if not fit.evaluation.failed else math.inf
        trial = Trial(
            effect,
            axis,
            held,
            setup.earlier,
            setup.earlier_values,
            fit,
            bic,
            dropped=dropped,
            alternative=unit.alternative,
        )
        if best is not None and not (bic < best.bic):
            # the stage's parameters are not supported by the data: left at their
            # defaults, the next stage is tried on the best so far
            fields = tuple(f for f in fields if f not in stage)
            continue
        best = trial
        earlier_stages.update(
            {p.field: float(v) for p, v in zip(fit.free, fit.values, strict=True)}
        )
    return best


def _fit_stage(objective, new, stage, *, first: bool, starts, features) -> opt.FitResult:
    """Least squares on one stage: the core from its best scan points, a later stage
    from a scan around the earlier stage's values, then all together."""
    if first:
        points = list(starts) or opt.coarse(objective, extra=_extra_points(new, features))[0]
        # (a later stage starts from the core's values: the seeds are for the core's scan)
        return opt.local(objective, points[:2], thin_iterations=12, full_iterations=6)
    base = np.array([p.start for p in new], float)
    extra = _extra_points(new, features, base) + _stage_grid(new, stage, base)
    points, best, _ = opt.coarse(objective, extra=extra, keep=2)
    reference = opt.thinned_cost(objective, base)
    if not best < reference * (1.0 - HOPELESS):
        # no scan point of the stage beats the earlier stages' fit: the data do not
        # support its parameters (the stage is dropped by the BIC); one short polish
        return opt.local(objective, [base], thin_iterations=1, full_iterations=2)
    return opt.local(objective, points, thin_iterations=10, full_iterations=5)


#: A later stage whose scan improves the earlier stages' chi^2 (on the thinned data) by
#: less than this share is not fitted in full (as :func:`slides.compare.optimiser.fit`
#: treats a hopeless scan)
HOPELESS = 1e-3


def _not_worse_than_null(objective, new, fit: opt.FitResult, null) -> opt.FitResult:
    """``fit``, or the effect's null (the model without the unit) when that fits better."""
    if null is None:
        return fit
    null_ev = objective.evaluate(null)
    if not null_ev.failed and (fit.evaluation.failed or fit.chi2 > null_ev.chi2):
        return opt.FitResult(new, null, np.full(len(new), np.inf), null_ev, fit.nfev, "null")
    return fit


def _drop_nulls(fit: opt.FitResult, held: ModelSpec, nulls, n_earlier, n, context: FitContext):
    """Parameters back at their null: held there and the rest refitted, when the BIC
    prefers the smaller unit. ``(fit, model spec, dropped fields)``."""
    at_null = [
        i
        for i, p in enumerate(fit.free)
        if p.field in nulls and un.at_null(p, fit.values[i], nulls[p.field])
    ]
    if not at_null or len(at_null) >= len(fit.free):
        return fit, held, ()
    keep = [i for i in range(len(fit.free)) if i not in at_null]
    null_values = [
        min(max(nulls.get(q.field, v), q.lower), q.upper)
        for q, v in zip(fit.free, fit.values, strict=True)
    ]
    held_at_null = _held(held, fit, at_null, null_values)
    smaller = _refit(held_at_null, tuple(fit.free[i] for i in keep), fit.values[keep], context)
    if opt.bic(smaller.chi2, n, n_earlier + smaller.k) <= opt.bic(fit.chi2, n, n_earlier + fit.k):
        return smaller, held_at_null, tuple(fit.free[i].field for i in at_null)
    return fit, held, ()


def _hold_undetermined(fit: opt.FitResult, held: ModelSpec, context: FitContext):
    """Parameters the data do not determine: held at their fitted value, not counted,
    the least determined first. ``(fit, model spec)``."""
    while len(fit.free) > 1 and sc.undetermined(fit):
        worst = max(range(len(fit.free)), key=lambda i: sc.relative_sigma(fit, i))
        held = _held(held, fit, [worst], fit.values)
        keep = [i for i in range(len(fit.free)) if i != worst]
        fit = _refit(held, tuple(fit.free[i] for i in keep), fit.values[keep], context)
    return fit, held


def _extra_points(
    new: tuple[FreeParameter, ...], features, base=None, seeds=()
) -> list[np.ndarray]:
    """Scan points informed by the signature: a frequency parameter at each residual
    mode's frequency, a delay parameter at each dead time the phase slopes show; with
    ``seeds`` (:attr:`~slides.effects.base.Effect.scan_seeds`) each mode's frequency also
    with every seed's values."""
    out = []
    base = np.array([q.start for q in new], float) if base is None else np.asarray(base, float)
    fields = [p.field for p in new]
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
                for seed in seeds if p.unit == "Hz" else ():
                    w = v.copy()
                    for name, value in seed.items():
                        if name in fields:
                            q = new[fields.index(name)]
                            w[fields.index(name)] = min(max(float(value), q.lower), q.upper)
                    out.append(w)
    return out


def _mode_points(new, features, effect, axis_design) -> list[np.ndarray]:
    """Scan points from the effect's :attr:`~slides.effects.base.Effect.mode_seeds` at
    each residual mode's frequency (the other parameters at their starts)."""
    hook = getattr(effect, "mode_seeds", None)
    if hook is None:
        return []
    fields = [p.field for p in new]
    base = np.array([q.start for q in new], float)
    out = []
    for f in features:
        if f.kind != "mode":
            continue
        for seed in hook(axis_design, f.frequency):
            v = base.copy()
            hit = False
            for name, value in seed.items():
                if name in fields:
                    q = new[fields.index(name)]
                    v[fields.index(name)] = min(max(float(value), q.lower), q.upper)
                    hit = True
            if hit:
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


def _refit(spec: ModelSpec, free, start, context: FitContext) -> opt.FitResult:
    objective = rsd.Objective(spec, free, context.data, context.fit_options)
    return opt.local(objective, [np.asarray(start, float)])


def _null_vector(new, nulls):
    vals = [min(max(nulls[p.field], p.lower), p.upper) for p in new if p.field in nulls]
    return np.asarray(vals, float) if len(vals) == len(new) else None


__all__ = ["FitContext", "fit_unit", "rescan_unit", "scan_unit"]
