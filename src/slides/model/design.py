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

Length = quantity("m")
Mass = quantity("kg")
Stiffness = quantity("N/m")
Inertia = quantity("kg*m^2")
Frequency = quantity("Hz")
Time = quantity("s")
Pressure = quantity("Pa")
Density = quantity("kg/m^3")
Force = quantity("N")
Acceleration = quantity("m/s^2")
AngularSpeed = quantity("rad/s")
Angle = quantity("rad")
PerSecond = quantity("1/s")
TorquePerSpeed = quantity("N*m*s/rad")
TorqueConstant = quantity("N*m/A")

Positive = Field(gt=0)


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Material(_Frozen):
    """Screw material; defaults are steel as in thesis §2.1.3 (G 80 GPa, ρ 7850 kg/m³)."""

    youngs_modulus: Annotated[Pressure, Positive] = 210e9
    shear_modulus: Annotated[Pressure, Positive] = 80e9
    density: Annotated[Density, Positive] = 7850.0


Supports = Literal["fixed-free", "fixed-supported", "fixed-fixed", "supported-supported"]


class Screw(_Frozen):
    """Ball screw geometry. ``effective_length`` is the span used for EA/L (Table 2.3)."""

    diameter: Annotated[Length, Positive]
    lead: Annotated[Length, Positive]
    length: Annotated[Length, Positive]
    effective_length: Annotated[Length, Positive]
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

    stiffness: Annotated[Stiffness, Positive]
    reference_diameter: Annotated[Length, Positive]
    scale_with_diameter: bool = True


class StiffnessChain(_Frozen):
    """The four axial stiffnesses in series (thesis §2.2): side plate, bearings, screw, nut.

    The screw's EA/L is computed from the screw; the others are given. Damping sits in
    the screw-nut contact and is proportional to the nut stiffness (ch. 4 assumption 4):
    ``c = damping_per_nut_stiffness * k_nut``.
    """

    side_plate: Annotated[Stiffness, Positive]
    bearings: Annotated[Stiffness, Positive]
    nut: NutStiffness
    damping_per_nut_stiffness: Annotated[Time, Positive]


class Masses(_Frozen):
    """Translating masses: nut ``m2a`` and slide with attachments ``m2b`` (eq. 2.7)."""

    nut: Annotated[Mass, Positive]
    slide: Annotated[Mass, Positive]


class Motor(_Frozen):
    rotor_inertia: Annotated[Inertia, Positive]
    coupling_inertia: Annotated[Inertia, Field(ge=0)] = 0.0
    torque_constant: Annotated[TorqueConstant, Positive] = 1.0


class CurrentLoop(_Frozen):
    """Closed current loop as a lag (eq. 2.4, first order) or a PT2, from a bandwidth."""

    model: Literal["first_order", "pt2"] = "first_order"
    bandwidth: Annotated[Frequency, Positive] = 1000.0
    damping: Annotated[float, Field(gt=0, le=2)] = 0.7


class LowPass(_Frozen):
    """PT2 low-pass on the current setpoint."""

    frequency: Annotated[Frequency, Positive]
    damping: Annotated[float, Field(gt=0, le=2)] = 0.7


class Notch(_Frozen):
    """Band-stop on the current setpoint: centre, -3 dB bandwidth, depth at the centre."""

    frequency: Annotated[Frequency, Positive]
    bandwidth: Annotated[Frequency, Positive]
    depth_db: Annotated[float, Field(le=0, ge=-80)] = -20.0


class Filters(_Frozen):
    lowpass: LowPass | None = None
    notches: Annotated[list[Notch], Field(max_length=4)] = []


class Drive(_Frozen):
    """Sinumerik-style drive clocks and the measurement delays.

    ``position_feedback_delay`` lumps the linear-encoder transfer and the NC's
    actual-value processing (not printed in the thesis; chosen globally, see README).
    """

    position_clock: Annotated[Frequency, Positive] = 500.0
    speed_clock: Annotated[Frequency, Positive] = 8000.0
    current_clock: Annotated[Frequency, Positive] | None = None
    dsc: bool = False
    current_loop: CurrentLoop = CurrentLoop()
    filters: Filters = Filters()
    position_feedback_delay: Annotated[Time, Field(ge=0)] = 1.5e-3
    speed_feedback_delay: Annotated[Time, Field(ge=0)] = 0.0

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
        if self.current_clock is not None and self.current_clock < self.speed_clock:
            raise ValueError("current_clock must be at least the speed_clock")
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

    kxp: Annotated[PerSecond, Positive]
    kvp: Annotated[TorquePerSpeed, Positive]
    tn: Annotated[Time, Positive]


class Buckling(_Frozen):
    """Eq. 4.1, with the safety factor applied to the capacity (see README, thesis errata)."""

    safety_factor: Annotated[float, Field(gt=0, le=1)] = 0.5
    length_factor: Annotated[float, Field(gt=0, le=2.5)] | None = None
    cutting_force: Annotated[Force, Field(ge=0)] = 2000.0
    acceleration: Annotated[Acceleration, Field(ge=0)] = 4.0
    incline: Annotated[Angle, Field(ge=-math.pi / 2, le=math.pi / 2)] = 0.0


class CriticalSpeed(_Frozen):
    """Eq. 4.2, with the safety factor applied to the capacity."""

    safety_factor: Annotated[float, Field(gt=0, le=1)] = 0.8
    bearing_factor: Annotated[float, Positive] | None = None
    max_screw_speed: Annotated[AngularSpeed, Positive] = 3000 * 2 * math.pi / 60


class Constraints(_Frozen):
    min_mass_ratio: Annotated[float, Field(ge=0)] = 0.1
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
