"""Two stacked slides coupled through the structure: the other axis's axial mode on this slide.

A cross-slide carries one axis on the other (the Hembrug: x on z). Each axis's drive
model (thesis §1.7) describes its slide as if the other axis were not there; thesis
§3.5 (fig. 3.22) shows it is: the z axis's load-side response peaks at the x axis's
axial resonance above 200 Hz. Here the other axis's axial mode, a slide of mass ``M``
on its screw chain ``k, c`` (the locked-rotor mode of eq. 2.1, or with a free rotor the
two-mass mode of eq. 1.33), is coupled to this axis's slide through a *coupling factor*
``kappa``: the direction cosine between the other slide's axial motion and this axis's
feed (an equivalent skew of the other axis's mode shape, from the structure's
compliance). The coupling is inertial, so it is reciprocal and passive.

Coordinates: ``x`` this axis's slide along its feed, ``q`` the other slide's axial
displacement relative to the structure it rides on [m]. The upper slide (the one that
rides on the other and carries the tool, mass ``m_c``) moves by ``x e_feed + q e_q``
with ``e_q . e_feed = kappa``, so the kinetic energy has the cross term
``mu x' q'`` with ``mu = kappa m_c`` (the other axis's force fraction ``kappa`` of the
carried mass's inertia), and

    Z_B x + mu s^2 q = F_nut,        mu s^2 x + D(s) q = 0,

with ``Z_B = 1 / Y22B`` this axis's slide (substructure B of eq. 2.5) and ``D(s)`` the
other axis's dynamic stiffness (:func:`other_mode_dynamic_stiffness`).
"""

from __future__ import annotations

import numpy as np


def other_mode_dynamic_stiffness(s, mass, stiffness, damping, rotary_mass=None):
    """Dynamic stiffness of the other axis's slide on its drive, along its axis [N/m].

    Parameters
    ----------
    s : array_like
        Complex frequency [rad/s].
    mass : float
        The other axis's translating mass m2 [kg] (eq. 2.7).
    stiffness : float
        Its axial chain stiffness k [N/m] (§2.2).
    damping : float
        Its screw-nut damping c [N s/m].
    rotary_mass : float or None, optional
        Its equivalent rotary mass m1 [kg] (eq. 1.31) for a free rotor; None: the rotor
        is held (locked rotor).

    Returns
    -------
    ndarray
        ``D(s) = m2 s^2 + c s + k`` (locked rotor), or with a free rotor
        ``D(s) = m2 s^2 + (k + c s) m1 s^2 / (m1 s^2 + c s + k)``.

    Notes
    -----
    ``D`` vanishes (for ``c = 0``) at the locked-rotor frequency ``sqrt(k / m2)`` (eq.
    1.34, 2.1) or, with a free rotor, at the structural resonance
    ``sqrt(k (m1 + m2) / (m1 m2))`` (eq. 1.33): the other slide's axial mode with its
    own drive, the free rotor being the chain's series mass.

    Examples
    --------
    >>> w = np.sqrt(1.6e8 / 120.0)
    >>> abs(complex(other_mode_dynamic_stiffness(1j * w, 120.0, 1.6e8, 0.0))) < 1e-6
    True
    """
    s = np.asarray(s, complex)
    chain = stiffness + damping * s
    if rotary_mass is None:
        return mass * s * s + chain
    return mass * s * s + chain * rotary_mass * s * s / (rotary_mass * s * s + chain)


def coupled_slide_receptances(s, y22b, y32b, coupling, coupling_mass, other, tool_mass=0.0):
    """Substructure B (eq. 2.5) of this axis with the other axis's mode coupled to its slide.

    Parameters
    ----------
    s : array_like
        Complex frequency [rad/s].
    y22b, y32b : array_like
        This axis's substructure B without the coupling: slide (at the nut) and tool
        displacement per force at the nut [m/N].
    coupling : float
        Coupling factor ``kappa`` [-] (module docstring).
    coupling_mass : float
        Mass of the upper slide, the one that carries the tool ``m_c`` [kg].
    other : array_like
        The other axis's dynamic stiffness ``D(s)`` on ``s`` [N/m]
        (:func:`other_mode_dynamic_stiffness`).
    tool_mass : float, optional
        Modal mass ``m_t`` of a tool mode in ``y32b`` [kg] (0: the tool moves with the
        slide).

    Returns
    -------
    y22b : ndarray
        Slide displacement per force at the nut [m/N].
    y32b : ndarray
        Tool displacement along this axis's feed per force at the nut [m/N].
    y3ob : ndarray
        Tool displacement along the other axis per force at the nut [m/N].

    Notes
    -----
    The tool rides on the upper slide, whose feed motion is ``u = x + kappa q``; a tool
    mode on it (``H = Y32B / Y22B``, base excitation) is driven by ``u`` and pushes back
    on it with ``-Z_t u``, ``Z_t = m_t s^2 H``, which acts on ``x`` and, through
    ``kappa``, on ``q``. With ``c = mu s^2 + kappa Z_t`` and ``D' = D + kappa^2 Z_t``
    the module's equations become ``Z_B x + c q = F_nut``, ``c x + D' q = 0``, so
    ``q = -c x / D'`` and

        ``Y22B' = 1 / (1 / Y22B - c^2 / D')``,
        ``Y32B' = H (1 - kappa c / D') Y22B'``,
        ``Y3oB' = -sqrt(1 - kappa^2) c / D' Y22B'``

    (the tool moves along the other axis by ``sqrt(1 - kappa^2) q``). The other mode
    acts as a vibration absorber on this slide (Den Hartog): the slide has an
    anti-resonance where ``D' = 0``, at the other axis's own axial frequency, next to a
    resonance just above it. With ``kappa = 0`` everything is the uncoupled substructure B.

    Examples
    --------
    >>> s = 2j * np.pi * np.array([50.0, 400.0])
    >>> y = 1 / (349.0 * s**2)
    >>> d = other_mode_dynamic_stiffness(s, 120.0, 1.6e8, 1.5e4)
    >>> a, b, c = coupled_slide_receptances(s, y, y, 0.0, 120.0, d)
    >>> bool(np.allclose(a, y) and np.allclose(b, y) and np.all(c == 0))
    True
    """
    s = np.asarray(s, complex)
    y22b = np.asarray(y22b, complex)
    h = np.asarray(y32b, complex) / y22b
    cross = coupling * coupling_mass * s * s + coupling * tool_mass * s * s * h
    q_per_x = -cross / (np.asarray(other, complex) + coupling**2 * tool_mass * s * s * h)
    y22 = 1.0 / (1.0 / y22b + cross * q_per_x)
    return y22, h * (1.0 + coupling * q_per_x) * y22, np.sqrt(1.0 - coupling**2) * q_per_x * y22


def coupled_frequency(frequency, coupling, coupling_mass, other_mass, slide_mass):
    """Resonance of the coupled pair with this slide free along its feed [Hz].

    Parameters
    ----------
    frequency : float
        The other mode's own frequency ``sqrt(k / M)`` [Hz] (rotor locked).
    coupling : float
        Coupling factor ``kappa`` [-].
    coupling_mass : float
        Mass of the upper slide ``m_c`` [kg].
    other_mass : float
        The other axis's translating mass ``M`` [kg].
    slide_mass : float
        This slide's mass ``m`` [kg].

    Returns
    -------
    float
        ``f / sqrt(1 - mu^2 / (m M))`` with ``mu = kappa m_c``: the zero of
        ``m D(s) - mu^2 s^2`` (``c = 0``), a little above ``f``.

    Examples
    --------
    >>> round(coupled_frequency(183.8, 0.0, 120.0, 120.0, 349.0), 1)
    183.8
    """
    mu = coupling * coupling_mass
    return float(frequency / np.sqrt(1.0 - mu * mu / (slide_mass * other_mass)))
