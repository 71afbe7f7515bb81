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
