"""All effect registrations, explicitly, in one place.

Outside packages add effects through the ``slides.effects`` entry-point group: each
entry point names a callable returning an :class:`~slides.effects.base.Effect`.
"""

from __future__ import annotations

from slides.effects.base import Effect
from slides.errors import EffectError
from slides.model.effects import SLOTS

_REGISTRY: dict[str, dict[str, Effect]] = {slot: {} for slot in SLOTS}
_LOADED = False


def register(effect: Effect) -> Effect:
    if effect.slot not in _REGISTRY:
        raise EffectError(f"unknown slot {effect.slot!r}; known: {', '.join(SLOTS)}")
    _REGISTRY[effect.slot][effect.name] = effect
    return effect


def _load() -> None:
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    for slot in SLOTS:
        register(Effect(name="none", slot=slot, source="no effect (null choice)"))
    from slides.effects import sensors

    register(sensors.EFFECT)
    try:
        from slides.effects import (
            axial_stiffness,
            cross_coupling,
            current_loop,
            friction,
            hydrostatics,
            tool_structure,
            torsion,
        )
    except ImportError as exc:
        # The design model validates its default (all-"none") effects while its class is
        # being defined; when that happens halfway through an import of slides.stages
        # (which these effects build on), they cannot load yet. The null choices, all
        # that validation needs, are registered; the rest loads at the next lookup (a
        # genuine import error surfaces there).
        if "partially initialized" not in str(exc):
            raise
        _LOADED = False
        return
    register(torsion.EFFECT)
    register(axial_stiffness.EFFECT)
    register(tool_structure.EFFECT)
    register(friction.EFFECT)
    register(current_loop.EFFECT)
    register(hydrostatics.EFFECT)
    register(cross_coupling.EFFECT)
    from importlib.metadata import entry_points

    for ep in entry_points(group="slides.effects"):
        register(ep.load()())


def get(slot: str, name: str) -> Effect:
    _load()
    if slot not in _REGISTRY:
        raise EffectError(f"unknown slot {slot!r}; known: {', '.join(SLOTS)}")
    try:
        return _REGISTRY[slot][name]
    except KeyError:
        known = ", ".join(sorted(_REGISTRY[slot]))
        raise EffectError(
            f"unknown effect {name!r}; known for this slot: {known}", field=f"effects.{slot}.name"
        ) from None


def known(slot: str | None = None) -> dict[str, list[str]]:
    _load()
    slots = [slot] if slot else list(SLOTS)
    return {s: sorted(_REGISTRY[s]) for s in slots}
