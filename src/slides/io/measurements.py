"""Read measured data into SI objects: FRF CSV, UFF dataset 58, traces (H1), peak tables.

The entry point is :func:`load_measurements`, which reads a manifest (see
:mod:`slides.model.measurements` for its format), reads every file it lists and
returns a frozen :class:`~slides.model.measurements.MeasurementSet`. The readers it
uses are public too, for a notebook or a test that has a single file or two arrays.

Every problem in a data file is one line naming the file and where in it:
``line L (data row R)`` for CSV (``L`` counts every line of the file from 1, the
header included; ``R`` counts data rows from 1), ``dataset N, point K`` for UFF. A
problem in the manifest names the manifest and the field (``frfs.2.unit``).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import ValidationError as PydanticValidationError

from slides.errors import InputFileError, SlidesError, UnitError, ValidationError
from slides.files import read_text
from slides.io.yaml_io import pydantic_line, read_yaml
from slides.model.measurements import (
    QUANTITIES,
    Frf,
    FrfData,
    Manifest,
    MeasuredMode,
    MeasurementSet,
    ModeTable,
    ModeTableEntry,
    Peak,
    PeakColumns,
    PeakTable,
    PeakTableEntry,
    Travel,
    frf_si_unit,
    frf_unit_factor,
    unit_factor,
)


class MeasurementDataError(InputFileError):
    """A measurement data file (CSV, UFF, trace) has bad content; names the file and row."""

    code = "E104"


# --------------------------------------------------------------------------- CSV basics


@dataclass(frozen=True)
class _Row:
    line: int  # 1-based line of the file (header and comments counted)
    number: int  # 1-based data row
    cells: dict[str, str]

    @property
    def where(self) -> str:
        return f"line {self.line} (data row {self.number})"


def _read_text(path: Path) -> str:
    """The file as UTF-8 text (:func:`slides.files.read_text`: binary or non-UTF-8 is one line)."""
    return read_text(path)


def _read_csv(path: Path) -> tuple[list[str], list[_Row]]:
    """Header and data rows; blank lines and lines starting with ``#`` are skipped."""
    header: list[str] | None = None
    header_line = 0
    rows: list[_Row] = []
    for lineno, raw in enumerate(_read_text(path).splitlines(), start=1):
        if not raw.strip() or raw.lstrip().startswith("#"):
            continue
        try:
            cells = [c.strip() for c in next(csv.reader([raw]))]
        except csv.Error as exc:
            raise MeasurementDataError(
                f"line {lineno}: not CSV ({exc})", source=str(path)
            ) from None
        if header is None:
            for i, name in enumerate(cells):
                if not name:
                    raise MeasurementDataError(
                        f"line {lineno} (header): column {i + 1} has no name", source=str(path)
                    )
                if name in cells[:i]:
                    raise MeasurementDataError(
                        f"line {lineno} (header): column {name!r} appears twice", source=str(path)
                    )
            header, header_line = cells, lineno
            continue
        row = _Row(lineno, len(rows) + 1, {})
        if len(cells) != len(header):
            raise MeasurementDataError(
                f"{row.where}: expected {len(header)} cells ({', '.join(header)}), "
                f"got {len(cells)}",
                source=str(path),
            )
        rows.append(_Row(lineno, row.number, dict(zip(header, cells, strict=True))))
    if header is None:
        raise MeasurementDataError("no header line: the file is empty", source=str(path))
    if not rows:
        raise MeasurementDataError(
            f"no data rows below the header (line {header_line})", source=str(path)
        )
    return header, rows


def _require(path: Path, header: list[str], required: list[str], what: str) -> None:
    missing = [c for c in required if c not in header]
    if missing:
        raise MeasurementDataError(
            f"missing column(s) {', '.join(missing)} for {what} (header has {', '.join(header)})",
            source=str(path),
        )


def _number(path: Path, row: _Row, column: str) -> float:
    text = row.cells[column]
    if text == "":
        raise MeasurementDataError(f"{row.where}: column {column!r} is empty", source=str(path))
    try:
        value = float(text)
    except ValueError:
        raise MeasurementDataError(
            f"{row.where}: column {column!r}: {text!r} is not a number", source=str(path)
        ) from None
    if not math.isfinite(value):
        raise MeasurementDataError(
            f"{row.where}: column {column!r} is {text!r}; expected a finite number",
            source=str(path),
        )
    return value


def _text(path: Path, row: _Row, column: str) -> str:
    text = row.cells[column]
    if text == "":
        raise MeasurementDataError(f"{row.where}: column {column!r} is empty", source=str(path))
    return text


def _choice(path: Path, row: _Row, column: str, allowed: tuple[str, ...]) -> str:
    text = _text(path, row, column)
    if text not in allowed:
        raise MeasurementDataError(
            f"{row.where}: column {column!r}: unknown value {text!r}; expected one of "
            f"{', '.join(allowed)}",
            source=str(path),
        )
    return text


def _increasing(path: Path, rows: list[_Row], freq: np.ndarray, column: str) -> None:
    for i, row in enumerate(rows):
        if freq[i] < 0:
            raise MeasurementDataError(
                f"{row.where}: {column} {freq[i]:g} is negative", source=str(path)
            )
        if i and freq[i] == freq[i - 1]:
            raise MeasurementDataError(
                f"{row.where}: duplicate frequency {freq[i]:g} (also at line {rows[i - 1].line})",
                source=str(path),
            )
        if i and freq[i] < freq[i - 1]:
            raise MeasurementDataError(
                f"{row.where}: frequency {freq[i]:g} is below {freq[i - 1]:g} on line "
                f"{rows[i - 1].line}; expected strictly increasing frequencies",
                source=str(path),
            )


def _coherence(path: Path, rows: list[_Row], values: np.ndarray, where=None) -> None:
    for i, v in enumerate(values):
        if not 0.0 <= v <= 1.0:
            at = rows[i].where if where is None else where(i)
            raise MeasurementDataError(f"{at}: coherence {v:g} is outside [0, 1]", source=str(path))


# --------------------------------------------------------------------------- FRF CSV

FRF_FREQUENCY = "frequency_hz"
FRF_FORMS = (("real", "imag"), ("magnitude", "phase_deg"))
FRF_COHERENCE = "coherence"


def read_frf_csv(path: str | Path, *, scale: float = 1.0) -> FrfData:
    """Read an FRF from a CSV file.

    Columns: ``frequency_hz`` [Hz], then either ``real, imag`` or ``magnitude,
    phase_deg`` (linear magnitude, phase [deg]), optionally ``coherence`` [-] in
    [0, 1]. Other columns are errors (a typo must not pass silently). Blank lines
    and lines starting with ``#`` are skipped.

    Parameters
    ----------
    path : str or Path
        The CSV file.
    scale : float
        Factor from the file's FRF unit to SI [-] (see
        :func:`~slides.model.measurements.frf_unit_factor`).

    Returns
    -------
    FrfData
        Frequencies [Hz] (strictly increasing, >= 0), complex ``h`` in SI, coherence
        or None.

    Raises
    ------
    MeasurementDataError
        Naming the file and ``line L (data row R)``: missing or unknown columns, empty,
        non-numeric or non-finite cells, negative / duplicate / decreasing frequencies,
        a negative magnitude, coherence outside [0, 1].
    """
    p = Path(path)
    header, rows = _read_csv(p)
    forms = [form for form in FRF_FORMS if any(c in header for c in form)]
    if len(forms) > 1:
        raise MeasurementDataError(
            "both real/imag and magnitude/phase_deg columns: give one form only", source=str(p)
        )
    form = forms[0] if forms else FRF_FORMS[0]
    _require(
        p,
        header,
        [FRF_FREQUENCY, *form],
        "an FRF (frequency_hz with real, imag or magnitude, phase_deg)",
    )
    known = {FRF_FREQUENCY, *form, FRF_COHERENCE}
    unknown = [c for c in header if c not in known]
    if unknown:
        raise MeasurementDataError(
            f"unknown column(s) {', '.join(unknown)}; expected {FRF_FREQUENCY}, "
            f"{' or '.join(' + '.join(f) for f in FRF_FORMS)}, optional {FRF_COHERENCE}",
            source=str(p),
        )
    columns = [FRF_FREQUENCY, *form] + ([FRF_COHERENCE] if FRF_COHERENCE in header else [])
    table = np.array([[_number(p, r, c) for c in columns] for r in rows])  # first bad row first
    freq, a, b = table[:, 0], table[:, 1], table[:, 2]
    coh = table[:, 3] if FRF_COHERENCE in header else None
    _increasing(p, rows, freq, FRF_FREQUENCY)
    if form == FRF_FORMS[1]:
        for i, m in enumerate(a):
            if m < 0:
                raise MeasurementDataError(
                    f"{rows[i].where}: magnitude {m:g} is negative; expected a linear "
                    "magnitude (not dB)",
                    source=str(p),
                )
        h = a * np.exp(1j * np.radians(b))
    else:
        h = a + 1j * b
    if coh is not None:
        _coherence(p, rows, coh)
    return FrfData(frequency=freq, h=h * scale, coherence=coh, source=str(p))


# --------------------------------------------------------------------------- UFF 58

_UFF_FUNCTION_TYPES = {
    0: "general or unknown",
    1: "time response",
    2: "auto spectrum",
    3: "cross spectrum",
    4: "frequency response function",
    5: "transmissibility",
    6: "coherence",
    9: "power spectral density",
}
_UFF_FREQUENCY_TYPES = (0, 18)  # abscissa specific data type: 0 unknown, 18 frequency


def _uff_dataset(uff, path: Path, index: int, n: int, types, field: str) -> dict:
    if index >= n:
        raise MeasurementDataError(
            f"{field} {index} does not exist: the file holds {n} dataset(s), indices 0-{n - 1}",
            source=str(path),
        )
    if int(types[index]) != 58:
        raise MeasurementDataError(
            f"dataset {index} is a type {int(types[index])} dataset; expected 58 "
            "(function at nodal DOF)",
            source=str(path),
        )
    try:
        return uff.read_sets(index)
    except Exception as exc:  # pyuff raises bare Exception
        raise MeasurementDataError(
            f"cannot read dataset {index} ({exc})", source=str(path)
        ) from None


def _uff_abscissa(path: Path, index: int, d: dict) -> np.ndarray:
    spec = int(d.get("abscissa_spec_data_type", 0) or 0)
    if spec not in _UFF_FREQUENCY_TYPES:
        raise MeasurementDataError(
            f"dataset {index}: abscissa specific data type is {spec}; expected 18 "
            "(frequency) or 0 (unknown)",
            source=str(path),
        )
    x = np.asarray(d["x"], dtype=float)
    for k in range(len(x)):
        where = f"dataset {index}, point {k + 1}"
        if not math.isfinite(x[k]):
            raise MeasurementDataError(f"{where}: frequency is not finite", source=str(path))
        if x[k] < 0:
            raise MeasurementDataError(f"{where}: frequency {x[k]:g} is negative", source=str(path))
        if k and x[k] <= x[k - 1]:
            word = "duplicate" if x[k] == x[k - 1] else "decreasing"
            raise MeasurementDataError(
                f"{where}: {word} frequency {x[k]:g} after {x[k - 1]:g}; expected strictly "
                "increasing frequencies",
                source=str(path),
            )
    return x


def read_frf_uff(
    path: str | Path,
    *,
    dataset: int,
    coherence_dataset: int | None = None,
    scale: float = 1.0,
) -> FrfData:
    """Read a complex FRF from a universal file (UFF) dataset 58 with pyuff.

    The dataset must be function type 4 (frequency response function) with complex
    ordinates; its abscissa (``x``) is taken as frequency [Hz]. The file's own unit
    exponents are not interpreted: ``scale`` (from the manifest's unit) converts the
    values to SI. A coherence may come from another dataset 58 of function type 6
    with the same abscissa.

    Parameters
    ----------
    path : str or Path
        The ``.uff`` / ``.unv`` file.
    dataset : int
        0-based index of the FRF among all datasets of the file (pyuff's ``setn``).
    coherence_dataset : int, optional
        0-based index of a coherence dataset (function type 6).
    scale : float
        Factor from the file's FRF unit to SI [-].

    Returns
    -------
    FrfData
        Frequencies [Hz], complex ``h`` in SI, coherence or None; ``source`` is
        ``"<path>#dataset <N>"``.

    Raises
    ------
    MeasurementDataError
        Unreadable file, index out of range, wrong dataset or function type, real
        data, non-finite values, non-increasing frequencies, coherence outside [0, 1]
        (naming ``dataset N, point K``, K 1-based).
    """
    import pyuff

    p = Path(path)
    if not p.is_file():
        raise InputFileError("file not found", source=str(p))
    try:
        uff = pyuff.UFF(str(p))
        n = int(uff.get_n_sets())
        types = uff.get_set_types()
    except Exception as exc:  # pyuff raises bare Exception
        raise MeasurementDataError(f"not a readable UFF file ({exc})", source=str(p)) from None
    if n == 0:
        raise MeasurementDataError("no UFF datasets found in the file", source=str(p))
    d = _uff_dataset(uff, p, dataset, n, types, "dataset")
    func = int(d.get("func_type", 0))
    if func != 4:
        raise MeasurementDataError(
            f"dataset {dataset} has function type {func} "
            f"({_UFF_FUNCTION_TYPES.get(func, 'other')}); expected 4 (frequency response function)",
            source=str(p),
        )
    x = _uff_abscissa(p, dataset, d)
    data = np.asarray(d["data"])
    if not np.iscomplexobj(data):
        raise MeasurementDataError(
            f"dataset {dataset} holds real values; an FRF needs complex values", source=str(p)
        )
    if data.shape != x.shape:
        raise MeasurementDataError(
            f"dataset {dataset}: {data.size} values but {x.size} frequencies", source=str(p)
        )
    bad = np.flatnonzero(~np.isfinite(data))
    if bad.size:
        raise MeasurementDataError(
            f"dataset {dataset}, point {bad[0] + 1}: value is not finite", source=str(p)
        )
    coh = None
    if coherence_dataset is not None:
        c = _uff_dataset(uff, p, coherence_dataset, n, types, "coherence_dataset")
        cfunc = int(c.get("func_type", 0))
        if cfunc != 6:
            raise MeasurementDataError(
                f"coherence_dataset {coherence_dataset} has function type {cfunc} "
                f"({_UFF_FUNCTION_TYPES.get(cfunc, 'other')}); expected 6 (coherence)",
                source=str(p),
            )
        cx = _uff_abscissa(p, coherence_dataset, c)
        if cx.shape != x.shape or not np.allclose(cx, x, rtol=1e-6, atol=0.0):
            raise MeasurementDataError(
                f"coherence_dataset {coherence_dataset} has other frequencies than dataset "
                f"{dataset}",
                source=str(p),
            )
        coh = np.real(np.asarray(c["data"])).astype(float)
        rows = [f"dataset {coherence_dataset}, point {k + 1}" for k in range(coh.size)]
        _coherence(p, [], coh, where=rows.__getitem__)
    return FrfData(frequency=x, h=data * scale, coherence=coh, source=f"{p}#dataset {dataset}")


# --------------------------------------------------------------------------- traces and H1


@dataclass(frozen=True, eq=False)
class TimeSeries:
    """An excitation/response pair sampled at one rate (SI).

    Attributes
    ----------
    excitation, response : numpy.ndarray
        Samples in the SI units of the input and output quantities.
    sample_rate : float
        [Hz].
    source : str
        The file.
    """

    excitation: np.ndarray
    response: np.ndarray
    sample_rate: float
    source: str


TRACE_COLUMNS = ("input", "output")
TRACE_TIME = "time_s"


def read_time_series_csv(
    path: str | Path,
    *,
    sample_rate: float,
    input_scale: float = 1.0,
    output_scale: float = 1.0,
) -> TimeSeries:
    """Read an excitation/response trace from a CSV with columns ``input, output``.

    An optional ``time_s`` column [s] must step by ``1 / sample_rate`` (within 1 %,
    which allows the rounding of printed times but not a wrong rate).

    Parameters
    ----------
    path : str or Path
        The CSV file.
    sample_rate : float
        [Hz].
    input_scale, output_scale : float
        Factors from the columns' units to SI [-].

    Returns
    -------
    TimeSeries

    Raises
    ------
    MeasurementDataError
        Missing/unknown columns, bad cells, a time step that does not match the rate.
    """
    p = Path(path)
    header, rows = _read_csv(p)
    _require(p, header, list(TRACE_COLUMNS), "a trace (input, output, optional time_s)")
    unknown = [c for c in header if c not in (*TRACE_COLUMNS, TRACE_TIME)]
    if unknown:
        raise MeasurementDataError(
            f"unknown column(s) {', '.join(unknown)}; expected input, output, optional time_s",
            source=str(p),
        )
    columns = [*TRACE_COLUMNS] + ([TRACE_TIME] if TRACE_TIME in header else [])
    table = np.array([[_number(p, r, c) for c in columns] for r in rows])
    x, y = table[:, 0] * input_scale, table[:, 1] * output_scale
    if TRACE_TIME in header:
        t = table[:, 2]
        dt = 1.0 / sample_rate
        for i in range(1, len(t)):
            if abs((t[i] - t[i - 1]) - dt) > 0.01 * dt:
                raise MeasurementDataError(
                    f"{rows[i].where}: time step {t[i] - t[i - 1]:g} s does not match "
                    f"1 / sample_rate = {dt:g} s",
                    source=str(p),
                )
    return TimeSeries(excitation=x, response=y, sample_rate=sample_rate, source=str(p))


def frf_from_time_series(
    excitation,
    response,
    *,
    sample_rate: float,
    segment_length: int = 4096,
    overlap: float = 0.5,
    window: str = "hann",
    source: str = "<arrays>",
) -> FrfData:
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
        Recorded in the result.

    Returns
    -------
    FrfData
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
    >>> frf = frf_from_time_series(x, 2.5 * x, sample_rate=1000.0, segment_length=256)
    >>> bool(np.allclose(frf.h, 2.5)), bool(np.allclose(frf.coherence, 1.0))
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
    return FrfData(frequency=f, h=h, coherence=np.clip(coh, 0.0, 1.0), source=source)


# --------------------------------------------------------------------------- peak tables


def read_peak_table(
    path: str | Path,
    spec: PeakTableEntry,
    *,
    travel: Travel | None = None,
) -> PeakTable:
    """Read a table of spectrum peaks (thesis Appendix A style) into SI.

    Parameters
    ----------
    path : str or Path
        The CSV file; the columns are named by ``spec.columns`` (other columns are
        ignored).
    spec : PeakTableEntry
        The manifest entry: units, column names, point labels.
    travel : Travel, optional
        Slide travel [m]; a position outside it is an error.

    Returns
    -------
    PeakTable
        Positions [m], frequencies [Hz], amplitudes in SI of response / input.

    Raises
    ------
    MeasurementDataError
        Naming ``line L (data row R)``: missing columns, bad cells, unknown axis, point
        or direction, a non-positive frequency, a negative amplitude, a position outside
        the travel, a measurement or position label whose metadata changes between rows,
        a peak frequency repeated within one measurement.
    """
    p = Path(path)
    header, rows = _read_csv(p)
    cols = spec.columns
    _require(p, header, [getattr(cols, name) for name in PeakColumns.model_fields], "a peak table")
    to_m = unit_factor(spec.position_unit, "m")
    to_hz = unit_factor(spec.frequency_unit, "Hz")
    to_si = frf_unit_factor(spec.amplitude_unit, output=f"slide_{spec.response}", input=spec.input)
    points = tuple(spec.points)
    peaks: list[Peak] = []
    first_of: dict[str, Peak] = {}
    label_at: dict[str, Peak] = {}
    for r in rows:
        text = _text(p, r, cols.series)
        try:
            series = int(text)
        except ValueError:
            raise MeasurementDataError(
                f"{r.where}: column {cols.series!r}: {text!r} is not an integer", source=str(p)
            ) from None
        point = _choice(p, r, cols.measurement_point, points)
        direction = _choice(p, r, cols.direction, ("x", "y", "z"))
        peak = Peak(
            series=series,
            measurement=_text(p, r, cols.measurement),
            axis=_choice(p, r, cols.excitation_motor, ("x", "z")),
            point=point,
            point_kind=spec.points[point],
            direction=direction,
            position_label=_text(p, r, cols.position),
            x_position=_number(p, r, cols.x_position) * to_m,
            z_position=_number(p, r, cols.z_position) * to_m,
            frequency=_number(p, r, cols.frequency) * to_hz,
            amplitude=_number(p, r, cols.amplitude) * to_si,
            output=spec.output_for(spec.points[point], direction),
            line=r.line,
        )
        if peak.frequency <= 0:
            raise MeasurementDataError(
                f"{r.where}: column {cols.frequency!r} must be positive", source=str(p)
            )
        if peak.amplitude < 0:
            raise MeasurementDataError(
                f"{r.where}: column {cols.amplitude!r} is negative; expected a magnitude",
                source=str(p),
            )
        for axis in ("x", "z"):
            why = travel.violation(axis, getattr(peak, f"{axis}_position")) if travel else None
            if why:
                raise MeasurementDataError(f"{r.where}: {why}", source=str(p))
        _consistent(
            p,
            r,
            peak,
            first_of.setdefault(peak.measurement, peak),
            "measurement",
            ("series", "axis", "point", "direction", "position_label", "x_position", "z_position"),
        )
        _consistent(
            p,
            r,
            peak,
            label_at.setdefault(peak.position_label, peak),
            "position",
            ("x_position", "z_position"),
        )
        for q in peaks:
            if q.measurement == peak.measurement and q.frequency == peak.frequency:
                raise MeasurementDataError(
                    f"{r.where}: measurement {peak.measurement!r} lists {peak.frequency:g} Hz "
                    f"twice (also line {q.line})",
                    source=str(p),
                )
        peaks.append(peak)
    return PeakTable(
        id=spec.id,
        input=spec.input,
        unit=frf_si_unit(f"slide_{spec.response}", spec.input),
        peaks=tuple(peaks),
        source=str(p),
        notes=spec.notes,
    )


def _consistent(p: Path, r: _Row, peak: Peak, first: Peak, what: str, attrs) -> None:
    label = peak.measurement if what == "measurement" else peak.position_label
    for a in attrs:
        now, then = getattr(peak, a), getattr(first, a)
        if now != then:
            fmt = (lambda v: f"{v * 1e3:g} mm") if a.endswith("_position") else repr
            raise MeasurementDataError(
                f"{r.where}: {what} {label!r} has {a} {fmt(now)} but {fmt(then)} on line "
                f"{first.line}",
                source=str(p),
            )


# --------------------------------------------------------------------------- mode tables


def read_mode_table(path: str | Path, spec: ModeTableEntry) -> ModeTable:
    """Read a table of measured modal frequencies (thesis Table 3.3 style).

    Parameters
    ----------
    path : str or Path
        The CSV file; columns named by ``spec.columns`` (others are ignored).
    spec : ModeTableEntry
        The manifest entry.

    Returns
    -------
    ModeTable
        Frequencies (and predictions, if the table has them) [Hz].

    Raises
    ------
    MeasurementDataError
        Missing columns, bad cells, unknown axis, a non-positive frequency, a (mode, axis)
        pair listed twice.
    """
    p = Path(path)
    header, rows = _read_csv(p)
    cols = spec.columns
    names = [cols.mode, cols.axis, cols.frequency] + ([cols.predicted] if cols.predicted else [])
    _require(p, header, names, "a mode table")
    to_hz = unit_factor(spec.frequency_unit, "Hz")
    modes: list[MeasuredMode] = []
    for r in rows:
        mode = MeasuredMode(
            mode=_text(p, r, cols.mode),
            axis=_choice(p, r, cols.axis, ("x", "z")),
            frequency=_number(p, r, cols.frequency) * to_hz,
            predicted=_number(p, r, cols.predicted) * to_hz if cols.predicted else None,
            line=r.line,
        )
        for value, column in ((mode.frequency, cols.frequency), (mode.predicted, cols.predicted)):
            if value is not None and value <= 0:
                raise MeasurementDataError(
                    f"{r.where}: column {column!r} must be positive", source=str(p)
                )
        for m in modes:
            if (m.mode, m.axis) == (mode.mode, mode.axis):
                raise MeasurementDataError(
                    f"{r.where}: mode {mode.mode!r} on axis {mode.axis!r} is listed twice "
                    f"(also line {m.line})",
                    source=str(p),
                )
        modes.append(mode)
    return ModeTable(id=spec.id, modes=tuple(modes), source=str(p), notes=spec.notes)


# --------------------------------------------------------------------------- the manifest


def _is_unit_error(exc: PydanticValidationError, field: str, msg: str) -> bool:
    """Whether the reported error is a unit that cannot be read or does not fit."""
    last = field.rsplit(".", 1)[-1]
    for err in exc.errors():
        if err["type"] == "value_error" and err["loc"] and str(err["loc"][-1]) == last:
            return last.endswith("unit") or msg.startswith(("input_unit:", "output_unit:"))
    return False


def load_manifest(path: str | Path) -> Manifest:
    """Read and validate a measurement manifest (data files are not opened).

    Raises
    ------
    InputFileError
        Missing file or bad YAML.
    UnitError
        A unit that cannot be read or does not fit its quantities (names the field).
    ValidationError
        Any other schema violation (names the field), including positions outside the
        travel.
    """
    data = read_yaml(path)
    try:
        return Manifest.model_validate(data)
    except PydanticValidationError as exc:
        field, msg = pydantic_line(exc)
        cls = UnitError if _is_unit_error(exc, field, msg) else ValidationError
        raise cls(msg, source=str(path), field=field) from None
    except SlidesError as exc:
        raise type(exc)(exc.message, source=str(path), field=exc.field) from None


def load_measurements(manifest_path: str | Path) -> MeasurementSet:
    """Read a manifest and every file it lists into a frozen, SI :class:`MeasurementSet`.

    Parameters
    ----------
    manifest_path : str or Path
        The manifest YAML; data paths in it are relative to its folder.

    Returns
    -------
    MeasurementSet
        FRFs, peak tables and mode tables in manifest order.

    Raises
    ------
    SlidesError
        The first problem found, as one line: :class:`InputFileError` (missing file,
        naming the manifest field), :class:`UnitError` / :class:`ValidationError`
        (manifest fields), :class:`MeasurementDataError` (data-file content, naming
        the file and the row).
    """
    path = Path(manifest_path)
    manifest = load_manifest(path)
    base = path.parent

    def resolve(rel: str, field: str) -> Path:
        p = Path(os.path.normpath(base / rel))
        if not p.is_file():
            raise InputFileError(
                f"file {rel!r} not found (looked for {p})", source=str(path), field=field
            )
        return p

    frfs = []
    for i, entry in enumerate(manifest.frfs):
        p = resolve(entry.file, f"frfs.{i}.file")
        ts = entry.time_series
        if ts is not None:
            trace = read_time_series_csv(
                p,
                sample_rate=ts.sample_rate,
                input_scale=unit_factor(ts.input_unit, QUANTITIES[entry.input]),
                output_scale=unit_factor(ts.output_unit, QUANTITIES[entry.output]),
            )
            data = frf_from_time_series(
                trace.excitation,
                trace.response,
                sample_rate=ts.sample_rate,
                segment_length=ts.segment_length,
                overlap=ts.overlap,
                window=ts.window,
                source=str(p),
            )
        elif p.suffix.lower() == ".csv":
            data = read_frf_csv(p, scale=entry.scale)
        else:
            data = read_frf_uff(
                p,
                dataset=entry.dataset,
                coherence_dataset=entry.coherence_dataset,
                scale=entry.scale,
            )
        frfs.append(Frf.from_data(entry, data))
    peaks = tuple(
        read_peak_table(resolve(e.file, f"peak_tables.{i}.file"), e, travel=manifest.travel)
        for i, e in enumerate(manifest.peak_tables)
    )
    modes = tuple(
        read_mode_table(resolve(e.file, f"mode_tables.{i}.file"), e)
        for i, e in enumerate(manifest.mode_tables)
    )
    machine = str(resolve(manifest.machine, "machine")) if manifest.machine else None
    return MeasurementSet(
        name=manifest.name,
        description=manifest.description,
        source=str(path),
        machine=machine,
        travel=manifest.travel,
        frfs=tuple(frfs),
        peak_tables=peaks,
        mode_tables=modes,
    )
