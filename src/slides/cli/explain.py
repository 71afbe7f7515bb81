"""``slides explain DESIGN.yaml``: what limits the cut-off, which fields move it."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from slides.cli import app, fail
from slides.errors import SlidesError


@app.command()
def explain(
    design: Path = typer.Argument(..., help="Design YAML file."),
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON."),
    fields: str | None = typer.Option(
        None, "--fields", help="Only the design fields matching this glob (axes.*.screw.*)."
    ),
):
    """Explain DESIGN: the binding tuning limit per axis and for the machine, the
    elasticity of the machine cut-off to every numeric field (re-tuned, +-5 %) with the
    constraints' changes, and three checked suggestions.

    Exit codes: 0 feasible; 2 bad input; 3 evaluated but infeasible or without a stable
    tuning (the report is printed first).
    """
    from slides.analyses.explain import explain as run_explain
    from slides.cli._common import infeasible
    from slides.io.readers.designs import load_machine
    from slides.io.writers.explain import explain_dict, explain_text

    try:
        ex = run_explain(load_machine(design), fields=fields)
        if as_json:
            typer.echo(json.dumps(explain_dict(ex), indent=2, allow_nan=False))
        else:
            typer.echo(explain_text(ex))
        if not ex.result.feasible:
            raise infeasible(design, ex.result.problems())
    except SlidesError as exc:
        fail(exc)
