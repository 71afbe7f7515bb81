"""Cutting-force spectrum and spindle-speed advice (thesis §2.3.2, §3.5).

An interrupted cut with ``N`` interruptions per revolution, contact fraction ``d`` and
force ``F0`` excites the axis with the harmonics ``A_n`` of eq. 3.3/3.4
(:func:`slides.physics.cutting.pulse_train_coefficients`) at ``n N Omega / (2 pi)``. In
steady state each harmonic displaces the slide by ``|C(j n N Omega)| |A_n|``, ``C`` the
dynamic compliance (:mod:`slides.analyses.disturbance`).

Slide error at a spindle speed
------------------------------
``error = sum_{n >= 1} |C(j n N Omega)| |A_n|`` [m], the **magnitude sum** over the
harmonics. It bounds the largest excursion of the slide about its mean position for
any phase relation of the harmonics, so it stays a safe bound when the interruptions
are unevenly spaced or the phases of ``C`` are uncertain (the model's phase above the
position loop's bandwidth is the least certain part); for a single dominant harmonic
it is that harmonic's amplitude. The RMS ``sqrt(sum |C|^2 |A_n|^2 / 2)`` is reported
too (the measure of §3.5's spectra, which see each harmonic separately); it is at most
the magnitude sum. The mean force ``A_0 = F0 d`` is left out: the speed loop's integral
action rejects a static force completely (the compliance is 0 at 0 Hz).

The series is truncated at ``f_max`` (default: just below half the speed clock, where
the quasi-continuous loop model ends): by default every harmonic up to ``f_max`` of the
slowest speed is kept (at most ``MAX_HARMONICS``), or the first ``harmonics`` orders. ``|A_n| <= 2 F0 / (n
pi)`` and above the axial mode ``|C| -> 1 / (m2 w^2)``, so the remainder decays as
``n^-3``.

Advice
------
A speed is *acceptable* when its error is at most the threshold (default
``factor`` = 2 times the smallest error on the map, or a given threshold [m]) and, with
``avoid_bands`` (by default the compliance's high-compliance bands: within 6 dB of its
peak, which holds region 2 around the axial mode), no *significant* harmonic
(``|A_n| >= significance * max |A_n|``) falls inside them (thesis §2.3.2:
"a spindle speed should be chosen such that the spindle frequency and its higher
orders do not coincide with the second region"). Contiguous acceptable speeds form the
recommended windows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slides.physics import cutting
from slides.physics.cutting import OperatingPointError
from slides.physics.disturbance import thesis_compliance, translational_gains

#: cap on the number of harmonics kept when they are counted up to f_max
MAX_HARMONICS = 2000
#: default threshold factor over the smallest error on the map
FACTOR = 2.0
#: a harmonic is significant at this fraction of the largest one
SIGNIFICANCE = 0.1


@dataclass(frozen=True)
class SpindleMap:
    """Slide error over spindle speed and the recommended speed windows.

    Attributes
    ----------
    speeds : ndarray
        Spindle speeds [rad/s], ascending.
    error : ndarray
        Magnitude sum of the harmonic displacements [m] (module docstring).
    rms : ndarray
        RMS of the vibration [m].
    dominant : ndarray of int
        Harmonic order with the largest displacement at each speed.
    clear : ndarray of bool
        No significant harmonic in the avoided band.
    acceptable : ndarray of bool
        ``clear`` and ``error <= threshold``.
    threshold : float
        The error limit used [m].
    windows : tuple of (float, float)
        Recommended speed ranges [rad/s].
    interruptions, force, contact : int, float, float
        The cut: ``N`` [-], ``F0`` [N], ``d`` [-].
    avoid_bands : tuple of (float, float)
        The avoided frequency bands [Hz] (empty: none).
    coefficients : ndarray
        ``A_n`` for ``n = 1 ... harmonics`` [N].
    """

    speeds: np.ndarray
    error: np.ndarray
    rms: np.ndarray
    dominant: np.ndarray
    clear: np.ndarray
    acceptable: np.ndarray
    threshold: float
    windows: tuple
    interruptions: int
    force: float
    contact: float
    avoid_bands: tuple
    coefficients: np.ndarray

    @property
    def rpm(self) -> np.ndarray:
        return self.speeds * 60 / (2 * np.pi)

    @property
    def best_speed(self) -> float:
        """Speed of the smallest error among the acceptable ones (else overall) [rad/s]."""
        err = np.where(self.acceptable, self.error, np.inf)
        if not np.isfinite(err).any():
            err = self.error
        return float(self.speeds[int(np.argmin(err))])

    @property
    def worst_speed(self) -> float:
        """Speed of the largest error on the map [rad/s]."""
        return float(self.speeds[int(np.argmax(self.error))])

    def to_dict(self) -> dict:
        to_rpm = 60 / (2 * np.pi)
        i_best = int(np.argmin(np.abs(self.speeds - self.best_speed)))
        i_worst = int(np.argmax(self.error))
        return {
            "interruptions": self.interruptions,
            "force_n": self.force,
            "contact": self.contact,
            "measure": "magnitude sum over harmonics (bound on the slide excursion)",
            "threshold_um": self.threshold * 1e6,
            "avoid_bands_hz": [list(b) for b in self.avoid_bands],
            "min_error_um": float(self.error.min() * 1e6),
            "best_rpm": self.best_speed * to_rpm,
            "best_error_um": float(self.error[i_best] * 1e6),
            "worst_rpm": self.worst_speed * to_rpm,
            "worst_error_um": float(self.error[i_worst] * 1e6),
            "worst_dominant_harmonic": int(self.dominant[i_worst]),
            "windows_rpm": [[lo * to_rpm, hi * to_rpm] for lo, hi in self.windows],
        }


def harmonic_displacements(
    compliance, spindle_speeds, *, interruptions, force, contact, harmonics=None, f_max
):
    """Displacement amplitude of every harmonic at every speed [m].

    Parameters
    ----------
    compliance : callable
        ``compliance(omega)`` [m/N] on an array of frequencies [rad/s].
    spindle_speeds : array_like
        Spindle speeds ``Omega`` [rad/s], positive.
    interruptions : int
        ``N`` >= 1.
    force : float
        ``F0`` [N], positive.
    contact : float
        ``d`` in (0, 1].
    harmonics : int, optional
        Harmonic orders ``1 ... harmonics`` of ``N Omega``; default: enough to reach
        ``f_max`` at the slowest speed (at most ``MAX_HARMONICS``).
    f_max : float
        Harmonics above this frequency are dropped [Hz].

    Returns
    -------
    amplitudes : ndarray
        ``|C(j n N Omega)| |A_n|``, shape ``(speeds, harmonics)`` [m] (0 where dropped).
    coefficients : ndarray
        ``A_n`` [N].
    frequencies : ndarray
        ``n N Omega / (2 pi)`` [Hz], same shape as ``amplitudes``.
    """
    speeds = cutting.check_positive(spindle_speeds, "speeds", "rad/s")
    cutting.check_positive(force, "force", "N")
    f1 = cutting.interruption_frequency(speeds, interruptions)
    if harmonics is None:
        harmonics = min(MAX_HARMONICS, max(1, int(np.floor(f_max / f1.min()))))
    n = np.arange(1, int(harmonics) + 1)
    coeff = cutting.pulse_train_coefficients(n, force=force, contact=contact)
    freqs = f1[:, None] * n[None, :]
    keep = freqs <= f_max
    amp = np.zeros(freqs.shape)
    if keep.any():
        amp[keep] = np.abs(compliance(2 * np.pi * freqs[keep])) * np.abs(
            np.broadcast_to(coeff, freqs.shape)[keep]
        )
    return amp, coeff, freqs


def speed_windows(speeds, acceptable) -> tuple:
    """Contiguous runs of ``acceptable`` speeds as ``((lo, hi), ...)`` [rad/s].

    Examples
    --------
    >>> speed_windows(np.arange(6.0), np.array([0, 1, 1, 0, 1, 1], bool))
    ((1.0, 2.0), (4.0, 5.0))
    """
    speeds = np.asarray(speeds, float)
    ok = np.asarray(acceptable, bool)
    edges = np.diff(np.r_[0, ok.astype(int), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return tuple((float(speeds[a]), float(speeds[b])) for a, b in zip(starts, ends, strict=True))


def spindle_map(
    compliance,
    spindle_speeds,
    *,
    interruptions: int,
    force: float,
    contact: float,
    f_max: float,
    harmonics: int | None = None,
    threshold: float | None = None,
    factor: float = FACTOR,
    avoid_bands=(),
    significance: float = SIGNIFICANCE,
) -> SpindleMap:
    """Slide error vs spindle speed and the recommended windows (module docstring).

    Parameters
    ----------
    compliance : callable
        ``compliance(omega)`` [m/N], ``omega`` [rad/s].
    spindle_speeds : array_like
        Spindle speeds [rad/s], positive.
    interruptions, force, contact : int, float, float
        The cut, ``N`` [-], ``F0`` [N], ``d`` in (0, 1] [-].
    f_max : float
        Highest harmonic frequency kept [Hz].
    harmonics : int, optional
        Harmonic orders kept; default all up to ``f_max`` at the slowest speed (at most
        ``MAX_HARMONICS``).
    threshold : float, optional
        Error limit [m]; default ``factor`` times the smallest error on the map.
    factor : float
        See ``threshold``; > 1.
    avoid_bands : sequence of (float, float)
        Frequency bands no significant harmonic may enter [Hz].
    significance : float
        Fraction of the largest ``|A_n|`` above which a harmonic counts [-].

    Raises
    ------
    OperatingPointError
        A speed, the force or the threshold is not positive, the contact fraction lies
        outside (0, 1], or the interruption count is not a whole number >= 1.
    """
    cutting.check_interruptions(interruptions)
    cutting.check_contact(contact)
    if threshold is not None:
        threshold = float(cutting.check_positive(threshold, "threshold", "m"))
    if not factor > 1.0:
        raise OperatingPointError(f"must be > 1, got {factor:g}", field="factor")
    speeds = np.sort(cutting.check_positive(spindle_speeds, "speeds", "rad/s").ravel())
    amp, coeff, freqs = harmonic_displacements(
        compliance,
        speeds,
        interruptions=interruptions,
        force=force,
        contact=contact,
        harmonics=harmonics,
        f_max=f_max,
    )
    error = amp.sum(axis=1)
    rms = np.sqrt(0.5 * (amp * amp).sum(axis=1))
    dominant = np.argmax(amp, axis=1) + 1
    bands = tuple((float(lo), float(hi)) for lo, hi in avoid_bands)
    clear = np.ones(speeds.shape, bool)
    if bands:
        big = np.abs(coeff) >= significance * np.abs(coeff).max()
        for lo, hi in bands:
            hit = (freqs >= lo) & (freqs <= hi) & big[None, :]
            clear &= ~hit.any(axis=1)
    limit = factor * float(error.min()) if threshold is None else threshold
    acceptable = clear & (error <= limit)
    return SpindleMap(
        speeds=speeds,
        error=error,
        rms=rms,
        dominant=dominant,
        clear=clear,
        acceptable=acceptable,
        threshold=limit,
        windows=speed_windows(speeds, acceptable),
        interruptions=int(interruptions),
        force=float(force),
        contact=float(contact),
        avoid_bands=bands,
        coefficients=coeff,
    )


def spindle_advice(
    disturbance,
    spindle_speeds,
    *,
    interruptions: int,
    force: float,
    contact: float = 0.5,
    avoid_peak: bool = True,
    continuous: bool = False,
    **kwargs,
) -> SpindleMap:
    """:func:`spindle_map` with an axis's dynamic compliance.

    Parameters
    ----------
    disturbance : DisturbanceResult
        From :func:`slides.analyses.disturbance.axis_disturbance`.
    spindle_speeds : array_like
        Spindle speeds [rad/s].
    interruptions, force, contact : int, float, float
        ``N``, ``F0`` [N], ``d`` (default 0.5).
    avoid_peak : bool
        Keep significant harmonics out of the compliance's high-compliance bands
        (within ``band_db`` of its peak; region 2 is one of them).
    continuous : bool
        Use the thesis's continuous eq. 2.11 instead of the sampled cascade.
    **kwargs
        ``harmonics``, ``threshold``, ``factor``, ``significance``, ``f_max``.
    """
    d = disturbance
    if continuous:
        kvp, kvi, kpx = translational_gains(
            kvp=d.gains.kvp, tn=d.gains.tn, kxp=d.gains.kxp, lead=d.mechanics.lead
        )
        m = d.mechanics

        def comp(w):
            return thesis_compliance(
                1j * w, m1=m.m1, m2=m.m2, k=m.k, c=m.c, kvp=kvp, kvi=kvi, kxp=kpx
            )

        summary = d.continuous_summary
    else:
        comp = d.at
        summary = d.sampled_summary
    kwargs.setdefault("f_max", 0.499 / d.blocks.speed_period)
    return spindle_map(
        comp,
        spindle_speeds,
        interruptions=interruptions,
        force=force,
        contact=contact,
        avoid_bands=summary.high_bands if avoid_peak else (),
        **kwargs,
    )
