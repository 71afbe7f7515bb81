"""Linear structures from mass, damping and stiffness matrices: receptances and poles.

A free-floating drive train (motor, coupling, screw, nut) has a rigid-body mode, so
``K + s C + s^2 M`` is nearly singular at low ``|s|``: a plain solve loses as many
digits as ``|K| / |s^2 M|`` (twelve and more on a Nyquist indentation near s = 0).
:func:`floating_receptances` separates the rigid-body coordinate exactly, so the
answer keeps full precision from the origin to tens of kHz. Polynomials are never
formed, so nothing is lost to ``np.polyval`` at high order either.
"""

from __future__ import annotations

import numpy as np


def modal_damping_matrix(mass, stiffness, damping_ratio):
    """Damping matrix giving every elastic mode the damping ratio ``zeta`` [N m s/rad].

    Parameters
    ----------
    mass, stiffness : array_like, shape (n, n)
        Symmetric mass (positive definite) and stiffness (positive semi-definite)
        matrices [kg m^2, N m/rad or any consistent set].
    damping_ratio : float
        Modal damping ratio ``zeta`` of every elastic mode [-].

    Returns
    -------
    ndarray, shape (n, n)
        ``C = M Phi diag(2 zeta omega_i) Phi^T M`` with mass-normalised modes ``Phi``.

    Notes
    -----
    With ``Phi^T M Phi = I`` this gives ``Phi^T C Phi = diag(2 zeta omega_i)``, i.e.
    classical (proportional) modal damping; rigid-body modes (``omega_i = 0``) get none,
    so ``C e = 0`` for the rigid-body vector ``e`` and low-frequency behaviour is
    unchanged. Standard modal damping (e.g. Craig & Kurdila, *Fundamentals of
    Structural Dynamics*).

    Examples
    --------
    >>> m = np.eye(2)
    >>> k = np.array([[1.0, -1.0], [-1.0, 1.0]])
    >>> c = modal_damping_matrix(m, k, 0.1)
    >>> bool(np.allclose(c @ np.ones(2), 0.0))
    True
    """
    from scipy.linalg import eigh

    m = np.asarray(mass, float)
    lam, phi = eigh(np.asarray(stiffness, float), m)
    w = np.sqrt(np.clip(lam, 0.0, None))
    # the rigid-body eigenvalue is zero up to rounding; give it exactly no damping
    w[w < 1e-6 * max(w.max(), 1e-300)] = 0.0
    mp = m @ phi
    return (mp * (2.0 * damping_ratio * w)) @ mp.T


def floating_receptances(
    s, mass, stiffness, damping_relative, damping_absolute, forces, outputs=None
):
    """Responses of a floating structure to unit loads, rigid-body mode separated.

    Parameters
    ----------
    s : array_like, shape (ns,)
        Complex frequencies [rad/s], none at 0.
    mass, stiffness, damping_relative, damping_absolute : array_like, shape (n, n)
        System matrices in coordinates whose rigid-body mode is ``e = (1, ..., 1)``
        (all angles, or angle-equivalent translations ``x 2 pi / l``), so that
        ``K e = 0`` and ``C_rel e = 0``; ``C_abs`` holds dampers to ground.
    forces : array_like, shape (n, nf)
        Load vectors (one column per load case).
    outputs : sequence of int, optional
        Coordinates to return (default all).

    Returns
    -------
    ndarray, shape (ns, len(outputs), nf)
        Displacements ``x`` of the output coordinates for every load case and ``s``.

    Notes
    -----
    Coordinates ``z = (x_0, x_i - x_0)`` (``x = T z``) put the rigid-body motion in
    ``z_0`` alone; ``T^T K T`` and ``T^T C_rel T`` then have an exactly zero first row and
    column (set to zero, not left to rounding). Scaling ``z_0`` by ``s`` leaves a matrix
    whose first pivot is ``m_ee + c_ee / s`` instead of ``s^2 m_ee``, well conditioned
    for every ``s``. The result equals ``(K + s C + s^2 M)^{-1} f`` exactly.

    Examples
    --------
    >>> m = np.diag([2.0, 1.0])
    >>> k = 100.0 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    >>> zero = np.zeros((2, 2))
    >>> x = floating_receptances([1e-6j], m, k, zero, zero, np.array([[1.0], [0.0]]))
    >>> round(complex(x[0, 0, 0] * (1e-6j) ** 2 * 3.0).real, 12)  # rigid body: 1/(s^2 (m1+m2))
    1.0
    """
    s = np.atleast_1d(np.asarray(s, complex))
    m = np.asarray(mass, float)
    k = np.asarray(stiffness, float)
    cr = np.asarray(damping_relative, float)
    ca = np.asarray(damping_absolute, float)
    f = np.asarray(forces, float)
    n = m.shape[0]
    t = np.eye(n)
    t[1:, 0] = 1.0
    mz, kz, cz, az = (t.T @ a @ t for a in (m, k, cr, ca))
    kz[0, :] = kz[:, 0] = 0.0
    cz[0, :] = cz[:, 0] = 0.0
    cz = cz + az
    fz = t.T @ f
    ss = s[:, None, None]
    d = kz[None] + ss * cz[None] + ss * ss * mz[None]
    # symmetric scaling of the rigid-body coordinate by 1/s
    d[:, 0, 1:] = s[:, None] * mz[0, 1:] + cz[0, 1:]
    d[:, 1:, 0] = s[:, None] * mz[1:, 0] + cz[1:, 0]
    d[:, 0, 0] = mz[0, 0] + cz[0, 0] / s
    rhs = np.broadcast_to(fz, (s.size, n, f.shape[1])).astype(complex)
    rhs[:, 0, :] = fz[0] / s[:, None]
    z = np.linalg.solve(d, rhs)
    z0 = z[:, 0, :] / s[:, None]
    idx = np.arange(n) if outputs is None else np.asarray(outputs, int)
    # x = T z: x_0 = z_0, x_i = z_0 + z_i
    return z0[:, None, :] + np.where((idx > 0)[None, :, None], z[:, idx, :], 0.0)


def state_space_poles(mass, damping, stiffness):
    """Eigenvalues of ``M x'' + C x' + K x = 0`` [rad/s] (the poles of every receptance).

    Parameters
    ----------
    mass, damping, stiffness : array_like, shape (n, n)
        System matrices; ``M`` must be invertible.

    Returns
    -------
    ndarray, shape (2n,)
        Complex eigenvalues of ``[[0, I], [-M^-1 K, -M^-1 C]]``.

    Examples
    --------
    >>> p = state_space_poles([[1.0]], [[0.0]], [[(2 * np.pi) ** 2]])
    >>> sorted(round(float(abs(x) / (2 * np.pi)), 6) for x in p)
    [1.0, 1.0]
    """
    m = np.atleast_2d(np.asarray(mass, float))
    n = m.shape[0]
    mk = np.linalg.solve(m, np.atleast_2d(np.asarray(stiffness, float)))
    mc = np.linalg.solve(m, np.atleast_2d(np.asarray(damping, float)))
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -mk
    a[n:, n:] = -mc
    return np.linalg.eigvals(a)
