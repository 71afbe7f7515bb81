"""The thesis's continuous disturbance model, eq. 2.11-2.16 (§2.3.2, after [21]).

The two-mass plant of fig. 1.18 in its translational equivalent (force ``F1 = T 2 pi / l``
on the equivalent rotary mass ``m1``, shaft position ``x1 = phi l / (2 pi)``, disturbing
force ``F2`` on the slide mass ``m2``, slide position ``x2``), a continuous PI speed loop
on ``dx1/dt`` and a P position loop on ``x2``; no delays, holds, filters or current loop.
The sampled cascade with the same force input is :mod:`slides.analyses.disturbance`.

Eq. 2.16 as printed
-------------------
The thesis prints ``L = (k_vp + k_vi) / s (G11 s + G21 k_px)``. ``k_vp`` [N s/m] and
``k_vi`` [N/m] cannot be added, and a PI speed controller is ``k_vp + k_vi / s``; the
numerator of eq. 2.11 carries ``(k_vp s + k_vi) = s (k_vp + k_vi / s)``, i.e. the PI
times the ``s`` that turns ``x1`` into the measured speed. The loop gain of the cascade
broken at the torque is therefore

    ``L = (k_vp + k_vi / s) (G11 s + G21 k_px)``

(speed feedback ``s x1`` through ``G11``, position feedback ``k_px x2`` through ``G21``;
:func:`thesis_loop`). The printed form is not a typesetting variant of a meaningful
loop (it is dimensionally inconsistent), so no function reproduces it. With this
``L`` eq. 2.11 is exact for the continuous cascade; the tests check it against an
independent python-control interconnection. ``G11 G23 - G13 G21 = 1 / aa`` (a 2 x 2
receptance determinant of a free-free two-mass system), so eq. 2.11 is also
``(G23 + (k_vp s + k_vi) / aa) / (1 + L)``.

Gains in the thesis's frame
---------------------------
slides' gains are rotational: ``kvp`` [N m s/rad] from motor-speed error [rad/s] to
torque [N m], ``Tn`` [s], ``kxp`` [1/s] from slide-position error [m] to a linear speed
setpoint [m/s] (turned into a motor-speed setpoint by ``2 pi / l``). With ``F1 = g T``
and ``x1 = phi / g``, ``g = 2 pi / l``: ``k_vp = g^2 kvp`` [N s/m],
``k_vi = k_vp / Tn`` [N/m], ``k_px = kxp`` [1/s] (:func:`translational_gains`).
"""

from __future__ import annotations

import numpy as np

from slides.physics import drive


def thesis_plant(s, *, m1, m2, k, c) -> dict[str, np.ndarray]:
    """Eq. 2.12-2.15: receptances of the free two-mass drive (fig. 1.18) [m/N].

    Parameters
    ----------
    s : array_like
        Complex frequency [rad/s], nonzero.
    m1 : float
        Equivalent rotary mass, eq. 1.31 [kg].
    m2 : float
        Translating mass [kg].
    k : float
        Axial stiffness [N/m].
    c : float
        Nut damping [N s/m].

    Returns
    -------
    dict
        ``aa`` (eq. 2.12) [kg^2/s^4], ``G11 = x1/F1`` (2.13), ``G21 = x2/F1`` and
        ``G13 = x1/F2`` (2.14), ``G23 = x2/F2`` (2.15) [m/N].

    Examples
    --------
    >>> g = thesis_plant(2j * np.pi * 1e-3, m1=1500.0, m2=350.0, k=1.6e8, c=1.5e4)
    >>> round(float(abs(g["G23"] * (2j * np.pi * 1e-3) ** 2 * 1850.0)), 6)  # rigid body
    1.0
    """
    s = np.asarray(s, complex)
    num_x1, num_x2, den = drive.two_mass_polynomials(m1, m2, k, c)
    aa = np.polyval(den, s)
    g21 = np.polyval(num_x2, s) / aa
    return {
        "aa": aa,
        "G11": np.polyval(num_x1, s) / aa,
        "G21": g21,
        "G13": g21,
        "G23": (m1 * s**2 + c * s + k) / aa,
    }


def translational_gains(*, kvp, tn, kxp, lead) -> tuple[float, float, float]:
    """slides' rotational gains in the thesis's translational frame.

    Parameters
    ----------
    kvp : float
        Speed-loop proportional gain [N m s/rad].
    tn : float
        Speed-loop reset time [s].
    kxp : float
        Position-loop gain [1/s].
    lead : float
        Screw lead [m].

    Returns
    -------
    k_vp, k_vi, k_px : float
        ``(2 pi / l)^2 kvp`` [N s/m], ``k_vp / Tn`` [N/m], ``kxp`` [1/s].

    Examples
    --------
    >>> kvp, kvi, kpx = translational_gains(kvp=1.0, tn=0.01, kxp=90.0, lead=2 * np.pi)
    >>> (kvp, kvi, kpx)
    (1.0, 100.0, 90.0)
    """
    g = drive.rotation_per_translation(lead)
    k_vp = g * g * kvp
    return float(k_vp), float(k_vp / tn), float(kxp)


def thesis_loop(s, *, m1, m2, k, c, kvp, kvi, kxp):
    """Eq. 2.16 corrected: ``L = (k_vp + k_vi / s)(G11 s + G21 k_px)`` [-].

    The printed ``(k_vp + k_vi) / s`` is dimensionally inconsistent (module docstring).
    Gains in the translational frame (:func:`translational_gains`): ``kvp`` [N s/m],
    ``kvi`` [N/m], ``kxp`` [1/s].
    """
    s = np.asarray(s, complex)
    g = thesis_plant(s, m1=m1, m2=m2, k=k, c=c)
    return (kvp + kvi / s) * (g["G11"] * s + g["G21"] * kxp)


def thesis_compliance(s, *, m1, m2, k, c, kvp, kvi, kxp):
    """Eq. 2.11 with the corrected eq. 2.16: slide force -> slide position [m/N].

    Parameters
    ----------
    s : array_like
        Complex frequency [rad/s], nonzero.
    m1, m2, k, c : float
        Two-mass parameters [kg], [kg], [N/m], [N s/m].
    kvp, kvi, kxp : float
        Translational gains [N s/m], [N/m], [1/s] (:func:`translational_gains`).

    Returns
    -------
    ndarray
        ``TF_dr = (G23 + (k_vp s + k_vi)(G11 G23 - G13 G21)) / (1 + L)`` [m/N].

    Notes
    -----
    At low frequency ``TF_dr -> (1 + k_vi / k) s / (k_vi k_px)``: the integral action
    rejects a static force completely, and the compliance rises at +20 dB/decade with
    ``1 / (k_vi k_px)``; above the axial mode it follows the plant, ``G23 -> 1/(m2 s^2)``.

    Examples
    --------
    >>> s = 2j * np.pi * 0.01
    >>> c = thesis_compliance(s, m1=1500.0, m2=350.0, k=1.6e8, c=1.5e4,
    ...                       kvp=2e5, kvi=3e7, kxp=90.0)
    >>> round(float(abs(c) / abs((1 + 3e7 / 1.6e8) * s / (3e7 * 90.0))), 3)
    1.0
    """
    s = np.asarray(s, complex)
    g = thesis_plant(s, m1=m1, m2=m2, k=k, c=c)
    loop = (kvp + kvi / s) * (g["G11"] * s + g["G21"] * kxp)
    num = g["G23"] + (kvp * s + kvi) * (g["G11"] * g["G23"] - g["G13"] * g["G21"])
    return num / (1.0 + loop)
