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
