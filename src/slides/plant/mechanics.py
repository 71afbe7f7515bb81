"""Mechanics of one axis: the lumped two-mass parameters from its design (SI)."""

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
    ``nut_position`` [m] (from the screw's driven end) and ``screw_span`` [m] are set
    by an effect that made ``k_screw`` depend on where the nut is; None otherwise.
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
    nut_position: float | None = None
    screw_span: float | None = None

    @property
    def inertia(self) -> float:
        """Rotor + coupling + screw inertia [kg m^2]."""
        return self.inertia_rotor + self.inertia_coupling + self.inertia_screw

    @property
    def m2(self) -> float:
        return self.m2a + self.m2b

    @property
    def g(self) -> float:
        """Rotation per translation, 2 pi / lead [rad/m]."""
        return float(drive.rotation_per_translation(self.lead))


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
