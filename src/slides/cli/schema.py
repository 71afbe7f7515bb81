"""``slides schema``: print the JSON Schema of a design (for editor autocompletion)."""

from __future__ import annotations

import json

import typer

from slides.cli import app


@app.command()
def schema(
    kind: str = typer.Argument("design", help="design, study or measurements"),
):
    """Print the JSON Schema of a design, study or measurement-manifest file."""
    if kind == "measurements":
        from slides.model.measurements import Manifest

        typer.echo(json.dumps(Manifest.model_json_schema(), indent=2))
        return
    if kind == "study":
        from slides.sweep.study import Study

        typer.echo(json.dumps(Study.model_json_schema(), indent=2))
        return
    from slides.model.design import Machine

    typer.echo(json.dumps(Machine.model_json_schema(), indent=2))
