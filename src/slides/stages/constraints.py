"""Constraints stage: buckling (eq. 4.1), critical speed (eq. 4.2), mass ratio (§1.7.4).

Each check reports demand, capacity, ``utilisation = demand / capacity`` and
``margin = 1 - utilisation`` (negative = violated), with its reason.

The thesis writes its safety factors (0.5-0.7 buckling, 0.7-0.8 critical speed) on the
*load* side of eq. 4.1/4.2, which lets a load exceed the capacity: non-conservative.
slides applies them to the capacity (allowable = SF x capacity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from slides.model.design import Axis
from slides.physics import screw as sc
from slides.plant.mechanics import AxisMechanics

G = 9.80665
#: utilisation above 1 by less than this is float noise, not a violation
TOLERANCE = 1e-9


@dataclass(frozen=True)
class Check:
    name: str
    demand: float
    capacity: float
    unit: str
    reason: str

    @property
    def utilisation(self) -> float:
        return self.demand / self.capacity

    @property
    def margin(self) -> float:
        return 1.0 - self.utilisation

    @property
    def ok(self) -> bool:
        return self.utilisation <= 1.0 + TOLERANCE


@dataclass(frozen=True)
class ConstraintsResult:
    checks: tuple[Check, ...]

    @property
    def feasible(self) -> bool:
        return all(c.ok for c in self.checks)

    @property
    def violated(self) -> tuple[Check, ...]:
        return tuple(c for c in self.checks if not c.ok)

    def get(self, name: str) -> Check:
        return next(c for c in self.checks if c.name == name)


def axial_force(axis: Axis, mech: AxisMechanics) -> float:
    """Axial screw force from gravity, acceleration and cutting [N] (eq. 4.1's F_axial)."""
    b = axis.constraints.buckling
    return mech.m2 * (G * abs(math.sin(b.incline)) + b.acceleration) + b.cutting_force


def constraints(axis: Axis, mech: AxisMechanics, mass_ratio: float) -> ConstraintsResult:
    s, mat, cons = axis.screw, axis.screw.material, axis.constraints
    kb = cons.buckling.length_factor or sc.BUCKLING_LENGTH_FACTOR[s.supports]
    p_cr = float(sc.buckling_load(mat.youngs_modulus, s.diameter, s.length, kb))
    f_ax = axial_force(axis, mech)
    lam = cons.critical_speed.bearing_factor or sc.CRITICAL_SPEED_FACTOR[s.supports]
    w_cr = float(sc.critical_speed(mat.youngs_modulus, s.diameter, s.length, mat.density, lam))
    checks = (
        Check(
            "buckling",
            f_ax,
            cons.buckling.safety_factor * p_cr,
            "N",
            f"axial force {f_ax:.0f} N vs {cons.buckling.safety_factor:g} x Euler load "
            f"{p_cr:.0f} N (K = {kb:g}, eq. 4.1)",
        ),
        Check(
            "critical_speed",
            cons.critical_speed.max_screw_speed,
            cons.critical_speed.safety_factor * w_cr,
            "rad/s",
            f"screw speed {cons.critical_speed.max_screw_speed * 60 / (2 * math.pi):.0f} rpm vs "
            f"{cons.critical_speed.safety_factor:g} x critical {w_cr * 60 / (2 * math.pi):.0f} rpm "
            f"(lambda = {lam:g}, eq. 4.2)",
        ),
        Check(
            "mass_ratio",
            cons.min_mass_ratio,
            mass_ratio,
            "-",
            f"mass ratio m2/m1 = {mass_ratio:.3f} vs minimum {cons.min_mass_ratio:g} (eq. 1.38)",
        ),
    )
    return ConstraintsResult(checks)
