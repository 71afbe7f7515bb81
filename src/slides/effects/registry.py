"""All effect registrations, explicitly, in one place, and the check of a design's choices.

An effect is one module of :mod:`slides.effects` that defines ``EFFECT``, an
:class:`~slides.effects.base.Effect` (its slot, name, parameters, hooks, diagnosis
candidate, data needs, docs and source); it is registered by its one line in the import
below, and everything else (the design check, the pipeline's hooks, diagnosis,
calibration, the docs) finds it here. How to add one: ``docs/architecture/effects.md``.

:func:`machine_from_data` validates a design given as data (a YAML file's mapping, a
study's generated case): the schema, then its effect names and parameters.

Outside packages add effects through the ``slides.effects`` entry-point group: each
entry point names a callable returning an :class:`~slides.effects.base.Effect`; they
load at the first lookup.
"""

from __future__ import annotations

from types import ModuleType

from pydantic import BaseModel
from pydantic import ValidationError as PydanticValidationError

from slides import kept

# The effect modules, one line each (the alias marks the import as the registration).
from slides.effects import axial_stiffness as axial_stiffness
from slides.effects import cross_coupling as cross_coupling
from slides.effects import current_loop as current_loop
from slides.effects import friction as friction
from slides.effects import hydrostatics as hydrostatics
from slides.effects import presliding as presliding
from slides.effects import rocking as rocking
from slides.effects import sensors as sensors
from slides.effects import tool_structure as tool_structure
from slides.effects import torsion as torsion
from slides.effects.base import Effect
from slides.errors import EffectError, SlidesError, ValidationError
from slides.model.design import Machine
from slides.model.effects import SLOTS, EffectsSpec
from slides.model.validation import pydantic_line

#: The effect modules imported above (each defines ``EFFECT``), by module name.
MODULES: tuple[ModuleType, ...] = tuple(
    sorted(
        (m for m in dict(globals()).values() if isinstance(m, ModuleType) and hasattr(m, "EFFECT")),
        key=lambda m: m.__name__,
    )
)

_REGISTRY: dict[str, dict[str, Effect]] = {slot: {} for slot in SLOTS}
_ENTRY_POINTS_LOADED = False
kept.register(
    _REGISTRY,
    name="effects.registry",
    owner=__name__,
    limit=None,
    kind="registry",
    invalidated_by=(
        "source code, and the slides.effects entry points installed (loaded once, at the "
        "first lookup)"
    ),
    held=lambda: (sum(len(names) for names in _REGISTRY.values()), 0),
)


def register(effect: Effect) -> Effect:
    if effect.slot not in _REGISTRY:
        raise EffectError(f"unknown slot {effect.slot!r}; known: {', '.join(SLOTS)}")
    _REGISTRY[effect.slot][effect.name] = effect
    return effect


for _slot in SLOTS:
    register(Effect(name="none", slot=_slot, source="no effect (null choice)"))
for _module in MODULES:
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


def machine_from_data(data: dict, *, source: str = "<design>") -> Machine:
    """Validate a design: the schema, then its effect names and parameters (:func:`check`).

    Raises
    ------
    ValidationError
        One line naming ``source`` and the field (an :class:`EffectError` for effects).
    """
    try:
        machine = Machine.model_validate(data)
        check(machine.effects)
        return machine
    except PydanticValidationError as exc:
        field, msg = pydantic_line(exc)
        raise ValidationError(msg, source=source, field=field) from None
    except SlidesError as exc:
        exc.source = exc.source or source
        raise type(exc)(exc.message, source=exc.source, field=exc.field) from None
