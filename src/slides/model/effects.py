"""The ``effects`` section of a design: one named slot per place an effect can act.

Every slot holds an explicit choice; the null choice is the string ``none``, so a
validated design never holds ``None``. A choice is data: a name and a dict of
parameters. Names are versioned (``sensors.delay.v1``); they and their parameters are
checked where a design is loaded or evaluated (:func:`slides.effects.registry.check`).
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, create_model, model_validator

#: The slots, in the order the pipeline fills them: the one list of them. A new effect
#: names one of these (:attr:`slides.effects.base.Effect.slot`); a new slot is a line
#: here (with its line in SLOT_DESCRIPTIONS) and a place in the pipeline that runs its hooks.
SLOTS: tuple[str, ...] = (
    "axial_stiffness",
    "torsion",
    "tool_structure",
    "sensors",
    "friction",
    "current_loop",
    "hydrostatics",
    "rocking",
    "cross_coupling",
)

#: What each slot's effect acts on, one line (the design reference's description column).
SLOT_DESCRIPTIONS: dict[str, str] = {
    "axial_stiffness": "effect on the axial stiffness chain (e.g. the nut's position on the screw)",
    "torsion": "effect twisting the motor, coupling and screw (torsional modes)",
    "tool_structure": "effect adding a tool-side structural mode on the slide",
    "sensors": "effect delaying the position and speed measurements",
    "friction": "effect adding friction on the motor side and at the slide",
    "current_loop": "effect replacing the current-loop model (and an actuator dead time)",
    "hydrostatics": "effect adding the slide's rigid-body modes on its hydrostatic guides",
    "rocking": "effect letting the slide pitch on its guideways, driven and seen off its centre "
    "of mass",
    "cross_coupling": "effect coupling the other axis's axial mode into this feed",
}


class EffectChoice(BaseModel):
    """One slot's choice: a registered effect name and its parameters (SI or with units)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: Annotated[
        str,
        Field(description="registered effect name, versioned (e.g. sensors.delay.v1); none: off"),
    ] = "none"
    params: Annotated[
        dict[str, Any],
        Field(description="the effect's parameters, SI or with units (see Effect parameters)"),
    ] = {}

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, data: Any) -> Any:
        if data is None:
            return {"name": "none"}
        if isinstance(data, str):
            return {"name": data}
        return data


class _Effects(BaseModel):
    """Effect choices per slot; an unknown slot is an error here, an unknown name at loading."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    def active(self) -> dict[str, EffectChoice]:
        return {s: getattr(self, s) for s in SLOTS if getattr(self, s).name != "none"}


#: One field per slot of :data:`SLOTS`, each an :class:`EffectChoice` (default ``none``).
EffectsSpec = create_model(
    "EffectsSpec",
    __base__=_Effects,
    __doc__=_Effects.__doc__,
    __module__=__name__,
    **{
        slot: (
            Annotated[EffectChoice, Field(description=SLOT_DESCRIPTIONS[slot])],
            EffectChoice(),
        )
        for slot in SLOTS
    },
)
