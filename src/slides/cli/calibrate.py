"""``slides calibrate DESIGN MANIFEST --fit PARAMS --out NEW.yaml``: fit, write a new design."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from slides.cli import app, fail
from slides.cli._common import PROGRESS_HELP, progress_printer
from slides.cli.compare import NUT_HELP, fit_options
from slides.errors import SlidesError


@app.command()
def calibrate(
    design: Path = typer.Argument(..., help="Design YAML file (never modified)."),
    manifest: Path = typer.Argument(..., help="Measurement manifest (manifest.yaml)."),
    fit: str = typer.Option(
        ...,
        "--fit",
        help="Parameters, comma separated: slot.field, slot.z.field, axes.x.stiffness.side_plate.",
    ),
    out: Path = typer.Option(
        ..., "--out", help="The calibrated design to write (.yaml; never an input file)."
    ),
    settings: str | None = typer.Option(
        None,
        "--set",
        help="Hold these, comma separated NAME=VALUE (a diagnosis's arrangement, e.g. "
        "axial_stiffness.z.supports=fixed-fixed: written into the design as "
        "axes.z.screw.supports).",
    ),
    positions: str | None = typer.Option(
        None,
        "--positions",
        help="Fit on these position labels only (e.g. A,E,I); hold out the rest.",
    ),
    overwrite: bool = typer.Option(
        False,
        "--overwrite",
        "--force",
        help="Replace OUT and the report if they exist (--force: the old spelling).",
    ),
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON."),
    report: Path | None = typer.Option(None, "--report", help="Write a Markdown report (.md)."),
    nut_direction: int = typer.Option(-1, "--nut-direction", help=NUT_HELP),
    min_coherence: float = typer.Option(
        0.2, "--min-coherence", help="Drop FRF points below this coherence, in [0, 1]."
    ),
    progress: bool = typer.Option(True, "--progress/--no-progress", help=PROGRESS_HELP),
):
    """Fit PARAMS within their bounds and write OUT, a design with the effects switched on."""
    from slides.compare.report import calibration_markdown, calibration_text
    from slides.files import atomic_write
    from slides.io.comparisons import calibrate_files, input_files
    from slides.io.outputs import check_report

    try:
        if report is not None:  # --out is checked by calibrate_files, also before work
            check_report(report, inputs=[*input_files(design, manifest), out], overwrite=overwrite)
        result, path = calibrate_files(
            design,
            manifest,
            fit,
            out=out,
            positions=positions.split(",") if positions else None,
            options=fit_options(nut_direction, min_coherence),
            overwrite=overwrite,
            progress=progress_printer(progress),
            settings=settings or (),
        )
        typer.echo(f"wrote {path}", err=True)
        if report is not None:
            atomic_write(report, calibration_markdown(result, out=path))
            typer.echo(f"wrote {report}", err=True)
    except SlidesError as exc:
        fail(exc)
    typer.echo(json.dumps(result.to_dict(), indent=2) if as_json else calibration_text(result))
