"""Read an excitation/response trace (CSV) and turn it into an FRF by the H1 estimator.

The estimator itself is :func:`slides.physics.signal.h1_estimate`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slides.errors import MeasurementDataError
from slides.io.readers.csv_rows import (
    NumericTable,
    first_true,
    read_numeric_table,
    require_columns,
)
from slides.model.measurements import FrfData
from slides.physics.signal import h1_estimate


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
    table = read_numeric_table(p, lambda header: _trace_columns(p, header))
    x = _scaled(table, TRACE_COLUMNS[0], input_scale)
    y = _scaled(table, TRACE_COLUMNS[1], output_scale)
    t = table.columns.get(TRACE_TIME)
    if t is not None:
        dt = 1.0 / sample_rate
        with np.errstate(over="ignore", invalid="ignore"):
            step = np.diff(t)
            i = first_true(~(np.abs(step - dt) <= 0.01 * dt))
        if i is not None:
            raise table.fail(
                i + 1, f"time step {step[i]:g} s does not match 1 / sample_rate = {dt:g} s"
            )
    return TimeSeries(excitation=x, response=y, sample_rate=sample_rate, source=str(p))


def _trace_columns(p: Path, header: list[str]) -> list[str]:
    require_columns(p, header, list(TRACE_COLUMNS), "a trace (input, output, optional time_s)")
    unknown = [c for c in header if c not in (*TRACE_COLUMNS, TRACE_TIME)]
    if unknown:
        raise MeasurementDataError(
            f"unknown column(s) {', '.join(unknown)}; expected input, output, optional time_s",
            source=str(p),
        )
    return [*TRACE_COLUMNS] + ([TRACE_TIME] if TRACE_TIME in header else [])


def _scaled(table: NumericTable, column: str, factor: float) -> np.ndarray:
    """A column times its unit factor to SI; a sample that overflows is one line."""
    with np.errstate(over="ignore", invalid="ignore"):
        out = table.columns[column] * factor
    i = first_true(~np.isfinite(out))
    if i is not None:
        raise table.fail(
            i,
            f"column {column!r}: {table.columns[column][i]:g} times the unit factor "
            f"{factor:g} is not a finite number",
        )
    return out


def frf_from_time_series(
    excitation, response, *, sample_rate: float, source: str = "<arrays>", **options
) -> FrfData:
    """:func:`~slides.physics.signal.h1_estimate` (``options``: its segment length,
    overlap and window) as :class:`FrfData` from ``source``.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).standard_normal(8192)
    >>> frf = frf_from_time_series(x, 2.5 * x, sample_rate=1000.0, segment_length=256)
    >>> bool(np.allclose(frf.h, 2.5)), frf.source
    (True, '<arrays>')

    Raises
    ------
    MeasurementDataError
        What :func:`~slides.physics.signal.h1_estimate` refuses, and an estimate that is
        not finite (samples so large that their spectra overflow).
    """
    with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
        est = h1_estimate(excitation, response, sample_rate=sample_rate, source=source, **options)
    i = first_true(~(np.isfinite(est.h) & np.isfinite(est.coherence)))
    if i is not None:  # the spectra square the samples: beyond about 1e150 they overflow
        peak = max(float(np.max(np.abs(excitation))), float(np.max(np.abs(response))))
        raise MeasurementDataError(
            f"the H1 estimate at {est.frequency[i]:g} Hz is not a finite number: samples "
            f"up to {peak:g} overflow its spectra; give the trace in a unit that keeps "
            "them well below 1e150",
            source=source,
        )
    return FrfData(frequency=est.frequency, h=est.h, coherence=est.coherence, source=source)
