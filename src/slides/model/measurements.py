"""Measurements of a machine: the manifest a user writes, and the data objects read from it.

A *manifest* (``manifest.yaml``) lists what was measured on one machine and where the
data lives, all paths relative to the manifest:

- ``frfs``: measured frequency response functions, each from an FRF CSV, a UFF
  dataset 58, or an excitation/response trace turned into an FRF by the H1 estimator;
- ``peak_tables``: resonance peaks picked from spectra (thesis Appendix A style);
- ``mode_tables``: measured modal frequencies with an optional prediction (thesis
  Table 3.3 style).

Every signal is named from a closed vocabulary (:data:`QUANTITIES`) with its SI unit,
so the unit written for an FRF (``"(mm/s^2)/(N*m)"``) is checked with pint against
``output / input`` and converted to SI once, at the edge. Angles are a dimension
(:mod:`slides.model.units`): ``m/rad`` and ``m`` differ, ``rev``, ``deg`` and ``rpm``
convert with their 2 pi factors, and a frequency unit (``frequency_unit``, a sample
rate) may be given as ``rpm`` (60 rpm = 1 Hz).

After reading, everything is SI: positions [m], frequencies [Hz], FRFs in SI units of
``output / input`` (``(m/s^2)/(N*m)``, ``(rad/s)/(N*m)``, ...), as frozen objects
(:class:`Frf`, :class:`PeakTable`, :class:`ModeTable`, :class:`MeasurementSet`). The
readers live in :mod:`slides.io.measurements`.

Example manifest::

    kind: measurements
    name: hembrug100
    machine: ../../hembrug100-measured.yaml
    travel: {x: [0 mm, 200 mm], z: [0 mm, 500 mm]}
    frfs:
      - id: x_torque_speed_G
        file: x_torque_speed_G.csv          # frequency_hz, real, imag [, coherence]
        input: motor_torque
        output: motor_speed
        unit: (rad/s)/(N*m)
        axis: x
        x_position: 20 mm
        z_position: 160 mm
        position_label: G
      - id: z_tool_G
        file: shaker.uff                    # UFF dataset 58, 0-based index in the file
        dataset: 2
        input: motor_torque
        output: tool_acceleration_z
        unit: (m/s^2)/(N*m)
        axis: z
        x_position: 20 mm
        z_position: 160 mm
    peak_tables:
      - id: appendix_a
        file: appendix_a_peaks.csv
        input: motor_torque
        response: acceleration
        amplitude_unit: (mm/s^2)/(N*m)
"""

from __future__ import annotations

import difflib
import functools
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import PurePath
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)

from slides.errors import ValidationError
from slides.model.units import quantity, registry

# --------------------------------------------------------------------------- vocabulary

#: Every signal a manifest can name, with the SI unit it is stored in.
QUANTITIES: dict[str, str] = {
    "motor_torque": "N*m",
    "motor_current": "A",
    "current_setpoint": "A",
    "motor_angle": "rad",
    "motor_speed": "rad/s",
    "speed_setpoint": "rad/s",
    "slide_position": "m",
    "slide_velocity": "m/s",
    "slide_acceleration": "m/s^2",
    "tool_position_x": "m",
    "tool_position_y": "m",
    "tool_position_z": "m",
    "tool_velocity_x": "m/s",
    "tool_velocity_y": "m/s",
    "tool_velocity_z": "m/s",
    "tool_acceleration_x": "m/s^2",
    "tool_acceleration_y": "m/s^2",
    "tool_acceleration_z": "m/s^2",
    "position_setpoint": "m",
    "position_error": "m",
    "cutting_force": "N",
}

QuantityName = Literal[tuple(QUANTITIES)]  # type: ignore[valid-type]
AxisName = Literal["x", "z"]
Direction = Literal["x", "y", "z"]
Response = Literal["position", "velocity", "acceleration"]
PointKind = Literal["slide", "tool"]

# Logarithmic and offset units: an FRF magnitude is linear and a ratio, so these are refused.
_NON_LINEAR_UNITS = frozenset(
    {"decibel", "bel", "neper", "decade", "octave", "degree_Celsius", "degree_Fahrenheit"}
)


def _known_quantity(value: Any) -> Any:
    if isinstance(value, str) and value not in QUANTITIES:
        close = difflib.get_close_matches(value, list(QUANTITIES), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(
            f"unknown quantity {value!r}{hint}; expected one of: {', '.join(QUANTITIES)}"
        )
    return value


QuantityField = Annotated[QuantityName, BeforeValidator(_known_quantity)]


def frf_si_unit(output: str, input: str) -> str:
    """The SI unit an FRF from ``input`` to ``output`` is stored in.

    Parameters
    ----------
    output, input : str
        Names from :data:`QUANTITIES`.

    Returns
    -------
    str
        ``"(<output SI unit>)/(<input SI unit>)"`` in pint syntax.

    Examples
    --------
    >>> frf_si_unit("slide_acceleration", "motor_torque")
    '(m/s^2)/(N*m)'
    """
    return f"({QUANTITIES[output]})/({QUANTITIES[input]})"


@functools.cache
def unit_factor(unit: str, si_unit: str) -> float:
    """Factor that converts a value in ``unit`` to ``si_unit`` (same dimension required).

    Parameters
    ----------
    unit : str
        A pint unit expression without a number: ``"(mm/s^2)/(N*m)"``, ``"rpm"``, ``"1"``.
    si_unit : str
        The SI unit expected.

    Returns
    -------
    float
        ``value_si = factor * value`` [-].

    Raises
    ------
    ValueError
        If ``unit`` cannot be read, is logarithmic (dB) or has another dimension.

    Examples
    --------
    >>> unit_factor("(mm/s^2)/(N*m)", "(m/s^2)/(N*m)")
    0.001
    >>> round(unit_factor("rpm", "rad/s"), 6)
    0.10472
    """
    from slides.model.units import ROTATION_CONTEXT, is_rotational

    ureg = registry()
    text = unit.strip()
    if not text:
        raise ValueError(f"expected a unit convertible to {si_unit}, got an empty string")
    try:
        parsed = ureg.parse_units(text)
    except Exception:  # pint raises many types
        raise ValueError(
            f"cannot read unit {unit!r} (expected a unit convertible to {si_unit})"
        ) from None
    if any(name in _NON_LINEAR_UNITS for name in parsed._units):
        raise ValueError(f"unit {unit!r} is not linear: give magnitudes as ratios, not in dB")
    have = ureg.Quantity(1.0, parsed)
    want = ureg.Quantity(1.0, si_unit)
    # a frequency and a rotation rate meet with one turn per cycle (1 Hz = 1 rev/s)
    rotation = is_rotational(si_unit) and have.dimensionality in (
        ureg.Quantity(1.0, "1/s").dimensionality,
        ureg.Quantity(1.0, "rad/s").dimensionality,
    )
    if have.dimensionality != want.dimensionality and not rotation:
        raise ValueError(
            f"unit {unit!r} has the dimension {have.dimensionality} but {si_unit} is "
            f"{want.dimensionality}; expected a unit convertible to {si_unit}"
        )
    try:
        out = have.to(si_unit, ROTATION_CONTEXT) if rotation else have.to(si_unit)
        factor = float(out.magnitude)
    except Exception:  # pint raises many types
        raise ValueError(f"cannot convert unit {unit!r} to {si_unit}") from None
    if not (np.isfinite(factor) and factor != 0.0):
        raise ValueError(f"unit {unit!r} gives the factor {factor:g}; expected a finite unit")
    return factor


def frf_unit_factor(unit: str, *, output: str, input: str) -> float:
    """Factor from an FRF's written unit to SI, checking it fits ``output / input``.

    Parameters
    ----------
    unit : str
        The FRF unit as written, e.g. ``"(mm/s^2)/(N*m)"``; ``"1"`` for a ratio.
    output, input : str
        Names from :data:`QUANTITIES`.

    Returns
    -------
    float
        ``h_si = factor * h`` [-].

    Examples
    --------
    >>> frf_unit_factor("(mm/s^2)/(N*m)", output="slide_acceleration", input="motor_torque")
    0.001
    >>> frf_unit_factor("1", output="slide_position", input="position_setpoint")
    1.0
    """
    try:
        return unit_factor(unit, frf_si_unit(output, input))
    except ValueError as exc:
        raise ValueError(f"{exc} (the unit of {output} / {input})") from None


# --------------------------------------------------------------------------- the manifest

#: a position on the machine [m]: within +-100 m (a generous physical range)
Length = quantity("m", ge=-100.0, le=100.0)
#: a cycle frequency [Hz] (``rpm`` converts, 60 rpm = 1 Hz)
Frequency = quantity("Hz", rotation=True)
Identifier = Annotated[
    str,
    Field(
        min_length=1,
        max_length=80,
        pattern=r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$",
        description="letters, digits, '_', '.', '-'",
    ),
]


def _relative_path(value: Any) -> Any:
    if not isinstance(value, str):
        return value  # the str type check reports it
    if not value.strip():
        raise ValueError("expected a file path relative to the manifest, got an empty string")
    if PurePath(value).is_absolute():
        raise ValueError(f"{value!r} is absolute; expected a path relative to the manifest")
    return value


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class TimeSeriesSpec(_Frozen):
    """An excitation/response trace turned into an FRF by the H1 estimator (Welch).

    The CSV holds columns ``input`` and ``output`` (and optionally ``time_s``), sampled
    at ``sample_rate``; ``input_unit`` and ``output_unit`` are the units of those
    columns and must fit the entry's input and output quantities.
    """

    sample_rate: quantity("Hz", "sampling rate of the trace", rotation=True, gt=0.0, le=1e9)
    input_unit: str
    output_unit: str
    segment_length: Annotated[int, Field(ge=16, le=2**24)] = 4096
    overlap: Annotated[float, Field(ge=0, lt=1)] = 0.5
    window: Literal["hann", "hamming", "blackman", "boxcar", "flattop"] = "hann"


class FrfEntry(_Frozen):
    """One measured FRF: which signals, where on the machine, and in which file.

    ``file`` is relative to the manifest: a ``.csv`` FRF (``frequency_hz`` and either
    ``real, imag`` or ``magnitude, phase_deg``, optional ``coherence``), a ``.uff`` /
    ``.unv`` file with ``dataset`` (0-based index of a dataset 58 in the file), or a
    ``.csv`` trace with ``time_series``. ``unit`` is the unit of the stored FRF values
    (linear magnitude); a trace gives the units of its two columns instead.
    """

    id: Identifier
    file: Annotated[str, BeforeValidator(_relative_path)]
    dataset: Annotated[int, Field(ge=0)] | None = None
    coherence_dataset: Annotated[int, Field(ge=0)] | None = None
    input: QuantityField
    output: QuantityField
    unit: str | None = None
    time_series: TimeSeriesSpec | None = None
    axis: AxisName
    x_position: Length
    z_position: Length
    position_label: Annotated[str, Field(min_length=1, max_length=20)] | None = None
    notes: str = ""

    @field_validator("unit")
    @classmethod
    def _unit_fits(cls, v: str | None, info: ValidationInfo) -> str | None:
        out, inp = info.data.get("output"), info.data.get("input")
        if v is not None and out is not None and inp is not None and out != inp:
            frf_unit_factor(v, output=out, input=inp)
        return v

    @field_validator("time_series")
    @classmethod
    def _trace_units_fit(cls, v: TimeSeriesSpec | None, info: ValidationInfo):
        if v is None:
            return v
        for end in ("input", "output"):
            name = info.data.get(end)
            if name is not None:
                try:
                    unit_factor(getattr(v, f"{end}_unit"), QUANTITIES[name])
                except ValueError as exc:
                    raise ValueError(f"{end}_unit: {exc} (the unit of {name})") from None
        return v

    @model_validator(mode="after")
    def _source_kind(self) -> FrfEntry:
        suffix = PurePath(self.file).suffix.lower()
        if self.input == self.output:
            raise ValueError(f"input and output are both {self.input}; expected two signals")
        if suffix in (".uff", ".unv"):
            if self.dataset is None:
                raise ValueError(f"{self.file} is a UFF file: give 'dataset' (0-based index)")
            if self.time_series is not None:
                raise ValueError("time_series needs a .csv trace, not a UFF file")
        elif suffix == ".csv":
            if self.dataset is not None or self.coherence_dataset is not None:
                raise ValueError(f"{self.file} is a CSV file: 'dataset' is for UFF files only")
        else:
            raise ValueError(
                f"{self.file}: unknown file type {suffix or '(none)'!r}; expected .csv, .uff or .unv"
            )
        if self.time_series is None and self.unit is None:
            raise ValueError("give 'unit', the unit of the FRF values (e.g. '(m/s^2)/(N*m)')")
        if self.time_series is not None and self.unit is not None:
            raise ValueError(
                "a trace has no FRF unit: give time_series.input_unit and output_unit, not 'unit'"
            )
        return self

    @property
    def si_unit(self) -> str:
        """SI unit of the FRF once read, e.g. ``(m/s^2)/(N*m)``."""
        return frf_si_unit(self.output, self.input)

    @property
    def scale(self) -> float:
        """Factor from the file's FRF values to SI [-] (1 for a trace: its columns scale)."""
        if self.unit is None:
            return 1.0
        return frf_unit_factor(self.unit, output=self.output, input=self.input)


class PeakColumns(_Frozen):
    """Column names of a peak table (defaults: the shipped ``appendix_a_peaks.csv``)."""

    series: str = "series"
    measurement: str = "measurement"
    excitation_motor: str = "excitation_motor"
    measurement_point: str = "measurement_point"
    direction: str = "direction"
    position: str = "position"
    x_position: str = "x_position_mm"
    z_position: str = "z_position_mm"
    frequency: str = "frequency_hz"
    amplitude: str = "amplitude_mm_s2_per_Nm"


_DEFAULT_POINTS = {"x_slide_near_nut": "slide", "z_slide_near_nut": "slide", "tool_tip": "tool"}


class PeakTableEntry(_Frozen):
    """A table of spectrum peaks: one row per (measurement, peak), thesis Appendix A style.

    Each row names the excited axis (``excitation_motor``), the accelerometer's point
    and direction, the slide positions, and one peak's frequency and amplitude. The
    amplitude is ``response`` (of the point, in ``direction``) per unit of ``input``,
    in ``amplitude_unit``; ``points`` says which point labels sit on the slide of the
    excited axis and which on the tool.
    """

    id: Identifier
    file: Annotated[str, BeforeValidator(_relative_path)]
    input: QuantityField = "motor_torque"
    response: Response = "acceleration"
    amplitude_unit: str
    position_unit: str = "mm"
    frequency_unit: str = "Hz"
    columns: PeakColumns = PeakColumns()
    points: dict[str, PointKind] = Field(default_factory=lambda: dict(_DEFAULT_POINTS))
    notes: str = ""

    @field_validator("amplitude_unit")
    @classmethod
    def _amplitude_fits(cls, v: str, info: ValidationInfo) -> str:
        inp, resp = info.data.get("input"), info.data.get("response")
        if inp is not None and resp is not None:
            frf_unit_factor(v, output=f"slide_{resp}", input=inp)
        return v

    @field_validator("position_unit")
    @classmethod
    def _position_unit(cls, v: str) -> str:
        unit_factor(v, "m")
        return v

    @field_validator("frequency_unit")
    @classmethod
    def _frequency_unit(cls, v: str) -> str:
        unit_factor(v, "Hz")
        return v

    @field_validator("points")
    @classmethod
    def _points(cls, v: dict[str, str]) -> dict[str, str]:
        if not v:
            raise ValueError("expected at least one measurement point label")
        return v

    def output_for(self, kind: str, direction: str) -> str:
        """Quantity name of a peak's response: ``slide_<response>`` or ``tool_<response>_<dir>``."""
        if kind == "slide":
            return f"slide_{self.response}"
        return f"tool_{self.response}_{direction}"


class ModeColumns(_Frozen):
    """Column names of a mode table (defaults: the shipped ``table_3_3_torsional_modes.csv``)."""

    mode: str = "mode"
    axis: str = "axis"
    frequency: str = "experimental_hz"
    predicted: str | None = "theoretical_hz"


class ModeTableEntry(_Frozen):
    """A table of measured modal frequencies, one row per (mode, axis), Table 3.3 style."""

    id: Identifier
    file: Annotated[str, BeforeValidator(_relative_path)]
    frequency_unit: str = "Hz"
    columns: ModeColumns = ModeColumns()
    notes: str = ""

    @field_validator("frequency_unit")
    @classmethod
    def _frequency_unit(cls, v: str) -> str:
        unit_factor(v, "Hz")
        return v


class Travel(_Frozen):
    """Travel of each slide as ``[min, max]`` [m]; positions outside it are errors."""

    x: tuple[Length, Length] | None = None
    z: tuple[Length, Length] | None = None

    @field_validator("x", "z")
    @classmethod
    def _ordered(cls, v):
        if v is not None and not v[0] < v[1]:
            raise ValueError(f"expected [min, max] with min < max, got [{v[0]:g}, {v[1]:g}] m")
        return v

    def violation(self, axis: str, position: float) -> str | None:
        """Why ``position`` [m] is outside the ``axis`` travel, or None if inside (or unset)."""
        span = getattr(self, axis)
        if span is None or span[0] <= position <= span[1]:
            return None
        return (
            f"{axis} position {position * 1e3:g} mm is outside the {axis} travel "
            f"[{span[0] * 1e3:g}, {span[1] * 1e3:g}] mm"
        )


class Manifest(_Frozen):
    """A machine's measurements: FRFs, peak tables and mode tables, paths relative to it."""

    kind: Literal["measurements"] = "measurements"
    name: Annotated[str, Field(min_length=1, max_length=120)]
    description: str = ""
    machine: str | None = Field(
        default=None, description="design file of the measured machine, relative to the manifest"
    )
    travel: Travel = Travel()
    frfs: tuple[FrfEntry, ...] = ()
    peak_tables: tuple[PeakTableEntry, ...] = ()
    mode_tables: tuple[ModeTableEntry, ...] = ()

    @model_validator(mode="after")
    def _consistent(self) -> Manifest:
        seen: dict[str, str] = {}
        for group in ("frfs", "peak_tables", "mode_tables"):
            for i, entry in enumerate(getattr(self, group)):
                here = f"{group}.{i}.id"
                if entry.id in seen:
                    raise ValidationError(
                        f"duplicate id {entry.id!r} (also {seen[entry.id]})", field=here
                    )
                seen[entry.id] = here
        for i, frf in enumerate(self.frfs):
            for axis in ("x", "z"):
                why = self.travel.violation(axis, getattr(frf, f"{axis}_position"))
                if why:
                    raise ValidationError(why, field=f"frfs.{i}.{axis}_position")
        return self


# --------------------------------------------------------------------------- data objects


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
        Quantity names from :data:`QUANTITIES`.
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
