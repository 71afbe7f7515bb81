"""Read an FRF file written by :func:`slides.io.writers.frf_export.write_frf`.

``.frf`` / ``.txt``: three tab-separated numbers a line, no header; ``.csv``: a header
line of three names, then three comma-separated numbers a line. Blank lines and lines
starting with ``#`` are skipped. The file is read as every data file is
(:mod:`slides.io.readers.csv_rows`: a regular file of at most
:data:`slides.files.MAX_DATA_BYTES`, parsed into float arrays), and a problem is one
line naming the file and ``line L (data row R)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slides.errors import MeasurementDataError
from slides.io.readers.csv_rows import CsvFile, first_true

#: Column names of a file without a header (the writer's CSV header).
COLUMNS = ("frequency_hz", "real_m_per_n", "imag_m_per_n")


def read_frf(path) -> tuple[np.ndarray, np.ndarray]:
    """``(frequency_hz, compliance)`` of a file :func:`~slides.io.writers.frf_export.write_frf` wrote.

    Returns
    -------
    frequency_hz : numpy.ndarray
        Positive, strictly increasing frequencies [Hz].
    compliance : numpy.ndarray
        Complex compliance [m/N].

    Raises
    ------
    MeasurementDataError
        Naming the file and the row: an empty file, a header only, a row without three
        cells, a cell that is not a finite number, a frequency that is not positive or
        not above the one before. A missing, oversized or non-regular file (a FIFO,
        ``/dev/zero``) is an :class:`~slides.errors.InputFileError` line.
    """
    p = Path(path)
    if p.suffix.lower() == ".csv":
        table = CsvFile(p)
        if len(table.header) != len(COLUMNS):
            raise MeasurementDataError(
                f"line {table.header_line} (header): expected {len(COLUMNS)} columns "
                f"({','.join(COLUMNS)}), got {len(table.header)}",
                source=str(p),
            )
        if all(_is_number(c) for c in table.header):
            raise MeasurementDataError(
                f"line {table.header_line} (header): expected the header line "
                f"{','.join(COLUMNS)}, got numbers",
                source=str(p),
            )
    else:
        table = CsvFile(p, delimiter="\t", header=list(COLUMNS))
    data = table.numbers(table.header)
    f = data.columns[table.header[0]]
    with np.errstate(invalid="ignore"):
        bad = ~(f > 0) | np.concatenate([[False], ~(np.diff(f) > 0)])
    i = first_true(bad)
    if i is not None:
        if not f[i] > 0:
            raise data.fail(i, f"frequency {f[i]:g} Hz is not positive")
        raise data.fail(
            i,
            f"frequency {f[i]:g} Hz is not above {f[i - 1]:g} Hz on line "
            f"{int(data.lines[i - 1])}; expected strictly increasing frequencies",
        )
    return f, data.columns[table.header[1]] + 1j * data.columns[table.header[2]]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
