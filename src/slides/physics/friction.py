"""Viscous friction in the two-mass ball-screw model: b1 and b2 of thesis fig. 1.18."""

from __future__ import annotations

import numpy as np


def two_mass_viscous(m1, m2, k, c, b1, b2):
    """Force on the shaft -> shaft and slide position with viscous friction b1, b2 [m/N].

    Parameters
    ----------
    m1 : float
        Equivalent rotary mass (eq. 1.31) [kg].
    m2 : float
        Translating mass [kg].
    k : float
        Axial chain stiffness [N/m].
    c : float
        Nut damping [N s/m].
    b1 : float
        Viscous friction on the rotary side (motor and screw bearings, seals), as a
        translational equivalent ``b_rot (2 pi / l)^2`` [N s/m].
    b2 : float
        Viscous friction on the slide (guides) [N s/m].

    Returns
    -------
    num_x1, num_x2, den : ndarray
        Polynomial coefficients in s, highest power first: ``x1 / F = num_x1 / den`` and
        ``x2 / F = num_x2 / den``.

    Notes
    -----
    Thesis fig. 1.18 with the friction forces ``b1 x1'`` and ``b2 x2'`` kept:

    ``(m1 s^2 + (b1 + c) s + k) x1 - (c s + k) x2 = F``,
    ``-(c s + k) x1 + (m2 s^2 + (b2 + c) s + k) x2 = 0``,

    so ``den = s [m1 m2 s^3 + (m1 (b2 + c) + m2 (b1 + c)) s^2
    + (k (m1 + m2) + b1 b2 + c (b1 + b2)) s + k (b1 + b2)]``,
    ``num_x1 = m2 s^2 + (b2 + c) s + k`` and ``num_x2 = c s + k``. With
    ``b1 = b2 = 0`` these are eq. 1.32 and (times eq. 1.37) the slide transfer.

    Examples
    --------
    >>> n1, n2, d = two_mass_viscous(1500.0, 350.0, 1.6e8, 1.5e4, 0.0, 0.0)
    >>> [float(x) for x in d / d[0]][-2:]  # the double integrator of eq. 1.32
    [0.0, 0.0]
    """
    num_x1 = np.array([m2, b2 + c, k], dtype=float)
    num_x2 = np.array([c, k], dtype=float)
    den = np.array(
        [
            m1 * m2,
            m1 * (b2 + c) + m2 * (b1 + c),
            k * (m1 + m2) + b1 * b2 + c * (b1 + b2),
            k * (b1 + b2),
            0.0,
        ]
    )
    return num_x1, num_x2, den
