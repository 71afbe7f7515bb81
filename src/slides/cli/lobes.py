"""``slides lobes DESIGN.yaml | TOOL.frf``: turning stability lobes (thesis eq. 1.43, Tlusty)."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from slides.cli import app, fail
from slides.cli._common import given, only_with, overwrite_option
from slides.cli.spindle import quantity, speed_range
from slides.errors import InputFileError, SlidesError, ValidationError

FRF_SUFFIXES = (".frf", ".txt", ".csv")


@app.command()
def lobes(
    ctx: typer.Context,
    source: Path = typer.Argument(
        ..., help="Design YAML, or an FRF file (.frf/.txt tab-separated, .csv; Hz, Re, Im m/N)."
    ),
    axis: str = typer.Option("z", "--axis", help="Axis whose compliance is cut against (z or x)."),
    point: str = typer.Option(
        "tool", "--point", help="tool (the slide without a tool model) or slide."
    ),
    cutting_stiffness: str = typer.Option(
        "2000N/mm^2",
        "--cutting-stiffness",
        help="Slope K of force over chip area (fig. 1.16); ignored with --kc11.",
    ),
    kc11: str | None = typer.Option(
        None, "--kc11", help="Kienzle k_c1.1 (e.g. 1800N/mm^2): K from --feed and --mc."
    ),
    mc: float = typer.Option(0.25, "--mc", help="Kienzle exponent m_c in [0, 1)."),
    feed: str | None = typer.Option(None, "--feed", help="Feed per revolution h0 (with --kc11)."),
    orientation: float = typer.Option(
        1.0, "--orientation", help="Directional factor mu in (0, 1] of the chip thickness."
    ),
    speeds: str = typer.Option("100..6000rpm", "--speeds", help="Spindle speed range A..B[unit]."),
    points: int = typer.Option(2000, "--points", help="Speeds in the range."),
    pockets: int = typer.Option(5, "--pockets", help="Stability pockets to list."),
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON."),
    plot: Path | None = typer.Option(
        None, "--plot", help="Write the lobe diagram (.png, .pdf or .svg)."
    ),
    overwrite: bool = overwrite_option(),
):
    """Limiting depth of cut vs spindle speed from the tool-point FRF, and the stable pockets."""
    from slides.analyses.chatter import axis_lobes, frf_lobes
    from slides.io.outputs import check_plot, design_inputs
    from slides.physics.chatter import kienzle_stiffness
    from slides.physics.cutting import check_positive

    is_frf = source.suffix.lower() in FRF_SUFFIXES
    try:
        only_with(ctx, {"mc": "--mc", "feed": "--feed"}, acts=kc11 is not None, needs="with --kc11")
        only_with(
            ctx,
            {"cutting_stiffness": "--cutting-stiffness"},
            acts=kc11 is None,
            needs="without --kc11 (which sets K from --feed and --mc)",
        )
        only_with(
            ctx, {"axis": "--axis", "point": "--point"}, acts=not is_frf, needs="with a design"
        )
        if plot is not None:
            check_plot(
                plot, inputs=[source] if is_frf else design_inputs(source), overwrite=overwrite
            )
        if axis not in ("z", "x"):
            raise ValidationError(f"expected z or x, got {axis!r}", field="axis")
        if point not in ("slide", "tool"):
            raise ValidationError(f"expected tool or slide, got {point!r}", field="point")
        if pockets < 0:
            raise ValidationError(f"must be >= 0, got {pockets}", field="pockets")
        if kc11 is not None:
            if feed is None:
                raise ValidationError("--kc11 needs the feed per revolution", field="feed")
            k = float(
                kienzle_stiffness(
                    quantity(feed, "m", "feed"), kc11=quantity(kc11, "N/m^2", "kc11"), mc=mc
                )
            )
        else:
            k = quantity(cutting_stiffness, "N/m^2", "cutting-stiffness")
            check_positive(k, "cutting-stiffness", "N/m^2")
        w = speed_range(speeds, points, points_given=given(ctx, "points"))
        if is_frf:
            from slides.io.readers.frf_export import read_frf

            try:
                f, g = read_frf(source)
            except (OSError, ValueError) as exc:
                msg = f"cannot read the FRF: {exc}".splitlines()[0]
                raise InputFileError(msg, field=str(source)) from None
            result = frf_lobes(
                f, g, stiffness=k, speeds=w, orientation=orientation, source=source.name
            )
        else:
            from slides.io.readers.designs import load_machine
            from slides.pipeline import evaluate

            machine = load_machine(source)
            result = axis_lobes(
                evaluate(machine).axes[axis],
                stiffness=k,
                speeds=w,
                orientation=orientation,
                point=point,
                source=machine.name,
            )
    except SlidesError as exc:
        fail(exc)
    out = result.to_dict(pockets)
    if as_json:
        typer.echo(json.dumps(out, indent=2))
    else:
        where = f"axis {result.axis} ({result.point})" if result.axis else "FRF file"
        typer.echo(
            f"{result.source}, {where}: K = {out['cutting_stiffness_n_per_mm2']:.0f} N/mm^2, "
            f"mu = {result.orientation:g}, {out['speed_range_rpm'][0]:.0f}-"
            f"{out['speed_range_rpm'][1]:.0f} rpm"
        )
        typer.echo(
            f"  stable at every speed up to {out['min_depth_mm']:.3g} mm depth of cut "
            f"(chatter at {out['min_depth_chatter_hz']:.0f} Hz)"
        )
        for p in out["pockets"]:
            typer.echo(f"  pocket: {p['speed_rpm']:.0f} rpm, stable to {p['depth_mm']:.3g} mm")
    if plot is not None:
        from slides.io.plots.cutting import plot_lobes

        try:
            plot_lobes(result, plot)
        except SlidesError as exc:
            fail(exc)
        typer.echo(f"wrote {plot}", err=True)
