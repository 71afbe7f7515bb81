"""``sensors.delay.v1``: extra dead time in the position and speed measurements.

Source: a measurement chain (encoder interface, filtering, bus) adds a pure delay
e^{-sT} to the fed-back signal; thesis §2.3.1 ("with a sensor delay the feedback
loop is closed") gives the structure but no value.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from slides.effects.base import Effect
from slides.model.units import quantity


class Params(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    position_delay: Annotated[quantity("s"), Field(ge=0, le=0.05)] = 0.0
    speed_delay: Annotated[quantity("s"), Field(ge=0, le=0.05)] = 0.0


def loop(axis_name, blocks, params: Params):
    return replace(
        blocks,
        position_feedback_delay=blocks.position_feedback_delay + params.position_delay,
        speed_feedback_delay=blocks.speed_feedback_delay + params.speed_delay,
    )


EFFECT = Effect(
    name="sensors.delay.v1",
    slot="sensors",
    params=Params,
    source="pure measurement delay e^{-sT}; thesis §2.3.1 (structure only)",
    signature="phase error growing linearly with frequency, magnitude unchanged",
    loop=loop,
    needs=("drive.position_feedback_delay", "drive.speed_feedback_delay"),
)
