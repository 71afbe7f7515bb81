"""Two-mass ball-screw drive (thesis §1.7): equivalent mass, eigenfrequencies, transfers."""

from __future__ import annotations

import numpy as np


def rotation_per_translation(lead):
    """The screw's transmission, g = 2 pi / l [rad/m]: motor angle per slide travel.

    Examples
    --------
    >>> round(float(rotation_per_translation(0.006)), 2)
    1047.2
    """
    return 2 * np.pi / np.asarray(lead)


def equivalent_rotary_mass(inertia, lead):
    """Rotary inertia as an equivalent translating mass, m1 = I (2 pi / l)^2 [kg] (eq. 1.31).

    Parameters
    ----------
    inertia : array_like
        Rotor + coupling + screw inertia [kg m^2].
    lead : array_like
        Screw lead [m].

    Examples
    --------
    >>> round(float(equivalent_rotary_mass(1.3678e-3, 0.006)))
    1500
    """
    return inertia * rotation_per_translation(lead) ** 2


def locked_rotor_frequency(k, m2):
    """Anti-resonance of torque->shaft (locked rotor), sqrt(k/m2) / 2 pi [Hz] (eq. 1.34, 2.1).

    Examples
    --------
    >>> round(float(locked_rotor_frequency(1.6e8, 350)), 1)
    107.6
    """
    return np.sqrt(k / m2) / (2 * np.pi)


def structural_resonance_frequency(k, m1, m2):
    """Resonance of torque->shaft, sqrt(k (m1+m2) / (m1 m2)) / 2 pi [Hz] (eq. 1.33).

    Examples
    --------
    >>> round(float(structural_resonance_frequency(1.6e8, 1500, 350)), 1)
    119.5
    """
    return np.sqrt(k * (m1 + m2) / (m1 * m2)) / (2 * np.pi)


def mass_ratio(m2, m1):
    """Translating over equivalent rotary mass, p = m2 / m1 [-] (eq. 1.38)."""
    return np.asarray(m2) / m1


def two_mass_polynomials(m1, m2, k, c, b1=0.0, b2=0.0):
    """The two-mass drive of fig. 1.18 as polynomials: force on the shaft -> x1 and x2 [m/N].

    Parameters
    ----------
    m1 : float
        Equivalent rotary mass (eq. 1.31) [kg].
    m2 : float
        Translating mass [kg] (the nut alone for substructure A, eq. 2.8/2.9).
    k : float
        Axial chain stiffness [N/m].
    c : float
        Nut damping [N s/m].
    b1, b2 : float, optional
        Viscous friction on the rotary side (motor and screw bearings, seals, as a
        translational equivalent ``b_rot (2 pi / l)^2``) and on the slide (guides) [N s/m]
        (§1.7.1: "usually neglected, set to zero").

    Returns
    -------
    num_x1, num_x2, den : ndarray
        Coefficients in s, highest power first: ``x1 / F = num_x1 / den`` (eq. 1.32) and
        ``x2 / F = num_x2 / den`` (eq. 1.32 times eq. 1.37).

    Notes
    -----
    Fig. 1.18 with the friction forces ``b1 x1'`` and ``b2 x2'``:
    ``(m1 s^2 + (b1 + c) s + k) x1 - (c s + k) x2 = F`` and
    ``-(c s + k) x1 + (m2 s^2 + (b2 + c) s + k) x2 = 0``, so ``den`` is the determinant
    ``s [m1 m2 s^3 + (c (m1 + m2) + m1 b2 + m2 b1) s^2 + (k (m1 + m2) + b1 b2 + c (b1 + b2)) s
    + k (b1 + b2)]``, ``num_x1 = m2 s^2 + (c + b2) s + k`` and ``num_x2 = c s + k``. The
    terms are ordered so that with ``b1 = b2 = 0`` the coefficients are eq. 1.32's
    exactly (the friction terms add zeros).

    Examples
    --------
    >>> n1, n2, d = two_mass_polynomials(1500.0, 350.0, 1.6e8, 1.5e4)
    >>> [float(x) for x in d / d[0]][-2:]  # the double integrator of eq. 1.32
    [0.0, 0.0]
    """
    num_x1 = np.array([m2, c + b2, k], dtype=float)
    num_x2 = np.array([c, k], dtype=float)
    den = np.array(
        [
            m1 * m2,
            c * (m1 + m2) + m1 * b2 + m2 * b1,
            k * (m1 + m2) + b1 * b2 + c * (b1 + b2),
            k * (b1 + b2),
            0.0,
        ]
    )
    return num_x1, num_x2, den


def force_to_shaft_position(m1, m2, k, c):
    """Numerator and denominator of eq. 1.32 (force on the shaft -> shaft position) [m/N].

    Returns polynomial coefficients in s, highest power first
    (:func:`two_mass_polynomials` without friction).
    """
    num, _, den = two_mass_polynomials(m1, m2, k, c)
    return num, den


def shaft_to_slide_position(m2, k, c):
    """Eq. 1.37, shaft position -> slide position (normalised to 1 at 0 Hz) [-]."""
    return np.array([c, k], dtype=float), np.array([m2, c, k], dtype=float)


def substructure_a(m1, m2a, k, c):
    """Analytic substructure A of §2.2.4 (shaft, screw and nut without the slide).

    Returns ``(num21, num22, den)`` of eq. 2.8 (force on the shaft -> nut position;
    the thesis calls it "motor shaft position", which it is not) and eq. 2.9 (force
    on the nut -> nut position): the two-mass drive with the nut alone as its second mass.
    """
    _, num21, den = two_mass_polynomials(m1, m2a, k, c)
    num22 = np.array([m1, c, k], dtype=float)
    return num21, num22, den


def modal_sum(s, alpha0, modes):
    """Modal extension eq. 1.35: alpha0/s^2 + sum alpha_i/(s^2 + 2 xi_i w_i s + w_i^2).

    Parameters
    ----------
    s : array_like
        Complex frequency [rad/s].
    alpha0 : float
        Rigid-body residue.
    modes : iterable of (alpha, xi, omega)
        Residue, damping ratio [-] and eigenfrequency [rad/s] of each mode.
    """
    s = np.asarray(s, dtype=complex)
    out = alpha0 / s**2
    for alpha, xi, w in modes:
        out = out + alpha / (s**2 + 2 * xi * w * s + w**2)
    return out
