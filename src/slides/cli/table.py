"""``slides table``: regenerate results/table_4_1.{csv,md}; ``--check`` compares."""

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
):
    """Regenerate the thesis's Table 4.1 from the model, with its error against the thesis."""
    from slides import table41
    from slides.io import table41 as files41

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
