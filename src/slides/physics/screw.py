"""Ball-screw equations: inertia, axial stiffness, buckling, critical speed, eq. 2.2."""

from __future__ import annotations

import numpy as np

#: Euler buckling effective-length factor K per support arrangement (L_eff = K L): the
#: catalogues' end-fixity eta1 = 1/K^2 = 0.25 / 1 / 2 / 4 (THK eq. 5, see
#: :data:`slides.physics.catalogue.BUCKLING_COEFFICIENTS`). Fixed-supported is 1/sqrt(2)
#: = 0.707 there; the exact fixed-pinned column has K = 0.699 (1.2 % more load).
BUCKLING_LENGTH_FACTOR = {
    "fixed-free": 2.0,
    "supported-supported": 1.0,
    "fixed-supported": 2.0**-0.5,
    "fixed-fixed": 0.5,
}

#: First bending eigenvalue (beta L)^2 per support arrangement (eq. 4.2's lambda_cs).
CRITICAL_SPEED_FACTOR = {
    "fixed-free": 3.516,
    "supported-supported": np.pi**2,
    "fixed-supported": 15.42,
    "fixed-fixed": 22.37,
}


def cross_section_area(diameter):
    """Cross-section area of a solid shaft [m^2].

    Parameters
    ----------
    diameter : array_like
        Shaft diameter [m].

    Examples
    --------
    >>> round(float(cross_section_area(0.032)) * 1e6, 1)
    804.2
    """
    return np.pi * np.asarray(diameter) ** 2 / 4


def second_moment_of_area(diameter):
    """Area moment of inertia of a solid shaft, pi d^4 / 64 [m^4]."""
    return np.pi * np.asarray(diameter) ** 4 / 64


def screw_inertia(diameter, length, density):
    """Mass moment of inertia of a solid screw about its axis, rho pi d^4 L / 32 [kg m^2].

    Parameters
    ----------
    diameter : array_like
        Screw diameter [m]: the nominal diameter d0, as the catalogues' driving-torque
        sections do (THK "Studying the Driving Motor": ``J = pi gamma D^4 L / 32`` with
        the shaft's outer diameter); it errs on the safe side for the motor sizing.
    length : array_like
        Screw length [m].
    density : array_like
        Material density [kg/m^3].
    """
    return density * np.pi * np.asarray(diameter) ** 4 * length / 32


def screw_mass(diameter, length, density):
    """Mass of a solid screw [kg]."""
    return density * cross_section_area(diameter) * length


def screw_axial_stiffness(youngs_modulus, diameter, effective_length):
    """Axial stiffness EA/L of the screw over its effective length [N/m].

    Notes
    -----
    Thesis §2.2: 560e6 N/m for the x screw (32 mm, 0.3 m). The thesis's z value,
    380e6 N/m over 0.5 m, does not follow from a 32 mm steel screw (EA/L = 3.38e8);
    slides computes it.

    Examples
    --------
    >>> round(float(screw_axial_stiffness(210e9, 0.032, 0.3)) / 1e6)
    563
    """
    return youngs_modulus * cross_section_area(diameter) / effective_length


def series_stiffness(*stiffnesses):
    """Stiffnesses in series, 1 / sum(1/k_i) [N/m].

    Examples
    --------
    >>> float(series_stiffness(2e8, 2e8))
    100000000.0
    """
    return 1.0 / sum(1.0 / np.asarray(k, dtype=float) for k in stiffnesses)


def torsional_frequency_eq_2_2(shear_modulus, density, length, mode=1):
    """Torsional eigenfrequency of the screw *as printed* in thesis eq. 2.2 [Hz].

    ``f_i = i / (2 pi) * sqrt(G pi / (2 rho L))``.

    Notes
    -----
    Eq. 2.2 is dimensionally inconsistent: G/(rho L) has units m/s^2, so its square
    root is not a frequency, and the result changes with the unit of length. It also
    scales as i (1:2) while its own mode shapes, eq. 2.3, are those of a clamped-free
    shaft (1:3). It misses the measured modes by 10-29 % (Table 3.3). It is kept only
    to reproduce the thesis's numbers (750 Hz z, 800 Hz x); a physically consistent
    torsion model is an effect (torsion slot).

    Examples
    --------
    >>> round(float(torsional_frequency_eq_2_2(80e9, 7850, 0.72)))
    750
    """
    return mode / (2 * np.pi) * np.sqrt(shear_modulus * np.pi / (2 * density * length))


def buckling_load(youngs_modulus, diameter, length, length_factor):
    """Euler buckling load pi^2 E I / (K L)^2 [N] (the capacity side of eq. 4.1).

    Notes
    -----
    Eq. 4.1 writes ``lambda_bl L^2`` with lambda_bl "between 1 and 2". For Euler
    buckling the factor multiplying L^2 is K^2, which ranges 0.25 (fixed-fixed) to 4
    (fixed-free); slides takes K and squares it.
    """
    i = second_moment_of_area(diameter)
    return np.pi**2 * youngs_modulus * i / (length_factor * length) ** 2


def critical_speed(youngs_modulus, diameter, length, density, bearing_factor):
    """First bending (whirl) speed lambda_cs sqrt(E I / (M L^3)) [rad/s] (eq. 4.2).

    ``M`` is the shaft mass; lambda_cs = (beta L)^2 is 3.5 fixed-free and 15.4
    fixed-supported (thesis ch. 4).
    """
    i = second_moment_of_area(diameter)
    m = screw_mass(diameter, length, density)
    return bearing_factor * np.sqrt(youngs_modulus * i / (m * length**3))
