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
    robust: bool = typer.Option(
        False,
        "--robust",
        help="Also the guaranteed cut-off over the design's tolerances (as slides run "
        "--robust).",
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
    from slides.io.readers.designs import load_box, load_machine
    from slides.io.writers.explain import explain_dict, explain_text

    try:
        machine = load_machine(design)
        box = load_box(design, machine) if robust else ()
        ex = run_explain(machine, fields=fields)
        rob = None
        if robust and ex.result.stable:
            from slides.analyses.robust import robust as run_robust

            rob = run_robust(machine, box, base=ex.result)
        if as_json:
            out = explain_dict(ex)
            if rob is not None:
                from slides.io.writers.robust import robust_dict

                out["robust"] = robust_dict(rob)
            typer.echo(json.dumps(out, indent=2, allow_nan=False))
        else:
            typer.echo(explain_text(ex))
            if rob is not None:
                from slides.io.writers.robust import robust_text

                typer.echo(robust_text(rob))
        if not ex.result.feasible:
            raise infeasible(design, ex.result.problems())
    except SlidesError as exc:
        fail(exc)
