"""A study's cases into its store, ranked: the in-memory core of ``slides sweep``.

A :class:`Group` is one study's cases (or the design files given together). With the
store's lock held (:func:`locked`, which also checks that an existing store belongs to
the study and the model), :func:`evaluate_group` evaluates every case not already
stored and ranks the study's cases. :func:`show` ranks what a store holds. The files
(design and study files in; rankings and plots out) are :mod:`slides.io.studies`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from slides.errors import StudyError
from slides.files import inside, make_folder, safe_name
from slides.sweep.cases import Case
from slides.sweep.driver import RunStats, run_cases
from slides.sweep.ranking import (
    DEFAULT_OBJECTIVE,
    TOP,
    Ranking,
    parse_objective,
    rank_sorted,
    status_group,
)
from slides.sweep.store import CaseStore, check_meta, reading, set_aside, store_lock

STORE = "store.sqlite"
#: the group of the design files given together (``results/designs/``)
DESIGNS = "designs"


def study_folder(results: str | Path, name: str) -> Path:
    """``results/<name>``: a study's folder, always inside ``results`` (a plain name,
    :func:`slides.files.inside`; ``.`` or ``..`` is one ValidationError line)."""
    return inside(results, name, what="name")


@dataclass
class Group:
    name: str
    title: str
    #: a list, or a study's lazily generated cases (:class:`~slides.sweep.study.StudyCases`)
    cases: Sequence[Case] = field(default_factory=list)
    objective: str = DEFAULT_OBJECTIVE
    sense: str = "min"
    #: the study file's own Pareto objective (kept in the store for ``slides show``)
    own_objective: str = DEFAULT_OBJECTIVE
    own_sense: str = "min"

    def __post_init__(self):
        safe_name(self.name, what="name")  # every path built from it stays in results/


def objective_option(text: str) -> tuple[str, str]:
    """``--objective`` ("FIELD" or "FIELD:max") as (field, sense); one StudyError line."""
    try:
        return parse_objective(text)
    except ValueError as exc:
        raise StudyError(str(exc), field="--objective") from None


def check_store(g: Group, results: Path, *, fresh: bool = False) -> None:
    """With the store's lock held, before any work: the store belongs to the study and
    the model (unless ``fresh`` sets it aside) and is not corrupt or foreign."""
    from slides.fingerprint import model_fingerprint

    store = study_folder(results, g.name) / STORE
    if fresh or not store.exists() or store.stat().st_size == 0:
        return  # an empty file (new, or rebuilt from its WAL) is settled by CaseStore
    with reading(store) as st:  # its settings only: no record is read
        check_meta(st.meta, store, g.name, model_fingerprint())


@contextlib.contextmanager
def locked(g: Group, results: Path, *, fresh: bool):
    """``results/<study>/`` made, its store locked and checked (:func:`check_store`)."""
    folder = make_folder(study_folder(results, g.name), what="--results")
    with store_lock(folder / STORE):
        check_store(g, results, fresh=fresh)
        yield


def evaluate_group(
    g: Group,
    folder: Path,
    *,
    fresh: bool = False,
    top: int | None = TOP,
    then: Callable[[Ranking, Iterator[tuple[str, dict]]], Any] | None = None,
    **engine,
) -> tuple[RunStats, Ranking]:
    """Evaluate the study's cases into ``folder``'s store (the caller holds its lock,
    :func:`locked`) and rank them, streamed from the store (``top`` records of each
    status group kept); ``fresh`` sets an existing store aside first.

    ``then(ranking, rows)`` is called with the store still open, ``rows`` streaming
    ``(status group, record)`` of every case of the study in ranking order (for
    ``ranking.csv``)."""
    if fresh:
        set_aside(folder / STORE)
    with CaseStore(folder / STORE, g.name) as store:
        store.set_meta(objective=g.own_objective, sense=g.own_sense)
        stats = run_cases(g.cases, store, label=g.name, **engine)
        ranking = rank_sorted(
            lambda: store.rows(stats.keys), objective=g.objective, sense=g.sense, top=top
        )
        if then is not None:
            then(ranking, ((status_group(r), r) for r in store.rows(stats.keys)))
        return stats, ranking


def show(folder: str | Path, *, objective: str | None = None) -> tuple[str, Ranking, int]:
    """(study name, ranking over everything stored, number of stored cases).

    Reads only (a read-only folder is fine), streaming the store: the ranking keeps the
    first :data:`~slides.sweep.ranking.TOP` records of each status group. The Pareto
    front uses the study's own objective, kept in its store, unless ``objective``
    ("FIELD[:max]") overrides it.
    """
    folder = Path(folder)
    path = inside(folder, STORE, what="FOLDER") if folder.is_dir() else folder
    if objective:
        obj, sense = objective_option(objective)
    with reading(path) as st:
        if not objective:
            obj, sense = st.objective or DEFAULT_OBJECTIVE, st.sense or "min"
        return st.study, rank_sorted(st.rows, objective=obj, sense=sense), len(st)


def best_stored(folder: str | Path) -> dict | None:
    """The best feasible case of ``folder``'s store (by machine cut-off), or None when
    there is no store; reads only."""
    path = inside(folder, STORE, what="--results")
    if not path.exists():
        return None
    with reading(path) as st:
        return rank_sorted(st.rows, top=1).best
