"""``slides run DESIGN.yaml``: evaluate one design and print a per-axis report."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from slides.cli import app, fail
from slides.cli._common import overwrite_option, robust_option
from slides.errors import SlidesError


@app.command()
def run(
    design: Path = typer.Argument(..., help="Design YAML file."),
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON."),
    plot: Path | None = typer.Option(
        None, "--plot", help="Write Bode plots of both axes (.png, .pdf or .svg)."
    ),
    overwrite: bool = overwrite_option(),
    robust: bool = robust_option(),
):
    """Evaluate DESIGN: eigenfrequencies, plant, closed loop (auto-tuned), constraints.

    Exit codes: 0 feasible; 2 bad input (nothing written); 3 evaluated but infeasible or
    without a stable tuning (the full report is printed first).
    """
    from slides.cli._common import infeasible
    from slides.io.outputs import check_plot, design_inputs
    from slides.io.readers.designs import load_machine, load_with_box
    from slides.io.writers.report import machine_dict, machine_text
    from slides.pipeline import evaluate

    try:
        if plot is not None:
            check_plot(plot, inputs=design_inputs(design), overwrite=overwrite)
        machine, box = load_with_box(design) if robust else (load_machine(design), ())
        result = evaluate(machine)
        rob = None
        if robust and result.stable:
            from slides.analyses.robust import robust as run_robust

            rob = run_robust(machine, box, base=result)
        if as_json:
            out = machine_dict(result)
            if rob is not None:
                from slides.io.writers.robust import robust_dict

                out["robust"] = robust_dict(rob)
            typer.echo(json.dumps(out, indent=2))
        else:
            typer.echo(machine_text(result))
            if rob is not None:
                from slides.io.writers.robust import robust_text

                typer.echo(robust_text(rob))
        if plot is not None:
            from slides.io.plots.bode import bode_machine

            bode_machine(result, plot)
            typer.echo(f"wrote {plot}", err=True)
        if not result.feasible:
            raise infeasible(design, result.problems())
    except SlidesError as exc:
        fail(exc)
