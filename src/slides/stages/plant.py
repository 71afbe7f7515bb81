"""Plant stage: the transfers of one axis as exact rationals (FRF and control.tf).

Conventions: motor torque T [N m], motor angle phi [rad], slide position x2 [m].
The two-mass model of §1.7 works on the translational equivalent: force
F = T 2 pi / l on the shaft, shaft position x1 = phi l / (2 pi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from slides.physics import drive
from slides.physics.lti import Rational
from slides.stages.mechanics import AxisMechanics


@dataclass(frozen=True)
class PlantResult:
    """Plant transfers of one axis.

    Attributes
    ----------
    force_to_shaft : Rational
        Eq. 1.32, F -> x1 [m/N].
    shaft_to_slide : Rational
        Eq. 1.37, x1 -> x2 [-].
    torque_to_angle : Rational
        T -> phi [rad/(N m)], eq. 1.32 scaled by (2 pi / l)^2; effects may add modes
        (eq. 1.36).
    angle_to_slide : Rational
        phi -> x2 [m/rad] = l/(2 pi) * eq. 1.37.
    torque_to_slide : Rational
        T -> x2 [m/(N m)].
    """

    force_to_shaft: Rational
    shaft_to_slide: Rational
    torque_to_angle: Rational
    angle_to_slide: Rational
    torque_to_slide: Rational
    extra_modes: tuple = field(default_factory=tuple)

    def angle(self, s):
        """T -> phi at complex ``s`` [rad/(N m)], with every effect's contribution.

        The closed loop uses only this and :meth:`slide`, so an effect may replace the
        plant with any model that evaluates at complex ``s`` (rational, modal, FE).
        """
        s = np.asarray(s, dtype=complex)
        out = self.torque_to_angle(s)
        for alpha, xi, w in self.extra_modes:
            out = out + alpha / (s**2 + 2 * xi * w * s + w**2)
        return out

    def slide(self, s):
        """phi -> x2 at complex ``s`` [m/rad]."""
        return self.angle_to_slide(s)

    def resonances(self) -> np.ndarray:
        """|pole| and |zero| frequencies [rad/s] where a Nyquist contour needs more points."""
        roots = np.r_[self.torque_to_angle.poles(), self.torque_to_angle.zeros()]
        extra = [w for _, _, w in self.extra_modes]
        w = np.abs(np.r_[roots, extra])
        return np.unique(w[w > 0])

    @property
    def torque_to_speed(self) -> Rational:
        """T -> d(phi)/dt [rad/(s N m)]."""
        return self.torque_to_angle * Rational([1.0, 0.0], [1.0])

    def angle_frf(self, omega):
        """T -> phi on ``omega`` [rad/s], including any modal extension terms."""
        return self.angle(1j * np.asarray(omega, float))


def plant(mech: AxisMechanics) -> PlantResult:
    """Two-mass plant of eq. 1.32 / 1.37 for ``mech``."""
    num, den = drive.force_to_shaft_position(mech.m1, mech.m2, mech.k, mech.c)
    f2x1 = Rational(num, den)
    n37, d37 = drive.shaft_to_slide_position(mech.m2, mech.k, mech.c)
    x1x2 = Rational(n37, d37)
    g = 2 * math.pi / mech.lead  # [rad/m]
    t2phi = f2x1 * (g * g)  # T -> F is *g, x1 -> phi is *g
    phi2x2 = x1x2 * (1.0 / g)
    t2x2 = Rational(np.array([mech.c, mech.k]) * g, den)
    return PlantResult(
        force_to_shaft=f2x1,
        shaft_to_slide=x1x2,
        torque_to_angle=t2phi,
        angle_to_slide=phi2x2,
        torque_to_slide=t2x2,
    )


def current_loop_tf(bandwidth: float) -> Rational:
    """Eq. 2.4, 1 / (tau s + 1) with tau = 1 / (2 pi f_bw)."""
    return Rational([1.0], [1.0 / (2 * math.pi * bandwidth), 1.0])


def modal_extension(p: PlantResult, modes) -> PlantResult:
    """Eq. 1.36: add torsional modes ``(alpha, xi, omega)`` to torque -> angle."""
    from dataclasses import replace

    return replace(p, extra_modes=tuple(p.extra_modes) + tuple(modes))


def substructured(mech: AxisMechanics, y22b, y32b, omega):
    """Eq. 2.5: Y31 = Y32B (Y22A + Y22B)^-1 Y21A on ``omega``, force on the shaft in.

    Parameters
    ----------
    mech : AxisMechanics
    y22b, y32b : callable or array_like
        Substructure B receptances (slide at the nut; tool from the nut) [m/N], either
        callables of ``s`` or arrays on ``omega``.
    omega : array_like
        Frequencies [rad/s].

    Returns
    -------
    ndarray
        F -> tool position [m/N]; multiply by 2 pi / l for motor torque in.
    """
    s = 1j * np.asarray(omega, float)
    n21, n22, den = drive.substructure_a(mech.m1, mech.m2a, mech.k, mech.c)
    y21a = np.polyval(n21, s) / np.polyval(den, s)
    y22a = np.polyval(n22, s) / np.polyval(den, s)
    b22 = y22b(s) if callable(y22b) else np.asarray(y22b)
    b32 = y32b(s) if callable(y32b) else np.asarray(y32b)
    return b32 / (y22a + b22) * y21a
