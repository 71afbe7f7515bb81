"""``slides table``: regenerate results/table_4_1.{csv,md}; ``--check`` compares."""

from __future__ import annotations

from pathlib import Path

import typer

from slides.cli import app, fail
from slides.errors import CheckError, InputFileError, OutputFileError, SlidesError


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
    from slides.files import atomic_write

    try:
        readme_text = None
        if not check:  # every output checked before the (long) computation
            readme_text = table41.check_outputs(out, readme=readme)
        rows = table41.compute(configs)
        files = {"table_4_1.csv": table41.to_csv(rows), "table_4_1.md": table41.to_markdown(rows)}
        if check:
            stale = [
                n for n, text in files.items() if not (out / n).exists() or _read(out / n) != text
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
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputFileError(
                f"cannot make the folder ({exc.strerror})", source=str(out), field="--out"
            ) from None
        for n, text in files.items():
            atomic_write(out / n, text)
        if readme_text is not None:
            atomic_write(readme, table41.with_readme_block(readme_text, files["table_4_1.md"]))
    except SlidesError as exc:
        fail(exc)
    typer.echo(table41.to_markdown(rows))


def _read(path: Path) -> str | None:
    from slides.files import read_text

    try:
        return read_text(path)
    except InputFileError:
        return None  # unreadable counts as differing
