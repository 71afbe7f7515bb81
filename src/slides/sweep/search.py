"""Search, not only grids: differential evolution over a study's variables.

Each study variable is one search dimension: a ``range`` is continuous over
[start, stop]; a ``values`` list is an integer index (scipy's ``integrality``), or,
with ``continuous=True``, continuous over [min, max] when its values are numbers
with one unit. The objective is the machine cut-off (the lower axis) of feasible
designs; an infeasible design scores below every feasible one by its worst
constraint utilisation, an unstable or failed one lower still. Evaluations are
cached by design hash (integer dimensions revisit designs often) and run through
the same worker function as the sweep, in a process pool when ``workers > 1``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from slides.effects.registry import machine_from_data
from slides.errors import StudyError
from slides.files import check_count
from slides.model.units import registry
from slides.sweep.cases import design_key
from slides.sweep.evaluate import evaluate_payload
from slides.sweep.study import (
    CASES_CEILING,
    Study,
    apply,
    check_size,
    field_paths,
    range_values,
    unit_of,
)


@dataclass(frozen=True)
class Dimension:
    label: str
    kind: str  # "index" or "continuous"
    low: float
    high: float
    values: tuple = ()
    unit: str = ""

    def value(self, x: float):
        if self.kind == "index":
            return self.values[int(np.clip(np.rint(x), 0, len(self.values) - 1))]
        return f"{x:.10g} {self.unit}" if self.unit else float(x)


@dataclass(frozen=True)
class SearchResult:
    study: str
    best: dict | None
    best_values: dict
    evaluations: int
    unique_designs: int
    seconds: float
    history: tuple  # best machine cut-off after each generation
    grid_best: dict | None

    @property
    def improvement_hz(self) -> float | None:
        if not self.best or not self.grid_best or self.best.get("cutoff_hz") is None:
            return None
        return self.best["cutoff_hz"] - self.grid_best["cutoff_hz"]


def _numeric(values) -> tuple[list[float], str] | None:
    ureg = registry()
    mags, unit = [], None
    for v in values:
        if isinstance(v, bool) or isinstance(v, dict):
            return None
        if isinstance(v, int | float):
            m, u = float(v), ""
        else:
            try:
                q = ureg.Quantity(str(v))
            except Exception:
                return None
            m, u = float(q.magnitude), f"{q.units:~}"
        if unit is None:
            unit = u
        elif u != unit:
            return None
        mags.append(m)
    return mags, unit or ""


def dimensions(study: Study, *, continuous: bool = False) -> list[Dimension]:
    paths = field_paths()
    dims = []
    for i, v in enumerate(study.variables):
        if v.range is not None:
            a, b, unit, _ = range_values(
                v.range, unit_of(paths[v.fields[0]]), f"variables.{i}.range"
            )
            dims.append(Dimension(v.label, "continuous", min(a, b), max(a, b), unit=unit))
            continue
        num = _numeric(v.values) if continuous else None
        if num is not None and len(v.values) > 1:
            mags, unit = num
            dims.append(Dimension(v.label, "continuous", min(mags), max(mags), unit=unit))
        else:
            dims.append(Dimension(v.label, "index", 0, len(v.values) - 1, tuple(v.values)))
    return dims


def score(rec: dict) -> float:
    """Value to minimise: -cut-off if feasible, else a penalty ordered by badness."""
    status = rec.get("status")
    if status == "feasible" and rec.get("cutoff_hz") is not None:
        return -float(rec["cutoff_hz"])
    if status == "infeasible":
        util = max(
            (v for k, v in rec.items() if k.endswith("_utilisation") and v is not None),
            default=10.0,
        )
        return 1000.0 + 100.0 * util
    return 10_000.0


def most_evaluations(study: Study, dims: int) -> int:
    """The most designs differential evolution evaluates: its population (``popsize``
    per dimension, at least 5) in the first generation and each of ``maxiter`` more."""
    s = study.search
    return (s.maxiter + 1) * max(5, s.popsize * max(1, dims))


def search(
    study: Study,
    base: dict,
    *,
    source: str = "<study>",
    continuous: bool = False,
    workers: int = 1,
    grid_best: dict | None = None,
    progress=None,
    max_cases: int | None = None,
) -> SearchResult:
    """Maximise the machine cut-off of ``study`` (``base``: its resolved base design, as
    :func:`slides.io.readers.study.load_study` returns them) under its constraints;
    ``source`` names the study in an error. A search of more than
    :data:`~slides.sweep.study.MAX_CASES` evaluations (:func:`most_evaluations`) needs
    ``max_cases`` (``--max-cases``). Memory: the best record, and a score per distinct
    design evaluated (the cache that spares a revisited design its tuning)."""
    from scipy.optimize import differential_evolution

    dims = dimensions(study, continuous=continuous)
    if not dims:
        raise StudyError("the study has no variable to search", source=source)
    if max_cases is not None:
        check_count(max_cases, what="--max-cases", high=CASES_CEILING)
    n = most_evaluations(study, len(dims))
    check_size(
        n,
        max_cases=max_cases,
        source=source,
        what="the search makes up to {n} evaluations",
        smaller="a smaller search.maxiter or search.popsize",
    )
    cache: dict[str, float] = {}  # design key -> score
    state = {"evals": 0, "history": [], "best": None, "best_score": np.inf}
    pool = None
    from slides.sweep.driver import usable_cpus, worker_init

    workers = min(workers, usable_cpus())  # never more processes than CPUs
    if workers > 1:
        import multiprocessing as mp
        import os

        # workers exit with the search (kill -9 included), as the sweep's do
        pool = mp.get_context("fork").Pool(
            workers, initializer=worker_init, initargs=(os.getpid(),)
        )

    def designs(xs):
        out = []
        for x in xs:
            vals = [d.value(xi) for d, xi in zip(dims, x, strict=True)]
            data = apply(study, base, vals)
            data["name"] = f"{study.name}-search"
            out.append((vals, data))
        return out

    def objective(x):
        xs = np.atleast_2d(x.T) if x.ndim == 2 else np.atleast_2d(x)
        todo, keys, scores = {}, [], []
        for vals, data in designs(xs):
            try:
                m = machine_from_data(data, source="search")
            except Exception as exc:  # an invalid combination is a failed case
                key = f"invalid:{vals}"
                cache.setdefault(key, score({"status": "failed", "reason": str(exc)}))
                state["best_score"] = min(state["best_score"], cache[key])
                keys.append(key)
                continue
            key = design_key(m)
            keys.append(key)
            if key not in cache and key not in todo:
                todo[key] = (key, m.name, m.model_dump(mode="json"), vals)
        payloads = [(k, n, d) for k, n, d, _ in todo.values()]
        results = pool.map(evaluate_payload, payloads) if pool else map(evaluate_payload, payloads)
        for key, rec in results:
            rec["values"] = {d.label: str(v) for d, v in zip(dims, todo[key][3], strict=True)}
            cache[key] = sc = score(rec)
            state["best_score"] = min(state["best_score"], sc)
            best = state["best"]
            if rec.get("status") == "feasible" and rec.get("cutoff_hz"):
                if best is None or rec["cutoff_hz"] > best["cutoff_hz"]:
                    state["best"] = rec  # the first of equal cut-offs, as max() picks it
        state["evals"] += len(payloads)
        scores = np.array([cache[k] for k in keys])
        return scores if x.ndim == 2 else scores[0]

    def callback(*args, **kwargs):
        best = state["best_score"]
        state["history"].append(-best if best < 0 else None)
        if progress:
            progress(len(state["history"]), state["evals"], -best if best < 0 else None)

    s = study.search
    t0 = time.perf_counter()
    try:
        differential_evolution(
            objective,
            bounds=[(d.low, d.high) for d in dims],
            integrality=[d.kind == "index" for d in dims],
            seed=s.seed,
            maxiter=s.maxiter,
            popsize=s.popsize,
            tol=s.tol,
            polish=False,
            init="sobol",
            vectorized=True,
            updating="deferred",
            callback=callback,
        )
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    best = state["best"]
    return SearchResult(
        study=study.name,
        best=best,
        best_values=dict(best["values"]) if best else {},
        evaluations=state["evals"],
        unique_designs=len(cache),
        seconds=time.perf_counter() - t0,
        history=tuple(state["history"]),
        grid_best=grid_best,
    )


def report_markdown(r: SearchResult) -> str:
    lines = [
        f"# Search: {r.study}",
        "",
        "Generated by `slides search`; differential evolution "
        "(scipy) over the study's variables, maximising the machine cut-off among feasible "
        "designs.",
        "",
    ]
    lines.append(
        f"- evaluations: {r.evaluations} tuned designs ({r.unique_designs} distinct), "
        f"{r.seconds:.1f} s"
    )
    if r.best is None:
        lines.append("- **no feasible design found**")
    else:
        b = r.best
        lines.append(
            f"- best: machine cut-off **{b['cutoff_hz']:.1f} Hz** (z {b.get('z_cutoff_hz')} Hz, "
            f"x {b.get('x_cutoff_hz')} Hz; kxp {b.get('kxp_per_s')} 1/s set by "
            f"{b.get('kxp_limiting_axis')})"
        )
        lines.append("- at: " + ", ".join(f"{k} = {v}" for k, v in r.best_values.items()))
    if r.grid_best:
        g = r.grid_best
        lines.append(
            f"- best grid case: {g['name']} {g['cutoff_hz']:.1f} Hz"
            + (f"; search {r.improvement_hz:+.1f} Hz" if r.improvement_hz is not None else "")
        )
    else:
        lines.append("- no grid ranking to compare with (run `slides sweep` on the study first)")
    hist = [h for h in r.history if h is not None]
    if hist:
        lines.append("- best cut-off by generation: " + ", ".join(f"{h:.1f}" for h in hist))
    return "\n".join(lines) + "\n"
