"""What an effect needs in the data to be diagnosable at all (its applicability rules)."""

from __future__ import annotations

from collections.abc import Callable

from slides.compare import model_frf as mf
from slides.compare.dataset import Dataset

_SETPOINTS = {"current_setpoint", "speed_setpoint", "position_setpoint"}


def _needs_tool(data: Dataset) -> str | None:
    if data.has_tool():
        return None
    return (
        "no tool FRF or tool peak in the data: a tool-side mode shows mainly at the tool "
        "(its signature), so the data cannot tell it"
    )


def _needs_setpoint(data: Dataset) -> str | None:
    if data.inputs() & _SETPOINTS:
        return None
    return (
        "no FRF from a current, speed or position setpoint: the current loop is outside "
        "the motor-torque plant these data measure"
    )


def _needs_drive_sensor(data: Dataset) -> str | None:
    seen = {o for o in data.outputs() if o in mf.SENSOR} | ({"motor_angle"} & data.inputs())
    if seen or data.inputs() & _SETPOINTS:
        return None
    return (
        "no signal of the drive's encoders in the data: measurement delays do not move "
        "peak frequencies or accelerometer signals"
    )


#: What an effect needs in the data to be diagnosable, per slot (None: anything).
DATA_NEEDS: dict[str, Callable[[Dataset], str | None]] = {
    "tool_structure": _needs_tool,
    "current_loop": _needs_setpoint,
    "sensors": _needs_drive_sensor,
}
