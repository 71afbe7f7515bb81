"""Library twin of ``slides sweep`` and ``slides show``.

Design files are grouped into the study ``designs``; each study file is its own study.
Everything is validated before anything runs; a bad file is reported and skipped,
and nothing is written for it. Each study writes ``results/<study>/ranking.csv``,
``ranking.md``, ``pareto.png`` and its case store ``store.sqlite``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from slides.errors import SlidesError, StudyError
from slides.io.yaml_io import load_machine, read_yaml
from slides.sweep.cases import Case, design_key
from slides.sweep.driver import RunStats, run_cases
from slides.sweep.ranking import Ranking, rank
from slides.sweep.store import CaseStore, open_existing, set_aside
from slides.sweep.study import generate, is_study, load_study

STORE = "store.sqlite"


@dataclass
class Group:
    name: str
    title: str
    cases: list[Case] = field(default_factory=list)
    objective: str = "screw_diameter_sum_mm"
    sense: str = "min"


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


def collect(paths: list[str | Path]) -> tuple[list[Group], list[str]]:
    """Validate every input; returns the groups to run and the one-line errors."""
    designs = Group("designs", "Design files ranked by machine cut-off")
    groups: list[Group] = []
    errors: list[str] = []
    names: set[str] = set()
    for p in paths:
        p = Path(p)
        try:
            data = read_yaml(p)
            if is_study(data):
                study, base = load_study(p, data)
                if study.name in names or study.name == "designs":
                    raise StudyError(
                        f"two studies are named {study.name!r}", source=str(p), field="name"
                    )
                names.add(study.name)
                cases = list(generate(study, base, source=str(p)))
                if not cases:
                    raise StudyError("the study generates no case (an empty sweep)", source=str(p))
                groups.append(
                    Group(
                        study.name,
                        study.description or f"Study {study.name}",
                        cases,
                        study.pareto.objective,
                        study.pareto.sense,
                    )
                )
            else:
                m = load_machine(p)
                designs.cases.append(Case(design_key(m), m.name, m, {"file": p.name}))
        except SlidesError as exc:
            errors.append(f"error[{exc.code}]: {exc.line()}")
    if designs.cases:
        groups.insert(0, designs)
    return groups, errors


def run_group(g: Group, results: Path, *, fresh: bool = False, **engine) -> StudyOutcome:
    folder = results / g.name
    folder.mkdir(parents=True, exist_ok=True)
    if fresh:
        set_aside(folder / STORE)
    with CaseStore(folder / STORE, g.name) as store:
        stats = run_cases(g.cases, store, label=g.name, **engine)
        keys = {c.key for c in g.cases}
        ranking = rank(store.records(keys), objective=g.objective, sense=g.sense)
    return StudyOutcome(
        g.name, folder, stats, ranking, tuple(write_outputs(folder, ranking, g.title))
    )


def write_outputs(folder: Path, ranking: Ranking, title: str) -> list[Path]:
    from slides.io.plots import pareto_plot
    from slides.io.results import write_ranking

    files = write_ranking(folder, ranking, title=title)
    files.append(pareto_plot(ranking, folder / "pareto.png", title=title))
    return files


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
) -> SweepOutcome:
    """Evaluate and rank every input; ``objective`` ("FIELD" or "FIELD:max") overrides
    each study's Pareto objective."""
    groups, errors = collect(paths)
    if objective:
        field, _, sense = objective.partition(":")
        for g in groups:
            g.objective, g.sense = field, (sense or "min")
    outs = []
    for g in groups:
        outs.append(
            run_group(
                g,
                Path(results),
                fresh=fresh,
                workers=workers,
                dask_workers=dask_workers,
                scheduler=scheduler,
                progress=progress,
            )
        )
    return SweepOutcome(tuple(outs), tuple(errors))


def show(folder: str | Path) -> tuple[str, Ranking, int]:
    """(study name, ranking over everything stored, number of stored cases)."""
    folder = Path(folder)
    study, records = open_existing(folder / STORE if folder.is_dir() else folder)
    return study, rank(records), len(records)
