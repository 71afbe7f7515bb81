"""Signal processing of measured traces: the H1 estimator of an FRF, with coherence.

Welch averages of auto and cross spectra (``scipy.signal``) give ``H1 = Pxy / Pxx`` and
the ordinary coherence ``|Pxy|^2 / (Pxx Pyy)`` (Bendat & Piersol, *Random Data*, ch. 9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slides.errors import MeasurementDataError


@dataclass(frozen=True, eq=False)
class H1Estimate:
    """An FRF estimated from an excitation/response pair.

    Attributes
    ----------
    frequency : numpy.ndarray
        ``k sample_rate / segment_length`` for k >= 1 [Hz].
    h : numpy.ndarray
        Complex H1 in SI units of response / excitation.
    coherence : numpy.ndarray
        Ordinary coherence in [0, 1] [-].
    """

    frequency: np.ndarray
    h: np.ndarray
    coherence: np.ndarray


def h1_estimate(
    excitation,
    response,
    *,
    sample_rate: float,
    segment_length: int = 4096,
    overlap: float = 0.5,
    window: str = "hann",
    source: str = "<arrays>",
) -> H1Estimate:
    """H1 estimate of the FRF from excitation to response, with coherence (Welch).

    Parameters
    ----------
    excitation, response : array_like
        Equally long 1-D samples of the input and output signals (SI).
    sample_rate : float
        [Hz].
    segment_length : int
        Samples per Welch segment; the resolution is ``sample_rate / segment_length`` [Hz].
    overlap : float
        Fraction of a segment shared with the next, in [0, 1) [-].
    window : str
        A scipy window name.
    source : str
        Names the data in an error.

    Returns
    -------
    H1Estimate
        Frequencies ``k sample_rate / segment_length`` for k >= 1 [Hz] (the DC bin is
        dropped: detrending removes the mean, so H1 is undefined there), ``h`` in
        SI of response / excitation, and the ordinary coherence [-].

    Raises
    ------
    MeasurementDataError
        Arrays of different length, non-finite samples, fewer samples than one segment,
        an excitation with no power.

    Notes
    -----
    ``H1(f) = Pxy(f) / Pxx(f)`` and ``coherence = |Pxy|^2 / (Pxx Pyy)`` with Welch
    averages of ``scipy.signal.welch`` and ``scipy.signal.csd``. scipy's cross spectrum
    is ``Pxy = conj(X) Y`` (its docstring: "computed with the conjugate FFT of X
    multiplied by the FFT of Y"), so ``Pxy / Pxx = Y / X``: a response that lags the
    excitation has a negative phase, as in ``e^{+j omega t}`` analysis. H1 is unbiased by
    noise on the response and biased low by noise on the excitation (Bendat & Piersol,
    *Random Data*, ch. 9).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> x = rng.standard_normal(8192)
    >>> est = h1_estimate(x, 2.5 * x, sample_rate=1000.0, segment_length=256)
    >>> bool(np.allclose(est.h, 2.5)), bool(np.allclose(est.coherence, 1.0))
    (True, True)
    """
    from scipy import signal

    x = np.asarray(excitation, dtype=float)
    y = np.asarray(response, dtype=float)
    if x.ndim != 1 or y.ndim != 1 or x.shape != y.shape:
        raise MeasurementDataError(
            f"excitation {x.shape} and response {y.shape} must be 1-D and equally long",
            source=source,
        )
    for name, arr in (("excitation", x), ("response", y)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise MeasurementDataError(f"{name} sample {bad[0] + 1} is not finite", source=source)
    if x.size < segment_length:
        raise MeasurementDataError(
            f"{x.size} samples are fewer than one segment ({segment_length})", source=source
        )
    if not 0 <= overlap < 1:
        raise ValueError(f"overlap must be in [0, 1), got {overlap}")
    kw = {
        "fs": sample_rate,
        "window": window,
        "nperseg": segment_length,
        "noverlap": int(overlap * segment_length),
        "detrend": "constant",
    }
    f, pxx = signal.welch(x, **kw)
    _, pyy = signal.welch(y, **kw)
    _, pxy = signal.csd(x, y, **kw)
    keep = f > 0
    f, pxx, pyy, pxy = f[keep], pxx[keep], pyy[keep], pxy[keep]
    if not np.all(pxx > 0):
        k = int(np.flatnonzero(~(pxx > 0))[0])
        raise MeasurementDataError(
            f"the excitation has no power at {f[k]:g} Hz (and maybe more): H1 is undefined",
            source=source,
        )
    h = pxy / pxx
    with np.errstate(invalid="ignore", divide="ignore"):
        coh = np.where(pyy > 0, np.abs(pxy) ** 2 / (pxx * pyy), 0.0)
    return H1Estimate(frequency=f, h=h, coherence=np.clip(coh, 0.0, 1.0))
