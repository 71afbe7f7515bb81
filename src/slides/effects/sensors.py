"""``sensors.delay.v1``: extra dead time in the position and speed measurements.

Source: a measurement chain (encoder interface, filtering, bus) adds a pure delay
e^{-sT} to the fed-back signal; thesis §2.3.1 ("with a sensor delay the feedback
loop is closed") gives the structure but no value.

This module also holds :class:`AxisParams`, the per-axis parameter convention every
effect's params model shares (top-level values for both axes, ``z:``/``x:`` overrides,
``axes:`` to act on one axis only). It belongs in :mod:`slides.effects.base`; it lives
here, with the first registered effect, until it moves.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Annotated

import numpy as np
from pydantic import Field

from slides.effects.base import AxisParams, Effect  # noqa: F401  (re-export)
from slides.model.units import quantity

# AxisParams moved to slides.effects.base (shared by every effect); re-exported here


class Params(AxisParams):
    # A measurement delay beyond 50 ms (25 position cycles at 500 Hz) would make any
    # position loop unstable; the thesis's NC chain is of the order of 1-2 ms.
    position_delay: Annotated[quantity("s"), Field(ge=0, le=0.05)] = 0.0
    speed_delay: Annotated[quantity("s"), Field(ge=0, le=0.05)] = 0.0


def loop(axis_name, blocks, params: Params):
    if not params.applies(axis_name):
        return blocks
    p = params.for_axis(axis_name)
    return replace(
        blocks,
        position_feedback_delay=blocks.position_feedback_delay + p.position_delay,
        speed_feedback_delay=blocks.speed_feedback_delay + p.speed_delay,
    )


def frf(params=None, omega=None, *, axis_name: str = "z") -> dict[str, np.ndarray]:
    """The extra feedback delays of this effect on ``omega`` [rad/s] (no closed loop).

    Returns ``{"position_feedback": e^{-j w T_p}, "speed_feedback": e^{-j w T_v}}`` [-].
    """
    p = EFFECT.validate_params(params or {}) if not isinstance(params, Params) else params
    s = 1j * np.asarray(omega, float)
    if not p.applies(axis_name):
        return {"position_feedback": np.ones_like(s), "speed_feedback": np.ones_like(s)}
    p = p.for_axis(axis_name)
    return {
        "position_feedback": np.exp(-s * p.position_delay),
        "speed_feedback": np.exp(-s * p.speed_delay),
    }


EFFECT = Effect(
    name="sensors.delay.v1",
    slot="sensors",
    params=Params,
    source="pure measurement delay e^{-sT}; thesis §2.3.1 (structure only)",
    signature="phase error growing linearly with frequency, magnitude unchanged",
    loop=loop,
    needs=("drive.position_feedback_delay", "drive.speed_feedback_delay"),
)
