"""``slides table``: regenerate results/table_4_1.{csv,md} (``--appendix-a``: results/appendix-a/,
the diagnosis of the thesis's real data); ``--check`` compares."""

from __future__ import annotations

from pathlib import Path

import typer

from slides.cli import app, fail
from slides.errors import CheckError, SlidesError


@app.command()
def table(
    configs: Path = typer.Option(Path("configs"), help="Folder with the Table 4.1 machines."),
    out: Path = typer.Option(Path("results"), help="Folder to write table_4_1.csv/.md."),
    check: bool = typer.Option(False, "--check", help="Exit 1 if the files differ."),
    readme: Path | None = typer.Option(
        None,
        "--readme",
        help="Also refresh (with --check: also check) the table block of this README.",
    ),
    appendix_a: bool = typer.Option(
        False,
        "--appendix-a",
        help="Instead: the diagnosis of the thesis's Appendix A data, OUT/appendix-a/.",
    ),
):
    """Regenerate the thesis's Table 4.1 from the model, with its error against the thesis."""
    from slides import table41
    from slides.io import table41 as files41

    if appendix_a:
        _appendix_a(configs, out, check)
        return
    try:
        readme_text = None
        if not check:  # every output checked before the (long) computation
            readme_text = files41.check_outputs(out, readme=readme)
        rows = files41.compute_files(configs)
        files = files41.table_files(rows)
        if check:
            stale = files41.stale_outputs(out, files, readme=readme)
            if stale:
                raise CheckError(
                    f"{', '.join(stale)} differ from what the code computes; run `slides table`",
                    source=str(out),
                )
            typer.echo(
                f"{out}/table_4_1.csv and .md are up to date "
                f"(MAE {table41.mean_absolute_error(rows):.1f} Hz)"
            )
            return
        files41.write_outputs(out, files, readme=readme, readme_text=readme_text)
    except SlidesError as exc:
        fail(exc)
    typer.echo(table41.to_markdown(rows))


def _appendix_a(configs: Path, out: Path, check: bool) -> None:
    """``--appendix-a``: :mod:`slides.compare.appendix_a` into ``out/appendix-a``."""
    from slides.compare import appendix_a as apx
    from slides.io.comparisons import load

    folder = out / apx.FOLDER
    root = configs.resolve().parent
    try:
        texts = apx.files(apx.compute(*load(root / apx.DESIGN, root / apx.MANIFEST)))
        if check:
            stale = apx.stale_outputs(folder, texts)
            if stale:
                raise CheckError(
                    f"{', '.join(stale)} differ from what the code computes; run "
                    "`slides table --appendix-a`",
                    source=str(folder),
                )
            typer.echo(f"{folder}/ is up to date")
            return
        apx.write_outputs(folder, texts)
    except SlidesError as exc:
        fail(exc)
    typer.echo(f"wrote {', '.join(str(folder / n) for n in texts)}")
