"""``slides table``: regenerate results/table_4_1.{csv,md}; ``--check`` compares."""

from __future__ import annotations

from pathlib import Path

import typer

from slides.cli import app, fail
from slides.errors import CheckError, InputFileError, SlidesError

FILES = ("table_4_1.csv", "table_4_1.md")


@app.command()
def table(
    configs: Path = typer.Option(Path("configs"), help="Folder with the Table 4.1 machines."),
    out: Path = typer.Option(Path("results"), help="Folder to write table_4_1.csv/.md."),
    check: bool = typer.Option(False, "--check", help="Exit 1 if the files differ."),
    readme: Path | None = typer.Option(
        None, "--readme", help="Also refresh the table block of this README (between markers)."
    ),
):
    """Regenerate the thesis's Table 4.1 from the model, with its error against the thesis."""
    from slides import table41
    from slides.files import atomic_write, check_output, read_text
    from slides.io.outputs import check_folder

    try:
        readme_text = None
        if not check:  # every output checked before the (long) computation
            check_folder(out, what="--out", names=FILES)
            if readme is not None:
                readme_text = read_text(readme)
                try:
                    table41.with_readme_block(readme_text, "title\n\n")  # markers present?
                except ValueError as exc:
                    raise InputFileError(str(exc).splitlines()[0], source=str(readme)) from None
                check_output(readme, what="--readme")
        rows = table41.compute(configs)
        files = {"table_4_1.csv": table41.to_csv(rows), "table_4_1.md": table41.to_markdown(rows)}
        if check:
            stale = [
                n
                for n, text in files.items()
                if not (out / n).exists() or (out / n).read_text() != text
            ]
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
        out.mkdir(parents=True, exist_ok=True)
        for n, text in files.items():
            atomic_write(out / n, text)
        if readme_text is not None:
            atomic_write(readme, table41.with_readme_block(readme_text, files["table_4_1.md"]))
    except SlidesError as exc:
        fail(exc)
    typer.echo(table41.to_markdown(rows))
