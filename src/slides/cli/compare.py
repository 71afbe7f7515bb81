"""``slides compare DESIGN MANIFEST``: the model against measurements, per FRF, band, position."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from slides.cli import app, fail
from slides.cli._common import overwrite_option
from slides.errors import SlidesError, ValidationError


def fit_options(nut_direction: int, min_coherence: float, bands: str | None = None):
    """:class:`slides.compare.Options` from the shared command-line options."""
    from slides.compare import Options
    from slides.compare.metrics import parse_bands

    if nut_direction not in (-1, 1):
        raise ValidationError("expected -1 or +1", field="--nut-direction")
    if not 0.0 <= min_coherence <= 1.0:  # NaN fails too
        raise ValidationError(
            f"expected a coherence in [0, 1], got {min_coherence:g}", field="--min-coherence"
        )
    parsed = None
    if bands:
        try:
            parsed = parse_bands(bands)
        except ValueError as exc:
            raise ValidationError(str(exc), field="--bands") from None
    return Options(nut_direction=nut_direction, min_coherence=min_coherence, bands=parsed)


NUT_HELP = (
    "-1: the nut approaches the motor end as the slide position grows (Hembrug z); +1: the "
    "other way (slides.compare.model_frf)."
)


def _frf_ids(manifest: Path) -> list[str]:
    """The FRF ids of a manifest (best effort: the loader reports a bad manifest)."""
    from slides.io.readers.manifest import load_manifest

    try:
        return [f.id for f in load_manifest(manifest).frfs]
    except SlidesError:
        return []


@app.command()
def compare(
    design: Path = typer.Argument(..., help="Design YAML file (its effects are on)."),
    manifest: Path = typer.Argument(..., help="Measurement manifest (manifest.yaml)."),
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON."),
    report: Path | None = typer.Option(None, "--report", help="Write a Markdown report (.md)."),
    plots: Path | None = typer.Option(
        None, "--plots", help="Write PNG plots into this folder (created if missing)."
    ),
    nut_direction: int = typer.Option(-1, "--nut-direction", help=NUT_HELP),
    bands: str | None = typer.Option(
        None, "--bands", help="Bands for the per-band errors, e.g. 10-100,100-1000 [Hz]."
    ),
    min_coherence: float = typer.Option(
        0.2, "--min-coherence", help="Drop FRF points below this coherence, in [0, 1]."
    ),
    overwrite: bool = overwrite_option(),
):
    """Compare DESIGN with the measurements of MANIFEST: errors per FRF, band, position, peak."""
    import os

    from slides.compare.report import compare_markdown, compare_text
    from slides.files import atomic_write, check_folder
    from slides.io.comparisons import compare_files, input_files
    from slides.io.outputs import check_report

    try:
        inputs = input_files(design, manifest)
        if plots is not None:
            from slides.io.plots.compare import file_names

            check_folder(
                plots,
                what="--plots",
                names=file_names(_frf_ids(manifest)),
                inputs=inputs,
                overwrite=overwrite,
            )
            from slides.io.outputs import check_plotting

            check_plotting()
        if report is not None:
            check_report(report, inputs=inputs, overwrite=overwrite)
        result = compare_files(
            design, manifest, options=fit_options(nut_direction, min_coherence, bands)
        )
        paths = None
        if plots is not None:
            from slides.io.plots.compare import write_all

            paths = write_all(result, plots)
            typer.echo(f"wrote plots into {plots}", err=True)
        if report is not None:
            if paths and report.parent.resolve() != Path(plots).resolve():
                paths = {
                    k: [os.path.relpath(p, report.parent) for p in v] for k, v in paths.items()
                }
            atomic_write(report, compare_markdown(result, plots=paths))
            typer.echo(f"wrote {report}", err=True)
    except SlidesError as exc:
        fail(exc)
    typer.echo(json.dumps(result.to_dict(), indent=2) if as_json else compare_text(result))
