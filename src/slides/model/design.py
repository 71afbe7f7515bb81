"""Pydantic models of what a user writes: one YAML file = one machine, axes ``x`` and ``z``.

All quantities are SI floats after validation (see :mod:`slides.model.units`). Models
are frozen and forbid unknown fields, so a typo is an error, not a silent default.
Defaults are the Hembrug 100 values of the thesis where it prints them (Table 2.3)
and are marked as chosen where it does not.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from slides.model.effects import EffectsSpec
from slides.model.units import quantity

# Physical ranges (issue 10): every number is finite and inside a generous range of
# real machines, so an absurd value (``diameter: 1e300 m``) is one validation line, not
# an overflow deep in the model. The ranges are far wider than any cross-slide; they
# only keep the arithmetic meaningful. Each field's description (and ``slides schema``)
# states its range.
LENGTH = {"ge": 1e-6, "le": 100.0}  # 1 um .. 100 m
MASS = {"ge": 1e-6, "le": 1e6}  # 1 mg .. 1000 t
STIFFNESS = {"ge": 1.0, "le": 1e13}  # N/m
INERTIA = {"ge": 1e-9, "le": 1e3}  # kg m^2
CLOCK = {"ge": 1.0, "le": 1e6}  # Hz
FILTER = {"ge": 1e-3, "le": 1e6}  # Hz
DELAY = {"ge": 0.0, "le": 1.0}  # s
#: the speed clock is 1 to MAX_CLOCK_RATIO times the position clock (an integer)
MAX_CLOCK_RATIO = 1000
#: relative tolerance on an integer clock ratio (the closed loop's hold needs 1e-9)
CLOCK_RATIO_TOLERANCE = 1e-10

Length = quantity("m", **LENGTH)
Mass = quantity("kg", **MASS)
Stiffness = quantity("N/m", **STIFFNESS)
Inertia = quantity("kg*m^2", **INERTIA)
#: a cycle frequency [Hz]: ``rpm`` and ``rad/s`` convert with 1 Hz = 1 rev/s = 2 pi rad/s
Frequency = quantity("Hz", rotation=True)
Time = quantity("s")
Pressure = quantity("Pa")
Density = quantity("kg/m^3")
Force = quantity("N")
Acceleration = quantity("m/s^2")
#: a rotation rate [rad/s]: ``rpm``, ``rev/s`` and ``Hz`` convert (1 Hz = 1 rev/s); bare: rad/s
AngularSpeed = quantity("rad/s", rotation=True)
#: an angle [rad]: ``deg``, ``rev`` convert; a bare number is rad
Angle = quantity("rad", rotation=False)
#: a plain rate [1/s] (the position gain): no angle, ``Hz`` and ``(m/min)/mm`` convert
PerSecond = quantity("1/s", rotation=False)
TorquePerSpeed = quantity("N*m*s/rad", rotation=False)
TorqueConstant = quantity("N*m/A")

Positive = Field(gt=0)


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Material(_Frozen):
    """Screw material; defaults are steel as in thesis §2.1.3 (G 80 GPa, ρ 7850 kg/m³)."""

    youngs_modulus: quantity("Pa", "Young's modulus E", ge=1e6, le=1e13) = 210e9
    shear_modulus: quantity("Pa", "shear modulus G", ge=1e5, le=1e13) = 80e9
    density: quantity("kg/m^3", "density rho", ge=1.0, le=1e5) = 7850.0


Supports = Literal["fixed-free", "fixed-supported", "fixed-fixed", "supported-supported"]


class Screw(_Frozen):
    """Ball screw geometry. ``effective_length`` is the span used for EA/L (Table 2.3)."""

    diameter: quantity("m", "screw diameter", **LENGTH)
    lead: quantity("m", "lead: slide travel per screw revolution", **LENGTH)
    length: quantity("m", "total screw length", **LENGTH)
    effective_length: quantity("m", "span used for EA/L", **LENGTH)
    supports: Supports = "fixed-supported"
    material: Material = Material()

    @model_validator(mode="after")
    def _geometry(self) -> Screw:
        # A ball screw's helix angle stays below about 30 deg (lead <= pi d tan 30 = 1.81 d);
        # beyond that no ball track fits the diameter.
        helix = math.degrees(math.atan(self.lead / (math.pi * self.diameter)))
        if helix > 30.0:
            raise ValueError(
                f"lead {self.lead * 1e3:g} mm cannot fit a {self.diameter * 1e3:g} mm screw "
                f"(helix angle {helix:.0f} deg > 30 deg; expected lead <= "
                f"{math.pi * self.diameter * math.tan(math.radians(30)) * 1e3:.0f} mm)"
            )
        if self.effective_length > self.length:
            raise ValueError(
                f"effective_length {self.effective_length:g} m exceeds the screw length "
                f"{self.length:g} m"
            )
        return self


class NutStiffness(_Frozen):
    """Nut stiffness at a reference diameter; scales linearly with diameter (ch. 4 assumption 3)."""

    stiffness: quantity("N/m", "nut stiffness at the reference diameter", **STIFFNESS)
    reference_diameter: quantity("m", "screw diameter the stiffness was given for", **LENGTH)
    scale_with_diameter: bool = True


class StiffnessChain(_Frozen):
    """The four axial stiffnesses in series (thesis §2.2): side plate, bearings, screw, nut.

    The screw's EA/L is computed from the screw; the others are given. Damping sits in
    the screw-nut contact and is proportional to the nut stiffness (ch. 4 assumption 4):
    ``c = damping_per_nut_stiffness * k_nut``.
    """

    side_plate: quantity("N/m", "side plate stiffness", **STIFFNESS)
    bearings: quantity("N/m", "axial bearing stiffness", **STIFFNESS)
    nut: NutStiffness
    damping_per_nut_stiffness: quantity("s", "c / k_nut", gt=0.0, le=1.0)


class Masses(_Frozen):
    """Translating masses: nut ``m2a`` and slide with attachments ``m2b`` (eq. 2.7)."""

    nut: quantity("kg", "nut mass m2a", **MASS)
    slide: quantity("kg", "slide and attachments m2b", **MASS)


class Motor(_Frozen):
    rotor_inertia: quantity("kg*m^2", "motor rotor inertia", **INERTIA)
    coupling_inertia: quantity("kg*m^2", "coupling inertia", ge=0.0, le=1e3) = 0.0
    torque_constant: quantity("N*m/A", "motor torque constant", ge=1e-6, le=1e4) = 1.0


class CurrentLoop(_Frozen):
    """Closed current loop as a lag (eq. 2.4, first order) or a PT2, from a bandwidth."""

    model: Literal["first_order", "pt2"] = "first_order"
    bandwidth: quantity("Hz", "closed current-loop bandwidth", rotation=True, **FILTER) = 1000.0
    damping: Annotated[float, Field(gt=0, le=2)] = 0.7


class LowPass(_Frozen):
    """PT2 low-pass on the current setpoint."""

    frequency: quantity("Hz", "low-pass frequency", rotation=True, **FILTER)
    damping: Annotated[float, Field(gt=0, le=2)] = 0.7


class Notch(_Frozen):
    """Band-stop on the current setpoint: centre, -3 dB bandwidth, depth at the centre."""

    frequency: quantity("Hz", "notch centre frequency", rotation=True, **FILTER)
    bandwidth: quantity("Hz", "notch -3 dB bandwidth", rotation=True, **FILTER)
    depth_db: Annotated[float, Field(le=0, ge=-80)] = -20.0


class Filters(_Frozen):
    lowpass: LowPass | None = None
    notches: Annotated[list[Notch], Field(max_length=4)] = []


def _integer_ratio(fast_name: str, fast: float, slow_name: str, slow: float) -> None:
    """Raise unless ``fast`` is 1 to MAX_CLOCK_RATIO times ``slow`` [Hz], an integer.

    A controller's held output is re-sampled by the faster one (eq. 2.4 ff.); the hold
    is only defined for whole multiples. The message names the nearest valid values.
    """
    ratio = fast / slow
    n = round(ratio)
    if n > MAX_CLOCK_RATIO:
        raise ValueError(
            f"{fast_name} {fast:g} Hz is {ratio:.4g} x {slow_name} {slow:g} Hz; expected at "
            f"most {MAX_CLOCK_RATIO} x (e.g. {slow_name} {fast / MAX_CLOCK_RATIO:g} Hz)"
        )
    if n >= 1 and abs(ratio - n) <= CLOCK_RATIO_TOLERANCE * ratio:
        return
    lo, hi = max(1, math.floor(ratio)), max(1, math.ceil(ratio))
    fasts = " or ".join(dict.fromkeys(f"{k * slow:g}" for k in (lo, hi)))
    slows = " or ".join(dict.fromkeys(f"{fast / k:.6g}" for k in (hi, lo)))
    raise ValueError(
        f"{fast_name} {fast:g} Hz is not an integer multiple of {slow_name} {slow:g} Hz "
        f"(ratio {ratio:.6g}); expected e.g. {fast_name} {fasts} Hz, or {slow_name} "
        f"{slows} Hz"
    )


class Drive(_Frozen):
    """Sinumerik-style drive clocks and the measurement delays.

    ``position_feedback_delay`` lumps the linear-encoder transfer and the NC's
    actual-value processing (not printed in the thesis; chosen globally, see README).
    """

    position_clock: quantity("Hz", "position-controller clock", rotation=True, **CLOCK) = 500.0
    speed_clock: quantity(
        "Hz",
        "speed-controller clock, an integer multiple of position_clock",
        rotation=True,
        **CLOCK,
    ) = 8000.0
    current_clock: (
        quantity(
            "Hz",
            "current-controller clock, an integer multiple of speed_clock (default: speed_clock)",
            rotation=True,
            **CLOCK,
        )
        | None
    ) = None
    dsc: bool = False
    current_loop: CurrentLoop = CurrentLoop()
    filters: Filters = Filters()
    position_feedback_delay: quantity("s", "encoder and NC actual-value delay", **DELAY) = 1.5e-3
    speed_feedback_delay: quantity("s", "speed measurement delay", **DELAY) = 0.0

    @property
    def current_clock_hz(self) -> float:
        return self.current_clock if self.current_clock is not None else self.speed_clock

    @model_validator(mode="after")
    def _clocks(self) -> Drive:
        if self.position_clock > self.speed_clock:
            raise ValueError(
                f"position_clock {self.position_clock:g} Hz is faster than speed_clock "
                f"{self.speed_clock:g} Hz; expected position_clock <= speed_clock"
            )
        _integer_ratio("speed_clock", self.speed_clock, "position_clock", self.position_clock)
        if self.current_clock is not None:
            if self.current_clock < self.speed_clock:
                raise ValueError(
                    f"current_clock {self.current_clock:g} Hz is slower than speed_clock "
                    f"{self.speed_clock:g} Hz; expected current_clock >= speed_clock"
                )
            _integer_ratio("current_clock", self.current_clock, "speed_clock", self.speed_clock)
        shannon = self.current_clock_hz / 2
        freqs = []
        if self.filters.lowpass is not None:
            freqs.append(("filters.lowpass.frequency", self.filters.lowpass.frequency))
        for i, n in enumerate(self.filters.notches):
            freqs.append((f"filters.notches.{i}.frequency", n.frequency))
        for name, f in freqs:
            if f >= shannon:
                raise ValueError(
                    f"{name} {f:g} Hz is above the Shannon limit {shannon:g} Hz of the "
                    f"current clock; expected < {shannon:g} Hz"
                )
        return self


class Gains(_Frozen):
    """P-PI gains: position kxp [1/s] (also ``"(m/min)/mm"``), speed kvp [N m s/rad], Tn [s]."""

    kxp: quantity(
        "1/s", "position gain (slide speed per position error)", rotation=False, gt=0.0, le=1e6
    )
    kvp: quantity("N*m*s/rad", "speed gain (torque per rotation rate)", gt=0.0, le=1e9)
    tn: quantity("s", "speed integral time", gt=0.0, le=1e3)


class Buckling(_Frozen):
    """Eq. 4.1, with the safety factor applied to the capacity (see README, thesis errata)."""

    safety_factor: Annotated[float, Field(gt=0, le=1)] = 0.5
    length_factor: Annotated[float, Field(gt=0, le=2.5)] | None = None
    cutting_force: quantity("N", "axial cutting force", ge=0.0, le=1e7) = 2000.0
    acceleration: quantity("m/s^2", "axial acceleration", ge=0.0, le=1e4) = 4.0
    incline: quantity(
        "rad", "axis incline from horizontal (deg or rev convert)", ge=-math.pi / 2, le=math.pi / 2
    ) = 0.0


class CriticalSpeed(_Frozen):
    """Eq. 4.2, with the safety factor applied to the capacity."""

    safety_factor: Annotated[float, Field(gt=0, le=1)] = 0.8
    bearing_factor: Annotated[float, Field(gt=0, le=100)] | None = None
    max_screw_speed: quantity(
        "rad/s", "highest screw speed in service", rotation=True, gt=0.0, le=1e5
    ) = 3000 * 2 * math.pi / 60


class Constraints(_Frozen):
    min_mass_ratio: Annotated[float, Field(ge=0, le=100)] = 0.1
    buckling: Buckling = Buckling()
    critical_speed: CriticalSpeed = CriticalSpeed()


class Axis(_Frozen):
    screw: Screw
    stiffness: StiffnessChain
    masses: Masses
    motor: Motor
    drive: Drive = Drive()
    controller: Gains | Literal["auto"] = "auto"
    constraints: Constraints = Constraints()


class Tuning(_Frozen):
    """Robustness limits of the automatic tuner: the same for every configuration.

    Defaults were chosen once, globally, to reproduce Table 4.1 (see README).
    """

    speed_phase_margin_deg: Annotated[float, Field(gt=0, lt=90)] = 60.0
    position_phase_margin_deg: Annotated[float, Field(gt=0, lt=90)] = 60.0
    gain_margin_db: Annotated[float, Field(gt=0, lt=40)] = 6.0
    max_peak_db: Annotated[float, Field(ge=0, lt=20)] = 0.5
    shared_kxp: bool = True


class Axes(_Frozen):
    x: Axis
    z: Axis

    def items(self):
        return (("z", self.z), ("x", self.x))


class Machine(_Frozen):
    """One cross-slide machine: the z axis and the x axis stacked on it."""

    name: Annotated[str, Field(min_length=1, max_length=120)]
    description: str = ""
    axes: Axes
    tuning: Tuning = Tuning()
    effects: EffectsSpec = Field(default_factory=EffectsSpec)

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if any(c in v for c in "/\\\n"):
            raise ValueError("name must not contain slashes or newlines")
        return v

    def axis(self, name: str) -> Axis:
        return getattr(self.axes, name)


def machine_from_dict(data: dict[str, Any]) -> Machine:
    return Machine.model_validate(data)
