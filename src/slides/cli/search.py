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
    workers: int = typer.Option(
        0,
        "--workers",
        "-j",
        help="Local processes (0 = one per usable CPU, at most 8); capped at the usable CPUs.",
    ),
    progress: bool = typer.Option(True, "--progress/--no-progress", help=PROGRESS_HELP),
    max_cases: int | None = typer.Option(
        None,
        "--max-cases",
        help="Allow a search of more than 100,000 evaluations (up to N; at most 1,000,000).",
    ),
):
    """Maximise the machine cut-off under the constraints; compare with the best grid case.

    Writes results/<study>/search.md (search-continuous.md with --continuous).
    """
    from slides.files import atomic_write, make_folder
    from slides.io.readers.study import load_study
    from slides.io.studies import check_search_output
    from slides.sweep.driver import cap_workers
    from slides.sweep.run import best_stored, study_folder
    from slides.sweep.search import report_markdown
    from slides.sweep.search import search as run_search

    try:
        st, base = load_study(study)
        folder = study_folder(results, st.name)
        out = check_search_output(folder, continuous=continuous, inputs=[study])  # before work
        grid_best = best_stored(folder)  # read only: a read-only or running store is fine

        def say(gen, evals, best):
            typer.echo(
                f"search: generation {gen:3d}: {evals:5d} evaluations, best "
                f"{'-' if best is None else f'{best:.1f} Hz'}",
                err=True,
            )

        n, note = cap_workers(workers, what="--workers")
        if note:
            typer.echo(note, err=True)
        res = run_search(
            st,
            base,
            source=str(study),
            continuous=continuous,
            workers=n,
            grid_best=grid_best,
            progress=say if progress else None,
            max_cases=max_cases,
        )
        text = report_markdown(res)
        make_folder(folder, what="--results")
        atomic_write(out, text)
    except SlidesError as exc:
        fail(exc)
    typer.echo(text)
