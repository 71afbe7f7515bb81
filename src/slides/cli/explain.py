"""``slides explain DESIGN.yaml``: what limits the cut-off, which fields move it."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from slides.cli import app, fail
from slides.cli._common import overwrite_option, robust_option
from slides.errors import SlidesError


@app.command()
def explain(
    design: Path = typer.Argument(..., help="Design YAML file."),
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON."),
    fields: str | None = typer.Option(
        None, "--fields", help="Only the design fields matching this glob (axes.*.screw.*)."
    ),
    write_design: Path | None = typer.Option(
        None,
        "--write-design",
        help="Write the best suggestion as a design file that extends DESIGN (.yaml).",
    ),
    overwrite: bool = overwrite_option(),
    robust: bool = robust_option(),
):
    """Explain DESIGN: the binding tuning limit per axis and for the machine, the
    elasticity of the machine cut-off to every numeric field (re-tuned, +-5 %) with the
    constraints' changes, and the three levers that raise the cut-off most, each applied
    and re-evaluated (DSC, clock pairs, mountings, catalogue sizes, preload, 5-20 % steps).

    Exit codes: 0 feasible; 2 bad input; 3 evaluated but infeasible or without a stable
    tuning (the report is printed first).
    """
    from slides.analyses.explain import explain as run_explain
    from slides.cli._common import infeasible
    from slides.io.readers.designs import load_machine, load_with_box
    from slides.io.writers.explain import explain_dict, explain_text

    try:
        if write_design is not None:
            from slides.io.outputs import design_inputs
            from slides.io.writers.design import check_design_output

            check_design_output(write_design, inputs=design_inputs(design), overwrite=overwrite)
        machine, box = load_with_box(design) if robust else (load_machine(design), ())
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
        if write_design is not None:
            if not ex.suggestions:
                typer.echo("no suggestion to write: nothing written", err=True)
            else:
                from slides.io.writers.design import write_suggested_design

                write_suggested_design(
                    ex.suggestions[0], machine, write_design, source=design, overwrite=overwrite
                )
                typer.echo(f"wrote {write_design}", err=True)
        if not ex.result.feasible:
            raise infeasible(design, ex.result.problems())
    except SlidesError as exc:
        fail(exc)
