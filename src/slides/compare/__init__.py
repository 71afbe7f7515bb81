"""Measurements against the model: metrics, mode matching, diagnosis, calibration.

Modules, each usable alone:

* :mod:`.model_frf` -- the model's FRF for a measured one (quantities, axis, positions);
* :mod:`.metrics` -- errors per FRF, band and slide position (:func:`compare`);
* :mod:`.modes` -- measured peaks against the model's modes;
* :mod:`.dataset` -- measurements prepared for comparison (points, sigma, settings);
* :mod:`.parameters` -- which parameters a fit varies; :mod:`.spec` -- the model spec;
* :mod:`.residuals` -- the residual model; :mod:`.optimiser` -- the fit, BIC;
* :mod:`.diagnose` -- which library effect explains the misfit (:func:`diagnose`);
* :mod:`.calibrate` -- fit chosen parameters (written by :mod:`slides.io.writers.design`);
* :mod:`.report` -- text and Markdown reports (plots: :mod:`slides.io.plots.compare`).

Everything here works on in-memory objects (a Machine, a MeasurementSet); the file-level
twins of ``slides compare``, ``slides diagnose`` and ``slides calibrate`` (paths in,
frozen result out) are :mod:`slides.io.comparisons`. (The functions ``diagnose``,
``calibrate`` and ``model_frf`` live in their modules and are not re-exported here, so
that ``import slides.compare.diagnose`` stays the module.)
"""

from __future__ import annotations

from slides.compare.calibrate import Calibration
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
    "compare",
    "response",
]
