"""Peak matching by likelihood: measured peaks against the model's modes.

A measured peak (a peak table row, thesis Appendix A, or a peak picked from a measured
FRF) is a frequency and an amplitude seen at one point of the machine while one axis is
excited. It can pair only with a mode (pole) of that axis's model at the same slide
positions **that shows as a peak at that point**: a pole counts as seen at a point when
the model's FRF to that point (acceleration per motor torque; motor speed for the motor),
averaged over one analyser line, stands at least :data:`PROMINENCE_DB` above both flanks
(:func:`seen_table`; a pole cancelled by a nearby zero, or too narrow and small for the
line spacing, does not show).

**The likelihood** (:class:`PeakLikelihood`). Every term is a squared residual in sigmas:

* a measured peak ``f`` paired with a model mode ``g`` costs ``(ln(g / f) / sigma)^2``;
  ``sigma = (df / sqrt 12) / f`` is the peak's frequency uncertainty: the excitation is a
  multisine on a line grid of spacing ``df`` (thesis eq. 3.1: 3.9 Hz), so a peak lies
  somewhere within one line, a uniform error of deviation ``df / sqrt 12``
  (``dataset.build_dataset``). Pairs are allowed within :data:`PARTNER_RANGE` (±20 %);
* a measured peak without a partner costs ``(ln 1.2 / sigma)^2``, a 20 % miss, whatever
  the parameters (the fit cannot lower it except by putting a mode there);
* a model mode that the spectrum should show but whose measured partner is missing costs
  the same, ``(ln 1.2 / sigma(g))^2``. "Should show": it is seen at that point in a
  direction the model produces, lies within the frequency band of that table's peaks of
  that axis (±1 line: outside it the table says nothing), and its level over one line is
  at least the lowest peak picked in that spectrum (the thesis picked every peak of a
  spectrum down to that level, Appendix A). Without measured amplitudes this term is off.

**Position consistency.** The peaks of one series (one table, excited axis, point and
direction: a column of Table 3.1) are linked into *tracks* -- one peak per spectrum,
sorted frequencies within :data:`TRACK_LINK` of the previous one and :data:`TRACK_SPAN`
of the first (the z axial mode moves 121 -> 129 -> 145 Hz over the positions,
Table A.5). Each track pairs with **one** model mode (its index among the axis's modes,
the same at every position), or none: the assignment of tracks to modes minimises the
terms above (``scipy.optimize.linear_sum_assignment``, one small problem per series). No
nearest-neighbour search: a mode taken by one track is not available to another.

**Directions.** A peak seen at the tool in another direction than the feed is paired with
the modes the model shows at the tool in that direction when the plant models it
(``tool_position_<d>`` of the hydrostatics / cross_coupling effects), else with those it
shows along the feed -- but then only with a model mode that is paired, at the same slide
position, with a peak in a direction the model does produce (the same structural mode
seen off its axis). A peak seen only in directions no library effect acts along cannot be
claimed by a unit acting along another direction: it stays unpaired, with that reason
(:attr:`ModeMatch.reason`).

Mode-table rows (Table 3.3) pair with every mode of their axis (seen or not), one row per
mode, by the same assignment without the missing-peak term.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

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
#: Peaks of one series are one track while each sorted frequency is within this factor of
#: the previous one (the z axial mode: 129 -> 145 Hz between neighbouring positions,
#: +12 %, Table A.5) ...
TRACK_LINK = 1.15
#: ... and within this factor of the track's lowest (signatures.MOVE_RANGE: 30 %).
TRACK_SPAN = 1.30
_LIM = math.log(PARTNER_RANGE)
#: Cost of a forbidden pairing in the assignment (far above any real term).
_FORBIDDEN = 1e18
#: Why a peak in a direction the model does not produce stays unpaired.
OFF_AXIS = (
    "seen at the {point} in {direction}, a direction no effect of the model acts along: only a "
    "model mode paired at this position with a peak in a direction the model produces can "
    "claim it"
)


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


def _poles(model: AxisModel, fmin: float, fmax: float) -> tuple[np.ndarray, np.ndarray]:
    """(frequency [Hz], damping [-]) of the resonant poles, ascending, deduplicated."""
    key = ("poles", fmin, fmax)
    hit = model.cache.get(key)
    if hit is not None:
        return hit
    p = np.asarray(model.plant.poles(), complex)
    p = p[(p.imag > 0) & np.isfinite(p)]
    w = np.abs(p)
    zeta = -p.real / np.where(w > 0, w, 1.0)
    f = p.imag / (2 * np.pi)
    keep = (f >= fmin) & (f <= fmax) & (zeta < MAX_DAMPING)
    f, zeta = f[keep], zeta[keep]
    order = np.argsort(f)
    f, zeta = f[order], zeta[order]
    # the same pole from two rationals (two-mass plant): keep one
    if f.size > 1:
        new = np.concatenate([[True], np.abs(f[1:] / f[:-1] - 1) > 1e-9])
        f, zeta = f[new], zeta[new]
    out = (f, zeta)
    model.cache[key] = out
    return out


def model_modes(
    model: AxisModel, *, fmin: float = 1.0, fmax: float = 2.0e4
) -> tuple[ModelMode, ...]:
    """Resonant modes of one axis model between ``fmin`` and ``fmax`` [Hz], ascending."""
    f, zeta = _poles(model, fmin, fmax)
    return tuple(ModelMode(float(a), float(b)) for a, b in zip(f, zeta, strict=True))


def _tool_direction(model: AxisModel, direction: str | None, r: dict) -> str | None:
    """The tool output of ``r`` for ``direction``: ``tool_position_<d>`` when the plant
    models that direction (it is not zero), else None (the feed)."""
    if direction in (None, model.name):
        return None
    key = f"tool_position_{direction}"
    v = r.get(key)
    return key if v is not None and np.any(v != 0) else None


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


@dataclass(frozen=True, eq=False)
class SeenModes:
    """The model modes seen at one point in one direction of one axis model.

    Attributes
    ----------
    index : ndarray of int
        Each mode's index among the axis's modes (:func:`model_modes`), ascending.
    frequency : ndarray
        [Hz].
    damping : ndarray
        [-].
    level : ndarray
        RMS of ``|H|`` over one analyser line around the mode, in the point's unit
        (acceleration per motor torque [(m/s^2)/(N m)], motor speed [(rad/s)/(N m)]).
    acts : bool
        The model produces this direction at this point (the feed, or a tool direction
        the plant models).
    """

    index: np.ndarray
    frequency: np.ndarray
    damping: np.ndarray
    level: np.ndarray
    acts: bool


def _line_grid(model: AxisModel, resolution: float, fmax: float, window=None):
    """The modes, the ones within ``window`` (``(lo, hi)`` [Hz], None: all), and the
    plant's response on the grid that :func:`seen_table` reads around those (one plant
    solve per model, every point and direction)."""
    key = ("line-grid", resolution, fmax, window)
    hit = model.cache.get(key)
    if hit is not None:
        return hit
    f, zeta = _poles(model, 1.0, fmax)
    at = (
        np.arange(f.size) if window is None else np.flatnonzero((f >= window[0]) & (f <= window[1]))
    )
    if at.size == 0:
        out = (f, zeta, at, None, None)
    else:
        fa = f[at]
        d = np.clip(np.maximum(3 * zeta[at], 1.5 * resolution / fa), 0.01, 0.2)
        centre = fa[:, None] + resolution * _CENTRE[None, :]
        grid = np.concatenate([fa * (1 - d), fa * (1 + d), centre.ravel()])
        s = 2j * np.pi * grid
        out = (f, zeta, at, s, model.plant.response(s))
    model.cache[key] = out
    return out


def seen_table(
    model: AxisModel,
    point: str,
    direction: str | None = None,
    *,
    resolution: float = RESOLUTION,
    fmax: float = 2.0e4,
    window: tuple[float, float] | None = None,
) -> SeenModes:
    """The model modes that show as a peak at ``point`` (``"motor"``, ``"slide"``,
    ``"tool"``) seen in ``direction`` (None: the feed).

    A mode is seen when the RMS of ``|H|`` over one analyser line around it (width
    ``resolution`` [Hz]) stands :data:`PROMINENCE_DB` above both flanks at
    ``f (1 +- delta)``, ``delta = max(3 zeta, 1.5 resolution / f, 1 %)`` (capped at 20 %):
    a pole whose peak is narrower than a line and tiny (an undamped mode of negligible
    mass) does not show in a spectrum. Only modes within ``window`` (``(lo, hi)`` [Hz];
    None: every mode below ``fmax``) are tried: a mode farther than the partner range from
    every measured peak can pair with none. One plant solve per model serves every point
    and direction (kept in ``model.cache``).
    """
    key = ("seen", point, direction, resolution, fmax, window)
    hit = model.cache.get(key)
    if hit is not None:
        return hit
    f, zeta, at, s, r = _line_grid(model, resolution, fmax, window)
    along = direction in (None, model.name)
    if s is None:
        z = np.zeros(0)
        out = SeenModes(np.zeros(0, int), z, z, z, along)
        model.cache[key] = out
        return out
    acts = along
    if point == "motor":
        h = s * r["motor_angle"]
    elif point == "tool":
        other = _tool_direction(model, direction, r)
        acts = acts or other is not None
        h = s * s * r[other or "tool_position"]
    else:
        h = s * s * r["slide_position"]
    mag = np.abs(h)
    n = at.size
    lo, hi = mag[:n], mag[n : 2 * n]
    mid = np.sqrt(np.mean(mag[2 * n :].reshape(n, -1) ** 2, axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = 20 * np.log10(mid / np.maximum(lo, hi))
    ok = ratio >= PROMINENCE_DB
    keep = at[ok]
    out = SeenModes(keep, f[keep], zeta[keep], mid[ok], acts)
    model.cache[key] = out
    return out


def seen_modes(
    model: AxisModel,
    point: str,
    direction: str | None = None,
    *,
    resolution: float = RESOLUTION,
    fmax: float = 2.0e4,
) -> tuple[ModelMode, ...]:
    """:func:`seen_table` as :class:`ModelMode` s."""
    t = seen_table(model, point, direction, resolution=resolution, fmax=fmax)
    return tuple(ModelMode(float(a), float(b)) for a, b in zip(t.frequency, t.damping, strict=True))


def assign(cost: np.ndarray, unmatched: np.ndarray) -> np.ndarray:
    """The pairing of rows with columns of least total cost, a row allowed to stay alone.

    Parameters
    ----------
    cost : ndarray, shape (n, k)
        Cost of pairing row ``i`` with column ``j`` (``inf``: not allowed).
    unmatched : ndarray, shape (n,)
        Cost of row ``i`` left without a partner.

    Returns
    -------
    ndarray of int, shape (n,)
        The column of each row, -1 for none. Each column is used at most once.

    Examples
    --------
    >>> assign(np.array([[1.0, 5.0], [0.5, 9.0]]), np.array([4.0, 4.0])).tolist()
    [-1, 0]
    """
    cost = np.asarray(cost, float)
    n, k = cost.shape
    if n == 0:
        return np.zeros(0, int)
    if k:
        # each row's own best (a column or alone) is a lower bound of the total; when no
        # two rows want the same column it is the optimum
        best = np.argmin(cost, axis=1)
        low = cost[np.arange(n), best]
        mine = np.where(low < unmatched, best, -1)
        taken = mine[mine >= 0]
        if taken.size == np.unique(taken).size:
            return mine
    else:
        return np.full(n, -1, int)
    big = np.full((n, n), _FORBIDDEN)
    np.fill_diagonal(big, unmatched)
    full = np.hstack([np.where(np.isfinite(cost), cost, _FORBIDDEN), big])
    rows, cols = linear_sum_assignment(full)
    out = np.full(n, -1, int)
    ok = cols < k
    out[rows[ok]] = cols[ok]
    bad = out >= 0
    bad[bad] = cost[np.flatnonzero(bad), out[bad]] >= _FORBIDDEN
    out[bad] = -1
    return out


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
        The frequency [Hz] of the model mode its track is assigned to, at this position;
        None when there is none.
    model_amplitude : float or None
        The model's response at the partner's frequency at that point (same unit as
        ``amplitude``; the axis direction for the tool).
    partner : bool
        The assigned model mode is seen here and lies within :data:`PARTNER_RANGE`.
    model_mode : int or None
        The assigned mode's index among the axis's modes (the same at every position of
        a series: position consistency).
    term : float or None
        This peak's term of the likelihood, ``r^2`` [-] (module docstring).
    reason : str
        Why it has no partner when the reason is not distance (a direction the model does
        not produce, :data:`OFF_AXIS`); empty otherwise.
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
    model_mode: int | None = None
    term: float | None = None
    reason: str = ""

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
            "model_mode": self.model_mode,
            "term": self.term,
            "reason": self.reason,
        }


@dataclass(frozen=True)
class ModelPeak:
    """A model mode that a measured spectrum should show but does not (module docstring).

    Attributes
    ----------
    source : str
        The spectrum (peak table id and measurement).
    axis, point, direction : str
        Excited axis, measurement point and direction.
    position_label : str or None
    frequency : float
        The model mode [Hz].
    level : float
        Its level over one line [(m/s^2)/(N m)].
    floor : float
        The lowest peak picked in that spectrum [(m/s^2)/(N m)].
    model_mode : int
        Its index among the axis's modes.
    term : float
        Its term of the likelihood [-].
    """

    source: str
    axis: str
    point: str
    direction: str
    position_label: str | None
    frequency: float
    level: float
    floor: float
    model_mode: int
    term: float

    def to_dict(self) -> dict:
        return {
            "source": self.source,
            "axis": self.axis,
            "point": self.point,
            "direction": self.direction,
            "position": self.position_label,
            "model_frequency": self.frequency,
            "model_level": self.level,
            "lowest_measured_peak": self.floor,
            "model_mode": self.model_mode,
            "term": self.term,
        }


def _position_key(setting) -> tuple:
    axis, x, z = setting
    return (axis, x if axis == "x" else z)


@dataclass(frozen=True, eq=False)
class _Spectrum:
    source: str
    axis: str
    point: str
    point_kind: str
    direction: str
    position_label: str | None
    setting: tuple
    peaks: np.ndarray
    floor: float  # nan without amplitudes


@dataclass(frozen=True, eq=False)
class _Series:
    axis: str
    spectra: np.ndarray  # indices into PeakLikelihood.spectra
    peaks: np.ndarray  # peak indices
    row: np.ndarray  # per peak: its spectrum's row within the series
    track: np.ndarray  # per peak: its track
    tracks: np.ndarray  # (n_tracks, n_peaks) one-hot
    track_rows: np.ndarray  # (n_tracks, n_spectra): the track has a peak there
    band: tuple[float, float]
    f: np.ndarray  # per peak [Hz]
    sigma: np.ndarray  # per peak: sigma of ln f
    cap: np.ndarray  # per peak: ln 1.2 / sigma
    unmatched: np.ndarray  # per track: its cost left alone
    floor: np.ndarray  # per spectrum: the lowest peak picked there (nan: no amplitudes)
    keys: np.ndarray  # per spectrum: its slide position's number


def _tracks(f: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Track number of each peak of one series (module docstring: :data:`TRACK_LINK`,
    :data:`TRACK_SPAN`, one peak per spectrum)."""
    order = np.argsort(f, kind="stable")
    track = np.zeros(f.size, int)
    n, first, last, used = -1, 0.0, 0.0, set()
    for i in order:
        if n < 0 or f[i] > last * TRACK_LINK or f[i] > first * TRACK_SPAN or rows[i] in used:
            n, first, used = n + 1, f[i], set()
        track[i] = n
        last = f[i]
        used.add(rows[i])
    return track


class Lazy(Sequence):
    """A tuple built on first use (``build()``): the matches of an evaluation, which a
    least-squares fit never reads."""

    __slots__ = ("_build", "_items")

    def __init__(self, build):
        self._build = build
        self._items = None

    def _all(self) -> tuple:
        if self._items is None:
            self._items = tuple(self._build())
            self._build = None
        return self._items

    def __len__(self) -> int:
        return len(self._all())

    def __getitem__(self, i):
        return self._all()[i]

    def __iter__(self):
        return iter(self._all())

    def __add__(self, other):
        return self._all() + tuple(other)

    def __radd__(self, other):
        return tuple(other) + self._all()

    def __reduce__(self):
        # pickled as the tuple it stands for (a worker process returns its evaluation;
        # the builder is a closure)
        return (tuple, (self._all(),))

    def __eq__(self, other):
        return self._all() == tuple(other) if isinstance(other, Sequence) else NotImplemented

    __hash__ = None

    def __repr__(self) -> str:
        return repr(self._all())


@dataclass(frozen=True, eq=False)
class _SeriesFit:
    """What one series' assignment found (arrays over the series' peaks and spectra)."""

    series: _Series
    G: np.ndarray  # (spectra, modes): model frequency where it may pair, else nan
    L: np.ndarray  # (spectra, modes): level over one line
    k_of: np.ndarray  # per peak: assigned model mode, -1 none
    paired: np.ndarray  # per peak
    residuals: np.ndarray  # per peak [sigma]
    off_axis: np.ndarray  # per peak: unpaired for its direction
    left: np.ndarray  # (spectra, modes): model peaks the spectrum lacks
    miss2: np.ndarray  # (spectra, modes): their terms
    missing: np.ndarray  # per spectrum: sqrt(sum of the missing terms)


@dataclass(frozen=True, eq=False)
class AxisFit:
    """The likelihood's answer for the peaks of one axis (:meth:`PeakLikelihood.axis_fit`).

    ``peaks`` are peak indices, ``residuals`` their signed residuals [sigma];
    ``missing`` the residual per spectrum (indices ``spectra``) of the model peaks it
    lacks. :attr:`matches` (:class:`ModeMatch` per peak) and :attr:`unseen`
    (:class:`ModelPeak`) are built when first read.
    """

    likelihood: PeakLikelihood
    models: dict
    fits: tuple[_SeriesFit, ...]
    peaks: np.ndarray
    residuals: np.ndarray
    spectra: np.ndarray
    missing: np.ndarray

    @property
    def matches(self) -> Lazy:
        return Lazy(self._matches)

    @property
    def unseen(self) -> Lazy:
        return Lazy(self._unseen)

    def _matches(self):
        lik = self.likelihood
        for fit in self.fits:
            ser = fit.series
            for n_i, i in enumerate(ser.peaks):
                p = lik.peaks[i]
                k = int(fit.k_of[n_i])
                g = fit.G[ser.row[n_i], k] if k >= 0 else math.nan
                mf = float(g) if k >= 0 and np.isfinite(g) else None
                amp = None
                if lik.amplitudes and mf is not None and p.amplitude is not None:
                    h = point_response(self.models[p.setting], p.point_kind, [mf], p.direction)
                    amp = float(np.abs(h)[0])
                reason = ""
                if fit.off_axis[n_i]:
                    reason = OFF_AXIS.format(point=p.point_kind, direction=p.direction)
                yield ModeMatch(
                    p.source,
                    p.axis,
                    p.point,
                    p.direction,
                    p.position_label,
                    p.setting[1],
                    p.setting[2],
                    float(p.frequency),
                    p.amplitude,
                    mf,
                    amp,
                    bool(fit.paired[n_i]),
                    None if k < 0 else k,
                    float(fit.residuals[n_i] ** 2),
                    reason,
                )

    def _unseen(self):
        lik = self.likelihood
        for fit in self.fits:
            for j, k in zip(*np.nonzero(fit.left), strict=True):
                sp = lik.spectra[fit.series.spectra[j]]
                yield ModelPeak(
                    sp.source,
                    sp.axis,
                    sp.point,
                    sp.direction,
                    sp.position_label,
                    float(fit.G[j, k]),
                    float(fit.L[j, k]),
                    float(sp.floor),
                    int(k),
                    float(fit.miss2[j, k]),
                )


class PeakLikelihood:
    """Measured peak tables against a model: assignment and likelihood (module docstring).

    Parameters
    ----------
    peaks : sequence of PeakItem
        :attr:`slides.compare.dataset.Dataset.peaks` (``source`` is ``"table:measurement"``;
        each has ``sigma``, the standard deviation of its ``ln f``).
    resolution : float
        Line spacing of the excitation [Hz] (thesis eq. 3.1).
    fmax : float
        Model modes above it are not searched [Hz].
    amplitudes : bool
        Evaluate the model's amplitude at each partner (:attr:`ModeMatch.model_amplitude`).
    """

    def __init__(
        self,
        peaks,
        *,
        resolution: float = RESOLUTION,
        fmax: float = 2.0e4,
        amplitudes: bool = False,
    ):
        self.peaks = tuple(peaks)
        self.resolution = resolution
        self.fmax = fmax
        self.amplitudes = amplitudes
        self.f = np.array([p.frequency for p in self.peaks], float)
        self.sigma = np.array([p.sigma for p in self.peaks], float)
        self.cap = math.log(PARTNER_RANGE) / self.sigma if self.peaks else np.zeros(0)
        #: ln-frequency sigma of a model peak at ``g`` is ``line_sigma / g`` (eq. 3.1)
        self.line_sigma = resolution / math.sqrt(12.0)
        by_source: dict[str, list[int]] = {}
        for i, p in enumerate(self.peaks):
            by_source.setdefault(p.source, []).append(i)
        spectra = []
        for src, idx in by_source.items():
            p = self.peaks[idx[0]]
            amps = [self.peaks[i].amplitude for i in idx]
            floor = min(amps) if all(a is not None and a > 0 for a in amps) else math.nan
            spectra.append(
                _Spectrum(
                    src,
                    p.axis,
                    p.point,
                    p.point_kind,
                    p.direction,
                    p.position_label,
                    p.setting,
                    np.asarray(idx, int),
                    floor,
                )
            )
        self.spectra = tuple(spectra)
        self.n_spectra = len(spectra)
        # slide positions (one model each) as small integers per axis, for corroboration
        keys: dict[tuple, int] = {}
        self._key = np.array(
            [keys.setdefault(_position_key(sp.setting), len(keys)) for sp in spectra], int
        )
        self._n_keys = len(keys)
        # the band a table says something about, per table and axis (±1 line)
        bands: dict[tuple, list[float]] = {}
        for p in self.peaks:
            bands.setdefault((p.source.split(":")[0], p.axis), []).append(p.frequency)
        groups: dict[tuple, list[int]] = {}
        for j, sp in enumerate(self.spectra):
            groups.setdefault(
                (sp.source.split(":")[0], sp.axis, sp.point, sp.direction), []
            ).append(j)
        series = []
        for key, js in groups.items():
            js = np.asarray(js, int)
            pk = np.concatenate([self.spectra[j].peaks for j in js])
            row = np.concatenate([np.full(self.spectra[j].peaks.size, r) for r, j in enumerate(js)])
            track = _tracks(self.f[pk], row)
            nt = int(track.max()) + 1
            one = np.zeros((nt, pk.size))
            one[track, np.arange(pk.size)] = 1.0
            has = np.zeros((nt, js.size))
            has[track, row] = 1.0
            fb = bands[(key[0], key[1])]
            band = (min(fb) - resolution, max(fb) + resolution)
            cap = self.cap[pk]
            series.append(
                _Series(
                    key[1],
                    js,
                    pk,
                    row,
                    track,
                    one,
                    has,
                    band,
                    self.f[pk],
                    self.sigma[pk],
                    cap,
                    one @ (cap * cap),
                    np.array([self.spectra[j].floor for j in js]),
                    self._key[js],
                )
            )
        self.series = tuple(series)
        #: ``{axis: (lo, hi)}`` [Hz]: the modes :func:`seen_table` tries -- farther than the
        #: partner range from every peak of the axis, a mode pairs with none and lies
        #: outside every table's band
        self.windows = {}
        for p in self.peaks:
            lo, hi = self.windows.get(p.axis, (math.inf, 0.0))
            self.windows[p.axis] = (min(lo, p.frequency), max(hi, p.frequency))
        self.windows = {
            a: (lo / PARTNER_RANGE, hi * PARTNER_RANGE) for a, (lo, hi) in self.windows.items()
        }

    @property
    def axes(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(s.axis for s in self.series))

    def axis_fit(self, axis: str, models) -> AxisFit:
        """Assign and score every peak of ``axis`` (``models``: ``{setting: AxisModel}``)."""
        tables, order, memo = {}, [], {}
        for n, ser in enumerate(self.series):
            if ser.axis != axis:
                continue
            tabs = []
            for j in ser.spectra:
                sp = self.spectra[j]
                mod = models[sp.setting]
                key = (id(mod), sp.point_kind, sp.direction)
                t = memo.get(key)
                if t is None:
                    t = memo[key] = seen_table(
                        mod,
                        sp.point_kind,
                        sp.direction,
                        resolution=self.resolution,
                        fmax=self.fmax,
                        window=self.windows[axis],
                    )
                tabs.append(t)
            tables[n] = tabs
            order.append(n)
        # series the model produces first: they corroborate the off-axis ones
        order.sort(key=lambda n: not tables[n][0].acts)
        K = max((int(t.index[-1]) + 1 for n in order for t in tables[n] if t.index.size), default=0)
        corroborated = np.zeros((self._n_keys, max(K, 1)), bool)
        fits = tuple(self._series_fit(self.series[n], tables[n], K, corroborated) for n in order)
        if self.amplitudes:
            models = dict(models)  # the partners' amplitudes are read from them
        else:
            models = {}  # an evaluation kept for its matches does not keep the models
        if not fits:
            z = np.zeros(0, int)
            return AxisFit(self, models, (), z, np.zeros(0), z, np.zeros(0))
        return AxisFit(
            self,
            models,
            fits,
            np.concatenate([f.series.peaks for f in fits]),
            np.concatenate([f.residuals for f in fits]),
            np.concatenate([f.series.spectra for f in fits]),
            np.concatenate([f.missing for f in fits]),
        )

    def _series_fit(self, ser: _Series, tabs, K: int, corroborated: np.ndarray) -> _SeriesFit:
        S = len(tabs)
        acts = tabs[0].acts
        f, sig, cap = ser.f, ser.sigma, ser.cap
        width = max(K, 1)
        G = np.full((S, width), np.nan)
        L = np.full((S, width), np.nan)
        for j, t in enumerate(tabs):
            G[j, t.index] = t.frequency
            L[j, t.index] = t.level
        lim = _LIM
        if not acts:  # off-axis: only modes paired at this position in a direction that acts
            G = np.where(corroborated[ser.keys], G, np.nan)
        with np.errstate(divide="ignore", invalid="ignore"):
            lr = np.log(G[ser.row] / f[:, None])
            valid = np.abs(lr) <= lim  # nan compares False
        c = np.where(valid, lr / sig[:, None], cap[:, None]) ** 2
        C = np.where(ser.tracks @ valid > 0, ser.tracks @ c, np.inf)
        if acts:
            lo, hi = ser.band
            with np.errstate(invalid="ignore"):
                E = (G >= lo) & (G <= hi) & (L >= ser.floor[:, None])
            miss2 = np.where(E, G * (lim / self.line_sigma), 0.0) ** 2
            C -= ser.track_rows @ miss2
        a = assign(C[:, :K], ser.unmatched) if K else np.full(ser.unmatched.size, -1)
        k_of = a[ser.track]
        has_k = np.flatnonzero(k_of >= 0)
        paired = np.zeros(f.size, bool)
        paired[has_k] = valid[has_k, k_of[has_k]]
        r = cap.copy()
        idx = np.flatnonzero(paired)
        r[idx] = lr[idx, k_of[idx]] / sig[idx]
        if not acts:
            z = np.zeros(G.shape, bool)
            return _SeriesFit(ser, G, L, k_of, paired, r, ~paired, z, z, np.zeros(S))
        if idx.size:
            corroborated[ser.keys[ser.row[idx]], k_of[idx]] = True
        chosen = np.zeros((a.size, width))
        ok = np.flatnonzero(a >= 0)
        chosen[ok, a[ok]] = 1.0
        left = E & ~((ser.track_rows.T @ chosen) > 0)
        missing = np.sqrt(np.sum(np.where(left, miss2, 0.0), axis=1))
        return _SeriesFit(ser, G, L, k_of, paired, r, np.zeros(f.size, bool), left, miss2, missing)


def match_rows(rows, models, *, fmax: float = 2.0e4):
    """Mode-table rows against every mode of their axis, one row per mode (assignment).

    ``rows``: :class:`~slides.compare.dataset.ModeItem` s; ``models``: ``{setting:
    AxisModel}``. Returns ``(residuals [sigma], matches)`` in the rows' order.
    """
    r = np.zeros(len(rows))
    out: list = [None] * len(rows)
    lim = math.log(PARTNER_RANGE)
    groups: dict = {}
    for i, q in enumerate(rows):
        groups.setdefault(q.setting, []).append(i)
    for setting, idx in groups.items():
        g, _ = _poles(models[setting], 1.0, fmax)
        f = np.array([rows[i].frequency for i in idx])
        sg = np.array([rows[i].sigma for i in idx])
        with np.errstate(divide="ignore", invalid="ignore"):
            lr = np.log(g[None, :] / f[:, None]) if g.size else np.zeros((f.size, 0))
        valid = np.abs(lr) <= lim
        cost = np.where(valid, (lr / sg[:, None]) ** 2, np.inf)
        a = assign(cost, (lim / sg) ** 2)
        for n, i in enumerate(idx):
            q = rows[i]
            k = int(a[n])
            ok = k >= 0
            r[i] = lr[n, k] / sg[n] if ok else lim / sg[n]
            out[i] = ModeMatch(
                q.source,
                q.axis,
                q.mode,
                q.axis,
                None,
                None,
                None,
                float(q.frequency),
                None,
                float(g[k]) if ok else None,
                None,
                ok,
                k if ok else None,
                float(r[i] ** 2),
            )
    return r, tuple(out)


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
    """One peak against the model on its own (a spectrum of one peak: its assignment
    is the seen mode of least cost within :data:`PARTNER_RANGE`, none beyond).

    Parameters
    ----------
    model : AxisModel
        The excited axis at the peak's slide positions.
    frequency : float
        Measured peak frequency [Hz].
    point_kind : {"slide", "tool", "motor"}
        Where the peak was seen (which model response shows it).
    any_mode : bool
        Match with every mode of the axis, seen or not (mode tables).
    """
    if any_mode:
        g, _ = _poles(model, 1.0, fmax)
    else:
        g = seen_table(model, point_kind, direction, resolution=resolution, fmax=fmax).frequency
    lim = math.log(PARTNER_RANGE)
    with np.errstate(divide="ignore"):
        lr = np.log(g / frequency) if g.size else np.zeros(0)
    a = assign(np.where(np.abs(lr) <= lim, lr * lr, np.inf)[None, :], np.array([lim * lim]))
    k = int(a[0])
    mf = float(g[k]) if k >= 0 else None
    amp = None
    if mf is not None and amplitude is not None:
        amp = float(np.abs(point_response(model, point_kind, [mf], direction))[0])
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
        model_frequency=mf,
        model_amplitude=amp,
        partner=k >= 0,
        term=None if k < 0 else float(lr[k] ** 2),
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
