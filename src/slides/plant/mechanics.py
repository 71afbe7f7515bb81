"""Mechanics of one axis: the lumped two-mass parameters from its design (SI)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from slides.model.design import Axis
from slides.physics import catalogue, drive, screw

G = 9.80665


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


def axial_force(axis: Axis) -> float:
    """Axial screw force of the buckling load case [N] (eq. 4.1's F_axial).

    Gravity along an inclined axis, the slide's acceleration, the cutting force and the
    guideway friction: ``m2 (g |sin i| + a) + F_cut + F_friction``.
    """
    b = axis.constraints.buckling
    m2 = axis.masses.nut + axis.masses.slide
    return (
        m2 * (G * abs(math.sin(b.incline)) + b.acceleration)
        + b.cutting_force
        + axis.duty.friction_force
    )


def nut_stiffness(axis: Axis) -> float:
    """Axial nut stiffness [N/m]: reference-diameter scaling or the catalogue form.

    ``reference_diameter`` (ch. 4 assumption 3): ``k d0 / d_ref`` (or ``k`` unscaled);
    ``catalogue``: :func:`slides.physics.catalogue.catalogue_nut_rigidity` at the nut's
    preload, or at :func:`axial_force` without preload.
    """
    nut, s = axis.stiffness.nut, axis.screw
    if nut.model == "catalogue":
        return float(
            catalogue.catalogue_nut_rigidity(
                nut.stiffness,
                axis.nut.dynamic_load_rating,
                axial_load=axial_force(axis),
                preload=axis.nut.preload,
            )
        )
    if not nut.scale_with_diameter:
        return nut.stiffness
    return nut.stiffness * s.diameter / nut.reference_diameter


def axis_mechanics(axis: Axis) -> AxisMechanics:
    """Lumped mechanics of ``axis`` (before effects).

    The screw's EA/L uses the thread root diameter d1 (:attr:`slides.model.design.Screw.root`,
    the catalogues' shaft rigidity ``K_s = A(d1) E / L``); its rotating inertia the
    nominal d0 (:func:`slides.physics.screw.screw_inertia`).
    """
    s = axis.screw
    mat = s.material
    j_screw = float(screw.screw_inertia(s.diameter, s.length, mat.density))
    inertia = axis.motor.rotor_inertia + axis.motor.coupling_inertia + j_screw
    k_screw = float(screw.screw_axial_stiffness(mat.youngs_modulus, s.root, s.effective_length))
    k_nut = nut_stiffness(axis)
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
