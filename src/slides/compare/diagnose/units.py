"""The candidates of a round: ``(effect, axis)`` units, their fit stages and null starts.

A unit is a library effect on one axis. What it fits comes from the effect itself
(:attr:`~slides.effects.base.Effect.fit`): a core stage, and later stages that add
effective parameters real machines need where the nominal geometry is wrong (a screw
stiffer in torsion than its diameter says, another inertia split); a later stage is kept
only when the data support it. Every fit starts from the effect's null
(:attr:`~slides.effects.base.Effect.nulls`, its "off" state inside the ranges), so a unit
can never end worse than the model without it; a parameter the fit returns to its null
is dropped and the smaller unit scored (nested units compared by BIC).

Only the newest version of each effect (``slot.model.vN``) is a candidate: older
versions stay registered so that old design files reproduce.

An effect may offer discrete alternatives to the design
(:attr:`~slides.effects.base.Effect.alternatives`: the screw held at both ends where the
design holds it at one): each is a unit of its own, its settings held in the effect's
parameters of its axis while its continuous parameters are fitted from its own null.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np

from slides import pipeline as pl
from slides.compare import parameters as prm
from slides.compare.dataset import Dataset, Options
from slides.compare.diagnose.results import EffectUnit, Skipped, UnitSetup
from slides.compare.diagnose.rules import data_gap
from slides.compare.model_spec import ModelSpec
from slides.compare.parameters import FreeParameter
from slides.effects import registry
from slides.effects.base import Alternative, Effect
from slides.model.design import Machine
from slides.model.effects import SLOTS

_VERSION = re.compile(r"^(?P<family>.+)\.v(?P<n>\d+)$")


def newest(names) -> list[str]:
    """The newest version of each effect family among ``names`` (``none`` dropped).

    >>> newest(["none", "sensors.delay.v1", "sensors.delay.v2", "sensors.other.v1"])
    ['sensors.delay.v2', 'sensors.other.v1']
    """
    best: dict[str, tuple[int, str]] = {}
    for n in names:
        if n == "none":
            continue
        m = _VERSION.match(n)
        family, v = (m["family"], int(m["n"])) if m else (n, 0)
        if family not in best or v > best[family][0]:
            best[family] = (v, n)
    return sorted(n for _, n in best.values())


def fitted_as(effect: Effect, alternative: Alternative | None) -> Effect:
    """``effect`` with an alternative's own fit stages, where it has them."""
    if alternative is None or not alternative.fit:
        return effect
    return replace(effect, fit=alternative.fit)


def stages(effect: Effect, alternative: Alternative | None = None) -> tuple[tuple[str, ...], ...]:
    """The effect's fit stages (an alternative's own where it has them), restricted to
    fields it can fit (one stage by default)."""
    effect = fitted_as(effect, alternative)
    fittable = [f.name for f in prm.fit_fields(effect)]
    declared = getattr(effect, "fit", ()) or ((*fittable,),)
    out = []
    for stage in declared:
        kept = tuple(n for n in stage if n in fittable)
        if kept:
            out.append(kept)
    return tuple(out)


def candidate_units(
    spec: ModelSpec, data: Dataset, only=None
) -> tuple[list[EffectUnit], list[Skipped]]:
    """``([EffectUnit, ...], [Skipped, ...])`` of the next round.

    ``only``: slots or effect names to consider (default every registered effect; an
    effect with :attr:`~slides.effects.base.Effect.opt_in` only when named).
    """
    units, skipped = [], []
    for slot in SLOTS:
        for name in newest(registry.known(slot)[slot]):
            if only and slot not in only and name not in only:
                continue
            eff = registry.get(slot, name)
            if eff.opt_in and not (only and name in only):
                skipped.append(Skipped(name, None, f"tried only when named: {eff.opt_in}"))
                continue
            why = data_gap(eff, data)
            if why:
                skipped.append(Skipped(name, None, why))
                continue
            if not stages(eff):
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
                units.append(EffectUnit(eff, axis))
                for alternative in alternatives(eff, spec.machine, axis):
                    units.append(EffectUnit(eff, axis, alternative))
    return units, skipped


def alternatives(effect: Effect, machine: Machine, axis: str) -> tuple[Alternative, ...]:
    """The effect's discrete alternatives to the design of ``axis`` (none by default)."""
    hook = effect.alternatives
    return () if hook is None else tuple(hook(machine.axis(axis)))


def _position_fields(effect: Effect) -> set[str]:
    return {f.name for f in prm.fit_fields(effect) if f.position}


#: Fields that travel with a nut position: how the nut moves with the slide.
NUT_COMPANIONS = ("nut_rate",)


def _spec_value(spec: ModelSpec, slot: str, axis: str, name: str):
    """The value ``spec`` holds for ``name`` of ``slot`` on ``axis`` (None: not set)."""
    if slot not in spec.effects:
        return None
    params = spec.effects[slot][1]
    here = params.get(axis)
    if isinstance(here, dict) and here.get(name) is not None:
        return here[name]
    if params.get(name) is not None and params.get("axes") in (None, [axis]):
        return params[name]
    return None


def _drop_field(spec: ModelSpec, slot: str, axis: str, name: str) -> ModelSpec:
    eff = {k: (n, dict(p)) for k, (n, p) in spec.effects.items()}
    n, params = eff[slot]
    params.pop(name, None) if params.get("axes") == [axis] else None
    if axis in params:
        params[axis] = {k: v for k, v in params[axis].items() if k != name}
    eff[slot] = (n, params)
    return replace(spec, effects=eff)


def null_start(
    effect: Effect,
    axis: str,
    machine: Machine,
    new: tuple[FreeParameter, ...],
    alternative: Alternative | None = None,
) -> tuple[FreeParameter, ...]:
    """``new`` started at the effect's null (clipped into the bounds) where it has one;
    an alternative's nulls, then its own starts, where it has them."""
    nulls = EffectUnit(effect, axis, alternative).null_values(machine)
    starts = {} if alternative is None else dict(alternative.starts)
    out = []
    for p in new:
        v = starts.get(p.field, nulls.get(p.field))
        if v is not None:
            p = replace(p, start=min(max(float(v), p.lower), p.upper))
        out.append(p)
    return tuple(out)


def _held_between_bearings(
    new: tuple[FreeParameter, ...], machine: Machine, axis: str, settings: dict
) -> tuple[FreeParameter, ...]:
    """A screw held at both ends by a unit's settings where the design holds it at one:
    its nut stays between the bearings (the bounds of :func:`.parameters.position_bounds`
    for a fixed-fixed design)."""
    if settings.get("supports") != "fixed-fixed":
        return new
    length = machine.axis(axis).screw.length
    out = []
    for p in new:
        if p.position:
            hi = min(p.upper, 0.99 * length)
            p = replace(p, upper=hi, start=min(p.start, hi))
        out.append(p)
    return tuple(out)


def unit_parameters(
    spec: ModelSpec,
    free: tuple[FreeParameter, ...],
    values: np.ndarray,
    effect: Effect,
    axis: str,
    machine: Machine,
    data: Dataset,
    options: Options,
    fields,
    *,
    alternative: Alternative | None = None,
) -> UnitSetup:
    """The unit switched on in ``spec``, ready to fit ``fields``.

    ``fields`` are the unit's parameters to fit. One nut position per axis: an effect in
    an earlier slot that fits it carries it, a later one hands its value over. An
    ``alternative``'s settings are held in the effect's parameters of ``axis``.
    """
    settings = {} if alternative is None else alternative.settings
    spec = spec.switched_on(effect, axis, data.axes, settings=settings)
    fitting = fitted_as(effect, alternative)
    fields = list(fields)
    start = {}
    keep = list(range(len(free)))
    for name in _position_fields(fitting):
        if name not in fields:
            continue
        # the nut: its position and its travel per slide travel go together
        pair = [name, *(f for f in NUT_COMPANIONS if f in fields)]
        carriers = [
            s
            for s in spec.effects
            if s != effect.slot
            and name in _position_fields(registry.get(s, spec.effects[s][0]))
            and spec.acts_on(s, axis)
            and (
                any(p.slot == s and p.field == name for p in free)
                or _spec_value(spec, s, axis, name) is not None
            )
        ]
        earlier = [s for s in carriers if SLOTS.index(s) < SLOTS.index(effect.slot)]
        if earlier:
            for f in pair:
                fields.remove(f)
            continue
        for s in carriers:  # later slots hand their nut over (fitted or held)
            for f in pair:
                held = _spec_value(spec, s, axis, f)
                if isinstance(held, int | float):  # a design's "0.6 m" is only dropped
                    start[f] = float(held)
                for i, p in enumerate(free):
                    if p.slot == s and p.field == f and p.axis in (axis, None) and i in keep:
                        start[f] = float(values[i])
                        keep.remove(i)
                spec = _drop_field(spec, s, axis, f)
    earlier = tuple(free[i] for i in keep)
    earlier_values = np.asarray([values[i] for i in keep], float)
    new = prm.effect_parameters(
        fitting, axis, machine=machine, data=data, options=options, fields=fields
    )
    new = null_start(effect, axis, machine, new, alternative)
    new = _held_between_bearings(new, machine, axis, settings)
    new = tuple(
        replace(p, start=min(max(start[p.field], p.lower), p.upper)) if p.field in start else p
        for p in new
    )
    return UnitSetup(spec, earlier, earlier_values, new)


def at_null(p: FreeParameter, value: float, null: float, margin: float = 0.02) -> bool:
    """Whether ``value`` is within ``margin`` of its range (fit coordinates) of ``null``."""
    lo, hi = p.to_u(p.lower), p.to_u(p.upper)
    nv = p.to_u(min(max(null, p.lower), p.upper))
    return bool(abs(p.to_u(value) - nv) <= margin * (hi - lo))


def positions_of(data: Dataset, axis: str) -> np.ndarray:
    """The measured slide positions of ``axis`` [m], sorted."""
    return np.unique(data.positions(axis))


def moved(spec: ModelSpec, machine: Machine, axis: str) -> dict:
    """The parameters of each effect on ``axis`` (per-axis merged), for suspect checks."""
    out = {}
    for eff, params in spec.effect_set():
        here = pl.params_for_axis(params, axis)
        if here is not None:
            out[eff.slot] = (eff, here)
    return out


def against_design_arrangement(scored: list, threshold: float, n: int) -> list:
    """The round's scored trials, an alternative arrangement that passes kept only where
    it beats the design's own arrangement of the same effect and axis by ``threshold``.

    The design's arrangement is what the user wrote: another one must earn it. Every
    parameter the alternative adds counts here, the ones its fit held undetermined too
    (``ln n`` each, BIC), so that a free parameter the data cannot fix does not tip a
    near tie. Rows re-ranked (:attr:`~.results.Scored.rank_key`).
    """
    from slides.compare.diagnose.results import Scored

    out = []
    for row in scored:
        trial, verdict = row.trial, row.verdict
        own = next(
            (
                r.trial
                for r in scored
                if r.trial.alternative is None
                and r.trial.effect.name == trial.effect.name
                and r.trial.axis == trial.axis
            ),
            None,
        )
        if trial.alternative is None or not verdict.passes or own is None:
            out.append(row)
            continue
        asked = {f for stage in stages(trial.effect, trial.alternative) for f in stage}
        held = asked - {p.field for p in trial.fit.free} - set(trial.dropped)
        bic = trial.bic + len(held) * math.log(n)
        if not bic < own.bic - threshold:
            what = ", ".join(f"{k} {v}" for k, v in trial.alternative.settings.items())
            why = (
                f"the design's own arrangement explains the data as well (with {what} the "
                f"BIC is {own.bic - bic:.0f} lower, counting its {len(asked)} parameters; "
                f"{threshold:g} needed): the data do not ask for {what}"
            )
            verdict = replace(verdict, contradictions=(*verdict.contradictions, why), passes=False)
            row = Scored(trial, verdict)
        out.append(row)
    out.sort(key=lambda row: row.rank_key)
    return out
