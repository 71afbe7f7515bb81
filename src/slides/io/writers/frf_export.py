"""Tool-point (or slide) FRF export for chatter and cutting-simulation tools.

Formats, chosen by the file suffix:

* ``.frf``, ``.txt``: CutPro-style plain text, one line per frequency with three
  tab-separated columns, frequency [Hz], real and imaginary part of the compliance
  [m/N], no header (numbers only, so an importer that expects three numeric columns
  reads it without configuration). The layout follows the common frequency / real /
  imaginary text convention of chatter tools; it was not checked against CutPro's own
  documentation, so set the importer's unit to m/N;
* ``.csv``: a header line ``frequency_hz,real_m_per_n,imag_m_per_n`` and the same columns.

Numbers are written with 10 significant digits (``%.10g``), enough that a round trip
reproduces the compliance to 1e-10 relative (the reader:
:func:`slides.io.readers.frf_export.read_frf`). Any other suffix is refused
(:data:`SUFFIXES`; ``slides export-frf`` checks it before any work), and the file is
written atomically (:func:`slides.files.atomic_write`).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from slides.errors import OutputFileError, ValidationError
from slides.files import atomic_write

TEXT_SUFFIXES = (".frf", ".txt")
#: Every suffix :func:`write_frf` writes (the format follows it).
SUFFIXES = (*TEXT_SUFFIXES, ".csv")
CSV_HEADER = "frequency_hz,real_m_per_n,imag_m_per_n"


#: Most lines an exported FRF may have (about 60 MB of text and 50 MB of memory).
MAX_LINES = 1_000_000


def linear_grid(f_min: float, f_max: float, step: float) -> np.ndarray:
    """``f_min, f_min + step, ... <= f_max`` [Hz], validated (all positive, ``f_min < f_max``,
    at most :data:`MAX_LINES` points: checked before the grid is made).

    Examples
    --------
    >>> linear_grid(1.0, 3.0, 1.0).tolist()
    [1.0, 2.0, 3.0]
    """
    for name, v in (("fmin", f_min), ("fmax", f_max), ("step", step)):
        if not (np.isfinite(v) and v > 0):
            raise ValidationError(f"must be positive, got {v:g} Hz", field=name)
    if f_max <= f_min:
        raise ValidationError(f"must exceed fmin {f_min:g} Hz, got {f_max:g} Hz", field="fmax")
    n = np.floor((f_max - f_min) / step + 1e-9) + 1
    if not n <= MAX_LINES:
        raise ValidationError(
            f"gives {n:,.0f} lines from {f_min:g} to {f_max:g} Hz, more than {MAX_LINES:,}; "
            "use a larger step",
            field="step",
        )
    return f_min + step * np.arange(int(n))


def write_frf(path, frequency_hz, compliance, *, fmt: str | None = None) -> Path:
    """Write an FRF: frequency [Hz] and complex compliance [m/N].

    Parameters
    ----------
    path : str or Path
        Output file; the suffix picks the format unless ``fmt`` is given.
    frequency_hz : array_like
        Frequencies [Hz].
    compliance : array_like
        Complex compliance [m/N], same length.
    fmt : {"frf", "csv"}, optional
        Override the suffix.

    Returns
    -------
    Path
    """
    p = Path(path)
    f = np.asarray(frequency_hz, float).ravel()
    h = np.asarray(compliance, complex).ravel()
    if f.shape != h.shape:
        raise ValueError("frequency_hz and compliance must have the same length")
    if fmt is None and p.suffix.lower() not in SUFFIXES:
        got = repr(p.suffix) if p.suffix else "no extension"
        raise OutputFileError(
            f"expected a file name ending in {' or '.join(SUFFIXES)}, got {got}", source=str(p)
        )
    kind = fmt or ("csv" if p.suffix.lower() == ".csv" else "frf")
    if kind not in ("frf", "csv"):
        raise ValidationError(f"unknown format {kind!r}; expected 'frf' or 'csv'", field="fmt")
    data = np.column_stack([f, h.real, h.imag])
    buf = io.StringIO()
    if kind == "csv":
        np.savetxt(buf, data, fmt="%.10g", delimiter=",", header=CSV_HEADER, comments="")
    else:
        np.savetxt(buf, data, fmt="%.10g", delimiter="\t")
    return atomic_write(p, buf.getvalue())
