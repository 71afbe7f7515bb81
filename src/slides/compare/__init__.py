"""Measurements against the model: metrics, mode matching, diagnosis, calibration.

Modules, each usable alone:

* :mod:`.model_frf` -- the model's FRF for a measured one (quantities, axis, positions);
* :mod:`.metrics` -- errors per FRF, band and slide position (:func:`compare`);
* :mod:`.modes` -- measured peaks against the model's modes;
* :mod:`.fitting` -- residual model, free parameters, the fit, BIC;
* :mod:`.diagnose` -- which library effect explains the misfit (:func:`diagnose`);
* :mod:`.calibrate` -- fit chosen parameters, write the calibrated design;
* :mod:`.report` -- text and Markdown reports (plots: :mod:`slides.io.compare_plots`).

The ``*_files`` functions are the library twins of ``slides compare``, ``slides
diagnose`` and ``slides calibrate``: paths in, frozen result out. (The functions
``diagnose``, ``calibrate`` and ``model_frf`` live in their modules and are not
re-exported here, so that ``import slides.compare.diagnose`` stays the module.)
"""

from __future__ import annotations

from pathlib import Path

from slides.compare.calibrate import Calibration, write_design
from slides.compare.diagnose import DiagnoseOptions, Diagnosis
from slides.compare.fitting import Options, build_dataset
from slides.compare.metrics import CompareResult, compare
from slides.compare.model_frf import response

__all__ = [
    "Calibration",
    "CompareResult",
    "DiagnoseOptions",
    "Diagnosis",
    "Options",
    "build_dataset",
    "calibrate_files",
    "compare",
    "compare_files",
    "diagnose_files",
    "load",
    "response",
    "write_design",
]


def load(design, manifest):
    """``(machine, measurements)`` from a design file and a measurement manifest."""
    from slides.io.measurements import load_measurements
    from slides.io.yaml_io import load_machine

    return load_machine(design), load_measurements(manifest)


def compare_files(design, manifest, *, options: Options = Options()) -> CompareResult:
    """:func:`compare` of a design file against a manifest."""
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
) -> Diagnosis:
    """:func:`diagnose` of a design file against a manifest."""
    from slides.compare.diagnose import diagnose

    machine, data = load(design, manifest)
    return diagnose(
        machine,
        data,
        options=options,
        fit_options=fit_options,
        validate_positions=validate_positions,
        only=only,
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
) -> tuple[Calibration, Path]:
    """:func:`calibrate` a design file against a manifest and write ``out``.

    The output is checked before any fitting: never the input file, never an existing
    file unless ``overwrite``.
    """
    from slides.errors import InputFileError

    out, design = Path(out), Path(design)
    if out.exists() and out.resolve() == design.resolve():
        raise InputFileError("refusing to write over the input design", source=str(out))
    if out.exists() and not overwrite:
        raise InputFileError("exists; give --force to overwrite it", source=str(out))
    from slides.compare.calibrate import calibrate

    machine, data = load(design, manifest)
    cal = calibrate(machine, data, fit, positions=positions, options=options)
    return cal, write_design(cal, out, source=design, overwrite=overwrite)
