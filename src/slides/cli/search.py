"""``slides search STUDY.yaml``: differential evolution over the study's variables."""

from __future__ import annotations

from pathlib import Path

import typer

from slides.cli import app, fail
from slides.errors import SlidesError


@app.command()
def search(
    study: Path = typer.Argument(..., help="A study file (kind: study)."),
    results: Path = typer.Option(Path("results"), help="Folder holding results/<study>/."),
    continuous: bool = typer.Option(
        False, "--continuous", help="Search numeric value lists as continuous ranges."
    ),
    workers: int = typer.Option(0, "--workers", "-j", help="Local processes (0 = one per core)."),
):
    """Maximise the machine cut-off under the constraints; compare with the best grid case."""
    import os

    from slides.sweep.ranking import rank
    from slides.sweep.run import STORE
    from slides.sweep.search import report_markdown
    from slides.sweep.search import search as run_search
    from slides.sweep.store import open_existing
    from slides.sweep.study import load_study

    try:
        st, _ = load_study(study)
        grid_best = None
        store = results / st.name / STORE
        if store.exists():
            _, recs = open_existing(store)
            grid_best = rank(recs).best

        def progress(gen, evals, best):
            typer.echo(
                f"generation {gen:3d}: {evals:5d} evaluations, best "
                f"{'-' if best is None else f'{best:.1f} Hz'}",
                err=True,
            )

        n = workers or max(1, min(os.cpu_count() or 1, 8))
        res = run_search(
            study, continuous=continuous, workers=n, grid_best=grid_best, progress=progress
        )
    except SlidesError as exc:
        fail(exc)
    text = report_markdown(res)
    folder = results / res.study
    folder.mkdir(parents=True, exist_ok=True)
    (folder / ("search-continuous.md" if continuous else "search.md")).write_text(text)
    typer.echo(text)
