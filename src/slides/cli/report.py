"""``slides report results/<study> --out FILE.html`` (or a design file): one HTML file."""

from __future__ import annotations

from pathlib import Path

import typer

from slides.cli import app, fail
from slides.cli._common import only_with, overwrite_option
from slides.errors import SlidesError


@app.command()
def report(
    ctx: typer.Context,
    target: Path = typer.Argument(..., help="A results folder (results/<study>) or a design file."),
    out: Path = typer.Option(..., "--out", help="The HTML file to write (.html)."),
    study: Path | None = typer.Option(
        None, "--study", help="The study file (default: the study of that name in configs/)."
    ),
    fields: str | None = typer.Option(
        None, "--fields", help="Explain summary: only the fields matching this glob."
    ),
    overwrite: bool = overwrite_option(),
):
    """Write one self-contained HTML report: the ranking (sortable), the Pareto front, the
    best designs' Bode plots and constraint utilisations, the explain summary of the best
    design, the study definition and the model version.

    Exit codes: 0 written; 2 bad input (nothing written).
    """
    from slides.io.report_html import write_report

    try:
        only_with(ctx, {"study": "--study"}, acts=target.is_dir(), needs="with a results folder")
        done = write_report(target, out, study=study, fields=fields, overwrite=overwrite)
    except SlidesError as exc:
        fail(exc)
    typer.echo(done.line)
