"""The model's FRF for a measured FRF: same quantities, same axis, same slide positions.

A measured FRF names an input and an output quantity (:data:`slides.model.measurements.QUANTITIES`),
the excited axis and the positions of both slides. This module evaluates the model of
that axis at those positions, with a set of effects, without the closed loop unless the
FRF's input is a setpoint, and turns the plant's motor-torque transfers into the
requested quantity pair.

The axis model is the pipeline's (:func:`slides.pipeline.axis_model`: the same chain as
:func:`slides.pipeline.evaluate`, at the FRF's slide positions, which move the nut;
see :mod:`slides.pipeline` for the convention).

Conventions
-----------
* **Quantities.** Per motor torque the plant gives the motor angle, the slide position
  and (with a tool-side model) the tool position in the axis direction; velocity and
  acceleration are ``s`` and ``s^2`` times position, the motor speed ``s`` times the angle.
  ``motor_current`` in: times the torque constant. ``current_setpoint`` in: the closed
  current loop (and any dead time) of the loop blocks first. ``motor_angle`` in: the
  output per motor angle (e.g. eq. 1.37). ``speed_setpoint`` / ``position_setpoint``
  in: the closed speed / position loop at the design's gains (auto-tuned as in the
  pipeline when ``controller: auto``). A tool quantity in a direction other than the
  axis, or a cutting-force input, has no model here (see :func:`supports`).
* **Measurement delays.** A measured FRF is a drive trace or an analyser reading of the
  drive's sensors: what the motor encoder reports (``motor_angle``, ``motor_speed``) and
  what the linear encoder reports (``slide_position``, ``slide_velocity``,
  ``position_error``) carry the *extra* feedback delays that the effects add to the
  loop blocks (``sensors.delay.v1``); the design's own ``position_feedback_delay`` is the
  NC's actual-value processing, inside the loop, and is not in a trace.
  Accelerometers (``*_acceleration``, ``tool_*``) carry none.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from pydantic import BaseModel

from slides.model.design import Machine
from slides.pipeline import NUT_DIRECTION, AxisModel, axis_model
from slides.stages.closed_loop import position_loops

#: Which drive sensor reports a quantity (for measurement delays): "speed" is the motor
#: encoder, "position" the linear encoder; absent: no drive sensor (accelerometer, current).
SENSOR = {
    "motor_angle": "speed",
    "motor_speed": "speed",
    "slide_position": "position",
    "slide_velocity": "position",
    "position_error": "position",
}

_KINEMATIC = {"position": 0, "velocity": 1, "acceleration": 2}


class Unsupported(ValueError):
    """The model has no transfer for this quantity pair (the message says why)."""


def per_torque(model: AxisModel, s) -> dict[str, np.ndarray]:
    """Motor angle [rad/(N m)], slide and tool position along the feed [m/(N m)] per motor
    torque at ``s`` (the tool moves with the slide without a tool model)."""
    r = model.plant.response(s)
    return {"motor": r["motor_angle"], "slide": r["slide_position"], "tool": r["tool_position"]}


def closed_loops(model: AxisModel, s) -> tuple[np.ndarray, np.ndarray]:
    """(speed setpoint -> motor speed, position setpoint -> slide position) at ``s``."""
    g = model.gains()
    pre = model.blocks.precompute(s)
    _, tv, _, tp = position_loops(model.blocks, pre, s, g.kvp, g.tn, g.kxp)
    return tv, tp


def _kind(quantity: str, axis_name: str) -> tuple[str, int]:
    """(signal, derivative order) of an output quantity, or raise :class:`Unsupported`."""
    if quantity == "motor_angle":
        return "motor", 0
    if quantity == "motor_speed":
        return "motor", 1
    if quantity.startswith("slide_"):
        return "slide", _KINEMATIC[quantity.removeprefix("slide_")]
    if quantity.startswith("tool_"):
        kin, _, direction = quantity.removeprefix("tool_").rpartition("_")
        if direction != axis_name:
            raise Unsupported(
                f"{quantity}: the base model moves the tool only along {axis_name} (the "
                "hydrostatics / cross_coupling effects add other directions, but a zero "
                "prediction has no log error to compare)"
            )
        return "tool", _KINEMATIC[kin]
    if quantity in ("motor_current", "motor_torque"):
        return "current", 0
    if quantity == "position_error":
        return "error", 0
    raise Unsupported(f"{quantity} is not an output the model has")


_INPUTS = (
    "motor_torque",
    "motor_current",
    "current_setpoint",
    "motor_angle",
    "speed_setpoint",
    "position_setpoint",
)


def supports(input: str, output: str, axis_name: str) -> str | None:
    """Why the model cannot produce ``input -> output`` on ``axis_name`` (None if it can)."""
    if input not in _INPUTS:
        return f"{input} as input has no model here (cutting forces need the disturbance stage)"
    try:
        kind, _ = _kind(output, axis_name)
    except Unsupported as exc:
        return str(exc)
    if kind == "current" and input not in ("current_setpoint",):
        return f"{input} -> {output}: only current_setpoint -> {output} is modelled"
    if kind == "error" and input != "position_setpoint":
        return "position_error needs position_setpoint as input"
    if input == "motor_angle" and kind == "motor":
        return "motor_angle -> a motor quantity is trivial"
    return None


def response(model: AxisModel, input: str, output: str, frequency) -> np.ndarray:
    """The model's FRF ``output / input`` at ``frequency`` [Hz], SI units.

    Parameters
    ----------
    model : AxisModel
        The evaluated axis.
    input, output : str
        Quantity names (:data:`slides.model.measurements.QUANTITIES`).
    frequency : array_like
        [Hz].

    Returns
    -------
    ndarray of complex
        In the SI unit of ``output / input`` (e.g. (rad/s)/(N m), m/rad, (m/s^2)/(N m)).

    Raises
    ------
    Unsupported
        When the model has no such transfer (:func:`supports`).
    """
    return responses(model, [(input, output)], frequency)[0]


def responses(model: AxisModel, pairs, frequency) -> list[np.ndarray]:
    """:func:`response` for each ``(input, output)`` of ``pairs`` on one ``frequency``
    grid [Hz], from one plant solve and one closed-loop evaluation (the FRFs measured at
    one setting share them)."""
    for input, output in pairs:
        why = supports(input, output, model.name)
        if why:
            raise Unsupported(why)
    f = np.asarray(frequency, float)
    s = 2j * np.pi * f
    shared: dict[str, Any] = {}

    def plant():
        if "t" not in shared:
            shared["t"] = per_torque(model, s)
        return shared["t"]

    def loops():
        if "cl" not in shared:
            shared["cl"] = closed_loops(model, s)
        return shared["cl"]

    def current():
        if "i" not in shared:
            shared["i"] = model.blocks.current_loop(s)
        return shared["i"]

    out = []
    for input, output in pairs:
        kind, order = _kind(output, model.name)
        delay_out = model.sensor_delay(SENSOR.get(output))
        meas = np.exp(-s * delay_out) if delay_out else 1.0
        if kind == "current":  # current setpoint -> motor current (or torque)
            h = current()
            if output == "motor_torque":
                h = h * model.axis.motor.torque_constant
            out.append(np.asarray(h * meas))
            continue
        if kind == "error":
            _, tp = loops()
            fb = np.exp(-s * model.base_blocks.position_feedback_delay)
            out.append(np.asarray(1.0 - tp * fb * meas))
            continue
        t = plant()
        h = t[kind] * s**order
        if input == "motor_current":
            h = h * model.axis.motor.torque_constant
        elif input == "current_setpoint":
            h = h * model.axis.motor.torque_constant * current()
        elif input == "motor_angle":
            d_in = model.sensor_delay("speed")
            h = h / t["motor"] * (np.exp(s * d_in) if d_in else 1.0)
        elif input == "speed_setpoint":
            h = h / (s * t["motor"]) * loops()[0]
        elif input == "position_setpoint":
            h = h / t["slide"] * loops()[1]
        out.append(np.asarray(h * meas))
    return out


def model_frf(
    frf,
    machine: Machine,
    *,
    effects: Iterable | None = None,
    frequency: Sequence[float] | None = None,
    nut_direction: int = NUT_DIRECTION,
) -> np.ndarray:
    """The model's counterpart of a measured FRF.

    Parameters
    ----------
    frf : slides.model.measurements.Frf
        The measured FRF (its quantities, axis and slide positions are used).
    machine : Machine
        The design.
    effects : iterable of (Effect, params), optional
        Effects to switch on (default: the design's own).
    frequency : array_like, optional
        [Hz]; default the FRF's own frequencies.
    nut_direction : {-1, +1}
        See the module docstring.

    Returns
    -------
    ndarray of complex
        In the FRF's SI unit.

    Examples
    --------
    >>> from pathlib import Path
    >>> from types import SimpleNamespace
    >>> from slides.io.readers.designs import load_machine
    >>> cfg = Path(__file__).resolve().parents[3] / "configs" / "hembrug100.yaml"
    >>> m = load_machine(cfg)
    >>> frf = SimpleNamespace(input="motor_angle", output="slide_position", axis="z",
    ...                       x_position=0.02, z_position=0.16, frequency=np.array([1.0]))
    >>> h = model_frf(frf, m)
    >>> round(float(abs(h[0])) * 2 * np.pi / 0.006, 3)  # eq. 1.37 at 1 Hz, normalised: 0 dB
    1.0
    """
    model = axis_model(
        machine,
        frf.axis,
        effects=effects,
        position=(frf.x_position, frf.z_position),
        nut_direction=nut_direction,
    )
    f = frf.frequency if frequency is None else frequency
    return response(model, frf.input, frf.output, f)


def describe(params: BaseModel) -> dict[str, Any]:
    """Parameters as plain JSON-able values (for reports)."""
    return params.model_dump(mode="json")
