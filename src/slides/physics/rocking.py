"""A rigid slide pitching on its guideways, driven off its centre of mass (SI).

The slide is a rigid body of mass ``m`` and pitch inertia ``J`` about its centre of mass,
held in pitch by the guideways' moment stiffness ``k_theta`` and damping ``c_theta``, free
along the feed. Its coordinates are the translation ``x`` of the centre of mass along the
feed [m] and the pitch angle ``theta`` [rad], signed so that a point at the height ``h``
above the centre of mass (along the guide plane's normal) moves ``x + h theta`` along the
feed. The nut pushes along the feed on the drive line, ``h_d`` from the centre of mass;
its force ``F`` does the virtual work ``F (dx + h_d dtheta)``, so it drives the pitch with
the moment ``h_d F``, and the nut's contact point moves ``x_c = x + h_d theta`` (the
drive is loaded back by the pitch). A sensor at ``h`` (the linear scale's reading head,
the tool point) reads ``x + h theta``; the motor encoder sees the pitch only through the
drive line. Lagrange's equations (thesis eq. 1.9, 1.10) with

    ``T = m x'^2 / 2 + J theta'^2 / 2``,  ``V = k_theta theta^2 / 2``

give ``M = diag(m, J)``, ``K = diag(0, k_theta)`` in ``(x, theta)``; in the coordinates
``(x_c, theta)`` that share the contact point with the drive, ``x = x_c - h_d theta`` and
:func:`slide_matrices`. Derivation and conventions: ``docs/effects/rocking.pitch.v1.md``.
"""

from __future__ import annotations

import numpy as np


def pitch_inertia(mass, gyration_radius):
    """Pitch inertia of the slide about its centre of mass, ``J = m rho^2`` [kg m^2].

    Parameters
    ----------
    mass : array_like
        Slide mass [kg].
    gyration_radius : array_like
        Radius of gyration about the pitch axis through the centre of mass [m].

    Examples
    --------
    >>> round(float(pitch_inertia(349.0, 0.2)), 6)
    13.96
    """
    return np.asarray(mass, float) * np.asarray(gyration_radius, float) ** 2


def pitch_stiffness(inertia, frequency):
    """Guideway pitch stiffness from the held slide's pitch frequency, ``J w^2`` [N m/rad].

    Parameters
    ----------
    inertia : array_like
        Pitch inertia about the centre of mass [kg m^2].
    frequency : array_like
        Pitch frequency of the slide with its translation held, ``sqrt(k_theta / J)``
        [rad/s].

    Examples
    --------
    >>> round(float(pitch_stiffness(10.0, 2 * np.pi * 800.0)) / 1e8, 4)
    2.5266
    """
    return np.asarray(inertia, float) * np.asarray(frequency, float) ** 2


def pitch_damping(inertia, frequency, damping_ratio):
    """Guideway pitch damping ``c_theta = 2 zeta J w`` [N m s/rad] of the held pitch mode.

    Parameters
    ----------
    inertia : array_like
        Pitch inertia [kg m^2].
    frequency : array_like
        Held pitch frequency [rad/s].
    damping_ratio : array_like
        Damping ratio of the held pitch mode [-].

    Examples
    --------
    >>> float(pitch_damping(10.0, 100.0, 0.05))
    100.0
    """
    return 2.0 * np.asarray(damping_ratio, float) * np.asarray(inertia, float) * frequency


def point_row(offset, drive_offset):
    """Row reading a point at ``offset`` along the feed from ``(x_c, theta)``.

    ``x + h theta = x_c + (h - h_d) theta``.

    Parameters
    ----------
    offset : float
        The point's height above the centre of mass [m].
    drive_offset : float
        The drive line's height above the centre of mass ``h_d`` [m].

    Returns
    -------
    ndarray, shape (2,)
        ``[1, h - h_d]`` [-, m].

    Examples
    --------
    >>> point_row(0.25, -0.1).tolist()
    [1.0, 0.35]
    """
    return np.array([1.0, float(offset) - float(drive_offset)])


def slide_matrices(
    mass,
    inertia,
    pitch_stiffness,
    pitch_damping,
    drive_offset,
    *,
    translational_stiffness=0.0,
    translational_damping=0.0,
):
    """Mass, damping and stiffness of the pitching slide in ``(x_c, theta)`` (module doc).

    Parameters
    ----------
    mass : float
        Slide mass ``m`` [kg].
    inertia : float
        Pitch inertia about the centre of mass ``J`` [kg m^2].
    pitch_stiffness, pitch_damping : float
        Guideway moment stiffness [N m/rad] and damping [N m s/rad].
    drive_offset : float
        Drive line above the centre of mass ``h_d`` [m].
    translational_stiffness, translational_damping : float
        A spring [N/m] and damper [N s/m] along the feed from the centre of mass to the
        frame (the guides' feed stiffness and friction, acting through the centre of
        mass).

    Returns
    -------
    mass, damping, stiffness : ndarray, shape (2, 2)

    Notes
    -----
    With ``x = x_c - h_d theta`` the kinetic energy ``(m (x_c' - h_d theta')^2 + J
    theta'^2) / 2`` gives ``M = [[m, -m h_d], [-m h_d, J + m h_d^2]]``; a feed spring
    ``k`` on ``x`` gives ``k [[1, -h_d], [-h_d, h_d^2]]`` and the pitch spring
    ``diag(0, k_theta)`` (Lagrange, thesis eq. 1.9, 1.10). With ``h_d = 0``, ``x_c = x``
    and translation and pitch decouple.

    Examples
    --------
    >>> m, c, k = slide_matrices(100.0, 4.0, 1e6, 0.0, -0.1)
    >>> m.tolist()
    [[100.0, 10.0], [10.0, 5.0]]
    """
    h = float(drive_offset)
    v = np.array([1.0, -h])  # x = v . (x_c, theta)
    e = np.array([0.0, 1.0])
    m = mass * np.outer(v, v) + inertia * np.outer(e, e)
    c = translational_damping * np.outer(v, v) + pitch_damping * np.outer(e, e)
    k = translational_stiffness * np.outer(v, v) + pitch_stiffness * np.outer(e, e)
    return m, c, k


def slide_receptances(s, mass, inertia, pitch_stiffness, pitch_damping, drive_offset, offsets):
    """Feed displacement of points of the free slide per force on the drive line [m/N].

    Parameters
    ----------
    s : array_like
        Complex frequency [rad/s].
    mass, inertia, pitch_stiffness, pitch_damping, drive_offset : float
        As :func:`slide_matrices` (no feed spring: the slide is free along the feed).
    offsets : sequence of float
        Heights of the points above the centre of mass [m].

    Returns
    -------
    ndarray, shape ``(len(offsets),) + s.shape``
        ``1 / (m s^2) + h h_d / (J s^2 + c_theta s + k_theta)`` for each offset ``h``
        (the drive line's own receptance at ``h = h_d``).

    Notes
    -----
    A force ``F`` on the drive line moves the centre of mass by ``F / (m s^2)`` and
    pitches the slide by ``h_d F / (J s^2 + c_theta s + k_theta)``; a point at ``h``
    moves ``x + h theta``. The drive-line receptance grows by ``h_d^2`` times the pitch
    receptance: the pitch mode loads the drive back. The scale and tool see it with the
    signs of ``h h_d``.

    Examples
    --------
    >>> s = 2j * np.pi * np.array([10.0])
    >>> y = slide_receptances(s, 100.0, 4.0, 1e6, 0.0, 0.0, [0.0, 0.3])
    >>> bool(np.allclose(y[0], y[1]) and np.allclose(y[0], 1 / (100.0 * s**2)))
    True
    """
    s = np.asarray(s, complex)
    translation = 1.0 / (mass * s * s)
    pitch = 1.0 / (inertia * s * s + pitch_damping * s + pitch_stiffness)
    return np.array([translation + h * drive_offset * pitch for h in offsets])
