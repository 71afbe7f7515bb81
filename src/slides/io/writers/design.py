"""Write design files: a validated design as YAML, the calibrated design of ``slides calibrate``.

:func:`write_design` writes a design that ``extends`` the input with the effects
switched on and the fitted values (SI numbers), never over any input (the design, a file
of its ``extends`` chain, the manifest or a file it lists; compared by inode) and never
over an existing file unless told; it is loaded back before it is written, then written
to a temporary file beside the output and renamed into place, so a failure leaves every
existing file as it was.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from slides.compare.calibrate import Calibration, design_dict
from slides.effects.registry import machine_from_data
from slides.errors import ModelError, SlidesError
from slides.files import atomic_write, check_output
from slides.io.outputs import DESIGN_SUFFIXES, design_inputs
from slides.io.readers.designs import resolve_extends, without_tolerances
from slides.model.design import Machine


def dump_machine(machine: Machine) -> str:
    """The validated design as YAML (SI numbers); reading it back gives the same model."""
    return yaml.safe_dump(machine.model_dump(mode="json"), sort_keys=False)


def check_design_output(out, *, inputs=(), overwrite: bool = False) -> Path:
    """Check the calibrated design's path before any work (:func:`slides.files.check_output`).

    ``inputs``: every file the calibration reads (:func:`slides.io.outputs.design_inputs`
    and :func:`~slides.io.outputs.manifest_inputs`); a ``.yaml`` or ``.yml`` name.
    """
    return check_output(
        out, what="--out", inputs=inputs, suffixes=DESIGN_SUFFIXES, overwrite=overwrite
    )


def write_design(cal: Calibration, out, *, source, overwrite: bool = False, inputs=()) -> Path:
    """Write the calibrated design to ``out`` (YAML) atomically, after checking it loads.

    Parameters
    ----------
    cal : slides.compare.calibrate.Calibration
    out : path-like
        The new design file (``.yaml`` / ``.yml``).
    source : path-like
        The input design (``out`` extends it).
    overwrite : bool
        Replace an existing ``out``.
    inputs : iterable of path-like
        Further files the calibration read (the manifest and its data); ``source`` and
        its ``extends`` chain are always added.

    Raises
    ------
    OutputFileError
        ``out`` is an input, exists and ``overwrite`` is False, or cannot be written.
    """
    source = Path(source)
    out = check_design_output(out, inputs=[*design_inputs(source), *inputs], overwrite=overwrite)
    content = design_dict(cal, source=source, out=out)
    lines = [
        f"# Calibrated by `slides calibrate` from {source.name} against {cal.data}.",
        f"# Fitted on positions {', '.join(cal.used) or '-'}; held out: {', '.join(cal.held_out) or '-'}.",
    ]
    for q in cal.parameters():
        lines.append(
            f"#   {q['name']} = {q['value']:.6g} +- {q['sigma']:.2g} {q['unit']}"
            + ("  (at a bound)" if q["at_bound"] else "")
        )
    lines.append(
        f"# Error: {cal.before.value:.3g} -> {cal.after.value:.3g} {cal.before.unit} "
        f"(every measurement); nut_direction {cal.options.nut_direction:+d}."
    )
    text = "\n".join(lines) + "\n" + yaml.safe_dump(content, sort_keys=False)
    return _write_checked(text, out, "calibrated")


def _write_checked(text: str, out: Path, what: str) -> Path:
    """Write the design ``text`` to ``out`` atomically once it loads back (its
    ``extends`` resolved from where it will be); nothing written when it does not."""
    try:
        machine_from_data(
            without_tolerances(resolve_extends(out, yaml.safe_load(text))), source=str(out)
        )
    except SlidesError as exc:
        raise ModelError(
            f"the {what} design does not load ({exc.message}); nothing written",
            source=str(out),
        ) from None
    atomic_write(out, text)
    return out


def write_suggested_design(
    suggestion, machine: Machine, out, *, source, overwrite: bool = False
) -> Path:
    """Write ``suggestion`` (:class:`slides.analyses.explain.Suggestion`) as a design that
    ``extends`` ``source`` with only its changes (SI numbers), loaded back before it is
    written, atomically, never over an input or an existing file unless told."""
    import os

    from slides.model import paths

    source = Path(source)
    out = check_design_output(out, inputs=design_inputs(source), overwrite=overwrite)
    changes = {c.field: c.new_value for c in suggestion.changes}
    content = {
        "extends": os.path.relpath(source.resolve(), out.resolve().parent),
        "name": f"{machine.name}-suggested",
        "description": f"{machine.name} with {suggestion.lever}: {suggestion.text}",
        **paths.apply({}, changes),
    }
    text = (
        f"# Suggested by `slides explain` for {source.name}: {suggestion.lever}, "
        f"{suggestion.gain_hz:+.2f} Hz re-evaluated ({suggestion.actual_cutoff_hz:.2f} Hz).\n"
        + yaml.safe_dump(content, sort_keys=False)
    )
    return _write_checked(text, out, "suggested")
