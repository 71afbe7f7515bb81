"""Residuals of a model against measurements.

**FRF points.** For a measured FRF ``H`` and the model ``M`` at the same frequency the
error is the complex logarithm ``e = ln(M / H) = ln|M/H| + j arg(M/H)`` (nepers and
radians: a magnitude error of 1 Np weighs like a phase error of 1 rad; the phase is
wrapped to (-pi, pi]). Each point gives two residuals, ``Re e / sigma`` and
``Im e / sigma``. ``sigma`` is the standard deviation of ``ln H``:

* its level per FRF is estimated from the data alone, without any model: the scatter of
  the second difference of ``ln H`` along frequency (``1.4826 MAD / sqrt(6)``, robust to
  the few points at sharp resonances; for white noise of deviation ``sigma`` the
  second difference has deviation ``sqrt(6) sigma``);
* its shape along frequency follows the coherence: the random error of an H1 estimate is
  proportional to ``sqrt(1 - gamma^2) / |gamma|`` (Bendat & Piersol, *Random Data*,
  ch. 9); points with ``gamma^2 < min_coherence`` are dropped.

**Peaks.** Peak tables enter through their likelihood (:class:`.modes.PeakLikelihood`):
measured peaks are assigned to model modes per series (one model mode per track of
peaks across the positions, ``scipy.optimize.linear_sum_assignment``, no nearest
neighbour). A paired peak gives ``ln(f_m / f) / sigma_f`` with ``sigma_f = (df / sqrt 12)
/ f``: the peak lies somewhere on the excitation's line grid of spacing ``df`` (thesis
eq. 3.1: 3.9 Hz), a uniform error of deviation ``df / sqrt(12)``. A peak with no partner
within ±20 % counts as a 20 % miss (``ln 1.2``), whatever the parameters. A model mode a
spectrum should show (seen there, within the table's band, at least as high as the
lowest peak picked in that spectrum) but that has no measured partner costs a 20 % miss
too: these terms are summed into one residual per spectrum, after the peak and mode-row
residuals (:attr:`Evaluation.extra` of them; they are not counted in ``n``). Mode-table
rows (Table 3.3) are assigned to every mode of their axis.

**n and chi^2.** ``n`` is the number of measured values (2 per FRF point, 1 per peak or
mode row); ``chi^2`` the sum of squares of every residual (the missing model peaks'
included).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slides import pipeline as pl
from slides.compare import model_frf as mf
from slides.compare import modes
from slides.compare.dataset import Dataset, Options
from slides.compare.model_spec import ModelSpec
from slides.errors import SlidesError

NEPER_DB = 20.0 / math.log(10.0)  # 1 Np = 8.686 dB


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Model against data at one set of parameter values.

    ``frf_model`` holds the model FRF on each item's points; ``frf_error`` the complex
    log errors ``ln(M / H)``; ``matches`` the :class:`~slides.compare.modes.ModeMatch` of
    every peak item then every mode item; ``residuals`` the full residual vector
    (module docstring); ``failed`` the reason when the model could not be evaluated;
    ``extra`` the number of residuals at the end that are not measured values (the
    model peaks missing from each spectrum), ``unseen`` those model peaks
    (:class:`~slides.compare.modes.ModelPeak`).
    """

    data: Dataset
    frf_model: tuple[np.ndarray, ...]
    frf_error: tuple[np.ndarray, ...]
    matches: tuple[modes.ModeMatch, ...]
    residuals: np.ndarray
    failed: str | None = None
    extra: int = 0
    unseen: tuple[modes.ModelPeak, ...] = ()

    @property
    def chi2(self) -> float:
        return float(self.residuals @ self.residuals)

    @property
    def n(self) -> int:
        return int(self.residuals.size) - self.extra

    def frf_residuals(self, i: int) -> np.ndarray:
        """Normalised residual magnitude per point of FRF item ``i``: ``|e| / sigma``."""
        return np.abs(self.frf_error[i]) / self.data.frfs[i].sigma

    def peak_residuals(self) -> np.ndarray:
        """Residual of every peak then mode item (signed, in sigmas), then the missing
        model peaks' residual of every spectrum."""
        n_f = 2 * sum(i.index.size for i in self.data.frfs)
        return self.residuals[n_f:]

    def summary(self) -> ErrorSummary:
        return ErrorSummary.of(self)


@dataclass(frozen=True)
class ErrorSummary:
    """The error of a model against a data set in a few numbers.

    Attributes
    ----------
    frf_db : float or None
        Coherence-weighted RMS of ``|ln(M/H)|`` over every FRF point, in dB (1 Np =
        8.686 dB; a phase error of 1 rad counts as 1 Np) [dB].
    frf_magnitude_db, frf_phase_deg : float or None
        RMS magnitude error [dB] and RMS phase error [deg] over every FRF point.
    peak_pct : float or None
        RMS of ``100 |ln(f_model / f)|`` over peaks and mode rows, a peak without a
        partner counted at the 20 % cap [%].
    unpaired : int
        Peaks and mode rows without a model partner.
    unseen : int
        Model peaks a measured spectrum should show but does not (:mod:`.modes`).
    chi2 : float
        Sum of squared residuals [-].
    n : int
        Number of residuals.
    """

    frf_db: float | None
    frf_magnitude_db: float | None
    frf_phase_deg: float | None
    peak_pct: float | None
    unpaired: int
    chi2: float
    n: int
    unseen: int = 0

    @classmethod
    def of(cls, ev: Evaluation) -> ErrorSummary:
        frf_db = mag = ph = None
        if ev.data.frfs and not ev.failed:
            e = np.concatenate(ev.frf_error)
            w = np.concatenate([i.weight for i in ev.data.frfs])
            frf_db = NEPER_DB * float(np.sqrt(np.sum(w * np.abs(e) ** 2) / np.sum(w)))
            mag = NEPER_DB * float(np.sqrt(np.mean(e.real**2)))
            ph = math.degrees(float(np.sqrt(np.mean(e.imag**2))))
        peak = None
        unpaired = 0
        if ev.matches and not ev.failed:
            cap = math.log(modes.PARTNER_RANGE)
            r = [
                min(abs(math.log(m.model_frequency / m.frequency)), cap) if m.partner else cap
                for m in ev.matches
            ]
            peak = 100.0 * float(np.sqrt(np.mean(np.square(r))))
            unpaired = sum(not m.partner for m in ev.matches)
        unseen = 0 if ev.failed else len(ev.unseen)
        return cls(frf_db, mag, ph, peak, unpaired, ev.chi2, ev.n, unseen)

    @property
    def value(self) -> float:
        """The headline error: ``frf_db`` when there are FRFs, else ``peak_pct``."""
        v = self.frf_db if self.frf_db is not None else self.peak_pct
        return float("nan") if v is None else v

    @property
    def unit(self) -> str:
        return "dB" if self.frf_db is not None else "%"

    @property
    def rms_sigma(self) -> float:
        """sqrt(chi^2 / n): 1 when the model is right and sigma is [-]."""
        return math.sqrt(self.chi2 / max(self.n, 1))

    def to_dict(self) -> dict:
        return {
            "error": self.value,
            "unit": self.unit,
            "frf_db": self.frf_db,
            "frf_magnitude_db": self.frf_magnitude_db,
            "frf_phase_deg": self.frf_phase_deg,
            "peak_pct": self.peak_pct,
            "unpaired": self.unpaired,
            "unseen_model_peaks": self.unseen,
            "chi2": self.chi2,
            "n": self.n,
            "rms_sigma": self.rms_sigma,
        }


#: Residual of every point when the model cannot be evaluated, in units of that
#: residual's own scale: 50 Np (434 dB) or 50 rad over sigma, beyond any real misfit.
PENALTY = 50.0


#: Evaluations an :class:`Objective` keeps (by their exact parameter values).
RECENT = 64


class Objective:
    """Residuals of ``spec`` with ``free`` parameters against ``data``.

    Parameters
    ----------
    spec : ModelSpec
        The design and the effects (with the effects to fit switched on).
    free : tuple of FreeParameter
        Parameters to vary.
    data : Dataset
    options : Options
    """

    def __init__(
        self,
        spec: ModelSpec,
        free,
        data: Dataset,
        options: Options = Options(),
        *,
        amplitudes: bool = False,
    ):
        self.spec = spec
        self.free = tuple(free)
        self.data = data
        self.options = options
        self.amplitudes = amplitudes
        self.calls = 0
        self._recent: dict[bytes, Evaluation] = {}
        self._settings, self._axes = data.settings, data.axes
        self._fixed_rows: dict = {}
        # the axes the free parameters act on; the others' models are built once
        axes = set()
        for p in self.free:
            axes |= set(data.axes) if p.axis is None else {p.axis}
        self._touched = axes
        self._penalty = None
        self._fixed_models: dict = {}
        self._fixed_peaks: dict = {}
        # modes far above the data cannot be partners (PARTNER_RANGE): not searched
        fs = [i.frequency for i in (*data.peaks, *data.modes)]
        self._fmax = modes.PARTNER_RANGE * 1.05 * max(fs) if fs else 2.0e4
        self._peaks = modes.PeakLikelihood(
            data.peaks,
            resolution=options.peak_resolution,
            fmax=self._fmax,
            amplitudes=amplitudes,
        )
        # one frequency grid per setting: every FRF there is read off one plant solve
        grids: dict[tuple, list] = {}
        for item in data.frfs:
            grids.setdefault(self.model_key(item.setting), []).append(item.frequency)
        self._grid = {k: np.unique(np.concatenate(v)) for k, v in grids.items()}
        self._at = [
            np.searchsorted(self._grid[self.model_key(i.setting)], i.frequency) for i in data.frfs
        ]
        groups: dict[tuple, list[int]] = {}
        for n, item in enumerate(data.frfs):
            groups.setdefault(self.model_key(item.setting), []).append(n)
        self._groups = tuple(
            (k, tuple(v), [(data.frfs[i].frf.input, data.frfs[i].frf.output) for i in v])
            for k, v in groups.items()
        )
        # every FRF's points in one array: the log error is one set of array operations
        sizes = [i.index.size for i in data.frfs]
        self._bounds = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        self._log_h = np.concatenate([i.log_h for i in data.frfs]) if data.frfs else np.zeros(0)
        sig = [np.broadcast_to(np.asarray(i.sigma, float), (i.index.size,)) for i in data.frfs]
        self._sigma = np.concatenate(sig) if sig else np.zeros(0)
        # residual order: each FRF's real parts, then its imaginary parts
        b = self._bounds
        self._re_at = np.concatenate(
            [np.arange(2 * b[i], 2 * b[i] + sizes[i]) for i in range(len(sizes))]
        ).astype(int) if sizes else np.zeros(0, int)
        self._im_at = self._re_at + np.repeat(np.asarray(sizes, int), sizes)

    @staticmethod
    def model_key(setting) -> tuple:
        """An axis model depends on its own slide's position only."""
        axis, x, z = setting
        return (axis, x if axis == "x" else z)

    def models(self, values) -> dict[tuple, pl.AxisModel]:
        """The evaluated axis model at every setting of the data (keyed by setting).

        Where no effect on an axis has a position field set (nothing moves with the
        slide), every setting of that axis shares one model (one plant solve per grid).
        """
        spec = self.spec.with_values(self.free, values) if self.free else self.spec
        effects = spec.effect_set()
        moving = {a: self._moves(effects, a) for a in self._axes}
        built: dict[tuple, pl.AxisModel] = {}
        out = {}
        for s in self._settings:
            key = self.model_key(s) if moving.get(s[0], True) else (s[0],)
            if key not in built:
                if s[0] not in self._touched and key in self._fixed_models:
                    built[key] = self._fixed_models[key]
                else:
                    built[key] = pl.axis_model(
                        spec.machine,
                        s[0],
                        effects=effects,
                        position=(s[1], s[2]),
                        nut_direction=self.options.nut_direction,
                    )
                    if s[0] not in self._touched:
                        self._fixed_models[key] = built[key]
            out[s] = built[key]
        return out

    @staticmethod
    def _moves(effects, axis: str) -> bool:
        """Whether an effect on ``axis`` has a position field set (moves with the slide)."""
        for _, params in effects:
            here = pl.params_for_axis(params, axis)
            if here is not None and any(
                getattr(here, name, None) is not None for name in pl.POSITION_FIELDS
            ):
                return True
        return False

    def evaluate(self, values=()) -> Evaluation:
        """Model against data at ``values`` [SI].

        The last :data:`RECENT` evaluations are kept by their exact values: a scan's
        lines through one point and a fit started from a scanned point ask for the same
        values again (about 15 % of a real-data diagnosis's evaluations).
        """
        self.calls += 1
        key = np.asarray(values, float).tobytes()
        hit = self._recent.get(key)
        if hit is not None:
            return hit
        ev = self._evaluate(values)
        if len(self._recent) >= RECENT:
            self._recent.pop(next(iter(self._recent)))
        self._recent[key] = ev
        return ev

    def _evaluate(self, values) -> Evaluation:
        data = self.data
        try:
            models = self.models(values)
            b = self._bounds
            m_all = np.empty(b[-1], complex)
            for key, idx, pairs in self._groups:
                hs = mf.responses(models[data.frfs[idx[0]].setting], pairs, self._grid[key])
                for i, h in zip(idx, hs, strict=True):
                    m_all[b[i] : b[i + 1]] = h[self._at[i]]
            with np.errstate(divide="ignore", invalid="ignore"):
                e_all = np.log(m_all) - self._log_h
            e_all = e_all.real + 1j * np.angle(np.exp(1j * e_all.imag))
            if not np.all(np.isfinite(e_all)):
                raise FloatingPointError("the model FRF is not finite")
            res_frf = np.empty(2 * b[-1])
            res_frf[self._re_at] = e_all.real / self._sigma
            res_frf[self._im_at] = e_all.imag / self._sigma
            frf_model = tuple(m_all[b[i] : b[i + 1]] for i in range(len(data.frfs)))
            frf_error = tuple(e_all[b[i] : b[i + 1]] for i in range(len(data.frfs)))
            matches, pr, extra, unseen = self._peak_part(models)
            res = np.concatenate([res_frf, pr, extra])
            return Evaluation(
                data,
                frf_model,
                frf_error,
                matches,
                res,
                extra=extra.size,
                unseen=unseen,
            )
        except (SlidesError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            return Evaluation(
                data, (), (), (), self.penalty(), failed=str(exc), extra=self._n_extra
            )

    @property
    def _n_extra(self) -> int:
        return self._peaks.n_spectra if self.data.peaks else 0

    def _peak_part(self, models):
        """Peak and mode-row matches, their residuals and the missing model peaks'
        residual per spectrum (:class:`~slides.compare.modes.PeakLikelihood`); the peaks
        of an axis no free parameter acts on are assigned once."""
        data, lik = self.data, self._peaks
        pr = np.zeros(len(data.peaks))
        extra = np.zeros(self._n_extra)
        fits = []
        for axis in lik.axes:
            fit = self._fixed_peaks.get(axis)
            if fit is None:
                fit = lik.axis_fit(axis, models)
                if axis not in self._touched:
                    self._fixed_peaks[axis] = fit
            pr[fit.peaks] = fit.residuals
            extra[fit.spectra] = fit.missing
            fits.append(fit)
        rows: list = []
        if data.modes:
            r = np.zeros(len(data.modes))
            rows = [None] * len(data.modes)
            for axis in self._axes:
                hit = self._fixed_rows.get(axis)
                if hit is None:
                    idx = [i for i, q in enumerate(data.modes) if q.axis == axis]
                    if not idx:
                        continue
                    ra, ma = modes.match_rows([data.modes[i] for i in idx], models, fmax=self._fmax)
                    hit = (idx, ra, ma)
                    if axis not in self._touched:
                        self._fixed_rows[axis] = hit
                idx, ra, ma = hit
                r[idx] = ra
                for i, m in zip(idx, ma, strict=True):
                    rows[i] = m
            pr = np.concatenate([pr, r])

        def matches():
            out: list = [None] * len(data.peaks)
            for fit in fits:
                for i, m in zip(fit.peaks, fit.matches, strict=True):
                    out[i] = m
            return (*out, *rows)

        def unseen():
            return [u for fit in fits for u in fit.unseen]

        return modes.Lazy(matches), pr, extra, modes.Lazy(unseen)

    def penalty(self) -> np.ndarray:
        """Residuals of a model that cannot be evaluated (:data:`PENALTY` per residual
        scale; nothing for the missing model peaks)."""
        if self._penalty is None:
            parts = [PENALTY / i.sigma for i in self.data.frfs for _ in (0, 1)]
            parts.append(
                np.array([PENALTY / q.sigma for q in (*self.data.peaks, *self.data.modes)])
            )
            parts.append(np.zeros(self._n_extra))
            self._penalty = np.concatenate(parts) if parts else np.zeros(0)
        return self._penalty

    def values(self, u) -> np.ndarray:
        """Parameter values [SI] at fit coordinates ``u``."""
        return np.array([p.from_u(x) for p, x in zip(self.free, u, strict=True)], float)

    def coordinates(self, values) -> np.ndarray:
        return np.array([p.to_u(x) for p, x in zip(self.free, values, strict=True)], float)

    def residuals(self, u) -> np.ndarray:
        """Residual vector at fit coordinates ``u`` (for least squares)."""
        return self.evaluate(self.values(u)).residuals

    def with_data(self, data: Dataset) -> Objective:
        return Objective(self.spec, self.free, data, self.options, amplitudes=self.amplitudes)
