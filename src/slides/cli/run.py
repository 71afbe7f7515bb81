"""``slides run DESIGN.yaml``: evaluate one design and print a per-axis report."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from slides.cli import app, fail
from slides.errors import SlidesError


@app.command()
def run(
    design: Path = typer.Argument(..., help="Design YAML file."),
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON."),
    plot: Path | None = typer.Option(None, "--plot", help="Write Bode plots of both axes (PNG)."),
):
    """Evaluate DESIGN: eigenfrequencies, plant, closed loop (auto-tuned), constraints."""
    from slides.io.report import machine_dict, machine_text
    from slides.io.yaml_io import load_machine
    from slides.pipeline import evaluate

    try:
        result = evaluate(load_machine(design))
    except SlidesError as exc:
        fail(exc)
    if as_json:
        typer.echo(json.dumps(machine_dict(result), indent=2))
    else:
        typer.echo(machine_text(result))
    if plot is not None:
        from slides.io.plots import bode_machine

        bode_machine(result, plot)
        typer.echo(f"wrote {plot}", err=True)
