"""Measurements prepared for comparison: the points used, their ``sigma``, grouped by setting.

The ``sigma`` of an FRF point is the standard deviation of ``ln H``, estimated from the
data alone (:func:`noise_level`, the scatter of the second difference along frequency)
and shaped by the coherence (the random error of an H1 estimate, Bendat & Piersol, *Random
Data*, ch. 9); a peak's is the line spacing of the excitation over sqrt 12 (thesis eq.
3.1). How they enter the residuals: :mod:`slides.compare.residuals`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from slides import pipeline as pl
from slides.compare import model_frf as mf
from slides.errors import ValidationError
from slides.model.design import Machine


@dataclass(frozen=True)
class Options:
    """Settings shared by compare, diagnose and calibrate.

    Attributes
    ----------
    nut_direction : {-1, +1}
        How the nut moves with the slide (:mod:`.model_frf`).
    min_coherence : float
        FRF points with a lower coherence are not compared [-].
    peak_resolution : float
        Line spacing of the excitation that the peaks were read on [Hz] (thesis eq. 3.1).
    fast_points : int
        FRF points per FRF in the coarse scan and the first least-squares pass.
    magnitude_limit_db, phase_limit_deg : float
        A band fails when its RMS magnitude error [dB] or RMS phase error [deg] exceeds
        these.
    bands : tuple of (float, float) or None
        Frequency bands [Hz] of the per-band errors; None: octave bands.
    """

    nut_direction: int = pl.NUT_DIRECTION
    min_coherence: float = 0.2
    peak_resolution: float = 3.9
    fast_points: int = 100
    magnitude_limit_db: float = 2.0
    phase_limit_deg: float = 20.0
    bands: tuple[tuple[float, float], ...] | None = None


# --------------------------------------------------------------------------- data


def _setting(axis: str, x: float, z: float) -> tuple[str, float, float]:
    return (axis, round(float(x), 9), round(float(z), 9))


def noise_level(h) -> float:
    """Model-free standard deviation of ``ln h`` per component [Np or rad] (see module doc).

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> f = np.geomspace(10, 1000, 2000)
    >>> h = 1 / (2j * np.pi * f) ** 2 * (1 + 0.01 * (rng.standard_normal(2000)
    ...     + 1j * rng.standard_normal(2000)) / np.sqrt(2))
    >>> round(float(noise_level(h) / (0.01 / np.sqrt(2))), 1)
    1.0
    """
    h = np.asarray(h, complex)
    if h.size < 5:
        return 1e-2
    lg = np.log(np.abs(h)) + 1j * np.unwrap(np.angle(h))
    d2 = lg[:-2] - 2 * lg[1:-1] + lg[2:]
    parts = []
    for x in (d2.real, d2.imag):
        parts.append(1.4826 * np.median(np.abs(x - np.median(x))) / math.sqrt(6.0))
    return float(max(math.sqrt(0.5 * (parts[0] ** 2 + parts[1] ** 2)), 1e-4))


@dataclass(frozen=True, eq=False)
class FrfItem:
    """A measured FRF prepared for comparison: the points used and their ``sigma``."""

    frf: Any
    index: np.ndarray
    sigma: np.ndarray
    weight: np.ndarray
    log_h: np.ndarray
    setting: tuple

    @property
    def frequency(self) -> np.ndarray:
        return self.frf.frequency[self.index]

    def thinned(self, n: int) -> FrfItem:
        """The same FRF on at most ``n`` points, the nearest to a log-spaced grid (so that
        FRFs measured on one grid keep the same frequencies)."""
        if self.index.size <= n:
            return self
        f = self.frequency
        target = np.geomspace(f[0], f[-1], n)
        pick = np.unique(np.clip(np.searchsorted(f, target), 0, f.size - 1))
        return self.picked(pick)

    def picked(self, pick) -> FrfItem:
        """The same FRF on the points ``pick`` (an index array, mask or slice of its
        points) only."""
        return replace(
            self,
            index=self.index[pick],
            sigma=self.sigma[pick],
            weight=self.weight[pick],
            log_h=self.log_h[pick],
        )


@dataclass(frozen=True)
class PeakItem:
    """A measured peak (peak table row or picked from an FRF)."""

    source: str
    axis: str
    point: str
    point_kind: str
    direction: str
    position_label: str | None
    frequency: float
    amplitude: float | None
    sigma: float
    setting: tuple


@dataclass(frozen=True)
class ModeItem:
    """A mode-table row (Table 3.3 style), matched with every mode of its axis."""

    source: str
    axis: str
    mode: str
    frequency: float
    sigma: float
    setting: tuple


@dataclass(frozen=True, eq=False)
class Dataset:
    """What a model can be compared with: FRFs, peaks and mode rows, grouped by setting.

    ``skipped`` lists ``(id, reason)`` of the measurements the model cannot produce.
    """

    name: str
    frfs: tuple[FrfItem, ...] = ()
    peaks: tuple[PeakItem, ...] = ()
    modes: tuple[ModeItem, ...] = ()
    skipped: tuple[tuple[str, str], ...] = ()

    @property
    def settings(self) -> tuple[tuple, ...]:
        seen: dict = {}
        for item in (*self.frfs, *self.peaks, *self.modes):
            seen.setdefault(item.setting, None)
        return tuple(seen)

    @property
    def axes(self) -> tuple[str, ...]:
        return tuple(sorted({s[0] for s in self.settings}, key="zx".index))

    @property
    def n(self) -> int:
        return 2 * sum(i.index.size for i in self.frfs) + len(self.peaks) + len(self.modes)

    @property
    def empty(self) -> bool:
        return not (self.frfs or self.peaks or self.modes)

    def positions(self, axis: str | None = None) -> np.ndarray:
        """Slide positions of ``axis`` (of the excited axis when None) in the data [m]."""
        out = []
        for a, x, z in self.settings:
            if axis is None or a == axis:
                out.append(x if (axis or a) == "x" else z)
        return np.asarray(out, float)

    def groups(self) -> dict[str, tuple]:
        """Position groups ``{label: (x, z)}`` (label from the data, else the positions)."""
        out: dict[str, tuple] = {}
        for item in (*self.frfs, *self.peaks):
            _, x, z = item.setting
            label = (
                item.frf.position_label if isinstance(item, FrfItem) else item.position_label
            ) or f"x{x * 1e3:g}/z{z * 1e3:g}"
            out.setdefault(label, (x, z))
        return out

    def select(self, keep) -> Dataset:
        """Items whose ``(x, z)`` position satisfies ``keep((x, z))`` (mode rows always)."""
        return replace(
            self,
            frfs=tuple(i for i in self.frfs if keep(i.setting[1:])),
            peaks=tuple(i for i in self.peaks if keep(i.setting[1:])),
        )

    def thinned(self, n: int) -> Dataset:
        return replace(self, frfs=tuple(i.thinned(n) for i in self.frfs))

    def below(self, fraction: float) -> Dataset:
        """FRF points below ``fraction`` of each FRF's top frequency (peaks unchanged)."""
        out = []
        for i in self.frfs:
            keep = i.frequency <= fraction * i.frequency[-1]
            if keep.sum() >= 5:
                out.append(i.picked(keep))
        return replace(self, frfs=tuple(out))

    def has_tool(self) -> bool:
        return any(i.frf.output.startswith("tool_") for i in self.frfs) or any(
            p.point_kind == "tool" for p in self.peaks
        )

    def inputs(self) -> set[str]:
        return {i.frf.input for i in self.frfs}

    def outputs(self) -> set[str]:
        return {i.frf.output for i in self.frfs}


def _check_positions(machine: Machine, axis: str, x: float, z: float, what: str) -> None:
    p = x if axis == "x" else z
    length = machine.axis(axis).screw.length
    if not 0.0 <= p <= length:
        raise ValidationError(
            f"{what}: {axis} position {p * 1e3:g} mm is outside the design's {axis} screw "
            f"(0..{length * 1e3:g} mm); design and measurements do not describe the same axis"
        )


def build_dataset(measurements, machine: Machine, options: Options = Options()) -> Dataset:
    """Prepare a :class:`~slides.model.measurements.MeasurementSet` for comparison.

    Parameters
    ----------
    measurements : MeasurementSet
        Read with :func:`slides.io.readers.manifest.load_measurements`.
    machine : Machine
        The design (positions are checked against its screws).
    options : Options

    Returns
    -------
    Dataset

    Raises
    ------
    ValidationError
        A measured position outside the design's screw (a design/measurement axis
        mismatch).
    """
    frfs, peaks, modes, skipped = [], [], [], []
    for frf in measurements.frfs:
        why = mf.supports(frf.input, frf.output, frf.axis)
        if why:
            skipped.append((frf.id, why))
            continue
        _check_positions(machine, frf.axis, frf.x_position, frf.z_position, f"FRF {frf.id}")
        h = np.asarray(frf.h, complex)
        ok = np.isfinite(h) & (np.abs(h) > 0) & (frf.frequency > 0)
        coh = None if frf.coherence is None else np.asarray(frf.coherence, float)
        if coh is not None:
            ok &= coh >= options.min_coherence
        index = np.flatnonzero(ok)
        if index.size < 5:
            skipped.append((frf.id, "fewer than 5 points with enough coherence"))
            continue
        level = noise_level(h[index])
        if coh is None:
            shape = np.ones(index.size)
        else:
            g2 = np.clip(coh[index], 1e-6, 1 - 1e-9)
            shape = np.sqrt((1 - g2) / g2)
            med = np.median(shape)
            shape = np.clip(shape / med, 0.1, None) if med > 0 else np.ones(index.size)
        weight = np.ones(index.size) if coh is None else coh[index]
        frfs.append(
            FrfItem(
                frf=frf,
                index=index,
                sigma=level * shape,
                weight=weight,
                log_h=np.log(h[index]),
                setting=_setting(frf.axis, frf.x_position, frf.z_position),
            )
        )
    sig = options.peak_resolution / math.sqrt(12.0)
    for table in measurements.peak_tables:
        for p in table.peaks:
            _check_positions(
                machine, p.axis, p.x_position, p.z_position, f"{table.id} line {p.line}"
            )
            peaks.append(
                PeakItem(
                    source=f"{table.id}:{p.measurement}",
                    axis=p.axis,
                    point=p.point,
                    point_kind=p.point_kind,
                    direction=p.direction,
                    position_label=p.position_label,
                    frequency=p.frequency,
                    amplitude=p.amplitude,
                    sigma=sig / p.frequency,
                    setting=_setting(p.axis, p.x_position, p.z_position),
                )
            )
    data = Dataset(measurements.name, tuple(frfs), tuple(peaks))
    for table in measurements.mode_tables:
        for m in table.modes:
            # a modal frequency of the axis: evaluated where most of the data sit
            pos = [s for s in data.settings if s[0] == m.axis]
            if pos:
                x = float(np.median([s[1] for s in pos]))
                z = float(np.median([s[2] for s in pos]))
            else:
                x = z = 0.0
            modes.append(
                ModeItem(
                    source=f"{table.id}:{m.mode}/{m.axis}",
                    axis=m.axis,
                    mode=m.mode,
                    frequency=m.frequency,
                    sigma=sig / m.frequency,
                    setting=_setting(m.axis, x, z),
                )
            )
    return replace(data, modes=tuple(modes), skipped=tuple(skipped))
