"""``slides disturbance DESIGN.yaml``: load-side disturbance rejection (dynamic compliance)."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from slides.cli import app, fail
from slides.cli._common import overwrite_option
from slides.errors import SlidesError, ValidationError


def _line(label: str, s) -> str:
    lo, hi = s.peak_band
    follow = "none" if s.follow_hz is None else f"{s.follow_hz:.0f} Hz"
    return (
        f"    {label:<10} peak {s.peak.um_per_n:.4f} um/N ({s.peak.db:.1f} dB) at "
        f"{s.peak.frequency_hz:.1f} Hz; axial {s.axial_peak.um_per_n:.4f} um/N at "
        f"{s.axial_peak.frequency_hz:.1f} Hz; peak band {lo:.0f}-{hi:.0f} Hz; plant from "
        f"{follow}; {s.reference_hz:g} Hz: {s.reference_compliance * 1e6:.5f} um/N"
    )


@app.command()
def disturbance(
    design: Path = typer.Argument(..., help="Design YAML file."),
    compare: Path | None = typer.Option(None, "--compare", help="A second design to compare."),
    axis: str = typer.Option("both", "--axis", help="z, x or both."),
    point: str = typer.Option("slide", "--point", help="slide, or tool (with a tool model)."),
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON."),
    plot: Path | None = typer.Option(
        None,
        "--plot",
        help="Write the compliance (.png, .pdf or .svg); with both axes one file per axis, "
        "NAME-z and NAME-x.",
    ),
    overwrite: bool = overwrite_option(),
):
    """Dynamic compliance cutting force -> slide (thesis §2.3.2 eq. 2.11, sampled cascade)."""
    from slides.analyses.disturbance import machine_disturbance
    from slides.analyses.tool import check_tool
    from slides.io.outputs import check_plot, design_inputs
    from slides.io.readers.designs import load_machine
    from slides.pipeline import evaluate

    try:
        if axis not in ("z", "x", "both"):
            raise ValidationError(f"expected z, x or both, got {axis!r}", field="axis")
        if point not in ("slide", "tool"):
            raise ValidationError(f"expected slide or tool, got {point!r}", field="point")
        names = ("z", "x") if axis == "both" else (axis,)
        targets = {}
        if plot is not None:
            inputs = design_inputs(design) + ([] if compare is None else design_inputs(compare))
            check_plot(plot, inputs=inputs, overwrite=True)  # the extension only
            for n in names:
                t = plot if len(names) == 1 else plot.with_name(f"{plot.stem}-{n}{plot.suffix}")
                targets[n] = check_plot(t, inputs=inputs, overwrite=overwrite)
        runs = []
        for path in [design] + ([compare] if compare is not None else []):
            machine = load_machine(path)
            result = evaluate(machine)
            dist = machine_disturbance(result, point=point)
            tools = {n: check_tool(result.axes[n]) for n in names}
            runs.append((machine.name, dist, tools))
        if as_json:
            out = {
                name: {n: {**dist[n].to_dict(), "tool": tools[n].to_dict()} for n in names}
                for name, dist, tools in runs
            }
            typer.echo(json.dumps(out, indent=2))
        else:
            typer.echo("dynamic compliance (dB re 1 m/N; Table 4.4: -140 dB = 0.1 um/N)")
            for name, dist, tools in runs:
                typer.echo(name)
                for n in names:
                    d = dist[n]
                    g = d.gains
                    typer.echo(
                        f"  {n} ({d.point}): kxp {g.kxp:.1f} 1/s, kvp {g.kvp:.3f} N m s/rad, "
                        f"Tn {g.tn * 1e3:.2f} ms; axial mode {d.resonance_hz:.1f} Hz"
                    )
                    typer.echo(_line("sampled", d.sampled_summary))
                    typer.echo(_line("eq. 2.11", d.continuous_summary))
                    typer.echo(f"    {tools[n].note}")
        if plot is not None:
            from slides.io.plots.cutting import plot_disturbance

            for n in names:
                plot_disturbance([(name, dist[n]) for name, dist, _ in runs], targets[n])
                typer.echo(f"wrote {targets[n]}", err=True)
    except SlidesError as exc:
        fail(exc)
