"""Interrupted-cut force (thesis §3.5, eq. 3.3/3.4): a rectangular pulse train and its spectrum.

A tool cutting a workpiece with ``N`` interruptions per revolution is in contact for the
fraction ``d`` of every interruption period ``1 / (N f_s)`` (``f_s`` the spindle frequency)
with the force ``F0``, and out of contact for the rest. The force is a rectangular pulse
train of fundamental frequency ``f = N f_s``; its Fourier series is eq. 3.3 with the
coefficients of eq. 3.4.

Everything here is SI: forces [N], spindle speeds [rad/s], frequencies [Hz] where the
name says so.
"""

from __future__ import annotations

import numpy as np

from slides.errors import ValidationError


class OperatingPointError(ValidationError):
    """A cutting or turning operating point is out of range (speed, force, contact, geometry)."""

    code = "E105"


def check_positive(value, name: str, unit: str) -> np.ndarray:
    """``value`` as a float array, or :class:`OperatingPointError` naming ``name``.

    Examples
    --------
    >>> check_positive(15.0, "force", "N").item()
    15.0
    """
    a = np.asarray(value, dtype=float)
    if a.size == 0 or not np.all(np.isfinite(a)) or np.any(a <= 0):
        bad = a[~(np.isfinite(a) & (a > 0))] if a.size else a
        shown = f"{bad.flat[0]:g} {unit}" if bad.size else "nothing"
        raise OperatingPointError(f"must be positive, got {shown}", field=name)
    return a


def check_contact(contact) -> float:
    """The contact fraction ``d`` as a float in (0, 1], or :class:`OperatingPointError`."""
    d = float(contact)
    if not (np.isfinite(d) and 0.0 < d <= 1.0):
        raise OperatingPointError(f"must lie in (0, 1], got {d:g}", field="contact")
    return d


def check_interruptions(interruptions) -> int:
    """The number of interruptions per revolution as an int >= 1."""
    n = int(interruptions)
    if n != interruptions or n < 1:
        raise OperatingPointError(
            f"must be a whole number >= 1, got {interruptions!r}", field="interruptions"
        )
    return n


def pulse_train_coefficients(harmonics, *, force, contact):
    """Cosine-series amplitudes of the interrupted-cut force, eq. 3.3/3.4 [N].

    Parameters
    ----------
    harmonics : array_like of int
        Harmonic orders ``n`` >= 0 of the interruption frequency ``f = N f_s``.
    force : float
        Force while the tool is in contact, ``F0`` [N].
    contact : float
        Fraction of each interruption period in contact, ``d`` in (0, 1] [-].

    Returns
    -------
    ndarray
        ``A_n`` [N]: ``A_0 = F0 d`` (the mean), ``A_n = 2 F0 / (n pi) sin(n pi d)
        = 2 F0 d sinc(n d)`` for ``n >= 1``, with ``sinc(x) = sin(pi x) / (pi x)``.
        Signed: a harmonic whose sine lobe is negative is in antiphase.

    Notes
    -----
    With the pulse centred on ``t = 0`` (contact for ``|t| < d / (2 f)`` in every period
    ``1 / f``) the force is even in ``t`` and eq. 3.3 holds:
    ``F(t) = F0 d + sum_{n>=1} A_n cos(2 pi n f t)``, ``A_n = 2 f int F(t) cos(2 pi n f t)
    dt`` over one period ``= 2 f F0 [sin(2 pi n f t) / (2 pi n f)]_{-d/2f}^{d/2f}
    = 2 F0 sin(n pi d) / (n pi)``, which is eq. 3.4 (printed there as ``A_0``; it is
    ``A_n``). Shifting the pulse in time changes only the phases, not ``|A_n|``.
    For ``d = 1`` (uninterrupted cut) every ``A_n`` with ``n >= 1`` vanishes; for
    ``d = 1/2`` the even harmonics vanish. ``|A_n| <= 2 F0 / (n pi)``: the spectrum
    decays as ``1 / n``.

    Examples
    --------
    >>> a = pulse_train_coefficients([0, 1, 2, 3], force=15.0, contact=0.5)
    >>> [round(float(x), 4) for x in a]
    [7.5, 9.5493, 0.0, -3.1831]
    """
    n = np.asarray(harmonics)
    if np.any(n < 0) or np.any(n != np.round(n)):
        raise ValueError("harmonics must be whole numbers >= 0")
    f0 = float(check_positive(force, "force", "N"))
    d = check_contact(contact)
    out = 2.0 * f0 * d * np.sinc(n * d)
    return np.where(n == 0, f0 * d, out)


def pulse_train(t, *, force, contact, frequency):
    """The interrupted-cut force itself, ``F0`` in contact and 0 out of it [N].

    Parameters
    ----------
    t : array_like
        Time [s].
    force : float
        ``F0`` [N].
    contact : float
        ``d`` in (0, 1] [-].
    frequency : float
        Interruption frequency ``f = N f_s`` [Hz].

    Returns
    -------
    ndarray
        ``F(t)`` [N], the pulse centred on ``t = 0`` as in :func:`pulse_train_coefficients`.

    Examples
    --------
    >>> pulse_train([0.0, 0.3, 0.5], force=15.0, contact=0.5, frequency=1.0).tolist()
    [15.0, 0.0, 0.0]
    """
    f0 = float(check_positive(force, "force", "N"))
    d = check_contact(contact)
    fr = float(check_positive(frequency, "frequency", "Hz"))
    phase = np.mod(np.asarray(t, float) * fr + 0.5, 1.0) - 0.5  # in [-1/2, 1/2)
    return np.where(np.abs(phase) < d / 2 - 1e-15, f0, 0.0) if d < 1 else np.full_like(phase, f0)


def interruption_frequency(spindle_speed, interruptions):
    """Fundamental of the cutting force, ``f = N Omega / (2 pi)`` [Hz].

    Parameters
    ----------
    spindle_speed : array_like
        Spindle speed ``Omega`` [rad/s].
    interruptions : int
        Interruptions per revolution ``N`` [-] (4 in the thesis's experiment, §3.5).

    Examples
    --------
    >>> round(float(interruption_frequency(2 * np.pi * 25.0, 4)), 6)  # 1500 rpm
    100.0
    """
    n = check_interruptions(interruptions)
    return n * np.asarray(spindle_speed, float) / (2 * np.pi)
