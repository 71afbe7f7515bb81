"""``slides diagnose DESIGN MANIFEST``: which library effect explains the misfit, ranked."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from slides.cli import app, fail
from slides.cli._common import PROGRESS_HELP, overwrite_option, progress_printer
from slides.cli.compare import NUT_HELP, fit_options
from slides.errors import SlidesError


@app.command()
def diagnose(
    design: Path = typer.Argument(..., help="Design YAML file (its effects stay on)."),
    manifest: Path = typer.Argument(..., help="Measurement manifest (manifest.yaml)."),
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON."),
    report: Path | None = typer.Option(
        None, "--report", help="Write a Markdown report (.md; runs the held-out validation)."
    ),
    only: str | None = typer.Option(
        None, "--only", help="Consider only these slots or effect names (comma separated)."
    ),
    nut_direction: int = typer.Option(-1, "--nut-direction", help=NUT_HELP),
    min_coherence: float = typer.Option(
        0.2, "--min-coherence", help="Drop FRF points below this coherence, in [0, 1]."
    ),
    progress: bool = typer.Option(True, "--progress/--no-progress", help=PROGRESS_HELP),
    overwrite: bool = overwrite_option(),
):
    """Try every library effect not yet on, fit it, rank by BIC, switch the best on, repeat."""
    from slides.compare.report import diagnosis_markdown, diagnosis_text
    from slides.files import atomic_write
    from slides.io.comparisons import diagnose_files, input_files
    from slides.io.outputs import check_report

    try:
        if report is not None:
            check_report(report, inputs=input_files(design, manifest), overwrite=overwrite)
        result = diagnose_files(
            design,
            manifest,
            fit_options=fit_options(nut_direction, min_coherence),
            validate_positions=report is not None,
            only=only.split(",") if only else None,
            progress=progress_printer(progress),
        )
        if report is not None:
            atomic_write(report, diagnosis_markdown(result))
            typer.echo(f"wrote {report}", err=True)
    except SlidesError as exc:
        fail(exc)
    typer.echo(json.dumps(result.to_dict(), indent=2) if as_json else diagnosis_text(result))
