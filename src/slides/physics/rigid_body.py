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


# --- a rigid body on point supports (bearing pads), thesis §1.3 ---------------------------

#: Generalised coordinates of a free rigid body, in this order: the translations of its
#: reference point along x, y, z [m] and its small rotations about x, y, z [rad].
COORDINATES = ("x", "y", "z", "rx", "ry", "rz")

_AXES = {"x": 0, "y": 1, "z": 2}


def unit_vector(direction):
    """The unit vector of a machine direction ``"x"``, ``"y"`` or ``"z"`` (or a given vector).

    Parameters
    ----------
    direction : {"x", "y", "z"} or array_like, shape (3,)
        A direction name or any non-zero vector (normalised here).

    Returns
    -------
    ndarray, shape (3,)
        Unit vector [-].

    Examples
    --------
    >>> unit_vector("y").tolist()
    [0.0, 1.0, 0.0]
    """
    if isinstance(direction, str):
        out = np.zeros(3)
        out[_AXES[direction]] = 1.0
        return out
    v = np.asarray(direction, float)
    return v / np.linalg.norm(v)


def point_jacobian(position, direction):
    """Row ``g`` that reads a point's displacement along ``direction`` from the coordinates.

    Parameters
    ----------
    position : array_like, shape (3,)
        The point, from the body's reference point (its centre of mass) [m].
    direction : {"x", "y", "z"} or array_like, shape (3,)
        Direction of the displacement read (or of a force applied) [-].

    Returns
    -------
    ndarray, shape (6,)
        ``g = (n, r x n)`` [-, m]: the displacement along ``n`` is ``g . q`` for the
        coordinates ``q`` of :data:`COORDINATES`, and a force ``F n`` at ``r`` is the
        generalised force ``g F``.

    Notes
    -----
    For small rotations ``theta`` the point moves by ``v + theta x r``, and
    ``n . (theta x r) = theta . (r x n)`` (scalar triple product). This is the kinematics
    behind the Lagrange equations (thesis eq. 1.9) of a rigid body on springs.

    Examples
    --------
    >>> point_jacobian([0.0, 0.0, 0.5], "y").tolist()  # turning about x moves it in -y
    [0.0, 1.0, 0.0, -0.5, 0.0, 0.0]
    """
    n = unit_vector(direction)
    r = np.asarray(position, float)
    return np.r_[n, np.cross(r, n)]


def point_support_matrix(positions, directions, values):
    """Stiffness (or damping) matrix of point supports on a rigid body [6 x 6].

    Parameters
    ----------
    positions : array_like, shape (n, 3)
        Support points from the body's centre of mass [m].
    directions : sequence of {"x", "y", "z"} or array_like, shape (n, 3)
        The direction each support acts in (a bearing pad's normal) [-].
    values : array_like, shape (n,)
        Stiffness of each support [N/m] (or its damping [N s/m]).

    Returns
    -------
    ndarray, shape (6, 6)
        ``K = sum_i k_i g_i g_i^T`` with ``g_i`` from :func:`point_jacobian` [N/m, N,
        N m/rad] (or the damping matrix ``C`` in the same way).

    Notes
    -----
    Thesis eq. 1.10 applied to the potential ``V = 1/2 sum_i k_i (g_i . q)^2`` of springs
    acting along their normals (a hydrostatic pad is stiff only out of plane, §1.2), and
    likewise to the Rayleigh dissipation function for dampers: ``K = d^2 V / dq^2``.

    Examples
    --------
    >>> k = point_support_matrix([[0, 0, -0.2], [0, 0, 0.2]], ["y", "y"], [1e8, 1e8])
    >>> round(float(k[1, 1])), round(float(k[3, 3]))  # 2 lambda, 2 lambda a^2
    (200000000, 8000000)
    """
    out = np.zeros((6, 6))
    vals = np.broadcast_to(np.asarray(values, float), (len(positions),))
    for r, n, v in zip(positions, directions, vals, strict=True):
        g = point_jacobian(r, n)
        out += v * np.outer(g, g)
    return out


def rigid_body_mass_matrix(mass, inertia):
    """Mass matrix of a rigid body about its centre of mass, principal axes along x, y, z.

    Parameters
    ----------
    mass : float
        Mass [kg].
    inertia : array_like, shape (3,)
        Principal moments of inertia about the centre of mass, about x, y, z [kg m^2].

    Returns
    -------
    ndarray, shape (6, 6)
        ``diag(m, m, m, Jx, Jy, Jz)`` (eq. 1.10 from ``T = 1/2 m |v|^2 + 1/2 sum J w^2``).

    Examples
    --------
    >>> np.diag(rigid_body_mass_matrix(2.0, [0.1, 0.2, 0.3])).tolist()
    [2.0, 2.0, 2.0, 0.1, 0.2, 0.3]
    """
    return np.diag(np.r_[np.full(3, float(mass)), np.asarray(inertia, float)])


def box_inertia(mass, size):
    """Principal moments of inertia of a uniform box about its centre [kg m^2].

    Parameters
    ----------
    mass : float
        Mass [kg].
    size : array_like, shape (3,)
        Edge lengths along x, y, z [m].

    Returns
    -------
    ndarray, shape (3,)
        ``(Jx, Jy, Jz)``, e.g. ``Jx = m (ly^2 + lz^2) / 12``.

    Examples
    --------
    >>> box_inertia(12.0, [1.0, 1.0, 0.0]).tolist()
    [1.0, 1.0, 2.0]
    """
    lx, ly, lz = np.asarray(size, float) ** 2
    return float(mass) / 12.0 * np.array([ly + lz, lx + lz, lx + ly])


def restrained_modes(mass, stiffness, *, rtol=1e-9):
    """The modes the supports hold: eigenfrequencies (eq. 1.11) and mode shapes (eq. 1.12).

    Parameters
    ----------
    mass, stiffness : array_like, shape (n, n)
        Mass (positive definite) and stiffness (positive semi-definite) matrices.
    rtol : float, optional
        Modes below ``rtol`` times the largest eigenvalue ``w^2`` count as unrestrained.

    Returns
    -------
    frequencies : ndarray, shape (m,)
        Eigenfrequencies of the restrained modes [Hz], ascending.
    shapes : ndarray, shape (n, m)
        Their mass-normalised mode shapes as columns, ``Q^T M Q = I`` (eq. 1.13).

    Notes
    -----
    A coordinate that no support acts on (e.g. the feed direction of a slide, held by
    its screw) leaves a zero eigenvalue; its mode is not a vibration of the supports and
    is dropped.

    Examples
    --------
    >>> f, q = restrained_modes(np.eye(2), np.diag([0.0, (2 * np.pi) ** 2]))
    >>> f.round(6).tolist(), q.shape
    ([1.0], (2, 1))
    """
    f = np.asarray(rigid_body_frequencies(mass, stiffness))
    q = mode_shapes(mass, stiffness)
    keep = f**2 > rtol * max(float(np.max(f, initial=0.0)) ** 2, 1e-300)
    return f[keep], q[:, keep]


def modal_response(s, frequencies, modal_damping, modal_load, modal_output):
    """Steady-state response of damped modes to a harmonic load (eq. 1.15-1.16 at ``s``).

    Parameters
    ----------
    s : array_like, shape (ns,)
        Complex frequencies [rad/s].
    frequencies : array_like, shape (m,)
        Undamped modal frequencies ``w_i`` [rad/s].
    modal_damping : array_like, shape (m, m)
        ``Q^T C Q`` of mass-normalised modes [1/s] (``diag(2 zeta_i w_i)`` for modal
        damping).
    modal_load : array_like, shape (m,)
        ``Q^T f`` for a unit load.
    modal_output : array_like, shape (k, m)
        Output rows times ``Q`` (each output is ``c . x = (c Q) eta``).

    Returns
    -------
    ndarray, shape (ns, k)
        Outputs per unit load at every ``s``.

    Notes
    -----
    Eq. 1.15 with ``Q^T M Q = I`` and ``Q^T K Q = diag(w_i^2)`` reads, at ``s``,
    ``(diag(w^2) + s Q^T C Q + s^2 I) eta = Q^T f``; eq. 1.16 returns ``x = Q eta``.
    A non-proportional damping matrix keeps its off-diagonal terms (a small solve per
    ``s``), so nothing is lost to decoupling.

    Examples
    --------
    >>> w = 2 * np.pi * 10.0
    >>> h = modal_response([0j + 1e-9], [w], [[0.0]], [1.0], [[1.0]])
    >>> round(float(h[0, 0].real * w**2), 9)  # static: 1 / k with k = w^2 (unit mass)
    1.0
    """
    s = np.atleast_1d(np.asarray(s, complex))
    w = np.asarray(frequencies, float)
    c = np.atleast_2d(np.asarray(modal_damping, float))
    out = np.atleast_2d(np.asarray(modal_output, float))
    m = w.size
    if m == 0:
        return np.zeros((s.size, out.shape[0]), complex)
    d = np.diag(w**2)[None] + s[:, None, None] * c[None] + (s * s)[:, None, None] * np.eye(m)[None]
    rhs = np.broadcast_to(np.asarray(modal_load, float)[None, :, None], (s.size, m, 1))
    eta = np.linalg.solve(d, rhs)[..., 0]
    return eta @ out.T
