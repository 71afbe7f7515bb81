"""All effect registrations, explicitly, in one place, and the check of a design's choices.

Outside packages add effects through the ``slides.effects`` entry-point group: each
entry point names a callable returning an :class:`~slides.effects.base.Effect`; they
load at the first lookup.
"""

from __future__ import annotations

from pydantic import BaseModel

from slides.effects import (
    axial_stiffness,
    cross_coupling,
    current_loop,
    friction,
    hydrostatics,
    sensors,
    tool_structure,
    torsion,
)
from slides.effects.base import Effect
from slides.errors import EffectError
from slides.model.effects import SLOTS, EffectsSpec

_REGISTRY: dict[str, dict[str, Effect]] = {slot: {} for slot in SLOTS}
_ENTRY_POINTS_LOADED = False


def register(effect: Effect) -> Effect:
    if effect.slot not in _REGISTRY:
        raise EffectError(f"unknown slot {effect.slot!r}; known: {', '.join(SLOTS)}")
    _REGISTRY[effect.slot][effect.name] = effect
    return effect


for _slot in SLOTS:
    register(Effect(name="none", slot=_slot, source="no effect (null choice)"))
for _module in (
    sensors,
    torsion,
    axial_stiffness,
    tool_structure,
    friction,
    current_loop,
    hydrostatics,
    cross_coupling,
):
    register(_module.EFFECT)


def _load_entry_points() -> None:
    global _ENTRY_POINTS_LOADED
    if _ENTRY_POINTS_LOADED:
        return
    _ENTRY_POINTS_LOADED = True
    from importlib.metadata import entry_points

    for ep in entry_points(group="slides.effects"):
        register(ep.load()())


def get(slot: str, name: str) -> Effect:
    _load_entry_points()
    if slot not in _REGISTRY:
        raise EffectError(f"unknown slot {slot!r}; known: {', '.join(SLOTS)}")
    try:
        return _REGISTRY[slot][name]
    except KeyError:
        known_ = ", ".join(sorted(_REGISTRY[slot]))
        raise EffectError(
            f"unknown effect {name!r}; known for this slot: {known_}", field=f"effects.{slot}.name"
        ) from None


def known(slot: str | None = None) -> dict[str, list[str]]:
    _load_entry_points()
    slots = [slot] if slot else list(SLOTS)
    return {s: sorted(_REGISTRY[s]) for s in slots}


def check(effects: EffectsSpec) -> tuple[tuple[Effect, BaseModel], ...]:
    """Every slot's effect and its validated parameters, in slot order.

    Raises
    ------
    EffectError
        An unknown name (field ``effects.<slot>.name``, the known names listed) or
        parameters that do not fit the effect (``effects.<slot>.params.<field>``).
    """
    out = []
    for slot in SLOTS:
        choice = getattr(effects, slot)
        eff = get(slot, choice.name)
        out.append((eff, eff.validate_params(choice.params)))
    return tuple(out)
