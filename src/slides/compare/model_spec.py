"""The model a fit evaluates: a design with effect choices as raw parameter dicts."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace

import numpy as np

from slides import pipeline as pl
from slides.compare.parameters import FreeParameter
from slides.effects import registry
from slides.effects.base import Effect
from slides.errors import ValidationError
from slides.model import paths
from slides.model.design import Machine
from slides.model.effects import SLOTS


@dataclass(frozen=True)
class ModelSpec:
    """A design with effect choices as raw parameter dicts (per-axis overrides allowed).

    ``effects`` maps slot -> (effect name, params dict); it replaces the design's own
    ``effects`` section.
    """

    machine: Machine
    effects: dict = field(default_factory=dict)

    @classmethod
    def from_machine(cls, machine: Machine) -> ModelSpec:
        eff = {}
        for slot, choice in machine.effects.active().items():
            eff[slot] = (choice.name, copy.deepcopy(dict(choice.params)))
        return cls(machine, eff)

    def acts_on(self, slot: str, axis: str) -> bool:
        """Whether the slot's effect is on for ``axis``."""
        if slot not in self.effects:
            return False
        name, params = self.effects[slot]
        eff = registry.get(slot, name)
        return pl.params_for_axis(eff.validate_params(params), axis) is not None

    def switched_on(self, effect: Effect, axis: str | None, axes, *, settings=None) -> ModelSpec:
        """This spec with ``effect`` on for ``axis`` (None: for ``axes``).

        ``settings``: parameter values held for ``axis`` (its per-axis overrides; for
        every axis when ``axis`` is None), e.g. a diagnosis's discrete alternative
        ``{"supports": "fixed-fixed"}``.
        """
        eff = dict(self.effects)
        want = [axis] if axis else list(axes)
        if effect.slot in eff:
            name, params = eff[effect.slot]
            if name != effect.name:
                raise ValidationError(
                    f"slot {effect.slot} holds {name}; cannot switch on {effect.name} as well"
                )
            params = copy.deepcopy(params)
            have = list(params.get("axes", ("z", "x")))
            params["axes"] = [a for a in ("z", "x") if a in have or a in want]
        else:
            params = {"axes": [a for a in ("z", "x") if a in want]}
            params.update(getattr(effect, "fit_settings", None) or {})
        if settings:
            if axis is None:
                params.update(settings)
            else:
                params[axis] = {**params.get(axis, {}), **settings}
        eff[effect.slot] = (effect.name, params)
        return replace(self, effects=eff)

    def with_values(self, free: tuple[FreeParameter, ...], values) -> ModelSpec:
        """This spec with ``values`` [SI] set for ``free``."""
        eff = {k: (n, copy.deepcopy(p)) for k, (n, p) in self.effects.items()}
        design: dict[str, float] = {}
        for prm, v in zip(free, values, strict=True):
            v = float(v)
            if prm.is_design:
                design[prm.key] = v
                continue
            name, params = eff[prm.slot]
            if prm.axis is None:
                params[prm.field] = v
            else:
                params.setdefault(prm.axis, {})
                params[prm.axis] = {**params[prm.axis], prm.field: v}
        machine = self.machine
        if design:
            machine = paths.with_changes(machine, design)
        return ModelSpec(machine, eff)

    def effect_set(self) -> pl.EffectSet:
        out = []
        for slot in SLOTS:
            if slot in self.effects:
                name, params = self.effects[slot]
                eff = registry.get(slot, name)
                out.append((eff, eff.validate_params(params)))
        return tuple(out)

    def effects_section(self) -> dict:
        """The ``effects:`` mapping of a design file for this spec (SI numbers)."""
        return {
            slot: {"name": name, "params": _plain(params)}
            for slot, (name, params) in self.effects.items()
        }


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj
