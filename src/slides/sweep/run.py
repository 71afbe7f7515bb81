"""Library twin of ``slides sweep`` and ``slides show``.

Design files are grouped into the study ``designs``; each study file is its own study.
Everything is validated before anything runs; a bad file (a study whose every case is
an invalid design included) is reported and skipped, and nothing is written for it.
Each study writes ``results/<study>/ranking.csv``, ``ranking.md``, ``pareto.png`` and
its case store ``store.sqlite``.

Before any case is evaluated: the ``--objective`` and every study's Pareto objective
are known ones, a ``--scheduler`` answers, every study folder and output file can be
written, every existing store belongs to its study (or ``--fresh`` sets it aside), and
no other sweep is writing any of the stores (each is locked until its outputs are
written). Outputs are written to a temporary file and renamed into place.
"""

from __future__ import annotations

import contextlib
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from slides.errors import OutputFileError, SlidesError, StudyError
from slides.files import atomic_write, check_folder, check_output
from slides.io.yaml_io import load_machine, read_yaml
from slides.sweep.cases import Case, design_key
from slides.sweep.driver import RunStats, check_scheduler, run_cases
from slides.sweep.ranking import DEFAULT_OBJECTIVE, Ranking, parse_objective, rank
from slides.sweep.store import (
    SIDECARS,
    CaseStore,
    check_meta,
    read_store,
    set_aside,
    store_lock,
)
from slides.sweep.study import generate, is_study, load_study

STORE = "store.sqlite"
OUTPUTS = ("ranking.csv", "ranking.md", "pareto.png")


@dataclass
class Group:
    name: str
    title: str
    cases: list[Case] = field(default_factory=list)
    objective: str = DEFAULT_OBJECTIVE
    sense: str = "min"
    #: the study file's own Pareto objective (kept in the store for ``slides show``)
    own_objective: str = DEFAULT_OBJECTIVE
    own_sense: str = "min"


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
                if all(c.machine is None for c in cases):
                    raise StudyError(
                        f"every case is an invalid design ({len(cases)} of {len(cases)}); "
                        f"the first, {cases[0].label}: {cases[0].error}",
                        source=str(p),
                    )
                po, ps = study.pareto.objective, study.pareto.sense
                groups.append(
                    Group(
                        study.name,
                        study.description or f"Study {study.name}",
                        cases,
                        objective=po,
                        sense=ps,
                        own_objective=po,
                        own_sense=ps,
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


def check_search_output(folder: Path, *, continuous: bool = False, inputs=()) -> Path:
    """The file ``slides search`` writes (``search.md`` or ``search-continuous.md``),
    checked before the search starts (never one of ``inputs``)."""
    name = "search-continuous.md" if continuous else "search.md"
    check_folder(folder, what="--results", names=[name], inputs=inputs)
    return folder / name


def preflight(g: Group, results: Path) -> None:
    """What can go wrong with a study's folder, checked before any work and before its
    lock is taken: a read-only folder or file, an output that is a folder."""
    folder = results / g.name
    check_folder(folder, what="--results")
    if not folder.exists():
        return
    for name in (*OUTPUTS, STORE, *(STORE + e for e in SIDECARS)):
        if name in OUTPUTS or (folder / name).exists():
            check_output(folder / name, what="--results")


def check_store(g: Group, results: Path, *, fresh: bool = False) -> None:
    """With the store's lock held, before any work: the store belongs to the study and
    the model (unless ``fresh`` sets it aside) and is not corrupt or foreign."""
    from slides.fingerprint import model_fingerprint

    store = results / g.name / STORE
    if fresh or not store.exists() or store.stat().st_size == 0:
        return  # an empty file (new, or rebuilt from its WAL) is settled by CaseStore
    check_meta(read_store(store).meta, store, g.name, model_fingerprint())


@contextlib.contextmanager
def _locked(g: Group, results: Path, *, fresh: bool):
    folder = results / g.name
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputFileError(
            f"cannot make the folder ({exc.strerror})", source=str(folder), field="--results"
        ) from None
    with store_lock(folder / STORE):
        check_store(g, results, fresh=fresh)
        yield


def run_group(
    g: Group, results: Path, *, fresh: bool = False, locked: bool = False, **engine
) -> StudyOutcome:
    """Evaluate, rank and write one study (``locked``: the caller holds its store lock
    and has run the checks)."""
    folder = results / g.name
    if not locked:
        preflight(g, results)
        with _locked(g, results, fresh=fresh):
            return run_group(g, results, fresh=fresh, locked=True, **engine)
    if fresh:
        set_aside(folder / STORE)
    with CaseStore(folder / STORE, g.name) as store:
        store.set_meta(objective=g.own_objective, sense=g.own_sense)
        stats = run_cases(g.cases, store, label=g.name, **engine)
        keys = {c.key for c in g.cases}
        ranking = rank(store.records(keys), objective=g.objective, sense=g.sense)
        files = tuple(write_outputs(folder, ranking, g.title))
    return StudyOutcome(g.name, folder, stats, ranking, files)


def write_outputs(folder: Path, ranking: Ranking, title: str) -> list[Path]:
    """ranking.csv, ranking.md and pareto.png, each rendered in full first and then
    written atomically (a temporary file renamed into place)."""
    from slides.io.plots import pareto_plot
    from slides.io.results import ranking_csv, ranking_markdown

    with tempfile.TemporaryDirectory(prefix="slides-plot-") as tmp:  # a private scratch
        png = pareto_plot(ranking, Path(tmp) / "pareto.png", title=title).read_bytes()
    out = []
    for name, data in (
        ("ranking.csv", ranking_csv(ranking)),
        ("ranking.md", ranking_markdown(ranking, title=title)),
        ("pareto.png", png),
    ):
        out.append(atomic_write(folder / name, data))
    return out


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
) -> SweepOutcome:
    """Evaluate and rank every input; ``objective`` ("FIELD" or "FIELD:max") overrides
    each study's Pareto objective. Nothing is evaluated or written unless every check
    in the module docstring passes (a bad input file is reported and skipped)."""
    override = None
    if objective:
        try:
            override = parse_objective(objective)
        except ValueError as exc:
            raise StudyError(str(exc), field="--objective") from None
    if scheduler:
        check_scheduler(scheduler, timeout=connect_timeout)
    groups, errors = collect(paths)
    if override:
        for g in groups:
            g.objective, g.sense = override
    results = Path(results)
    for g in groups:
        preflight(g, results)
    outs = []
    with contextlib.ExitStack() as locks:
        for g in groups:  # every store locked and checked before the first case runs
            locks.enter_context(_locked(g, results, fresh=fresh))
        for g in groups:
            outs.append(
                run_group(
                    g,
                    results,
                    fresh=fresh,
                    locked=True,
                    workers=workers,
                    dask_workers=dask_workers,
                    scheduler=scheduler,
                    progress=progress,
                )
            )
    return SweepOutcome(tuple(outs), tuple(errors))


def show(folder: str | Path, *, objective: str | None = None) -> tuple[str, Ranking, int]:
    """(study name, ranking over everything stored, number of stored cases).

    Reads only (a read-only folder is fine). The Pareto front uses the study's own
    objective, kept in its store, unless ``objective`` ("FIELD[:max]") overrides it.
    """
    folder = Path(folder)
    st = read_store(folder / STORE if folder.is_dir() else folder)
    if objective:
        try:
            obj, sense = parse_objective(objective)
        except ValueError as exc:
            raise StudyError(str(exc), field="--objective") from None
    else:
        obj, sense = st.objective or DEFAULT_OBJECTIVE, st.sense or "min"
    return st.study, rank(st.records, objective=obj, sense=sense), len(st.records)
