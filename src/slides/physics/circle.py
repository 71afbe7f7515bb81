"""Eccentric turning (thesis §4.2, eq. 4.3) and the least-squares circle of a contour.

The workpiece turns at constant speed; the x axis holds the tool at the distance
``P(theta)`` from the spindle axis so that the tool cuts a circle of radius ``R`` whose
centre lies at the distance ``d`` from the spindle axis. A realised contour is judged
by its least-squares circle (ISO 12181's LSCI reference): radius, midpoint,
eccentricity, and the peak-to-peak radial deviation from that circle (roundness).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def eccentric_setpoint(theta, *, radius, eccentricity):
    """Tool distance from the spindle axis cutting an eccentric circle, eq. 4.3 [m].

    Parameters
    ----------
    theta : array_like
        Workpiece angle ``omega t`` [rad].
    radius : float
        Radius ``R`` of the circle to cut [m] (5000 um in §4.2).
    eccentricity : float
        Distance ``d`` of its centre from the spindle axis [m] (100 um), ``0 <= d < R``.

    Returns
    -------
    ndarray
        ``P = -d cos(theta) + sqrt(R^2 - d^2 sin^2(theta))`` [m].

    Notes
    -----
    The point at angle ``theta`` and distance ``P`` from the spindle axis,
    ``P (cos theta, sin theta)``, lies on the circle of radius ``R`` about ``(-d, 0)``:
    ``P^2 + 2 P d cos(theta) + d^2 = R^2`` has the positive root eq. 4.3. The
    setpoint midpoint is therefore at ``(-d, 0)``, angle 180 deg (Table 4.3).

    Examples
    --------
    >>> p = eccentric_setpoint(np.array([0.0, np.pi]), radius=5e-3, eccentricity=1e-4)
    >>> [round(float(v) * 1e6, 6) for v in p]
    [4900.0, 5100.0]
    """
    th = np.asarray(theta, float)
    r, d = float(radius), float(eccentricity)
    if not (0.0 <= d < r):
        raise ValueError(f"expected 0 <= eccentricity < radius, got d = {d:g} m, R = {r:g} m")
    return -d * np.cos(th) + np.sqrt(r * r - (d * np.sin(th)) ** 2)


@dataclass(frozen=True)
class Circle:
    """A circle: centre ``(x, y)`` [m] and ``radius`` [m]."""

    x: float
    y: float
    radius: float

    @property
    def eccentricity(self) -> float:
        """Distance of the centre from the origin (the spindle axis) [m]."""
        return float(np.hypot(self.x, self.y))

    @property
    def angle(self) -> float:
        """Angular position of the centre in [0, 2 pi) [rad] (Table 4.3 "midpoint angle")."""
        return float(np.mod(np.arctan2(self.y, self.x), 2 * np.pi))


def kasa_fit(x, y) -> Circle:
    """Algebraic least-squares circle (Kasa 1976) through points ``(x, y)`` [m].

    Parameters
    ----------
    x, y : array_like
        Point coordinates [m], at least three points not on a line.

    Returns
    -------
    Circle

    Notes
    -----
    Minimises ``sum (x^2 + y^2 + D x + E y + F)^2``, linear in ``(D, E, F)``: centre
    ``(-D/2, -E/2)``, radius ``sqrt(D^2/4 + E^2/4 - F)``. Exact for points on a circle;
    for noisy or partial arcs it is biased towards smaller radii, which the geometric
    refinement of :func:`circle_fit` removes. The points are centred on their mean first
    (the normal equations of raw coordinates lose digits when the offset is large).
    I. Kasa, "A circle fitting procedure and its error analysis", IEEE Trans. Instrum.
    Meas. 25(1), 1976.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 7)[:-1]
    >>> c = kasa_fit(1 + 2 * np.cos(t), -3 + 2 * np.sin(t))
    >>> [round(v, 12) for v in (c.x, c.y, c.radius)]
    [1.0, -3.0, 2.0]
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.size < 3:
        raise ValueError("a circle fit needs at least three points")
    mx, my = x.mean(), y.mean()
    u, v = x - mx, y - my
    a = np.column_stack([u, v, np.ones_like(u)])
    (d, e, f), *_ = np.linalg.lstsq(a, -(u * u + v * v), rcond=None)
    cx, cy = -d / 2, -e / 2
    return Circle(float(cx + mx), float(cy + my), float(np.sqrt(cx * cx + cy * cy - f)))


def circle_fit(x, y, *, iterations: int = 50, tolerance: float = 1e-15) -> Circle:
    """Geometric least-squares circle: Kasa's fit refined by Gauss-Newton [m].

    Parameters
    ----------
    x, y : array_like
        Point coordinates [m].
    iterations : int
        Maximum Gauss-Newton steps.
    tolerance : float
        Stop when a step moves centre and radius by less than this fraction of the
        radius [-].

    Returns
    -------
    Circle
        The circle minimising ``sum (|p_i - c| - R)^2``.

    Notes
    -----
    Residual ``r_i = |p_i - c| - R``; its Jacobian rows are
    ``(-(x_i - x_c)/rho_i, -(y_i - y_c)/rho_i, -1)``. Starting from Kasa's circle, which
    is already within the squared relative roundness error of the answer, a few steps
    converge to rounding.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 9)[:-1]
    >>> c = circle_fit(-1e-4 + 5e-3 * np.cos(t), 5e-3 * np.sin(t))
    >>> [round(v * 1e6, 9) for v in (c.x, c.y, c.radius)]
    [-100.0, 0.0, 5000.0]
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    c = kasa_fit(x, y)
    mx, my = x.mean(), y.mean()
    u, v = x - mx, y - my
    p = np.array([c.x - mx, c.y - my, c.radius])
    for _ in range(iterations):
        du, dv = u - p[0], v - p[1]
        rho = np.hypot(du, dv)
        res = rho - p[2]
        jac = np.column_stack([-du / rho, -dv / rho, -np.ones_like(rho)])
        step, *_ = np.linalg.lstsq(jac, -res, rcond=None)
        p = p + step
        if np.max(np.abs(step)) <= tolerance * p[2]:
            break
    return Circle(float(p[0] + mx), float(p[1] + my), float(p[2]))


def radial_deviation(x, y, circle: Circle):
    """Distance of each point from ``circle``'s centre minus its radius [m].

    The peak-to-peak of this is the roundness error of the contour with respect to
    its least-squares circle (Table 4.3, fig. 4.16).

    Examples
    --------
    >>> radial_deviation([3.0, 0.0], [0.0, 1.0], Circle(0.0, 0.0, 2.0)).tolist()
    [1.0, -1.0]
    """
    return np.hypot(np.asarray(x, float) - circle.x, np.asarray(y, float) - circle.y) - (
        circle.radius
    )
