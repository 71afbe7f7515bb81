"""Frequency-domain blocks of a sampled P-PI cascade, exact in s (no Pade).

All functions take a complex frequency ``s`` [rad/s] (``1j*omega`` on the imaginary
axis, anything else on a Nyquist indentation) and broadcast over array parameters,
so a whole grid of candidate gains is evaluated in one call.
"""

from __future__ import annotations

import numpy as np


def delay(s, t):
    """Dead time e^{-s T} [-]."""
    return np.exp(-s * t)


def zoh(s, t):
    """Zero-order hold of period T, (1 - e^{-sT}) / (sT) [-]; 1 at s = 0."""
    st = s * t
    small = np.abs(st) < 1e-8
    safe = np.where(small, 1.0, st)
    return np.where(small, 1.0 - st / 2, -np.expm1(-safe) / safe)


def backward_difference(s, t):
    """Euler backward difference of a sampled signal, (1 - e^{-sT}) / T [1/s].

    Applied to the motor angle it gives the measured speed (thesis §2.3.1).
    """
    return -np.expm1(-s * t) / t


def discrete_pi(s, kp, tn, t):
    """PI with a backward-Euler integrator at period T: kp (1 + T / (Tn (1 - z^-1))).

    Parameters
    ----------
    s : array_like
        Complex frequency [rad/s].
    kp : array_like
        Proportional gain (units of the loop).
    tn : array_like
        Integral (reset) time [s].
    t : float
        Controller period [s].
    """
    zinv = np.exp(-s * t)
    return kp * (1.0 + t / (tn * (1.0 - zinv)))


def first_order_lag(s, bandwidth):
    """1 / (tau s + 1) with tau = 1 / (2 pi f_bw) (eq. 2.4)."""
    return 1.0 / (s / (2 * np.pi * bandwidth) + 1.0)


def pt2(s, frequency, damping):
    """w^2 / (s^2 + 2 zeta w s + w^2) with w = 2 pi f."""
    w = 2 * np.pi * frequency
    return w**2 / (s**2 + 2 * damping * w * s + w**2)


def notch(s, frequency, bandwidth, depth_db):
    """Band-stop (s^2 + 2 zeta_z w s + w^2) / (s^2 + 2 zeta_p w s + w^2).

    ``zeta_p = bandwidth / (2 f)`` sets the -3 dB width, ``zeta_z = zeta_p 10^(depth/20)``
    the depth at the centre frequency.
    """
    w = 2 * np.pi * frequency
    zp = bandwidth / (2 * frequency)
    zz = zp * 10 ** (depth_db / 20)
    return (s**2 + 2 * zz * w * s + w**2) / (s**2 + 2 * zp * w * s + w**2)


def sampled_hold(s, t_hold, t_sample):
    """A hold of period Th read by a controller sampling at Ts = Th / N [-].

    ``(1/N) sum_{i<N} e^{-s i Ts}``, which equals ZOH_Th / ZOH_Ts: the speed controller
    re-samples the position controller's held output every Ts, so the staircase it
    sees lags by (Th - Ts)/2, not Th/2. Written as the finite sum because the ratio
    is 0/0 at multiples of the sampling frequency.

    Notes
    -----
    Found by the multirate time-domain check (:mod:`slides.verify.timesim`): with a
    plain ZOH_Th the frequency-domain model lagged by half a speed period, 10.7 deg
    at 475 Hz for 1 kHz / 8 kHz clocks.

    Examples
    --------
    >>> s = 1j * 2 * np.pi * 100.0
    >>> bool(np.isclose(sampled_hold(s, 1e-3, 1.25e-4), zoh(s, 1e-3) / zoh(s, 1.25e-4)))
    True
    """
    n = int(round(t_hold / t_sample))
    if n < 1 or abs(n * t_sample - t_hold) > 1e-9 * t_hold:
        raise ValueError("the hold period must be an integer multiple of the sampling period")
    s = np.asarray(s)
    den = -np.expm1(-s * t_sample)  # geometric series: (1 - z^-N) / (N (1 - z^-1))
    near = np.abs(den) < 1e-3
    out = -np.expm1(-s * t_hold) / (n * np.where(near, 1.0, den))
    if np.any(near):
        i = np.arange(n) * t_sample
        if s.ndim == 0:
            return np.mean(np.exp(-np.multiply.outer(s, i)), axis=-1)
        out[near] = np.mean(np.exp(-np.multiply.outer(s[near], i)), axis=-1)  # only there
    return out
