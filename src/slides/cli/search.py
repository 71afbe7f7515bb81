"""``slides search STUDY.yaml``: differential evolution over the study's variables."""

from __future__ import annotations

from pathlib import Path

import typer

from slides.cli import app, fail
from slides.cli._common import PROGRESS_HELP
from slides.errors import SlidesError


@app.command()
def search(
    study: Path = typer.Argument(..., help="A study file (kind: study)."),
    results: Path = typer.Option(Path("results"), help="Folder holding results/<study>/."),
    continuous: bool = typer.Option(
        False, "--continuous", help="Search numeric value lists as continuous ranges."
    ),
    workers: int = typer.Option(0, "--workers", "-j", help="Local processes (0 = one per core)."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help=PROGRESS_HELP),
):
    """Maximise the machine cut-off under the constraints; compare with the best grid case.

    Writes results/<study>/search.md (search-continuous.md with --continuous).
    """
    import os

    from slides.files import atomic_write
    from slides.io.outputs import check_folder
    from slides.sweep.ranking import rank
    from slides.sweep.run import STORE
    from slides.sweep.search import report_markdown
    from slides.sweep.search import search as run_search
    from slides.sweep.store import open_existing
    from slides.sweep.study import load_study

    name = "search-continuous.md" if continuous else "search.md"
    try:
        st, _ = load_study(study)
        folder = check_folder(results / st.name, what="--results", names=[name], inputs=[study])
        grid_best = None
        store = results / st.name / STORE
        if store.exists():
            _, recs = open_existing(store)
            grid_best = rank(recs).best

        def say(gen, evals, best):
            typer.echo(
                f"search: generation {gen:3d}: {evals:5d} evaluations, best "
                f"{'-' if best is None else f'{best:.1f} Hz'}",
                err=True,
            )

        n = workers or max(1, min(os.cpu_count() or 1, 8))
        res = run_search(
            study,
            continuous=continuous,
            workers=n,
            grid_best=grid_best,
            progress=say if progress else None,
        )
        text = report_markdown(res)
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write(folder / name, text)
    except SlidesError as exc:
        fail(exc)
    typer.echo(text)
