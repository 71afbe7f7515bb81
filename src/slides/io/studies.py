"""File-level twins of ``slides sweep`` and ``slides search``: files in, files out.

Design files are grouped into the study ``designs``; each study file is its own study.
Everything is validated before anything runs; a bad file (a study whose every case is
an invalid design included) is reported and skipped, and nothing is written for it.
Each study writes ``results/<study>/ranking.csv``, ``ranking.md``, ``pareto.png`` and
its case store ``store.sqlite``.

Before any case is evaluated: the ``--objective`` and every study's Pareto objective
are known ones, a ``--scheduler`` answers, every study folder and output file can be
written, every existing store belongs to its study (or ``--fresh`` sets it aside), and
no other sweep is writing any of the stores (each is locked until its outputs are
written). Outputs are written to a temporary file and renamed into place. The
in-memory core (groups, the store, the ranking) is :mod:`slides.sweep.run`.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from slides.errors import OutputFileError, SlidesError, StudyError
from slides.files import atomic_open, check_count, check_folder, check_output, inside
from slides.io.readers.designs import load_machine
from slides.io.readers.study import load_study
from slides.io.readers.yaml_files import read_yaml
from slides.sweep.cases import Case, design_key
from slides.sweep.driver import RunStats, check_scheduler
from slides.sweep.ranking import Ranking
from slides.sweep.run import (
    DESIGNS,
    STORE,
    Group,
    evaluate_group,
    locked,
    objective_option,
    study_folder,
)
from slides.sweep.search import SearchResult, search
from slides.sweep.store import SIDECARS, is_full
from slides.sweep.study import CASES_CEILING, StudyCases, case_count, check_size, is_study

OUTPUTS = ("ranking.csv", "ranking.md", "pareto.png")


@dataclass(frozen=True)
class StudyOutcome:
    name: str
    folder: Path
    stats: RunStats
    ranking: Ranking
    files: tuple[Path, ...]


@dataclass(frozen=True)
class SweepOutcome:
    studies: tuple[StudyOutcome, ...]
    errors: tuple[str, ...]


def study_group(path: Path, data: dict, names: set[str], *, max_cases: int | None = None) -> Group:
    """The group of one study file (``data``: its mapping); ``names``: the studies so far.

    Its cases are counted, not generated (:func:`~slides.sweep.study.check_size`: more
    than :data:`~slides.sweep.study.MAX_CASES` need ``max_cases``, ``--max-cases``) and
    are generated lazily while the sweep runs; here only as many as it takes to find a
    valid design (a study of invalid designs only is refused)."""
    study, base = load_study(path, data)
    if study.name in names or study.name == DESIGNS:
        raise StudyError(f"two studies are named {study.name!r}", source=str(path), field="name")
    count = check_size(case_count(study), max_cases=max_cases, source=str(path))
    if not count:
        raise StudyError("the study generates no case (an empty sweep)", source=str(path))
    cases = StudyCases(study, base, source=str(path))
    first = None
    for c in cases:
        first = first or c
        if c.machine is not None:
            break
    else:
        raise StudyError(
            f"every case is an invalid design ({count} of {count}); "
            f"the first, {first.label}: {first.error}",
            source=str(path),
        )
    names.add(study.name)
    po, ps = study.pareto.objective, study.pareto.sense
    title = study.description or f"Study {study.name}"
    return Group(study.name, title, cases, po, ps, own_objective=po, own_sense=ps)


def collect(
    paths: list[str | Path], *, max_cases: int | None = None
) -> tuple[list[Group], list[str]]:
    """Validate every input; returns the groups to run and the one-line errors.
    ``max_cases``: ``--max-cases``, the most cases a study may have (default
    :data:`~slides.sweep.study.MAX_CASES`)."""
    designs = Group(DESIGNS, "Design files ranked by machine cut-off")
    groups: list[Group] = []
    errors: list[str] = []
    names: set[str] = set()
    for p in paths:
        p = Path(p)
        try:
            data = read_yaml(p)
            if is_study(data):
                groups.append(study_group(p, data, names, max_cases=max_cases))
            else:
                m = load_machine(p)
                designs.cases.append(Case(design_key(m), m.name, m, {"file": p.name}))
        except SlidesError as exc:
            errors.append(f"error[{exc.code}]: {exc.line()}")
    if designs.cases:
        groups.insert(0, designs)
    return groups, errors


def check_search_output(folder: Path, *, continuous: bool = False, inputs=()) -> Path:
    """The file ``slides search`` writes (``search.md`` or ``search-continuous.md``),
    checked before the search starts (never one of ``inputs``)."""
    name = "search-continuous.md" if continuous else "search.md"
    check_folder(folder, what="--results", names=[name], inputs=inputs, overwrite=True)
    return inside(folder, name, what="--results")


def preflight(g: Group, results: Path) -> None:
    """What can go wrong with a study's folder, checked before any work and before its
    lock is taken: a read-only folder or file, an output that is a folder, matplotlib
    unable to draw ``pareto.png`` (a bad ``MPLBACKEND``)."""
    from slides.io.outputs import check_plotting

    check_plotting()
    folder = study_folder(results, g.name)
    check_folder(folder, what="--results")
    if not folder.exists():
        return
    for name in (*OUTPUTS, STORE, *(STORE + e for e in SIDECARS)):
        path = inside(folder, name, what="--results")
        if name in OUTPUTS or path.exists():
            check_output(path, what="--results", overwrite=True)  # owned files


def run_group(
    g: Group, results: Path, *, fresh: bool = False, is_locked: bool = False, **engine
) -> StudyOutcome:
    """Evaluate, rank and write one study (``is_locked``: the caller holds its store
    lock and has run the checks)."""
    folder = study_folder(results, g.name)
    if not is_locked:
        preflight(g, results)
        with locked(g, results, fresh=fresh):
            return run_group(g, results, fresh=fresh, is_locked=True, **engine)
    files: list[Path] = []

    def write(ranking: Ranking, rows) -> None:  # ranking.csv streams every case
        files.extend(write_outputs(folder, ranking, g.title, rows=rows))

    stats, ranking = evaluate_group(g, folder, fresh=fresh, then=write, **engine)
    files = tuple(files)
    return StudyOutcome(g.name, folder, stats, ranking, files)


def _not_written(folder: Path, why: str, *, full: bool) -> OutputFileError:
    again = "free space and run" if full else "run"
    return OutputFileError(
        f"cannot write the ranking files: {why}; nothing was replaced: {again} the same "
        "command again to write them (the store holds every case)",
        source=str(folder),
    )


def write_outputs(folder: Path, ranking: Ranking, title: str, *, rows=None) -> list[Path]:
    """ranking.csv, ranking.md and pareto.png, each written to a temporary file in
    ``folder`` and renamed into place only when all three are whole: a failure (a full
    disk included: one :class:`~slides.errors.OutputFileError` line) leaves the previous
    files as they were, and the store, complete, lets the same command write them.

    ``rows``: ``(status group, record)`` of every ranked case in ranking order, streamed
    into ``ranking.csv`` (default: the ranking's own, when it holds every case)."""
    from slides.io.plots import pareto
    from slides.io.writers.results import ranking_markdown, write_ranking_csv

    paths = [inside(folder, name, what="--results") for name in OUTPUTS]
    try:
        with tempfile.TemporaryDirectory(prefix="slides-plot-") as tmp:  # a private scratch
            png = pareto.pareto_plot(ranking, Path(tmp) / "pareto.png", title=title).read_bytes()
        md = ranking_markdown(ranking, title=title)
        with contextlib.ExitStack() as renames:  # each renamed as the stack closes
            files = {
                p.name: renames.enter_context(atomic_open(p, "wb" if p.suffix == ".png" else "w"))
                for p in paths
            }
            write_ranking_csv(files["ranking.csv"], ranking, rows)
            files["ranking.md"].write(md)
            files["pareto.png"].write(png)
    except OSError as exc:
        raise _not_written(folder, exc.strerror or str(exc), full=is_full(exc)) from None
    except OutputFileError as exc:  # the plot's scratch file (its message has the reason)
        full = any(os.strerror(e) in exc.message for e in (errno.ENOSPC, errno.EDQUOT))
        raise _not_written(folder, f"pareto.png: {exc.message}", full=full) from None
    return paths


def sweep_paths(
    paths,
    results: str | Path = "results",
    *,
    workers: int = 1,
    dask_workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    fresh: bool = False,
    objective: str | None = None,
    connect_timeout: float = 5.0,
    memory_budget: int | None = None,
    max_cases: int | None = None,
) -> SweepOutcome:
    """Evaluate and rank every input; ``objective`` ("FIELD" or "FIELD:max") overrides
    each study's Pareto objective; ``memory_budget`` [bytes] bounds a batch of designs
    tuned together (:func:`slides.sweep.driver.run_cases`); ``max_cases``
    (``--max-cases``) lets a study have more than :data:`~slides.sweep.study.MAX_CASES`
    cases. Nothing is evaluated or written unless every check in the module docstring
    passes (a bad input file is reported and skipped)."""
    if max_cases is not None:
        check_count(max_cases, what="--max-cases", high=CASES_CEILING)
    override = objective_option(objective) if objective else None
    if scheduler:
        check_scheduler(scheduler, timeout=connect_timeout)
    groups, errors = collect(paths, max_cases=max_cases)
    if override:
        for g in groups:
            g.objective, g.sense = override
    results = Path(results)
    for g in groups:
        preflight(g, results)
    outs = []
    with contextlib.ExitStack() as locks:
        for g in groups:  # every store locked and checked before the first case runs
            locks.enter_context(locked(g, results, fresh=fresh))
        for g in groups:
            outs.append(
                run_group(
                    g,
                    results,
                    fresh=fresh,
                    is_locked=True,
                    workers=workers,
                    dask_workers=dask_workers,
                    scheduler=scheduler,
                    progress=progress,
                    memory_budget=memory_budget,
                )
            )
    return SweepOutcome(tuple(outs), tuple(errors))


def search_file(path: str | Path, **options) -> SearchResult:
    """:func:`slides.sweep.search.search` over the study file at ``path``."""
    study, base = load_study(path)
    return search(study, base, source=str(path), **options)
