"""The model's FRF for a measured FRF: same quantities, same axis, same slide positions.

A measured FRF names an input and an output quantity (:data:`slides.model.measurements.QUANTITIES`),
the excited axis and the positions of both slides. This module evaluates the model of
that axis at those positions, with a set of effects, without the closed loop unless the
FRF's input is a setpoint, and turns the plant's motor-torque transfers into the
requested quantity pair.

Stages used (the same chain as :func:`slides.pipeline.evaluate`, per axis):
``axis_mechanics -> effects' mechanics hooks -> plant -> effects' plant hooks ->
loop_blocks (effects' loop hooks)``; the hooks get the axis design (``axis=``) when they
accept it, as :func:`slides.effects.torsion.model_frfs` does.

Conventions
-----------
* **Slide position -> nut position.** A parameter named ``nut_position`` (the nut's
  distance from the screw's driven end, ``axial_stiffness.nut_position.v1`` and
  ``torsion.coupled_screw.v1``) is read as the nut position at slide position 0; at a
  measurement the nut sits at ``nut_position + nut_direction * p`` with ``p`` the
  excited axis's slide position. ``nut_direction = -1`` (default): the slide
  coordinate grows towards the motor end, so the nut approaches the thrust bearing;
  this is what the Hembrug z axis shows (Appendix A: 121 -> 145 Hz as z goes 160 ->
  480 mm; the opposite direction predicts a falling frequency,
  tests/effects/test_axial_stiffness.py). A ``nut_position`` left at None keeps the
  effect's own default (no position dependence).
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

import functools
import inspect
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import BaseModel

from slides.effects import registry
from slides.effects.base import Effect
from slides.errors import EffectError, ModelError
from slides.model.design import Axis, Gains, Machine
from slides.model.effects import SLOTS
from slides.pipeline import axis_plant
from slides.stages.closed_loop import LoopBlocks, loop_blocks, position_loops
from slides.stages.mechanics import AxisMechanics
from slides.stages.plant import PlantResult

#: Parameter names read as a position along the screw (moved with the slide).
POSITION_FIELDS = ("nut_position",)

#: Default nut direction: the slide coordinate grows towards the motor end (see module doc).
NUT_DIRECTION = -1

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

EffectSet = tuple[tuple[Effect, BaseModel], ...]


class Unsupported(ValueError):
    """The model has no transfer for this quantity pair (the message says why)."""


# --------------------------------------------------------------------------- effects


def effect_set(machine: Machine) -> EffectSet:
    """The effects a design switches on, validated, in slot order.

    Parameters
    ----------
    machine : Machine
        A validated design.

    Returns
    -------
    tuple of (Effect, params)
        Only slots whose choice is not ``none``.
    """
    out = []
    for slot in SLOTS:
        choice = getattr(machine.effects, slot)
        if choice.name == "none":
            continue
        eff = registry.get(slot, choice.name)
        out.append((eff, eff.validate_params(choice.params)))
    return tuple(out)


def as_effect_set(effects: Iterable) -> EffectSet:
    """Normalise ``[(Effect or "slot/name", params model or dict), ...]`` to an :data:`EffectSet`."""
    out = []
    for eff, params in effects:
        if isinstance(eff, str):
            slot, _, name = eff.partition("/")
            eff = registry.get(slot, name)
        if not isinstance(params, BaseModel):
            params = eff.validate_params(params or {})
        out.append((eff, params))
    return tuple(sorted(out, key=lambda ep: SLOTS.index(ep[0].slot)))


@functools.lru_cache(maxsize=256)
def _keywords(hook) -> frozenset:
    try:
        return frozenset(inspect.signature(hook).parameters)
    except (TypeError, ValueError):
        return frozenset()


def _call(hook, *args, axis, machine=None):
    """Call an effect hook with ``axis=`` and ``machine=`` when it declares them."""
    names = _keywords(hook)
    kw = {}
    if "axis" in names:
        kw["axis"] = axis
    if "machine" in names and machine is not None:
        kw["machine"] = machine
    return hook(*args, **kw)


def applies(params: BaseModel, axis_name: str) -> bool:
    """Whether an effect with ``params`` acts on ``axis_name`` (per-axis params convention)."""
    fn = getattr(params, "applies", None)
    return True if fn is None else bool(fn(axis_name))


def for_axis(params: BaseModel, axis_name: str) -> BaseModel:
    """The parameters of one axis (overrides merged) if the model has per-axis overrides."""
    fn = getattr(params, "for_axis", None)
    return params if fn is None else fn(axis_name)


def at_position(
    params: BaseModel, axis_name: str, slide_position: float, nut_direction: int = NUT_DIRECTION
) -> BaseModel:
    """``params`` of one axis with every position field moved with the slide.

    Parameters
    ----------
    params : pydantic model
        An effect's parameters (with per-axis overrides).
    axis_name : {"z", "x"}
        The excited axis.
    slide_position : float
        Position of that axis's slide [m].
    nut_direction : {-1, +1}
        See the module docstring.

    Returns
    -------
    pydantic model
        The merged parameters of ``axis_name`` with ``nut_position`` replaced by
        ``nut_position + nut_direction * slide_position`` (unchanged when None).
    """
    p = for_axis(params, axis_name)
    moved = {}
    for name in POSITION_FIELDS:
        value = getattr(p, name, None)
        if value is not None:
            moved[name] = float(value) + nut_direction * float(slide_position)
    if not moved:
        return p
    data = p.model_dump()
    data.update(moved)
    for scope in ("z", "x"):  # already merged; the overrides must not re-apply
        if scope in data:
            data[scope] = {}
    try:
        return type(p).model_validate(data)
    except Exception as exc:  # pydantic: the moved nut left the bounds
        raise EffectError(
            f"{axis_name} slide at {slide_position * 1e3:g} mm puts the nut at "
            f"{next(iter(moved.values())):.4g} m, outside the parameter's bounds",
            field="nut_position",
        ) from exc


# --------------------------------------------------------------------------- one axis


@dataclass(frozen=True)
class AxisModel:
    """One axis of the model at one pair of slide positions, with effects on.

    Attributes
    ----------
    name : str
        ``"z"`` or ``"x"``.
    axis : Axis
        The axis design.
    position : tuple of float
        ``(x_position, z_position)`` [m].
    mechanics : AxisMechanics
        After the effects' mechanics hooks.
    plant : PlantResult
        After the effects' plant hooks.
    blocks : LoopBlocks
        Loop blocks after the effects' loop hooks.
    base_blocks : LoopBlocks
        Loop blocks of the design alone (the reference for measurement delays).
    machine : Machine or None
        The design (for closed-loop transfers).
    effects : EffectSet
        The effects that act on this axis, at this position.
    """

    name: str
    axis: Axis
    position: tuple[float, float]
    mechanics: AxisMechanics
    plant: PlantResult
    blocks: LoopBlocks
    base_blocks: LoopBlocks
    machine: Machine | None = None
    effects: EffectSet = ()
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def slide_position(self) -> float:
        """The excited axis's slide position [m]."""
        return self.position[0] if self.name == "x" else self.position[1]

    def sensor_delay(self, sensor: str | None) -> float:
        """Extra delay of a drive sensor from the effects [s] (0 for no drive sensor)."""
        if sensor == "speed":
            return self.blocks.speed_feedback_delay - self.base_blocks.speed_feedback_delay
        if sensor == "position":
            return self.blocks.position_feedback_delay - self.base_blocks.position_feedback_delay
        return 0.0

    # ---- per motor torque ---------------------------------------------------------------
    def per_torque(self, s) -> dict[str, np.ndarray]:
        """Motor angle [rad/(N m)], slide and tool position [m/(N m)] per motor torque at ``s``."""
        s = np.asarray(s, complex)
        key = (s.shape, s.tobytes())
        hit = self._cache.get("torque")
        if hit is not None and hit[0] == key:
            return hit[1]
        pl = self.plant
        angle = pl.angle(s)
        slide = angle * pl.slide(s)
        tool = pl.tool(s) if has_tool_model(pl) else slide
        out = {"motor": angle, "slide": slide, "tool": tool}
        self._cache["torque"] = (key, out)
        return out

    def current_loop(self, s) -> np.ndarray:
        """Current setpoint -> actual current (closed current loop and dead time) [-]."""
        from slides.physics import control_blocks as cb

        b = self.blocks
        if b.current_model == "pt2":
            lag = cb.pt2(s, b.current_bandwidth, b.current_damping)
        else:
            lag = cb.first_order_lag(s, b.current_bandwidth)
        delay = getattr(b.plant, "delay", 0.0)  # current_loop.lag.v1's dead time
        return lag * cb.delay(s, delay)

    def gains(self) -> Gains:
        """The design's gains, or the pipeline's auto-tuned gains at this position."""
        if "gains" in self._cache:
            return self._cache["gains"]
        if isinstance(self.axis.controller, Gains):
            g = self.axis.controller
        else:
            g = _tuned_gains(self)
        self._cache["gains"] = g
        return g

    def closed_loops(self, s) -> tuple[np.ndarray, np.ndarray]:
        """(speed setpoint -> motor speed, position setpoint -> slide position) at ``s``."""
        g = self.gains()
        pre = self.blocks.precompute(s)
        _, tv, _, tp = position_loops(self.blocks, pre, s, g.kvp, g.tn, g.kxp)
        return tv, tp


def has_tool_model(plant) -> bool:
    """Whether ``plant`` models a tool apart from the slide.

    A structural plant (:class:`~slides.effects.torsion.DrivePlant`) without a tool spec
    has no tool mode: the tool moves with the slide, and the slide's transfer is used
    (earlier versions of its ``tool()`` returned a placeholder 1 rad/s mode there).
    """
    spec = getattr(plant, "spec", None)
    if spec is not None and hasattr(spec, "tool"):
        return spec.tool is not None
    return hasattr(plant, "tool")


def _tuned_gains(model: AxisModel) -> Gains:
    from slides.stages import tuning as tn

    machine = model.machine
    if machine is None:
        raise ModelError("a closed-loop FRF needs the design's gains or its tuning limits")
    blocks = {model.name: model.blocks}
    others = [n for n in ("z", "x") if n != model.name and machine.axis(n).controller == "auto"]
    for n in others:  # the shared kxp needs the other axis too (pipeline, tune_machine)
        blocks[n] = evaluate_axis(machine, n, effects=model.effects, position=model.position).blocks
    mt = tn.tune_machine(blocks, machine.tuning)
    t = mt.axes[model.name]
    if t.gains is None:
        raise ModelError(f"axis {model.name}: no stable tuning ({t.reason})")
    return t.gains


def evaluate_axis(
    machine: Machine,
    axis_name: str,
    *,
    effects: Iterable | None = None,
    position: tuple[float, float] = (0.0, 0.0),
    nut_direction: int = NUT_DIRECTION,
) -> AxisModel:
    """Mechanics, plant and loop blocks of one axis at one pair of slide positions.

    Parameters
    ----------
    machine : Machine
        The design.
    axis_name : {"z", "x"}
        Which axis.
    effects : iterable of (Effect, params), optional
        The effects to switch on (default: the design's own, :func:`effect_set`).
    position : (float, float)
        ``(x_position, z_position)`` of the slides [m].
    nut_direction : {-1, +1}
        How the nut moves with the slide (module docstring).

    Returns
    -------
    AxisModel
    """
    axis = machine.axis(axis_name)
    chosen = effect_set(machine) if effects is None else as_effect_set(effects)
    p = position[0] if axis_name == "x" else position[1]
    here = tuple(
        (e, at_position(prm, axis_name, p, nut_direction))
        for e, prm in chosen
        if applies(prm, axis_name)
    )
    mech, pl = axis_plant(axis_name, axis, here, machine=machine)
    hooks = [(eff.loop, prm) for eff, prm in here if eff.loop]
    blocks = loop_blocks(
        axis, pl, effects_loop=[lambda b, h=h, q=q: h(axis_name, b, q) for h, q in hooks]
    )
    base = loop_blocks(axis, pl) if hooks else blocks
    return AxisModel(axis_name, axis, tuple(position), mech, pl, blocks, base, machine, chosen)


# --------------------------------------------------------------------------- quantities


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
    why = supports(input, output, model.name)
    if why:
        raise Unsupported(why)
    f = np.asarray(frequency, float)
    s = 2j * np.pi * f
    kind, order = _kind(output, model.name)
    delay_out = model.sensor_delay(SENSOR.get(output))
    meas = np.exp(-s * delay_out) if delay_out else 1.0
    if kind == "current":  # current setpoint -> motor current (or torque)
        h = model.current_loop(s)
        if output == "motor_torque":
            h = h * model.axis.motor.torque_constant
        return np.asarray(h * meas)
    t = model.per_torque(s)
    if kind == "error":
        _, tp = model.closed_loops(s)
        fb = np.exp(-s * model.base_blocks.position_feedback_delay)
        return np.asarray(1.0 - tp * fb * meas)
    out = t[kind] * s**order
    if input == "motor_torque":
        h = out
    elif input == "motor_current":
        h = out * model.axis.motor.torque_constant
    elif input == "current_setpoint":
        h = out * model.axis.motor.torque_constant * model.current_loop(s)
    elif input == "motor_angle":
        d_in = model.sensor_delay("speed")
        h = out / t["motor"] * (np.exp(s * d_in) if d_in else 1.0)
    elif input == "speed_setpoint":
        tv, _ = model.closed_loops(s)
        h = out / (s * t["motor"]) * tv
    else:  # position_setpoint
        _, tp = model.closed_loops(s)
        h = out / t["slide"] * tp
    return np.asarray(h * meas)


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
    >>> from slides.io.yaml_io import load_machine
    >>> cfg = Path(__file__).resolve().parents[3] / "configs" / "hembrug100.yaml"
    >>> m = load_machine(cfg)
    >>> frf = SimpleNamespace(input="motor_angle", output="slide_position", axis="z",
    ...                       x_position=0.02, z_position=0.16, frequency=np.array([1.0]))
    >>> h = model_frf(frf, m)
    >>> round(float(abs(h[0])) * 2 * np.pi / 0.006, 3)  # eq. 1.37 at 1 Hz, normalised: 0 dB
    1.0
    """
    model = evaluate_axis(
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
