"""Eigen stage: the axial eigenfrequencies and mass ratio of one axis."""

from __future__ import annotations

from dataclasses import dataclass

from slides.model.design import Axis
from slides.physics import drive, screw
from slides.plant.mechanics import AxisMechanics


@dataclass(frozen=True)
class EigenResult:
    """Eigenfrequencies [Hz] and mass ratio of one axis.

    ``torsional_eq_2_2_hz`` reproduces thesis eq. 2.2 as printed (modes 1 and 2); the
    equation is dimensionally inconsistent (see
    :func:`slides.physics.screw.torsional_frequency_eq_2_2`) and is reported only for
    comparison with the thesis.
    """

    m1: float
    m2: float
    mass_ratio: float
    locked_rotor_frequency: float
    structural_resonance_frequency: float
    torsional_eq_2_2_hz: tuple[float, float]


def eigen(axis: Axis, mech: AxisMechanics) -> EigenResult:
    mat = axis.screw.material
    tors = tuple(
        float(
            screw.torsional_frequency_eq_2_2(mat.shear_modulus, mat.density, axis.screw.length, i)
        )
        for i in (1, 2)
    )
    return EigenResult(
        m1=mech.m1,
        m2=mech.m2,
        mass_ratio=float(drive.mass_ratio(mech.m2, mech.m1)),
        locked_rotor_frequency=float(drive.locked_rotor_frequency(mech.k, mech.m2)),
        structural_resonance_frequency=float(
            drive.structural_resonance_frequency(mech.k, mech.m1, mech.m2)
        ),
        torsional_eq_2_2_hz=tors,  # type: ignore[arg-type]
    )
