"""Read measured tables from CSV: FRFs, spectrum peaks (thesis Appendix A), modes (Table 3.3).

Every problem is one line naming the file and ``line L (data row R)``
(:mod:`slides.io.readers.csv_rows`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slides.errors import MeasurementDataError
from slides.io.readers.csv_rows import (
    CsvFile,
    Row,
    cell_choice,
    cell_number,
    cell_si,
    cell_text,
    check_coherence,
    check_increasing,
    first_true,
    read_numeric_table,
    require_columns,
    scaled,
)
from slides.model.manifest import ModeTableEntry, PeakColumns, PeakTableEntry, Travel
from slides.model.measurements import FrfData, MeasuredMode, ModeTable, Peak, PeakTable
from slides.model.quantities import frf_si_unit, frf_unit_factor, unit_factor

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
        :func:`~slides.model.quantities.frf_unit_factor`).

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
    table = read_numeric_table(p, lambda header: _frf_columns(p, header))
    freq = table.columns[FRF_FREQUENCY]
    check_increasing(table, FRF_FREQUENCY)
    if FRF_FORMS[1][0] in table.columns:
        mag, phase = (table.columns[c] for c in FRF_FORMS[1])
        i = first_true(mag < 0)
        if i is not None:
            raise table.fail(
                i, f"magnitude {mag[i]:g} is negative; expected a linear magnitude (not dB)"
            )
        with np.errstate(over="ignore", invalid="ignore"):
            h = mag * np.exp(1j * np.radians(phase))
    else:
        h = table.columns["real"] + 1j * table.columns["imag"]
    h = scaled(h, scale, table.where, str(p))
    coh = table.columns.get(FRF_COHERENCE)
    if coh is not None:
        check_coherence(p, coh, table.where)
    return FrfData(frequency=freq, h=h, coherence=coh, source=str(p))


def _frf_columns(p: Path, header: list[str]) -> list[str]:
    """The columns an FRF CSV's header names, in reading order; a bad header is one line."""
    forms = [form for form in FRF_FORMS if any(c in header for c in form)]
    if len(forms) > 1:
        raise MeasurementDataError(
            "both real/imag and magnitude/phase_deg columns: give one form only", source=str(p)
        )
    form = forms[0] if forms else FRF_FORMS[0]
    require_columns(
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
    return [FRF_FREQUENCY, *form] + ([FRF_COHERENCE] if FRF_COHERENCE in header else [])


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
    table = CsvFile(p)
    cols = spec.columns
    require_columns(
        p, table.header, [getattr(cols, name) for name in PeakColumns.model_fields], "a peak table"
    )
    to_m = unit_factor(spec.position_unit, "m")
    to_hz = unit_factor(spec.frequency_unit, "Hz")
    to_si = frf_unit_factor(spec.amplitude_unit, output=f"slide_{spec.response}", input=spec.input)
    points = tuple(spec.points)
    peaks: list[Peak] = []
    first_of: dict[str, Peak] = {}
    label_at: dict[str, Peak] = {}
    seen: dict[tuple[str, float], Peak] = {}
    for r in table.rows():
        series = cell_number(p, r, cols.series, integer=True)
        point = cell_choice(p, r, cols.measurement_point, points)
        direction = cell_choice(p, r, cols.direction, ("x", "y", "z"))
        peak = Peak(
            series=series,
            measurement=cell_text(p, r, cols.measurement),
            axis=cell_choice(p, r, cols.excitation_motor, ("x", "z")),
            point=point,
            point_kind=spec.points[point],
            direction=direction,
            position_label=cell_text(p, r, cols.position),
            x_position=cell_si(p, r, cols.x_position, to_m),
            z_position=cell_si(p, r, cols.z_position, to_m),
            frequency=cell_si(p, r, cols.frequency, to_hz),
            amplitude=cell_si(p, r, cols.amplitude, to_si),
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
        q = seen.setdefault((peak.measurement, peak.frequency), peak)
        if q is not peak:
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


def _consistent(p: Path, r: Row, peak: Peak, first: Peak, what: str, attrs) -> None:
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
    table = CsvFile(p)
    cols = spec.columns
    names = [cols.mode, cols.axis, cols.frequency] + ([cols.predicted] if cols.predicted else [])
    require_columns(p, table.header, names, "a mode table")
    to_hz = unit_factor(spec.frequency_unit, "Hz")
    modes: list[MeasuredMode] = []
    seen: dict[tuple[str, str], MeasuredMode] = {}
    for r in table.rows():
        mode = MeasuredMode(
            mode=cell_text(p, r, cols.mode),
            axis=cell_choice(p, r, cols.axis, ("x", "z")),
            frequency=cell_si(p, r, cols.frequency, to_hz),
            predicted=cell_si(p, r, cols.predicted, to_hz) if cols.predicted else None,
            line=r.line,
        )
        for value, column in ((mode.frequency, cols.frequency), (mode.predicted, cols.predicted)):
            if value is not None and value <= 0:
                raise MeasurementDataError(
                    f"{r.where}: column {column!r} must be positive", source=str(p)
                )
        m = seen.setdefault((mode.mode, mode.axis), mode)
        if m is not mode:
            raise MeasurementDataError(
                f"{r.where}: mode {mode.mode!r} on axis {mode.axis!r} is listed twice "
                f"(also line {m.line})",
                source=str(p),
            )
        modes.append(mode)
    return ModeTable(id=spec.id, modes=tuple(modes), source=str(p), notes=spec.notes)
