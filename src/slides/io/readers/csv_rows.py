"""CSV rows and cells with one-line errors, shared by the measurement readers.

A problem names the file and ``line L (data row R)``: ``L`` counts every line of the
file from 1, the header included; ``R`` counts data rows from 1. Blank lines and lines
starting with ``#`` are skipped.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slides.errors import MeasurementDataError
from slides.files import read_text


@dataclass(frozen=True)
class Row:
    line: int  # 1-based line of the file (header and comments counted)
    number: int  # 1-based data row
    cells: dict[str, str]

    @property
    def where(self) -> str:
        return f"line {self.line} (data row {self.number})"


def read_rows(path: Path) -> tuple[list[str], list[Row]]:
    """Header and data rows; blank lines and lines starting with ``#`` are skipped."""
    header: list[str] | None = None
    header_line = 0
    rows: list[Row] = []
    for lineno, raw in enumerate(read_text(path).splitlines(), start=1):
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
        row = Row(lineno, len(rows) + 1, {})
        if len(cells) != len(header):
            raise MeasurementDataError(
                f"{row.where}: expected {len(header)} cells ({', '.join(header)}), "
                f"got {len(cells)}",
                source=str(path),
            )
        rows.append(Row(lineno, row.number, dict(zip(header, cells, strict=True))))
    if header is None:
        raise MeasurementDataError("no header line: the file is empty", source=str(path))
    if not rows:
        raise MeasurementDataError(
            f"no data rows below the header (line {header_line})", source=str(path)
        )
    return header, rows


def require_columns(path: Path, header: list[str], required: list[str], what: str) -> None:
    missing = [c for c in required if c not in header]
    if missing:
        raise MeasurementDataError(
            f"missing column(s) {', '.join(missing)} for {what} (header has {', '.join(header)})",
            source=str(path),
        )


def cell_number(path: Path, row: Row, column: str, *, integer: bool = False) -> float | int:
    """The cell as a finite float (an int with ``integer``); empty or bad: one line."""
    text = cell_text(path, row, column)
    try:
        value = int(text) if integer else float(text)
    except ValueError:
        what = "an integer" if integer else "a number"
        raise MeasurementDataError(
            f"{row.where}: column {column!r}: {text!r} is not {what}", source=str(path)
        ) from None
    if not math.isfinite(value):
        raise MeasurementDataError(
            f"{row.where}: column {column!r} is {text!r}; expected a finite number",
            source=str(path),
        )
    return value


def cell_text(path: Path, row: Row, column: str) -> str:
    text = row.cells[column]
    if text == "":
        raise MeasurementDataError(f"{row.where}: column {column!r} is empty", source=str(path))
    return text


def cell_choice(path: Path, row: Row, column: str, allowed: tuple[str, ...]) -> str:
    text = cell_text(path, row, column)
    if text not in allowed:
        raise MeasurementDataError(
            f"{row.where}: column {column!r}: unknown value {text!r}; expected one of "
            f"{', '.join(allowed)}",
            source=str(path),
        )
    return text


def check_increasing(path: Path, rows: list[Row], freq: np.ndarray, column: str) -> None:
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


def check_coherence(path: Path, rows: list[Row], values: np.ndarray, where=None) -> None:
    for i, v in enumerate(values):
        if not 0.0 <= v <= 1.0:
            at = rows[i].where if where is None else where(i)
            raise MeasurementDataError(f"{at}: coherence {v:g} is outside [0, 1]", source=str(path))
