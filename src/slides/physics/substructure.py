"""Dynamic substructuring of thesis §2.2.4 (eq. 2.5) and the slide-side substructure B.

Substructure A is the drive (shaft, screw, nut) excited at point 1 (motor torque or
shaft force); substructure B is the slide with its attachments, joined to A at point 2
(the nut); point 3 is the tool on B. All functions take receptances on a common complex
frequency grid and broadcast.
"""

from __future__ import annotations

import numpy as np


def join(y11a, y12a, y21a, y22a, y22b, y32b):
    """Receptances of the assembly AB from those of A and B (eq. 2.5 and its companions).

    Parameters
    ----------
    y11a, y12a, y21a, y22a : array_like
        Substructure A: input point 1 and interface point 2 (e.g. [rad/(N m)], [rad/N],
        [m/(N m)], [m/N]).
    y22b, y32b : array_like
        Substructure B: interface point 2 and tool point 3 per force at 2 [m/N].

    Returns
    -------
    y11, y21, y31 : ndarray
        Assembly receptances from the load at point 1 to points 1, 2 and 3.

    Notes
    -----
    Thesis eq. 2.5, ``Y31 = Y32B (Y22A + Y22B)^-1 Y21A``; with the same interface force
    ``(Y22A + Y22B)^-1 Y21A f1`` acting on A and B, the other two follow:
    ``Y21 = Y22B (Y22A + Y22B)^-1 Y21A`` and ``Y11 = Y11A - Y12A (Y22A + Y22B)^-1 Y21A``
    (receptance coupling; de Klerk, Rixen & Voormeeren, "General framework for dynamic
    substructuring", AIAA J. 46(5), 2008).

    Examples
    --------
    >>> s = 2j * np.pi * 50.0
    >>> y = 1 / (2.0 * s**2)  # two free 2 kg masses glued together: one 4 kg mass
    >>> y11, y21, y31 = join(y, y, y, y, y, y)
    >>> bool(np.isclose(y11, 1 / (4.0 * s**2)))
    True
    """
    g = np.asarray(y21a) / (np.asarray(y22a) + np.asarray(y22b))
    return np.asarray(y11a) - np.asarray(y12a) * g, np.asarray(y22b) * g, np.asarray(y32b) * g


def tool_mode_receptances(s, slide_mass, tool_mass, tool_frequency, damping_ratio, viscous=0.0):
    """Substructure B: a slide body with a tool mode, forced at the nut [m/N].

    Parameters
    ----------
    s : array_like
        Complex frequency [rad/s].
    slide_mass : float
        Slide body without the tool's modal mass [kg].
    tool_mass : float
        Modal mass of the tool-side mode [kg] (0: rigid slide).
    tool_frequency : float
        Frequency of the tool mode with the slide held still, sqrt(k_t / m_t) [rad/s].
    damping_ratio : float
        Damping ratio of the tool mode with the slide held still [-].
    viscous : float, optional
        Viscous friction on the slide, b2 of thesis fig. 1.18 [N s/m].

    Returns
    -------
    y22b, y32b : ndarray
        Slide (at the nut) and tool displacement per force at the nut [m/N].

    Notes
    -----
    The tool follows the slide through ``H = (w^2 + 2 zeta w s) / (s^2 + 2 zeta w s + w^2)``
    (base excitation of a single-degree-of-freedom oscillator), so it loads the slide
    with the impedance ``m_t s^2 H`` and
    ``Y22B = 1 / (m_s s^2 + b_2 s + m_t s^2 H)``, ``Y32B = H Y22B``. With ``m_t = 0`` this
    is the rigid slide ``1 / (m_2b s^2)`` of thesis §2.2.4 (and the tool moves with it).

    Examples
    --------
    >>> s = 2j * np.pi * np.array([10.0, 305.0])
    >>> y22, y32 = tool_mode_receptances(s, 332.0, 17.0, 2 * np.pi * 305.0, 0.03)
    >>> [round(float(abs(r)), 2) for r in y32 / y22]  # tool / slide
    [1.0, 16.7]
    """
    s = np.asarray(s, complex)
    w = tool_frequency
    num = w * w + 2 * damping_ratio * w * s
    h = num / (s * s + num)
    y22 = 1.0 / (slide_mass * s * s + viscous * s + tool_mass * s * s * h)
    return y22, h * y22
