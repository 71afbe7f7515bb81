"""Rigid-body eigenfrequencies from mass and stiffness matrices (thesis §1.3)."""

from __future__ import annotations

import numpy as np


def rigid_body_frequencies(mass, stiffness):
    """Undamped eigenfrequencies from DET(K - w^2 M) = 0 [Hz] (eq. 1.11), ascending.

    Parameters
    ----------
    mass : array_like, shape (n, n)
        Symmetric positive-definite mass matrix [kg, kg m^2].
    stiffness : array_like, shape (n, n)
        Symmetric stiffness matrix [N/m, N m/rad].

    Examples
    --------
    >>> [round(f, 3) for f in rigid_body_frequencies([[1.0]], [[(2 * np.pi) ** 2]])]
    [1.0]
    """
    from scipy.linalg import eigh

    lam = eigh(np.asarray(stiffness, float), np.asarray(mass, float), eigvals_only=True)
    return [float(f) for f in np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi)]


def mode_shapes(mass, stiffness):
    """Eigenvectors q_i of (K - w_i^2 M) q_i = 0, mass-normalised, as columns (eq. 1.12-1.13)."""
    from scipy.linalg import eigh

    _, q = eigh(np.asarray(stiffness, float), np.asarray(mass, float))
    return q
