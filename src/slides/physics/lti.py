"""A small rational transfer function: exact polynomials, fast vectorised evaluation.

The two-mass plant's transfers are :class:`Rational` objects; ``.frf(omega)`` evaluates one on
a frequency grid with numpy (no python-control overhead) and ``.tf()`` returns the
same transfer as a ``control.TransferFunction``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _trim(p: np.ndarray) -> np.ndarray:
    p = np.atleast_1d(np.asarray(p, dtype=float))
    nz = np.flatnonzero(p != 0)
    return p[nz[0] :] if nz.size else np.zeros(1)


@dataclass(frozen=True, eq=False)
class Rational:
    """num(s)/den(s), coefficients highest power first."""

    num: np.ndarray
    den: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "num", _trim(self.num))
        object.__setattr__(self, "den", _trim(self.den))
        if not self.den.any():
            raise ValueError("zero denominator")

    def __call__(self, s):
        s = np.asarray(s, dtype=complex)
        return np.polyval(self.num, s) / np.polyval(self.den, s)

    def frf(self, omega):
        """Frequency response at ``s = j omega`` [rad/s]."""
        return self(1j * np.asarray(omega, dtype=float))

    def tf(self):
        """The same transfer as a ``control.TransferFunction``."""
        import control

        return control.tf(self.num, self.den)

    def __mul__(self, other):
        if isinstance(other, int | float):
            return Rational(self.num * other, self.den)
        return Rational(np.polymul(self.num, other.num), np.polymul(self.den, other.den))

    __rmul__ = __mul__

    def __add__(self, other):
        if isinstance(other, int | float):
            other = Rational([other], [1.0])
        num = np.polyadd(np.polymul(self.num, other.den), np.polymul(other.num, self.den))
        return Rational(num, np.polymul(self.den, other.den))

    def inv(self):
        return Rational(self.den, self.num)

    def poles(self):
        return np.roots(self.den)

    def zeros(self):
        return np.roots(self.num)


def s_power(n: int) -> Rational:
    """s**n as a Rational (n may be negative)."""
    if n >= 0:
        return Rational(np.r_[1.0, np.zeros(n)], [1.0])
    return Rational([1.0], np.r_[1.0, np.zeros(-n)])
