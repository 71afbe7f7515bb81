"""Measurements once read: frozen SI objects (FRFs, peak tables, mode tables, the set).

After reading, everything is SI: positions [m], frequencies [Hz], FRFs in SI units of
``output / input`` (``(m/s^2)/(N*m)``, ``(rad/s)/(N*m)``, ...), as frozen objects
(:class:`Frf`, :class:`PeakTable`, :class:`ModeTable`, :class:`MeasurementSet`). The
manifest that lists them is :mod:`slides.model.manifest`; the readers live in
:mod:`slides.io.readers`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from slides.errors import ValidationError
from slides.model.manifest import FrfEntry, Travel


def _frozen_array(values, dtype) -> np.ndarray:
    out = np.array(values, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class FrfData:
    """A frequency response as read from one file, before the manifest's metadata.

    Attributes
    ----------
    frequency : numpy.ndarray
        Strictly increasing, non-negative frequencies [Hz] (read-only).
    h : numpy.ndarray
        Complex response at ``frequency``, in SI units of output/input (read-only).
    coherence : numpy.ndarray or None
        Ordinary coherence in [0, 1] [-], if the source has one.
    source : str
        Where it came from (file path, ``path#dataset 3`` for UFF).
    """

    frequency: np.ndarray
    h: np.ndarray
    coherence: np.ndarray | None
    source: str

    def __post_init__(self):
        object.__setattr__(self, "frequency", _frozen_array(self.frequency, float))
        object.__setattr__(self, "h", _frozen_array(self.h, complex))
        if self.coherence is not None:
            object.__setattr__(self, "coherence", _frozen_array(self.coherence, float))


@dataclass(frozen=True, eq=False)
class Frf:
    """One measured FRF with its metadata, SI throughout.

    Attributes
    ----------
    id : str
        The manifest's id.
    input, output : str
        Quantity names from :data:`slides.model.quantities.QUANTITIES`.
    axis : str
        The excited axis, ``"x"`` or ``"z"``.
    x_position, z_position : float
        Slide positions during the measurement [m].
    frequency : numpy.ndarray
        Frequencies [Hz], strictly increasing.
    h : numpy.ndarray
        Complex FRF in :attr:`unit` (SI units of output/input).
    coherence : numpy.ndarray or None
        Ordinary coherence [-] or None.
    unit : str
        SI unit of ``h``, e.g. ``"(m/s^2)/(N*m)"``.
    source : str
        Data file (``path#dataset N`` for UFF).
    position_label : str or None
        A label such as ``"G"`` (thesis Table 3.2), if given.
    notes : str
        Free text from the manifest.
    """

    id: str
    input: str
    output: str
    axis: str
    x_position: float
    z_position: float
    frequency: np.ndarray
    h: np.ndarray
    coherence: np.ndarray | None
    unit: str
    source: str
    position_label: str | None = None
    notes: str = ""

    @classmethod
    def from_data(cls, entry: FrfEntry, data: FrfData) -> Frf:
        """Combine a manifest entry with the data read from its file."""
        return cls(
            id=entry.id,
            input=entry.input,
            output=entry.output,
            axis=entry.axis,
            x_position=entry.x_position,
            z_position=entry.z_position,
            frequency=data.frequency,
            h=data.h,
            coherence=data.coherence,
            unit=entry.si_unit,
            source=data.source,
            position_label=entry.position_label,
            notes=entry.notes,
        )

    @property
    def omega(self) -> np.ndarray:
        """Angular frequencies 2 pi f [rad/s]."""
        return 2 * np.pi * self.frequency

    @property
    def magnitude(self) -> np.ndarray:
        """|h| in :attr:`unit`."""
        return np.abs(self.h)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase of h, wrapped to (-180, 180] [deg]."""
        return np.degrees(np.angle(self.h))


@dataclass(frozen=True)
class Peak:
    """One spectrum peak of a peak table (SI).

    Attributes
    ----------
    series : int
        Measurement series (thesis Table 3.1: 1-8).
    measurement : str
        Measurement label, e.g. ``"5C"`` (series and position).
    axis : str
        Excited axis (the motor used as shaker), ``"x"`` or ``"z"``.
    point : str
        Measurement point label, e.g. ``"tool_tip"``.
    point_kind : str
        ``"slide"`` or ``"tool"``.
    direction : str
        Measurement direction ``"x"``, ``"y"`` or ``"z"``.
    position_label : str
        Slide-position label, e.g. ``"C"`` (thesis Table 3.2).
    x_position, z_position : float
        Slide positions [m].
    frequency : float
        Peak frequency [Hz].
    amplitude : float
        Peak amplitude in the table's SI unit (e.g. (m/s^2)/(N*m)).
    output : str
        Quantity name of the response, e.g. ``"tool_acceleration_y"``.
    line : int
        CSV line of the row (1-based, header = line 1).
    """

    series: int
    measurement: str
    axis: str
    point: str
    point_kind: str
    direction: str
    position_label: str
    x_position: float
    z_position: float
    frequency: float
    amplitude: float
    output: str
    line: int


def _group(items: Iterable, key: Callable) -> dict:
    out: dict = {}
    for item in items:
        out.setdefault(key(item), []).append(item)
    return {k: tuple(v) for k, v in out.items()}


@dataclass(frozen=True)
class PeakTable:
    """Peaks picked from spectra, with groupings for comparison against a model.

    Attributes
    ----------
    id : str
        The manifest's id.
    input : str
        Quantity name of the excitation, e.g. ``"motor_torque"``.
    unit : str
        SI unit of every :attr:`Peak.amplitude`.
    peaks : tuple of Peak
        In file order.
    source : str
        The CSV file.
    notes : str
        Free text from the manifest.
    """

    id: str
    input: str
    unit: str
    peaks: tuple[Peak, ...]
    source: str
    notes: str = ""

    def __len__(self) -> int:
        return len(self.peaks)

    def __iter__(self):
        return iter(self.peaks)

    def by_axis(self) -> dict[str, tuple[Peak, ...]]:
        """Peaks grouped by excited axis (``"x"``, ``"z"``)."""
        return _group(self.peaks, lambda p: p.axis)

    def by_position(self) -> dict[str, tuple[Peak, ...]]:
        """Peaks grouped by position label (``"A"`` ... ``"I"``)."""
        return _group(self.peaks, lambda p: p.position_label)

    def by_point(self) -> dict[tuple[str, str], tuple[Peak, ...]]:
        """Peaks grouped by (measurement point, direction), e.g. ``("tool_tip", "y")``."""
        return _group(self.peaks, lambda p: (p.point, p.direction))

    def by_series(self) -> dict[int, tuple[Peak, ...]]:
        """Peaks grouped by series number."""
        return _group(self.peaks, lambda p: p.series)

    def by_measurement(self) -> dict[str, tuple[Peak, ...]]:
        """Peaks grouped by measurement label (``"5C"``): one spectrum each."""
        return _group(self.peaks, lambda p: p.measurement)

    def select(
        self,
        *,
        axis: str | None = None,
        series: int | None = None,
        point: str | None = None,
        direction: str | None = None,
        position_label: str | None = None,
        output: str | None = None,
        fmin: float | None = None,
        fmax: float | None = None,
    ) -> tuple[Peak, ...]:
        """Peaks matching every given filter; ``fmin``/``fmax`` bound the frequency [Hz]."""
        want = {
            "axis": axis,
            "series": series,
            "point": point,
            "direction": direction,
            "position_label": position_label,
            "output": output,
        }
        out = []
        for p in self.peaks:
            if any(v is not None and getattr(p, k) != v for k, v in want.items()):
                continue
            if fmin is not None and p.frequency < fmin:
                continue
            if fmax is not None and p.frequency > fmax:
                continue
            out.append(p)
        return tuple(out)


@dataclass(frozen=True)
class MeasuredMode:
    """One row of a mode table: a measured modal frequency, with a prediction if given.

    Attributes
    ----------
    mode : str
        Mode name, e.g. ``"torsional_1"``.
    axis : str
        ``"x"`` or ``"z"``.
    frequency : float
        Measured frequency [Hz].
    predicted : float or None
        The table's predicted frequency [Hz], if it has one.
    line : int
        CSV line (1-based, header = line 1).
    """

    mode: str
    axis: str
    frequency: float
    predicted: float | None
    line: int


@dataclass(frozen=True)
class ModeTable:
    """Measured modal frequencies per (mode, axis)."""

    id: str
    modes: tuple[MeasuredMode, ...]
    source: str
    notes: str = ""

    def __len__(self) -> int:
        return len(self.modes)

    def __iter__(self):
        return iter(self.modes)

    def by_axis(self) -> dict[str, tuple[MeasuredMode, ...]]:
        """Modes grouped by axis."""
        return _group(self.modes, lambda m: m.axis)

    def get(self, mode: str, axis: str) -> MeasuredMode:
        """The row for ``mode`` on ``axis``; raises a one-line error naming the known rows."""
        for m in self.modes:
            if m.mode == mode and m.axis == axis:
                return m
        known = ", ".join(f"{m.mode}/{m.axis}" for m in self.modes)
        raise ValidationError(
            f"no mode {mode!r} on axis {axis!r}; known: {known}", source=self.source
        )


@dataclass(frozen=True, eq=False)
class MeasurementSet:
    """Everything a manifest lists, read and converted to SI.

    Attributes
    ----------
    name, description : str
        From the manifest.
    source : str
        The manifest file.
    machine : str or None
        Path of the measured machine's design file (resolved), if the manifest gives one.
    travel : Travel
        The slides' travel [m] (``None`` per axis if not given).
    frfs : tuple of Frf
        In manifest order.
    peak_tables : tuple of PeakTable
        In manifest order.
    mode_tables : tuple of ModeTable
        In manifest order.
    """

    name: str
    description: str
    source: str
    machine: str | None
    travel: Travel
    frfs: tuple[Frf, ...] = ()
    peak_tables: tuple[PeakTable, ...] = ()
    mode_tables: tuple[ModeTable, ...] = ()

    def _find(self, group: str, id: str):
        for item in getattr(self, group):
            if item.id == id:
                return item
        known = ", ".join(i.id for i in getattr(self, group)) or "(none)"
        raise ValidationError(f"no {group[:-1]} with id {id!r}; known: {known}", source=self.source)

    def frf(self, id: str) -> Frf:
        """The FRF with this id (one-line error listing the known ids otherwise)."""
        return self._find("frfs", id)

    def peak_table(self, id: str) -> PeakTable:
        """The peak table with this id."""
        return self._find("peak_tables", id)

    def mode_table(self, id: str) -> ModeTable:
        """The mode table with this id."""
        return self._find("mode_tables", id)

    def select_frfs(
        self, *, axis: str | None = None, input: str | None = None, output: str | None = None
    ) -> tuple[Frf, ...]:
        """FRFs matching every given filter."""
        want = {"axis": axis, "input": input, "output": output}
        return tuple(
            f for f in self.frfs if all(v is None or getattr(f, k) == v for k, v in want.items())
        )
