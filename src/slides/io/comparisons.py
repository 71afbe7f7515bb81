"""File-level twins of ``slides compare``, ``slides diagnose`` and ``slides calibrate``.

Paths in, frozen result out: each reads a design file and a measurement manifest and
calls the in-memory library (:func:`slides.compare.compare`,
:func:`slides.compare.diagnose.diagnose`, :func:`slides.compare.calibrate.calibrate`);
:func:`calibrate_files` also writes the calibrated design
(:func:`slides.io.writers.design.write_design`).
"""

from __future__ import annotations

from pathlib import Path

from slides.compare import Options
from slides.compare.calibrate import Calibration, calibrate
from slides.compare.diagnose import DiagnoseOptions, Diagnosis, diagnose
from slides.compare.metrics import CompareResult, compare
from slides.errors import InputFileError
from slides.io.outputs import design_inputs, manifest_inputs
from slides.io.readers.designs import load_machine
from slides.io.readers.manifest import load_measurements
from slides.io.writers.design import check_design_output, write_design


def load(design, manifest):
    """``(machine, measurements)`` from a design file and a measurement manifest.

    Raises
    ------
    InputFileError
        The manifest lists no measurement (no FRF, peak table or mode table): compare,
        diagnose and calibrate all refuse it, naming the file.
    """
    machine, data = load_machine(design), load_measurements(manifest)
    if not (data.frfs or data.peak_tables or data.mode_tables):
        raise InputFileError(
            "lists no measurement (frfs, peak_tables and mode_tables are empty); "
            "expected at least one to compare with",
            source=str(manifest),
        )
    return machine, data


def compare_files(design, manifest, *, options: Options = Options()) -> CompareResult:
    """:func:`~slides.compare.metrics.compare` of a design file against a manifest."""
    machine, data = load(design, manifest)
    return compare(machine, data, options=options)


def diagnose_files(
    design,
    manifest,
    *,
    options: DiagnoseOptions = DiagnoseOptions(),
    fit_options: Options = Options(),
    validate_positions: bool = False,
    only=None,
    progress=None,
) -> Diagnosis:
    """:func:`~slides.compare.diagnose.diagnose` of a design file against a manifest
    (``progress(line)``: see there)."""
    machine, data = load(design, manifest)
    return diagnose(
        machine,
        data,
        options=options,
        fit_options=fit_options,
        validate_positions=validate_positions,
        only=only,
        progress=progress,
    )


def calibrate_files(
    design,
    manifest,
    fit,
    *,
    out,
    positions=None,
    options: Options = Options(),
    overwrite: bool = False,
    progress=None,
    settings=(),
) -> tuple[Calibration, Path]:
    """:func:`~slides.compare.calibrate.calibrate` a design file against a manifest and
    write ``out``.

    ``out`` is checked before any fitting
    (:func:`slides.io.writers.design.check_design_output`): never an input -- the
    design, a file of its ``extends`` chain, the manifest or a file it lists, compared by
    inode so hard links and symlinks are caught -- and never an existing file unless
    ``overwrite``. ``progress(line)`` receives progress lines.
    """
    inputs = input_files(design, manifest)
    check_design_output(out, inputs=inputs, overwrite=overwrite)
    machine, data = load(design, manifest)
    cal = calibrate(
        machine,
        data,
        fit,
        positions=positions,
        options=options,
        progress=progress,
        settings=settings,
    )
    return cal, write_design(cal, out, source=design, overwrite=overwrite, inputs=inputs)


def input_files(design, manifest) -> list[Path]:
    """Every file ``compare``, ``diagnose`` and ``calibrate`` read: the design with its
    ``extends`` chain, the manifest and the files it lists (for output checks)."""
    return [*design_inputs(design), *manifest_inputs(manifest)]
