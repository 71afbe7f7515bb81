"""CSV rows and cells with one-line errors, shared by the measurement readers.

A problem names the file and ``line L (data row R)``: ``L`` counts every line of the
file from 1, the header included; ``R`` counts data rows from 1. Blank lines and lines
starting with ``#`` are skipped.

Bounded: a data file is read whole only if it is a regular file of at most
:data:`slides.files.MAX_DATA_BYTES` (checked before reading, :func:`slides.files.read_bytes`),
then parsed block by block without a list of its lines. Numeric tables (FRF points,
traces) go straight into float arrays, 8 bytes per value
(:func:`read_numeric_table`); tables of labelled rows (peaks, modes) are refused
beyond :data:`MAX_TABLE_ROWS` rows, as each row becomes a Python object.
"""

from __future__ import annotations

import csv
import math
from array import array
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slides.errors import MeasurementDataError
from slides.files import MAX_DATA_BYTES, read_bytes

#: Most data rows of a table read into Python objects (peak and mode tables): some
#: 1 KB each, so at most about 100 MB. A thesis-sized table has a few hundred.
MAX_TABLE_ROWS = 100_000
#: Most cells a line may have: a data file has a handful of columns, and a line of a
#: million commas must not become a list of a million strings.
MAX_COLUMNS = 1000
#: Bytes decoded and split at a time: the lines of one block are the only list.
_BLOCK = 1 << 20
_BOM = b"\xef\xbb\xbf"


def data_lines(path: Path, *, what: str = "measurement data file") -> Iterator[tuple[int, str]]:
    """``(line number, text)`` of every line of a UTF-8 data file, 1-based.

    The file is read with :func:`slides.files.read_bytes` (a regular file of at most
    :data:`~slides.files.MAX_DATA_BYTES`), then decoded and split one block of about
    1 MiB at a time. A NUL byte (a binary file) or bytes that are not UTF-8 are one
    :class:`~slides.errors.MeasurementDataError` line naming the file (and the line),
    found before any line is returned, so that error comes first wherever it is.
    """
    raw = read_bytes(path, limit=MAX_DATA_BYTES, what=what)
    if b"\x00" in raw:
        raise MeasurementDataError("is a binary file, expected UTF-8 text", source=str(path))
    start = len(_BOM) if raw.startswith(_BOM) else 0
    view = memoryview(raw)
    if not raw.isascii():
        lineno = 0
        for a, b in _blocks(raw, start):
            try:
                str(view[a:b], "utf-8")
            except UnicodeDecodeError as exc:
                line = lineno + raw.count(b"\n", a, a + exc.start) + 1
                raise MeasurementDataError(
                    f"is not UTF-8 text (byte 0x{raw[a + exc.start]:02x} at line {line}); "
                    "save it as UTF-8",
                    source=str(path),
                ) from None
            lineno += raw.count(b"\n", a, b)
    lineno = 0
    for a, b in _blocks(raw, start):
        for line in str(view[a:b], "utf-8").splitlines():
            lineno += 1
            yield lineno, line


def _blocks(raw: bytes, start: int) -> Iterator[tuple[int, int]]:
    """``(a, b)``: ``raw[start:]`` in pieces ``raw[a:b]`` of about :data:`_BLOCK` bytes,
    each ending after a newline (never inside a multi-byte UTF-8 character)."""
    while start < len(raw):
        end = raw.find(b"\n", start + _BLOCK) + 1 or len(raw)
        yield start, end
        start = end


def content_lines(path: Path, **kwargs) -> Iterator[tuple[int, str]]:
    """:func:`data_lines` without blank lines and lines starting with ``#``."""
    for lineno, line in data_lines(path, **kwargs):
        s = line.strip()
        if s and not s.startswith("#"):
            yield lineno, line


def split_cells(path: Path, lineno: int, line: str, delimiter: str = ",") -> list[str]:
    """The stripped cells of one line (CSV quoting with ``"``), or one error line."""
    n = line.count(delimiter) + 1
    if n > MAX_COLUMNS:
        raise MeasurementDataError(
            f"line {lineno}: {n:,} cells; expected at most {MAX_COLUMNS:,}", source=str(path)
        )
    if '"' not in line:
        return [c.strip() for c in line.split(delimiter)]
    try:
        return [c.strip() for c in next(csv.reader([line], delimiter=delimiter))]
    except (csv.Error, StopIteration) as exc:
        raise MeasurementDataError(f"line {lineno}: not CSV ({exc})", source=str(path)) from None


@dataclass(frozen=True)
class Row:
    line: int  # 1-based line of the file (header and comments counted)
    number: int  # 1-based data row
    cells: dict[str, str]

    @property
    def where(self) -> str:
        return f"line {self.line} (data row {self.number})"


class CsvFile:
    """A CSV data file: its header (the first line that is not blank or ``#``), then
    its rows, read once, either as :class:`Row` objects (:meth:`rows`) or as float
    columns (:meth:`numbers`)."""

    def __init__(self, path: Path, *, delimiter: str = ",", header: list[str] | None = None):
        self.path = path
        self.delimiter = delimiter
        self._lines = content_lines(path)
        if header is not None:  # a file without a header line: the columns are known
            self.header, self.header_line = list(header), 0
            return
        first = next(self._lines, None)
        if first is None:
            raise MeasurementDataError("no header line: the file is empty", source=str(path))
        self.header_line, text = first
        cells = split_cells(path, self.header_line, text, delimiter)
        seen: set[str] = set()
        for i, name in enumerate(cells):
            if not name:
                raise MeasurementDataError(
                    f"line {self.header_line} (header): column {i + 1} has no name",
                    source=str(path),
                )
            if name in seen:
                raise MeasurementDataError(
                    f"line {self.header_line} (header): column {name!r} appears twice",
                    source=str(path),
                )
            seen.add(name)
        self.header = cells

    def _no_rows(self) -> MeasurementDataError:
        if self.header_line == 0:
            return MeasurementDataError("no data rows: the file is empty", source=str(self.path))
        return MeasurementDataError(
            f"no data rows below the header (line {self.header_line})", source=str(self.path)
        )

    def _cells(self, lineno: int, number: int, text: str) -> list[str]:
        cells = split_cells(self.path, lineno, text, self.delimiter)
        if len(cells) != len(self.header):
            sep = "tab-separated " if self.delimiter == "\t" else ""
            raise MeasurementDataError(
                f"line {lineno} (data row {number}): expected {len(self.header)} {sep}cells "
                f"({', '.join(self.header)}), got {len(cells)}",
                source=str(self.path),
            )
        return cells

    def rows(self, *, limit: int | None = None) -> Iterator[Row]:
        """The data rows, one at a time; more than ``limit`` (default
        :data:`MAX_TABLE_ROWS`) is one error line."""
        limit = MAX_TABLE_ROWS if limit is None else limit
        n = 0
        for lineno, text in self._lines:
            n += 1
            if n > limit:
                raise MeasurementDataError(
                    f"line {lineno} (data row {n}): more than {limit:,} data rows; "
                    "expected a table of peaks or modes",
                    source=str(self.path),
                )
            cells = self._cells(lineno, n, text)
            yield Row(lineno, n, dict(zip(self.header, cells, strict=True)))
        if n == 0:
            raise self._no_rows()

    def numbers(self, columns: list[str]) -> NumericTable:
        """``columns`` of every data row as finite floats; the first bad cell (row by
        row, in the order of ``columns``) is one error line."""
        index = [self.header.index(c) for c in columns]
        values = [array("d") for _ in columns]
        lines = array("q")
        n = 0
        path = self.path
        for lineno, text in self._lines:
            n += 1
            cells = self._cells(lineno, n, text)
            for col, i, out in zip(columns, index, values, strict=True):
                cell = cells[i]
                try:
                    v = float(cell)
                except ValueError:
                    where = f"line {lineno} (data row {n}): column {col!r}"
                    if cell == "":
                        raise MeasurementDataError(f"{where} is empty", source=str(path)) from None
                    raise MeasurementDataError(
                        f"{where}: {cell!r} is not a number", source=str(path)
                    ) from None
                if not math.isfinite(v):
                    raise MeasurementDataError(
                        f"line {lineno} (data row {n}): column {col!r} is {cell!r}; "
                        "expected a finite number",
                        source=str(path),
                    )
                out.append(v)
            lines.append(lineno)
        if n == 0:
            raise self._no_rows()
        return NumericTable(
            source=str(path),
            columns={
                c: np.frombuffer(v, dtype=float) for c, v in zip(columns, values, strict=True)
            },
            lines=np.frombuffer(lines, dtype=np.int64),
        )


@dataclass(frozen=True, eq=False)
class NumericTable:
    """Float columns of a CSV file and the file line of each row."""

    source: str
    columns: dict[str, np.ndarray]
    lines: np.ndarray

    def where(self, i: int) -> str:
        """``line L (data row R)`` of the 0-based row ``i``."""
        return f"line {int(self.lines[i])} (data row {i + 1})"

    def fail(self, i: int, message: str) -> MeasurementDataError:
        return MeasurementDataError(f"{self.where(i)}: {message}", source=self.source)


def read_numeric_table(
    path: Path, choose: Callable[[list[str]], list[str]], **kwargs
) -> NumericTable:
    """Read the columns ``choose(header)`` (which checks the header) as float arrays."""
    table = CsvFile(path, **kwargs)
    return table.numbers(choose(table.header))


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


def scaled(h: np.ndarray, scale: float, where, source: str) -> np.ndarray:
    """``h * scale`` with every value finite; the first that is not (a value near 1e308
    times a unit factor above 1 overflows) is one line, ``where(i)`` naming the point."""
    with np.errstate(over="ignore", invalid="ignore"):
        out = h * scale
    i = first_true(~np.isfinite(out))
    if i is not None:
        raise MeasurementDataError(
            f"{where(i)}: value {h[i]:g} times the unit factor {scale:g} is not a finite number",
            source=source,
        )
    return out


def cell_si(path: Path, row: Row, column: str, factor: float) -> float:
    """:func:`cell_number` times the unit ``factor`` to SI, which must stay finite."""
    v = cell_number(path, row, column)
    si = v * factor
    if not math.isfinite(si):
        raise MeasurementDataError(
            f"{row.where}: column {column!r}: {v:g} times the unit factor {factor:g} is not a "
            "finite number",
            source=str(path),
        )
    return si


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


def first_true(mask: np.ndarray) -> int | None:
    """Index of the first True of ``mask``, or None."""
    hits = np.flatnonzero(mask)
    return int(hits[0]) if hits.size else None


def check_increasing(table: NumericTable, column: str) -> None:
    """``column`` non-negative and strictly increasing; the first row that is not is one line."""
    f = table.columns[column]
    step = np.diff(f)
    neg = f < 0
    dup = np.concatenate([[False], step == 0])
    dec = np.concatenate([[False], step < 0])
    i = first_true(neg | dup | dec)
    if i is None:
        return
    if neg[i]:
        raise table.fail(i, f"{column} {f[i]:g} is negative")
    before = int(table.lines[i - 1])
    if dup[i]:
        raise table.fail(i, f"duplicate frequency {f[i]:g} (also at line {before})")
    raise table.fail(
        i,
        f"frequency {f[i]:g} is below {f[i - 1]:g} on line {before}; expected strictly "
        "increasing frequencies",
    )


def check_coherence(path, values: np.ndarray, where: Callable[[int], str]) -> None:
    """Every value in [0, 1]; the first that is not (``where(i)`` names it) is one line."""
    values = np.asarray(values, dtype=float)
    i = first_true(~((values >= 0.0) & (values <= 1.0)))
    if i is not None:
        raise MeasurementDataError(
            f"{where(i)}: coherence {values[i]:g} is outside [0, 1]", source=str(path)
        )
