"""Errors of a model against measurements: per FRF, per band, per slide position, per peak.

Definitions (``M`` model, ``H`` measured, at the measured frequencies):

* magnitude error ``20 log10 |M / H|`` [dB]; phase error ``arg(M / H)`` wrapped to
  (-180, 180] [deg]; both reported as RMS over the points of an FRF or a band;
* coherence-weighted error: RMS of the complex log error ``|ln(M / H)|`` (1 Np = 8.686 dB
  and 1 rad weigh the same) with the coherence ``gamma^2`` as weight (1 without one), in
  dB: one number per FRF, band or position;
* a band **fails** when its RMS magnitude error exceeds ``magnitude_limit_db`` (2 dB)
  or its RMS phase error ``phase_limit_deg`` (20 deg), :class:`~slides.compare.dataset.Options`;
* bands: octave bands centred on ``1000 * 2^k`` Hz (IEC 61260 nominal edges
  ``f_c 2^(+-1/2)``) over the FRF's range, or the user's ``(lo, hi)`` pairs.

:func:`compare` returns a frozen :class:`CompareResult` with all of this, the mode table
(:mod:`.modes`) and what was skipped and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slides.compare import dataset as ds
from slides.compare import model_spec as msp
from slides.compare import residuals as rsd
from slides.compare.dataset import Dataset, Options
from slides.compare.modes import PARTNER_RANGE, ModeMatch, match, pick_peaks
from slides.compare.residuals import NEPER_DB, Evaluation
from slides.model.design import Machine


@dataclass(frozen=True)
class Band:
    """A frequency band ``[lo, hi)`` [Hz]."""

    lo: float
    hi: float

    @property
    def centre(self) -> float:
        return math.sqrt(self.lo * self.hi)

    @property
    def label(self) -> str:
        return f"{self.lo:.0f}-{self.hi:.0f} Hz"


def octave_bands(fmin: float, fmax: float, fraction: int = 1) -> tuple[Band, ...]:
    """``1/fraction``-octave bands centred on ``1000 * 2^(k/fraction)`` Hz covering [fmin, fmax].

    Examples
    --------
    >>> [b.label for b in octave_bands(100.0, 700.0)]
    ['88-177 Hz', '177-354 Hz', '354-707 Hz']
    """
    lo_k = math.floor(fraction * math.log2(fmin / 1000.0) + 0.5)
    hi_k = math.ceil(fraction * math.log2(fmax / 1000.0) - 0.5)
    out = []
    for k in range(lo_k, hi_k + 1):
        fc = 1000.0 * 2 ** (k / fraction)
        out.append(Band(fc * 2 ** (-0.5 / fraction), fc * 2 ** (0.5 / fraction)))
    return tuple(out)


def parse_bands(text: str) -> tuple[tuple[float, float], ...]:
    """``"10-100,100-1000"`` -> ``((10, 100), (100, 1000))`` [Hz].

    Raises
    ------
    ValueError
        On anything else.
    """
    out = []
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        try:
            a, b = float(lo), float(hi)
        except ValueError:
            raise ValueError(f"band {part.strip()!r}: expected LO-HI in Hz, e.g. 100-200") from None
        if not (sep and 0 < a < b):
            raise ValueError(f"band {part.strip()!r}: expected 0 < LO < HI")
        out.append((a, b))
    return tuple(out)


@dataclass(frozen=True)
class BandError:
    """Errors of one FRF in one band (RMS over its points)."""

    band: Band
    n: int
    magnitude_db: float
    phase_deg: float
    weighted_db: float
    failing: bool

    def to_dict(self) -> dict:
        return {
            "lo": self.band.lo,
            "hi": self.band.hi,
            "n": self.n,
            "magnitude_db": self.magnitude_db,
            "phase_deg": self.phase_deg,
            "weighted_db": self.weighted_db,
            "failing": self.failing,
        }


@dataclass(frozen=True, eq=False)
class FrfError:
    """Model against one measured FRF.

    Attributes
    ----------
    id, input, output, axis : str
        From the measurement.
    x_position, z_position : float
        [m].
    position_label : str or None
    frequency : ndarray
        Points compared [Hz].
    measured, model : ndarray
        Complex FRFs on those points (SI).
    magnitude_db, phase_deg, weighted_db : float
        RMS magnitude error [dB], RMS phase error [deg], coherence-weighted error [dB].
    max_magnitude_db, max_phase_deg : float
        Largest absolute errors.
    bands : tuple of BandError
    unit : str
        SI unit of the FRF (``"m/N"``, ``"(m/s^2)/N"``, ...).
    coherence : ndarray or None
        The measurement's ordinary coherence on the compared points (None: the data carry
        none).
    """

    id: str
    input: str
    output: str
    axis: str
    x_position: float
    z_position: float
    position_label: str | None
    frequency: np.ndarray
    measured: np.ndarray
    model: np.ndarray
    weight: np.ndarray
    magnitude_db: float
    phase_deg: float
    weighted_db: float
    max_magnitude_db: float
    max_phase_deg: float
    bands: tuple[BandError, ...]
    unit: str = ""
    coherence: np.ndarray | None = None

    @property
    def failing_bands(self) -> tuple[BandError, ...]:
        return tuple(b for b in self.bands if b.failing)

    def to_dict(self, *, curves: bool = False) -> dict:
        out = {
            "id": self.id,
            "input": self.input,
            "output": self.output,
            "axis": self.axis,
            "x_position": self.x_position,
            "z_position": self.z_position,
            "position": self.position_label,
            "n": int(self.frequency.size),
            "magnitude_db": self.magnitude_db,
            "phase_deg": self.phase_deg,
            "weighted_db": self.weighted_db,
            "max_magnitude_db": self.max_magnitude_db,
            "max_phase_deg": self.max_phase_deg,
            "bands": [b.to_dict() for b in self.bands],
        }
        if curves:
            out["frequency"] = self.frequency.tolist()
        return out


def _rms(x) -> float:
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")


def frf_error(
    item: ds.FrfItem, model: np.ndarray, error: np.ndarray, options: Options = Options()
) -> FrfError:
    """Errors of one prepared FRF (:class:`~slides.compare.dataset.FrfItem`) against ``model``."""
    f = item.frequency
    mag = NEPER_DB * error.real
    ph = np.degrees(error.imag)
    w = item.weight
    bands = (
        octave_bands(f.min(), f.max())
        if options.bands is None
        else tuple(Band(a, b) for a, b in options.bands)
    )
    out = []
    for b in bands:
        sel = (f >= b.lo) & (f < b.hi)
        if not sel.any():
            continue
        m, p = _rms(mag[sel]), _rms(ph[sel])
        wd = NEPER_DB * float(np.sqrt(np.sum(w[sel] * np.abs(error[sel]) ** 2) / np.sum(w[sel])))
        fails = m > options.magnitude_limit_db or p > options.phase_limit_deg
        out.append(BandError(b, int(sel.sum()), m, p, wd, bool(fails)))
    frf = item.frf
    return FrfError(
        id=frf.id,
        input=frf.input,
        output=frf.output,
        axis=frf.axis,
        x_position=frf.x_position,
        z_position=frf.z_position,
        position_label=frf.position_label,
        frequency=f,
        measured=np.exp(item.log_h),
        model=model,
        weight=w,
        magnitude_db=_rms(mag),
        phase_deg=_rms(ph),
        weighted_db=NEPER_DB * float(np.sqrt(np.sum(w * np.abs(error) ** 2) / np.sum(w))),
        max_magnitude_db=float(np.max(np.abs(mag))),
        max_phase_deg=float(np.max(np.abs(ph))),
        bands=tuple(out),
        unit=frf.unit,
        coherence=None if frf.coherence is None else np.asarray(frf.coherence, float)[item.index],
    )


@dataclass(frozen=True)
class PositionError:
    """Errors at one pair of slide positions, over every FRF and peak there."""

    label: str
    x_position: float
    z_position: float
    frf_db: float | None
    peak_pct: float | None
    n_frfs: int
    n_peaks: int

    def to_dict(self) -> dict:
        return {
            "position": self.label,
            "x_position": self.x_position,
            "z_position": self.z_position,
            "frf_db": self.frf_db,
            "peak_pct": self.peak_pct,
            "n_frfs": self.n_frfs,
            "n_peaks": self.n_peaks,
        }


def position_errors(ev: Evaluation) -> tuple[PositionError, ...]:
    """Error against slide position: one row per position group of the data."""
    data = ev.data
    out = []
    for label, (x, z) in data.groups().items():
        at = lambda s, x=x, z=z: s[1] == x and s[2] == z  # noqa: E731
        idx = [i for i, it in enumerate(data.frfs) if at(it.setting)]
        frf_db = None
        if idx and not ev.failed:
            e = np.concatenate([ev.frf_error[i] for i in idx])
            w = np.concatenate([data.frfs[i].weight for i in idx])
            frf_db = NEPER_DB * float(np.sqrt(np.sum(w * np.abs(e) ** 2) / np.sum(w)))
        pk = [m for m, it in zip(ev.matches, data.peaks, strict=False) if at(it.setting)]
        peak = None
        if pk:
            cap = math.log(PARTNER_RANGE)
            r = [
                min(abs(math.log(m.model_frequency / m.frequency)), cap) if m.partner else cap
                for m in pk
            ]
            peak = 100.0 * _rms(r)
        out.append(PositionError(label, x, z, frf_db, peak, len(idx), len(pk)))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class CompareResult:
    """Model against measurements (frozen).

    Attributes
    ----------
    design : str
        The design's name.
    data : str
        The measurement set's name.
    effects : tuple of (slot, name, source)
        The effects that were on.
    summary : ErrorSummary
        Headline errors.
    frfs : tuple of FrfError
    positions : tuple of PositionError
    modes : tuple of ModeMatch
        Every measured peak (peak tables, then peaks picked from FRFs) and mode-table row
        with its model partner.
    skipped : tuple of (id, reason)
    evaluation : Evaluation
    options : Options
    """

    design: str
    data: str
    effects: tuple[tuple[str, str, str], ...]
    summary: rsd.ErrorSummary
    frfs: tuple[FrfError, ...]
    positions: tuple[PositionError, ...]
    modes: tuple[ModeMatch, ...]
    skipped: tuple[tuple[str, str], ...]
    evaluation: Evaluation
    options: Options

    @property
    def unpaired(self) -> tuple[ModeMatch, ...]:
        return tuple(m for m in self.modes if not m.partner)

    def to_dict(self) -> dict:
        return {
            "design": self.design,
            "data": self.data,
            "effects": [{"slot": s, "name": n, "source": src} for s, n, src in self.effects],
            "summary": self.summary.to_dict(),
            "frfs": [f.to_dict() for f in self.frfs],
            "positions": [p.to_dict() for p in self.positions],
            "modes": [m.to_dict() for m in self.modes],
            "skipped": [{"id": i, "reason": r} for i, r in self.skipped],
            "nut_direction": self.options.nut_direction,
        }


def picked_peaks(data: Dataset, ev: Evaluation, objective: rsd.Objective) -> tuple[ModeMatch, ...]:
    """Peaks picked from the measured acceleration/speed FRFs, matched with the model."""
    from slides.pipeline import axis_model

    out = []
    cache: dict = {}
    for item in data.frfs:
        frf = item.frf
        if frf.input not in ("motor_torque", "motor_current") or not (
            frf.output == "motor_speed"
            or frf.output.endswith("acceleration")
            or "acceleration_" in frf.output
        ):
            continue
        point = (
            "motor"
            if frf.output == "motor_speed"
            else ("tool" if frf.output.startswith("tool_") else "slide")
        )
        f = item.frequency
        for fp, amp in pick_peaks(f, np.exp(item.log_h), fmin=f.min() * 1.05):
            s = item.setting
            if s not in cache:
                cache[s] = axis_model(
                    objective.spec.machine,
                    s[0],
                    effects=objective.spec.effect_set(),
                    position=(s[1], s[2]),
                    nut_direction=objective.options.nut_direction,
                )
            out.append(
                match(
                    cache[s],
                    frequency=fp,
                    point_kind=point,
                    source=f"{frf.id}",
                    point=point,
                    direction=frf.axis,
                    position_label=frf.position_label,
                    amplitude=amp,
                )
            )
    return tuple(out)


def compare(
    machine: Machine,
    measurements,
    *,
    options: Options = Options(),
    spec: msp.ModelSpec | None = None,
    data: Dataset | None = None,
) -> CompareResult:
    """Compare a design (with its effects) with measurements.

    Parameters
    ----------
    machine : Machine
        The design; its ``effects`` are on.
    measurements : MeasurementSet
        From :func:`slides.io.readers.manifest.load_measurements`.
    options : Options
        Nut direction, coherence limit, failing-band limits, bands.
    spec : ModelSpec, optional
        Use these effect choices instead of the design's.
    data : Dataset, optional
        Already prepared data (:func:`~slides.compare.dataset.build_dataset`).

    Returns
    -------
    CompareResult
    """
    data = data or ds.build_dataset(measurements, machine, options)
    if data.empty:  # as diagnose and calibrate: no empty comparison
        from slides.errors import ValidationError

        reasons = "; ".join(f"{i}: {r}" for i, r in data.skipped[:3])
        raise ValidationError(
            "no measurement the model can be compared with" + (f" ({reasons})" if reasons else "")
        )
    spec = spec or msp.ModelSpec.from_machine(machine)
    obj = rsd.Objective(spec, (), data, options, amplitudes=True)
    ev = obj.evaluate(())
    if ev.failed:
        from slides.errors import ModelError

        raise ModelError(f"the model cannot be evaluated against the data: {ev.failed}")
    frfs = tuple(
        frf_error(item, ev.frf_model[i], ev.frf_error[i], options)
        for i, item in enumerate(data.frfs)
    )
    effects = tuple((e.slot, e.name, e.source) for e, _ in spec.effect_set())
    return CompareResult(
        design=machine.name,
        data=data.name,
        effects=effects,
        summary=ev.summary(),
        frfs=frfs,
        positions=position_errors(ev),
        modes=ev.matches + picked_peaks(data, ev, obj),
        skipped=data.skipped,
        evaluation=ev,
        options=options,
    )
