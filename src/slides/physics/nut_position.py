"""Axial screw stiffness as a function of the nut position (thesis §3.1, §3.4.1).

The thesis takes the screw's stiffness as EA over a fixed "effective length" (Table 2.3),
yet its z axial mode moves from 121 to 145 Hz as the slide travels (Appendix A): the
loaded span of the screw is the distance from the axially fixed bearing to the nut.
"""

from __future__ import annotations

import numpy as np


def screw_span(nut_position, screw_length, fixed_end="motor_end"):
    """Screw length between the axially fixed bearing and the nut [m].

    Parameters
    ----------
    nut_position : array_like
        Distance of the nut from the screw's driven (motor) end [m].
    screw_length : float
        Screw length [m].
    fixed_end : {"motor_end", "far_end"}
        Where the axially fixed bearing sits.

    Examples
    --------
    >>> float(screw_span(0.2, 0.72, "far_end"))
    0.52
    """
    a = np.asarray(nut_position, float)
    if fixed_end == "motor_end":
        return a
    if fixed_end == "far_end":
        return screw_length - a
    raise ValueError(f"fixed_end must be 'motor_end' or 'far_end', got {fixed_end!r}")


def screw_stiffness_at_nut(
    axial_rigidity, nut_position, screw_length, supports, fixed_end="motor_end"
):
    """Axial stiffness of the screw seen by the nut [N/m].

    Parameters
    ----------
    axial_rigidity : float
        E A of the screw [N].
    nut_position : array_like
        Distance of the nut from the driven end [m], ``0 < a < L``.
    screw_length : float
        Screw length L [m].
    supports : str
        ``fixed-free``, ``fixed-supported``, ``supported-supported`` (one bearing takes
        the thrust) or ``fixed-fixed``.
    fixed_end : {"motor_end", "far_end"}
        The thrust bearing's end (ignored for ``fixed-fixed``).

    Returns
    -------
    ndarray
        ``EA / a_f`` with ``a_f`` the span from the fixed bearing to the nut; for
        ``fixed-fixed`` the two spans in parallel, ``EA / a + EA / (L - a)``.

    Notes
    -----
    A thrust load at the nut stretches only the screw between the nut and the bearing(s)
    that take the thrust (the axial-rigidity formulas of ball-screw catalogues; Altintas et al.,
    "Machine tool feed drives", CIRP Annals 60(2), 2011). Replaces the fixed
    ``EA / effective_length`` of thesis Table 2.3.

    Examples
    --------
    >>> ea = 210e9 * np.pi * 0.032**2 / 4
    >>> round(float(screw_stiffness_at_nut(ea, 0.5, 0.72, "fixed-supported")) / 1e6)
    338
    >>> round(float(screw_stiffness_at_nut(ea, 0.36, 0.72, "fixed-fixed")) / 1e6)
    938
    """
    a = np.asarray(nut_position, float)
    if supports == "fixed-fixed":
        return axial_rigidity / a + axial_rigidity / (screw_length - a)
    return axial_rigidity / screw_span(a, screw_length, fixed_end)


def thrust_ends_stiffness(
    axial_rigidity,
    nut_position,
    screw_length,
    supports,
    fixed_end="motor_end",
    *,
    support_stiffness,
    far_support_stiffness=None,
):
    """Axial stiffness from the machine frame to the screw at the nut [N/m].

    Parameters
    ----------
    axial_rigidity : float
        E A of the screw [N].
    nut_position : array_like
        Distance of the nut from the driven end [m], ``0 < a < L``.
    screw_length : float
        Screw length L [m].
    supports : str
        ``fixed-free``, ``fixed-supported``, ``supported-supported`` (one bearing takes
        the thrust) or ``fixed-fixed`` (a thrust bearing at each end).
    fixed_end : {"motor_end", "far_end"}
        The thrust bearing's end where one end takes it (ignored for ``fixed-fixed``).
    support_stiffness : float
        Axial stiffness of the thrust bearing with its housing (side plate) in series at
        the driven end, or at the one thrust end [N/m]; ``inf``: rigid.
    far_support_stiffness : float, optional
        The same at the far end of a ``fixed-fixed`` screw [N/m]; None: equal to
        ``support_stiffness``; 0: no thrust taken there (the one-end chain).

    Returns
    -------
    ndarray
        One thrust end: ``1 / (1/k_s + a_f/EA)`` with ``a_f`` the span from the thrust
        bearing to the nut. Both ends: each end's support in series with its own span,
        the two in parallel,
        ``1 / (1/k_s1 + a/EA) + 1 / (1/k_s2 + (L - a)/EA)``.

    Notes
    -----
    The axial-rigidity formulas of ball-screw catalogues (THK "Ball Screw" technical
    description, axial rigidity of the feed screw system: screw shaft, support bearing,
    nut and mounting in series; NSK "Precision Machine Components", screw shaft rigidity
    of fixed-fixed mounting with the two spans in parallel) and Altintas et al.,
    "Machine tool feed drives", CIRP Annals 60(2), 2011, §2. Each thrust bearing loads
    only its own span: the nut's force divides between the two ends in proportion to
    their stiffness. The nut itself is in series after this (thesis §2.2). With rigid
    supports both ends give :func:`screw_stiffness_at_nut`'s ``EA/a + EA/(L-a)``.

    Examples
    --------
    >>> ea = 210e9 * np.pi * 0.032**2 / 4
    >>> k = thrust_ends_stiffness(ea, 0.36, 0.72, "fixed-fixed", support_stiffness=1.5e9)
    >>> round(float(k) / 1e6)  # two halves of 0.36 m, each behind its 1.5e9 N/m bearing
    715
    >>> k1 = thrust_ends_stiffness(ea, 0.36, 0.72, "fixed-supported", support_stiffness=1.5e9)
    >>> round(float(k1) / 1e6)  # one of them
    357
    """
    a = np.asarray(nut_position, float)
    k1 = np.asarray(support_stiffness, float)
    k2 = k1 if far_support_stiffness is None else np.asarray(far_support_stiffness, float)
    with np.errstate(divide="ignore"):  # a rigid support (inf) or none (0)
        near = 1.0 / (1.0 / k1 + screw_span(a, screw_length, fixed_end) / axial_rigidity)
        if supports != "fixed-fixed":
            return near
        near = 1.0 / (1.0 / k1 + a / axial_rigidity)
        far = 1.0 / (1.0 / k2 + (screw_length - a) / axial_rigidity)
    return near + far
