"""Mode matching: measured peaks against the model's modes at the same position.

A measured peak (a peak table row, thesis Appendix A, or a peak picked from a measured
FRF) is a frequency and an amplitude seen at one point of the machine while one axis is
excited. Its model partner is the nearest mode (pole) of that axis's model at the same
slide positions **that shows as a peak at that point**: a pole counts as seen at a point
when the model's FRF to that point (acceleration per motor torque; motor speed for the
motor), averaged over one analyser line, stands at least :data:`PROMINENCE_DB` above
both flanks (:func:`seen_modes`; a pole cancelled by a nearby zero, or too narrow and
small for the line spacing, does not show).

A peak seen at the tool in another direction than the feed is matched with the modes the
model shows at the tool in that direction when the plant models it (``tool_position_<d>``
of the hydrostatics / cross_coupling effects), else with those it shows along the feed
(a mode's frequency is a property of the structure, not of the direction it is seen in).

A peak with no seen model mode within :data:`PARTNER_RANGE` (±20 % in frequency) has no
partner and is flagged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slides.compare.model_frf import per_torque
from slides.pipeline import AxisModel

#: A model pole is seen at a point when its FRF peak stands this far above its flanks [dB].
PROMINENCE_DB = 0.5
#: A measured peak's partner must lie within this factor in frequency (1.2: ±20 %).
PARTNER_RANGE = 1.2
#: Poles with more damping than this are not resonances (overdamped pairs, real poles).
MAX_DAMPING = 0.5
#: Default analyser line spacing [Hz] (thesis eq. 3.1: a 3.9 Hz comb).
RESOLUTION = 3.9


@dataclass(frozen=True)
class ModelMode:
    """One mode of the model: a pole pair of the axis.

    Attributes
    ----------
    frequency : float
        Damped natural frequency ``Im(p) / 2 pi`` [Hz].
    damping : float
        Damping ratio ``-Re(p) / |p|`` [-].
    """

    frequency: float
    damping: float


def model_modes(
    model: AxisModel, *, fmin: float = 1.0, fmax: float = 2.0e4
) -> tuple[ModelMode, ...]:
    """Resonant modes of one axis model between ``fmin`` and ``fmax`` [Hz], ascending."""
    key = ("modes", fmin, fmax)
    cache = model.cache.get(key)
    if cache is not None:
        return cache
    p = np.asarray(model.plant.poles(), complex)
    p = p[(p.imag > 0) & np.isfinite(p)]
    w = np.abs(p)
    zeta = -p.real / np.where(w > 0, w, 1.0)
    f = p.imag / (2 * np.pi)
    keep = (f >= fmin) & (f <= fmax) & (zeta < MAX_DAMPING)
    order = np.argsort(f[keep])
    out = tuple(
        ModelMode(float(a), float(b))
        for a, b in zip(f[keep][order], zeta[keep][order], strict=True)
    )
    # the same pole from two rationals (two-mass plant): keep one
    dedup: list[ModelMode] = []
    for m in out:
        if not dedup or abs(m.frequency / dedup[-1].frequency - 1) > 1e-9:
            dedup.append(m)
    out = tuple(dedup)
    model.cache[key] = out
    return out


def point_response(model: AxisModel, point: str, frequency, direction: str | None = None):
    """Per motor torque: motor speed (``"motor"``), slide or tool acceleration at ``frequency``.

    ``direction`` picks the tool's direction when the plant models more than the feed
    (``tool_position_<d>``, hydrostatics / cross_coupling effects) and moves the tool
    there; otherwise the tool along the feed.
    """
    s = 2j * np.pi * np.asarray(frequency, float)
    if point == "tool" and direction not in (None, model.name):
        r = model.plant.response(s)[f"tool_position_{direction}"]
        if np.any(r != 0):
            return s * s * r
    t = per_torque(model, s)
    if point == "motor":
        return s * t["motor"]
    return s * s * t["tool" if point == "tool" else "slide"]


#: Offsets of the centre samples within one analyser line, in line spacings.
_CENTRE = np.array([-0.5, -0.3, -0.1, 0.1, 0.3, 0.5])


def seen_modes(
    model: AxisModel,
    point: str,
    direction: str | None = None,
    *,
    resolution: float = RESOLUTION,
    fmax: float = 2.0e4,
) -> tuple[ModelMode, ...]:
    """The model modes that show as a peak at ``point`` (``"motor"``, ``"slide"``, ``"tool"``).

    A mode is seen when the RMS of ``|H|`` over one analyser line around it (width
    ``resolution`` [Hz]) stands :data:`PROMINENCE_DB` above both flanks at
    ``f (1 +- delta)``, ``delta = max(3 zeta, 1.5 resolution / f, 1 %)`` (capped at 20 %):
    a pole whose peak is narrower than a line and tiny (an undamped mode of negligible
    mass) does not show in a spectrum.
    """
    key = ("seen", point, direction, resolution, fmax)
    if key in model.cache:
        return model.cache[key]
    modes = model_modes(model, fmax=fmax)
    if not modes:
        model.cache[key] = ()
        return ()
    f = np.array([m.frequency for m in modes])
    d = np.clip(
        np.maximum(3 * np.array([m.damping for m in modes]), 1.5 * resolution / f), 0.01, 0.2
    )
    centre = f[:, None] + resolution * _CENTRE[None, :]
    grid = np.concatenate([f * (1 - d), f * (1 + d), centre.ravel()])
    mag = np.abs(point_response(model, point, grid, direction))
    n = f.size
    lo, hi = mag[:n], mag[n : 2 * n]
    mid = np.sqrt(np.mean(mag[2 * n :].reshape(n, -1) ** 2, axis=1))
    ratio = 20 * np.log10(mid / np.maximum(lo, hi))
    out = tuple(m for m, r in zip(modes, ratio, strict=True) if r >= PROMINENCE_DB)
    model.cache[key] = out
    return out


def nearest(modes, frequency: float):
    """The mode nearest to ``frequency`` in log frequency, or None if there is none."""
    if not modes:
        return None
    best, dist = None, math.inf
    for m in modes:
        d = abs(math.log(m.frequency / frequency))
        if d < dist:
            best, dist = m, d
    return best


@dataclass(frozen=True)
class ModeMatch:
    """One measured peak and its model partner.

    Attributes
    ----------
    source : str
        Peak table id and measurement (``"appendix_a:5C"``), FRF id or mode table row.
    axis : str
        Excited axis.
    point, direction : str
        Where and in which direction the peak was measured.
    position_label : str or None
        Slide-position label.
    x_position, z_position : float or None
        Slide positions [m] (None for a mode-table row).
    frequency : float
        Measured frequency [Hz].
    amplitude : float or None
        Measured amplitude in the table's SI unit, if any.
    model_frequency : float or None
        The partner's frequency [Hz]; None when there is no partner.
    model_amplitude : float or None
        The model's response at the partner's frequency at that point (same unit as
        ``amplitude``; the axis direction for the tool).
    partner : bool
        A seen model mode lies within :data:`PARTNER_RANGE`.
    """

    source: str
    axis: str
    point: str
    direction: str
    position_label: str | None
    x_position: float | None
    z_position: float | None
    frequency: float
    amplitude: float | None
    model_frequency: float | None
    model_amplitude: float | None
    partner: bool

    @property
    def error_pct(self) -> float | None:
        """Signed frequency error ``(f_model - f_measured) / f_measured`` [%]."""
        if self.model_frequency is None:
            return None
        return 100.0 * (self.model_frequency / self.frequency - 1.0)

    @property
    def amplitude_ratio(self) -> float | None:
        """Model amplitude / measured amplitude [-] (None without both)."""
        if not self.partner or self.amplitude in (None, 0) or self.model_amplitude is None:
            return None
        return self.model_amplitude / self.amplitude

    def to_dict(self) -> dict:
        return {
            "source": self.source,
            "axis": self.axis,
            "point": self.point,
            "direction": self.direction,
            "position": self.position_label,
            "x_position": self.x_position,
            "z_position": self.z_position,
            "frequency": self.frequency,
            "model_frequency": self.model_frequency,
            "error_pct": self.error_pct,
            "amplitude": self.amplitude,
            "model_amplitude": self.model_amplitude,
            "amplitude_ratio": self.amplitude_ratio,
            "partner": self.partner,
        }


def match(
    model: AxisModel,
    *,
    frequency: float,
    point_kind: str,
    source: str,
    point: str,
    direction: str,
    position_label: str | None = None,
    amplitude: float | None = None,
    any_mode: bool = False,
    resolution: float = RESOLUTION,
    fmax: float = 2.0e4,
) -> ModeMatch:
    """Match one measured peak with the nearest seen model mode.

    Parameters
    ----------
    model : AxisModel
        The excited axis at the peak's slide positions.
    frequency : float
        Measured peak frequency [Hz].
    point_kind : {"slide", "tool", "motor"}
        Where the peak was seen (which model response shows it).
    any_mode : bool
        Match with every mode of the axis, seen or not (mode tables: a modal frequency
        known to belong to the axis, wherever it was seen).
    """
    modes = (
        model_modes(model, fmax=fmax)
        if any_mode
        else seen_modes(model, point_kind, direction, resolution=resolution, fmax=fmax)
    )
    m = nearest(modes, frequency)
    ok = m is not None and abs(np.log(m.frequency / frequency)) <= np.log(PARTNER_RANGE)
    amp = None
    if m is not None and amplitude is not None:
        amp = float(np.abs(point_response(model, point_kind, [m.frequency], direction))[0])
    x, z = model.position if not any_mode else (None, None)
    return ModeMatch(
        source=source,
        axis=model.name,
        point=point,
        direction=direction,
        position_label=position_label,
        x_position=x,
        z_position=z,
        frequency=float(frequency),
        amplitude=amplitude,
        model_frequency=None if m is None else m.frequency,
        model_amplitude=amp,
        partner=bool(ok),
    )


def pick_peaks(frequency, h, *, prominence_db: float = 3.0, fmin: float | None = None):
    """Resonance peaks of a measured FRF: local maxima of |h| with a prominence [dB].

    Parameters
    ----------
    frequency : array_like
        [Hz].
    h : array_like
        Complex FRF (use an acceleration or speed FRF: a position FRF falls as 1/f^2 and
        hides peaks behind its slope).
    prominence_db : float
        Minimum prominence of a peak (``scipy.signal.find_peaks``) [dB].
    fmin : float, optional
        Ignore peaks below this frequency [Hz].

    Returns
    -------
    list of (frequency [Hz], magnitude)
        Peak frequency refined by a parabola through the peak and its neighbours (in
        log frequency and dB), and |h| there.

    Examples
    --------
    >>> f = np.linspace(50.0, 200.0, 301)
    >>> s = 2j * np.pi * f
    >>> w = 2 * np.pi * 120.0
    >>> h = s**2 / (s**2 + 2 * 0.02 * w * s + w**2)
    >>> [round(p, 0) for p, _ in pick_peaks(f, h)]
    [120.0]
    """
    from scipy.signal import find_peaks

    f = np.asarray(frequency, float)
    db = 20 * np.log10(np.maximum(np.abs(np.asarray(h)), 1e-300))
    idx, _ = find_peaks(db, prominence=prominence_db)
    out = []
    for i in idx:
        if fmin is not None and f[i] < fmin:
            continue
        fi = f[i]
        if 0 < i < f.size - 1:
            x = np.log(f[i - 1 : i + 2])
            y = db[i - 1 : i + 2]
            a, b, _ = np.polyfit(x - x[1], y, 2)
            if a < 0:
                fi = float(np.exp(x[1] - b / (2 * a)))
        out.append((float(fi), float(np.abs(h[i]))))
    return out
