"""``slides sweep FILES...`` and ``slides show FOLDER``."""

from __future__ import annotations

from pathlib import Path

import typer

from slides.cli import app, fail
from slides.errors import SlidesError


@app.command()
def sweep(
    ctx: typer.Context,
    files: list[Path] = typer.Argument(..., help="Design files and study files, mixed."),
    results: Path = typer.Option(Path("results"), help="Folder for results/<study>/."),
    workers: int = typer.Option(
        0,
        "--workers",
        "-j",
        help="Local processes (0 = one per usable CPU, at most 8); capped at the CPUs "
        "this process may use (affinity, cgroup quota).",
    ),
    dask_workers: int | None = typer.Option(
        None,
        "--dask-workers",
        help="Start a local Dask cluster with N workers (capped at the usable CPUs).",
    ),
    scheduler: str | None = typer.Option(
        None, "--scheduler", help="Use an existing Dask scheduler, tcp://HOST:PORT."
    ),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Progress bar on stderr."),
    objective: str | None = typer.Option(
        None,
        "--objective",
        help="Pareto's second objective: a ranking.csv column, FIELD or FIELD:max.",
    ),
    fresh: bool = typer.Option(
        False, "--fresh", help="Set existing stores aside (renamed, never deleted) and start over."
    ),
    connect_timeout: float = typer.Option(
        5.0, "--connect-timeout", min=0.1, help="Seconds to wait for --scheduler to answer."
    ),
    memory_budget: str | None = typer.Option(
        None,
        "--memory-budget",
        help="Memory of one batch of designs tuned together, e.g. 512MB "
        "(default: SLIDES_MEMORY_BUDGET, else 256 MiB).",
    ),
    max_cases: int | None = typer.Option(
        None,
        "--max-cases",
        help="Run a study of more than 100,000 cases (up to N; at most 1,000,000).",
    ),
):
    """Evaluate every design (resuming from each study's store) and rank by machine cut-off."""
    from slides.cli._common import only_with
    from slides.io.studies import sweep_paths
    from slides.sweep.driver import cap_workers, memory_budget_from_env, parse_memory_budget

    try:
        only_with(
            ctx,
            {"connect_timeout": "--connect-timeout"},
            acts=bool(scheduler),
            needs="with --scheduler",
        )
        only_with(
            ctx,
            {"dask_workers": "--dask-workers"},
            acts=not scheduler,
            needs="without --scheduler (a remote scheduler has its own workers)",
        )
        only_with(
            ctx,
            {"workers": "--workers"},
            acts=not (scheduler or dask_workers),
            needs="without Dask (--dask-workers or --scheduler set the workers)",
        )
        n, note = cap_workers(workers, what="--workers")
        notes = [note]
        if dask_workers and not scheduler:  # a local cluster's; a remote one's are its own
            dask_workers, note = cap_workers(dask_workers, what="--dask-workers")
            notes.append(note)
        for note in filter(None, notes):
            typer.echo(note, err=True)
        budget = parse_memory_budget(memory_budget) if memory_budget else memory_budget_from_env()
        out = sweep_paths(
            files,
            results,
            fresh=fresh,
            objective=objective,
            workers=n,
            dask_workers=dask_workers,
            scheduler=scheduler,
            progress=progress,
            connect_timeout=connect_timeout,
            memory_budget=budget,
            max_cases=max_cases,
        )
    except SlidesError as exc:
        fail(exc)
    for line in out.errors:
        typer.echo(line, err=True)
    for s in out.studies:
        r, st = s.ranking, s.stats
        typer.echo(
            f"\n== {s.name}: {st.total} cases, {st.evaluated} evaluated now, "
            f"{st.from_store} from the store"
            + (f", {st.invalid} invalid" if st.invalid else "")
            + (f" ({st.rate:.1f} designs/s)" if st.evaluated else "")
        )
        if st.n_duplicates:
            more = st.n_duplicates - len(st.duplicates)
            typer.echo(
                f"   {st.n_duplicates} duplicate design(s) evaluated once: "
                + "; ".join(st.duplicates)
                + (f"; and {more} more" if more else "")
            )
        n = r.counts
        if not n["feasible"]:
            typer.echo("   no design is feasible")
        else:
            typer.echo(f"   {'#':>3}  {'name':32s} {'cut-off':>8}  {'z':>6}  {'x':>6}  kxp set by")
            for i, rec in enumerate(r.feasible[:10], 1):
                typer.echo(
                    f"   {i:>3}  {rec['name'][:32]:32s} {rec['cutoff_hz']:8.1f}  "
                    f"{rec['z_cutoff_hz']:6.1f}  {rec['x_cutoff_hz']:6.1f}  "
                    f"{rec.get('kxp_limiting_axis') or '-'}"
                )
        bad = n["infeasible"] + n["unstable"] + n["failed"]
        if bad:
            typer.echo(
                f"   {n['infeasible']} infeasible, {n['unstable']} without stable tuning, "
                f"{n['failed']} failed (see ranking.md)"
            )
            for rec in (r.infeasible + r.unstable + r.failed)[:5]:
                typer.echo(f"     - {rec.get('name')}: {rec.get('reason')}")
        typer.echo(f"   wrote {', '.join(str(f) for f in s.files)}")
    if out.errors:
        raise typer.Exit(2)


@app.command()
def show(
    folder: Path = typer.Argument(..., help="A study folder results/<study> (or its store)."),
    objective: str | None = typer.Option(
        None,
        "--objective",
        help="Pareto's second objective (default: the study's own), FIELD or FIELD:max.",
    ),
):
    """Summarise a finished or partial study from its case store (reads only)."""
    from slides.sweep.run import show as show_study

    try:
        name, r, n = show_study(folder, objective=objective)
    except SlidesError as exc:
        fail(exc)
    c = r.counts
    typer.echo(
        f"study {name}: {n} cases stored: {c['feasible']} feasible, {c['infeasible']} "
        f"infeasible, {c['unstable']} without stable tuning, {c['failed']} failed"
    )
    if not c["feasible"]:
        typer.echo("no design is feasible")
    for i, rec in enumerate(r.feasible[:10], 1):
        typer.echo(
            f"{i:>3}  {rec['name']:32s} {rec['cutoff_hz']:8.1f} Hz  (z {rec['z_cutoff_hz']:.1f}, "
            f"x {rec['x_cutoff_hz']:.1f}; kxp set by {rec.get('kxp_limiting_axis') or '-'})"
        )
    if r.pareto:
        typer.echo(
            f"Pareto front vs {r.objective}: "
            + ", ".join(f"{p['name']} ({p['cutoff_hz']:.1f} Hz)" for p in r.pareto)
            + (f", and {r.n_pareto - len(r.pareto)} more" if r.n_pareto > len(r.pareto) else "")
        )
