"""Mechanics stage: the lumped two-mass parameters of one axis from its design."""

from __future__ import annotations

from dataclasses import dataclass

from slides.model.design import Axis
from slides.physics import drive, screw


@dataclass(frozen=True)
class AxisMechanics:
    """Lumped parameters of one ball-screw axis (SI).

    ``m1`` is the equivalent rotary mass (eq. 1.31), ``m2 = m2a + m2b`` the
    translating mass (eq. 2.7), ``k`` the series chain of side plate, bearings,
    screw EA/L and nut, ``c`` the nut damping (ch. 4 assumptions 3, 4).
    """

    lead: float
    inertia_rotor: float
    inertia_coupling: float
    inertia_screw: float
    m1: float
    m2a: float
    m2b: float
    k_side_plate: float
    k_bearings: float
    k_screw: float
    k_nut: float
    k: float
    c: float

    @property
    def inertia(self) -> float:
        return self.inertia_rotor + self.inertia_coupling + self.inertia_screw

    @property
    def m2(self) -> float:
        return self.m2a + self.m2b

    @property
    def transmission(self) -> float:
        """Rotation to translation, l / (2 pi) [m/rad]."""
        import math

        return self.lead / (2 * math.pi)


def axis_mechanics(axis: Axis) -> AxisMechanics:
    """Lumped mechanics of ``axis`` (before effects)."""
    s = axis.screw
    mat = s.material
    j_screw = float(screw.screw_inertia(s.diameter, s.length, mat.density))
    inertia = axis.motor.rotor_inertia + axis.motor.coupling_inertia + j_screw
    k_screw = float(screw.screw_axial_stiffness(mat.youngs_modulus, s.diameter, s.effective_length))
    nut = axis.stiffness.nut
    k_nut = nut.stiffness * (
        s.diameter / nut.reference_diameter if nut.scale_with_diameter else 1.0
    )
    chain = axis.stiffness
    k = float(screw.series_stiffness(chain.side_plate, chain.bearings, k_screw, k_nut))
    return AxisMechanics(
        lead=s.lead,
        inertia_rotor=axis.motor.rotor_inertia,
        inertia_coupling=axis.motor.coupling_inertia,
        inertia_screw=j_screw,
        m1=float(drive.equivalent_rotary_mass(inertia, s.lead)),
        m2a=axis.masses.nut,
        m2b=axis.masses.slide,
        k_side_plate=chain.side_plate,
        k_bearings=chain.bearings,
        k_screw=k_screw,
        k_nut=k_nut,
        k=k,
        c=chain.damping_per_nut_stiffness * k_nut,
    )
