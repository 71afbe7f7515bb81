"""``slides export-frf DESIGN.yaml --axis z --out tool.frf``: the tool-point (or slide) FRF."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from slides.cli import app, fail
from slides.cli._common import overwrite_option
from slides.cli.spindle import quantity
from slides.errors import SlidesError, ValidationError


@app.command("export-frf")
def export_frf(
    design: Path = typer.Argument(..., help="Design YAML file."),
    out: Path = typer.Option(
        ..., "--out", help="Output: .frf or .txt (tab-separated) or .csv; nothing else."
    ),
    axis: str = typer.Option("z", "--axis", help="z or x."),
    point: str = typer.Option(
        "tool", "--point", help="tool (the slide when the design has no tool model) or slide."
    ),
    fmin: str = typer.Option("1Hz", "--fmin", help="First frequency."),
    fmax: str | None = typer.Option(
        None, "--fmax", help="Last frequency (default: half the speed clock)."
    ),
    step: str = typer.Option("1Hz", "--step", help="Frequency step (linear grid)."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary."),
    overwrite: bool = overwrite_option(),
):
    """Closed-loop dynamic compliance [m/N] of an axis as frequency / real / imaginary columns."""
    import numpy as np

    from slides.analyses.disturbance import axis_disturbance
    from slides.files import check_output
    from slides.io.outputs import design_inputs
    from slides.io.readers.designs import load_machine
    from slides.io.writers.frf_export import SUFFIXES, linear_grid, write_frf
    from slides.pipeline import evaluate

    try:
        check_output(
            out,
            what="--out",
            inputs=design_inputs(design),
            suffixes=SUFFIXES,
            overwrite=overwrite,
        )
        if axis not in ("z", "x"):
            raise ValidationError(f"expected z or x, got {axis!r}", field="axis")
        if point not in ("slide", "tool"):
            raise ValidationError(f"expected tool or slide, got {point!r}", field="point")
        machine = load_machine(design)
        nyquist = 0.5 * machine.axis(axis).drive.speed_clock
        top = nyquist * 0.998 if fmax is None else quantity(fmax, "Hz", "fmax")
        if top >= nyquist:
            raise ValidationError(
                f"must lie below half the speed clock ({nyquist:g} Hz), got {top:g} Hz",
                field="fmax",
            )
        f = linear_grid(quantity(fmin, "Hz", "fmin"), top, quantity(step, "Hz", "step"))
        d = axis_disturbance(evaluate(machine).axes[axis], omega=2 * np.pi * f, point=point)
        write_frf(out, f, d.compliance)
    except SlidesError as exc:
        fail(exc)
    mag = np.abs(d.compliance)
    info = {
        "design": machine.name,
        "axis": axis,
        "point": d.point,
        "file": str(out),
        "lines": int(f.size),
        "fmin_hz": float(f[0]),
        "fmax_hz": float(f[-1]),
        "peak_hz": float(f[int(np.argmax(mag))]),
        "peak_um_per_n": float(mag.max() * 1e6),
    }
    if as_json:
        typer.echo(json.dumps(info, indent=2))
    else:
        note = "" if d.point == point else " (no tool model: the slide's)"
        typer.echo(
            f"wrote {out}: {info['lines']} lines {info['fmin_hz']:g}-{info['fmax_hz']:g} Hz, "
            f"{d.point} compliance{note}, peak {info['peak_um_per_n']:.4f} um/N at "
            f"{info['peak_hz']:.0f} Hz"
        )
