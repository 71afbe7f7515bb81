"""``sensors.delay.v1``: extra dead time in the position and speed measurements.

Source: a measurement chain (encoder interface, filtering, bus) adds a pure delay
e^{-sT} to the fed-back signal; thesis §2.3.1 ("with a sensor delay the feedback
loop is closed") gives the structure but no value.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Annotated

from pydantic import Field

from slides.effects.base import AxisContext, AxisParams, Effect
from slides.model.units import quantity
from slides.plant.loop import LoopBlocks


class Params(AxisParams):
    # A measurement delay beyond 50 ms (25 position cycles at 500 Hz) would make any
    # position loop unstable; the thesis's NC chain is of the order of 1-2 ms.
    position_delay: Annotated[quantity("s"), Field(ge=0, le=0.05)] = 0.0
    speed_delay: Annotated[quantity("s"), Field(ge=0, le=0.05)] = 0.0


def loop(ctx: AxisContext, blocks: LoopBlocks, params: Params) -> LoopBlocks:
    """Loop hook: the measurement delays added to the feedback paths."""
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
