"""Read an FRF file written by :func:`slides.io.writers.frf_export.write_frf`."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def read_frf(path) -> tuple[np.ndarray, np.ndarray]:
    """``(frequency_hz, compliance)`` of a file :func:`~slides.io.writers.frf_export.write_frf` wrote."""
    p = Path(path)
    csv = p.suffix.lower() == ".csv"
    data = np.loadtxt(p, delimiter="," if csv else "\t", skiprows=1 if csv else 0, ndmin=2)
    return data[:, 0], data[:, 1] + 1j * data[:, 2]
