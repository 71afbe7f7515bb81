"""``slides spindle DESIGN.yaml``: slide error vs spindle speed of an interrupted cut, and advice.

Also holds the small argument parsers the cutting commands share (quantities with
units, speed ranges, clock pairs).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import typer

from slides.cli import app, fail
from slides.cli._common import overwrite_option
from slides.errors import SlidesError, UnitError, ValidationError


def quantity(text: str, unit: str, option: str) -> float:
    """``text`` ("15N", "30 Hz", "0.05um", or a bare SI number) in ``unit``, or UnitError."""
    from slides.model.units import to_si

    try:
        return to_si(text, unit)
    except ValueError as exc:
        raise UnitError(str(exc), field=option) from None


#: Most spindle speeds one command evaluates (``--points``, a list): about 0.3 GB for
#: ``spindle`` (every harmonic of every speed) and 0.15 GB for ``lobes``.
MAX_SPEEDS = 10_000


def speed_range(
    text: str, points: int, option: str = "speeds", *, points_given: bool = True
) -> np.ndarray:
    """``"100..3000rpm"`` (``points`` speeds, linear), ``"800,1200rpm"`` or ``"1500rpm"`` [rad/s].

    A unit on one end applies to the other; a bare number is rad/s (SI). ``points``
    (at most :data:`MAX_SPEEDS`) acts only with a range: given with a list it is refused.
    """
    from slides.files import check_count

    text = text.strip()
    if ".." in text:
        check_count(points, what="--points", low=2, high=MAX_SPEEDS)
    if text.count(",") >= MAX_SPEEDS:
        raise ValidationError(f"more than {MAX_SPEEDS:,} speeds", field=option)
    out = _speeds(text, points, option)
    if out.size == 0 or np.any(out <= 0):
        from slides.physics.cutting import OperatingPointError

        raise OperatingPointError(f"must be positive, got {text!r}", field=option)
    if ".." not in text and points_given:
        raise ValidationError("acts only with a range A..B of --speeds", field="--points")
    return out


def _speeds(text: str, points: int, option: str) -> np.ndarray:
    if ".." in text:
        lo, hi = (p.strip() for p in text.split("..", 1))
        unit = _unit(hi) or _unit(lo)
        num = lambda p: p if _unit(p) else f"{p} {unit}".strip()  # noqa: E731
        a, b = quantity(num(lo), "rad/s", option), quantity(num(hi), "rad/s", option)
        if points < 2:
            raise ValidationError(f"must be >= 2 for a range, got {points}", field="points")
        if not b > a:
            raise ValidationError(f"the range must increase, got {text!r}", field=option)
        return np.linspace(a, b, points)
    parts = [p.strip() for p in text.split(",") if p.strip()]
    unit = _unit(parts[-1]) if parts else ""
    return np.array(
        [quantity(p if _unit(p) else f"{p} {unit}".strip(), "rad/s", option) for p in parts]
    )


def _unit(text: str) -> str:
    """The unit written after a number (``"1e9rpm"`` -> ``"rpm"``; ``"300"`` -> ``""``)."""
    import re

    m = re.match(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*(.*)$", text)
    return (m.group(3) if m else text).strip()


def clocks(text: str, option: str) -> dict:
    """``"500Hz/8kHz"`` -> ``{"position_clock": 500.0, "speed_clock": 8000.0}`` [Hz]."""
    if "/" not in text:
        raise ValidationError(
            f"expected POSITION/SPEED, e.g. 500Hz/8kHz, got {text!r}", field=option
        )
    p, v = text.split("/", 1)
    return {
        "position_clock": quantity(p.strip(), "Hz", option),
        "speed_clock": quantity(v.strip(), "Hz", option),
    }


@app.command()
def spindle(
    ctx: typer.Context,
    design: Path = typer.Argument(..., help="Design YAML file."),
    interruptions: int = typer.Option(
        4, "--interruptions", help="Cutting interruptions per revolution N."
    ),
    force: str = typer.Option("15N", "--force", help="Force while in contact F0 (e.g. 15N)."),
    contact: float = typer.Option(0.5, "--contact", help="Contact fraction d in (0, 1]."),
    speeds: str = typer.Option(
        "100..3000rpm", "--speeds", help="Spindle speeds: A..B[unit], a list, or one value."
    ),
    points: int = typer.Option(600, "--points", help="Speeds in a range."),
    axis: str = typer.Option("z", "--axis", help="Axis the force acts along (z or x)."),
    threshold: str | None = typer.Option(
        None, "--threshold", help="Error limit (e.g. 0.05um); default --factor x the minimum."
    ),
    factor: float = typer.Option(2.0, "--factor", help="Threshold over the smallest error."),
    avoid_peak: bool = typer.Option(
        True, "--avoid-peak/--no-avoid-peak", help="Keep harmonics out of the compliance peak band."
    ),
    continuous: bool = typer.Option(
        False,
        "--continuous",
        help="Use the thesis's continuous eq. 2.11 instead of the sampled loop.",
    ),
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON."),
    plot: Path | None = typer.Option(None, "--plot", help="Write the map (.png, .pdf or .svg)."),
    overwrite: bool = overwrite_option(),
):
    """Slide error vs spindle speed for an interrupted cut (thesis eq. 3.3/3.4) and speed windows."""
    from slides.analyses.disturbance import axis_disturbance
    from slides.analyses.spindle import spindle_advice
    from slides.cli._common import given, only_with
    from slides.io.outputs import check_plot, design_inputs
    from slides.io.readers.designs import load_machine
    from slides.pipeline import evaluate

    try:
        only_with(ctx, {"factor": "--factor"}, acts=threshold is None, needs="without --threshold")
        if plot is not None:
            check_plot(plot, inputs=design_inputs(design), overwrite=overwrite)
        if axis not in ("z", "x"):
            raise ValidationError(f"expected z or x, got {axis!r}", field="axis")
        f0 = quantity(force, "N", "force")
        w = speed_range(speeds, points, points_given=given(ctx, "points"))
        lim = None if threshold is None else quantity(threshold, "m", "threshold")
        machine = load_machine(design)
        dist = axis_disturbance(evaluate(machine).axes[axis])
        smap = spindle_advice(
            dist,
            w,
            interruptions=interruptions,
            force=f0,
            contact=contact,
            threshold=lim,
            factor=factor,
            avoid_peak=avoid_peak,
            continuous=continuous,
        )
    except SlidesError as exc:
        fail(exc)
    out = {"design": machine.name, "axis": axis, **smap.to_dict()}
    if as_json:
        typer.echo(json.dumps(out, indent=2))
    else:
        bands = out["avoid_bands_hz"]
        typer.echo(
            f"{machine.name}, axis {axis}: N = {interruptions}, F0 = {f0:g} N, d = {contact:g}, "
            f"{'continuous eq. 2.11' if continuous else 'sampled cascade'}"
        )
        if bands:
            shown = ", ".join(f"{lo:.1f}-{hi:.1f} Hz" for lo, hi in bands)
            typer.echo(f"  avoided (compliance within 6 dB of its peak): {shown}")
        typer.echo(
            f"  slide error: min {out['min_error_um']:.4f} um, worst {out['worst_error_um']:.4f} um "
            f"at {out['worst_rpm']:.0f} rpm (harmonic {out['worst_dominant_harmonic']})"
        )
        typer.echo(f"  threshold {out['threshold_um']:.4f} um; recommended speeds:")
        for lo, hi in out["windows_rpm"] or []:
            typer.echo(f"    {lo:7.0f} - {hi:7.0f} rpm")
        if not out["windows_rpm"]:
            typer.echo("    none on this grid")
        typer.echo(f"  best {out['best_rpm']:.0f} rpm ({out['best_error_um']:.4f} um)")
    if plot is not None:
        from slides.io.plots.cutting import plot_spindle

        try:
            plot_spindle(smap, plot, disturbance=dist, title=f"{machine.name}, axis {axis}")
        except SlidesError as exc:
            fail(exc)
        typer.echo(f"wrote {plot}", err=True)
