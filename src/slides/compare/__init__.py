"""Measurements against the model: metrics, mode matching, diagnosis, calibration.

Modules, each usable alone:

* :mod:`.model_frf` -- the model's FRF for a measured one (quantities, axis, positions);
* :mod:`.metrics` -- errors per FRF, band and slide position (:func:`compare`);
* :mod:`.modes` -- measured peaks against the model's modes;
* :mod:`.dataset` -- measurements prepared for comparison (points, sigma, settings);
* :mod:`.parameters` -- which parameters a fit varies; :mod:`.spec` -- the model spec;
* :mod:`.residuals` -- the residual model; :mod:`.optimiser` -- the fit, BIC;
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
from slides.compare.dataset import Options, build_dataset
from slides.compare.diagnose import DiagnoseOptions, Diagnosis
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
    "input_files",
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
    progress=None,
) -> Diagnosis:
    """:func:`diagnose` of a design file against a manifest (``progress(line)``: see there)."""
    from slides.compare.diagnose import diagnose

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
) -> tuple[Calibration, Path]:
    """:func:`calibrate` a design file against a manifest and write ``out``.

    ``out`` is checked before any fitting (:func:`slides.compare.calibrate.check_out`):
    never an input -- the design, a file of its ``extends`` chain, the manifest or a file
    it lists, compared by inode so hard links and symlinks are caught -- and never an
    existing file unless ``overwrite``. ``progress(line)`` receives progress lines.
    """
    from slides.compare.calibrate import calibrate, check_out

    inputs = input_files(design, manifest)
    check_out(out, inputs=inputs, overwrite=overwrite)
    machine, data = load(design, manifest)
    cal = calibrate(machine, data, fit, positions=positions, options=options, progress=progress)
    return cal, write_design(cal, out, source=design, overwrite=overwrite, inputs=inputs)


def input_files(design, manifest) -> list[Path]:
    """Every file ``compare``, ``diagnose`` and ``calibrate`` read: the design with its
    ``extends`` chain, the manifest and the files it lists (for output checks)."""
    from slides.io.outputs import design_inputs, manifest_inputs

    return [*design_inputs(design), *manifest_inputs(manifest)]
