"""Hydrostatic bearing stiffness and damping, thesis eq. 1.1-1.8.

Eq. 1.1 uses a symbol ``b`` that the thesis never defines; from fig. 1.6 it is the
bearing width ``W``, which is what these functions use.
"""

from __future__ import annotations


def effective_area(length, width, wall):
    """A_e = (L - d)(W - d) [m^2] (eq. 1.1, with the undefined ``b`` read as W)."""
    return (length - wall) * (width - wall)


def bearing_force(recess_pressure, area):
    """Nominal bearing force F = R_p A_e [N] (eq. 1.2)."""
    return recess_pressure * area


def outflow_length(length, width, wall):
    """L_of = 2L + 2W - 4d [m] (eq. 1.3)."""
    return 2 * length + 2 * width - 4 * wall


def outflow_resistance(viscosity, wall, outflow_len, gap):
    """R = 12 eta d / (L_of t^3) [Pa s/m^3] (eq. 1.4)."""
    return 12 * viscosity * wall / (outflow_len * gap**3)


def volume_flow(recess_pressure, resistance):
    """q = R_p / R [m^3/s] (eq. 1.5)."""
    return recess_pressure / resistance


def out_of_plane_stiffness(force, gap, pressure_ratio):
    """lambda = 3 F / t (1 - beta) [N/m] (eq. 1.6)."""
    return 3 * force / gap * (1 - pressure_ratio)


def out_of_plane_damping(area, pump_pressure, flow, pressure_ratio):
    """C_oop = A_e^2 P_p / q beta (1 - beta) [N s/m] (eq. 1.7)."""
    return area**2 * pump_pressure / flow * pressure_ratio * (1 - pressure_ratio)


def in_plane_damping(length, width, wall, gap, viscosity):
    """C_ip = (2 L d + 2 (W - 2d) d) / t eta [N s/m] (eq. 1.8)."""
    return (2 * length * wall + 2 * (width - 2 * wall) * wall) / gap * viscosity


def bearing(length, width, wall, gap, pump_pressure, pressure_ratio, viscosity):
    """All of eq. 1.1-1.8 for one bearing pad; returns a dict of SI values.

    Examples
    --------
    >>> b = bearing(0.1, 0.1, 0.01, 20e-6, 5e6, 0.5, 0.03)
    >>> round(b["stiffness"] / 1e9, 2)
    1.52
    """
    a = effective_area(length, width, wall)
    rp = pump_pressure * pressure_ratio
    f = bearing_force(rp, a)
    lof = outflow_length(length, width, wall)
    r = outflow_resistance(viscosity, wall, lof, gap)
    q = volume_flow(rp, r)
    return {
        "effective_area": a,
        "force": f,
        "outflow_length": lof,
        "resistance": r,
        "flow": q,
        "stiffness": out_of_plane_stiffness(f, gap, pressure_ratio),
        "damping_out_of_plane": out_of_plane_damping(a, pump_pressure, q, pressure_ratio),
        "damping_in_plane": in_plane_damping(length, width, wall, gap, viscosity),
    }
