"""Read a measurement manifest and every data file it lists into SI objects.

:func:`load_measurements` reads a manifest (its schema: :mod:`slides.model.manifest`),
reads each file with the reader of its format (:mod:`.csv_tables`, :mod:`.uff`,
:mod:`.traces`) and returns a frozen :class:`~slides.model.measurements.MeasurementSet`.
A problem in the manifest names the manifest and the field (``frfs.2.unit``); a problem
in a data file names the file and where in it.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from pydantic import ValidationError as PydanticValidationError

from slides.errors import InputFileError, SlidesError, UnitError, ValidationError
from slides.io.readers.csv_tables import read_frf_csv, read_mode_table, read_peak_table
from slides.io.readers.traces import frf_from_time_series, read_time_series_csv
from slides.io.readers.uff import read_frf_uff
from slides.io.readers.yaml_files import check_kind, read_yaml
from slides.model.manifest import Manifest
from slides.model.measurements import Frf, MeasurementSet
from slides.model.quantities import QUANTITIES, unit_factor
from slides.model.validation import pydantic_line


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
    check_kind(data, "measurements", source=str(path))  # a design or study given here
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
        try:
            st = p.stat()
        except (OSError, ValueError):  # missing, a symlink loop, a NUL in the name
            raise InputFileError(
                f"file {rel!r} not found (looked for {p})", source=str(path), field=field
            ) from None
        if not stat.S_ISREG(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a device, pipe or socket"
            raise InputFileError(
                f"{p} is {kind}, not a regular file; expected a data file",
                source=str(path),
                field=field,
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
