"""The units of a round fitted side by side: forked worker processes, results in order.

A round's scans and full fits are independent of each other (each reads the round's model
and the data, and writes nothing shared), so they run in worker processes. The workers are
forked from the diagnosing process, so they start with its imports, the data and the
round's model in memory (nothing is pickled on the way in); each returns its
:class:`~slides.compare.diagnose.results.Trial` without the effect (whose hooks need not be
picklable), and the effect is put back from the unit. Results come back in the order of
the jobs, so a diagnosis is the same whatever the number of workers (the kept stores a
worker fills are its own; cold and warm results are identical, tests/test_kept.py).

Workers: ``workers`` given (1: in this process), else the environment variable
``SLIDES_WORKERS``, else the cores this process may use, at most :data:`MAX_WORKERS`.
Where ``fork`` is not available (Windows, macOS' default), or the workers cannot be
started or fail (a sandbox without processes, a result that does not pickle), the jobs
run in this process: the same results, one after the other.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace

from slides import kept
from slides.errors import ValidationError

#: Most worker processes a diagnosis starts by default (a round has 2-3 full fits; a
#: campaign runs several diagnoses at once).
MAX_WORKERS = 4

#: The jobs of the map running now, by key: what a forked worker reads (it is forked with
#: them in memory); emptied when the map returns.
_JOBS: dict[int, list[tuple[Callable, tuple]]] = {}
kept.register(
    _JOBS,
    name="diagnose.parallel.jobs",
    owner=__name__,
    limit=4,  # one map runs at a time; nested maps would add one each
    invalidated_by="the end of each map_trials call (the jobs are removed when it returns)",
    held=lambda: (len(_JOBS), 0),
)


def worker_count(workers: int | None = None, jobs: int | None = None) -> int:
    """The worker processes to use for ``jobs`` jobs (1: run in this process)."""
    if workers is None:
        raw = os.environ.get("SLIDES_WORKERS", "").strip()
        if raw:
            try:
                workers = int(raw)
            except ValueError:
                raise ValidationError(
                    f"SLIDES_WORKERS={raw!r}: expected a whole number of worker processes >= 1",
                    field="SLIDES_WORKERS",
                ) from None
        else:
            try:
                cores = len(os.sched_getaffinity(0))
            except AttributeError:  # not on Linux
                cores = os.cpu_count() or 1
            workers = min(cores, MAX_WORKERS)
    if workers < 1:
        raise ValidationError(
            f"workers = {workers}: expected at least 1 worker process", field="workers"
        )
    if jobs is not None:
        workers = min(workers, jobs)
    if workers > 1 and "fork" not in mp.get_all_start_methods():
        return 1
    return max(workers, 1)


#: What a fit imports on first use (least squares, the sparse modal fit): imported here
#: before the workers are forked, or every worker imports them again (~0.3-1 s each, more
#: than the work of a scan). Not scipy.stats: the diagnosis never needs it (~1 s).
PRELOAD = ("scipy.optimize", "scipy.sparse", "scipy.linalg", "osqp")


def _preload() -> None:
    import importlib

    for name in PRELOAD:
        try:
            importlib.import_module(name)
        except ImportError:  # an optional solver missing: the job imports what it has
            pass


def _portable_call(fn: Callable, job: tuple):
    """``fn(*job)``, a Trial, without its effect (its hooks may be lambdas, which do not
    pickle)."""
    return replace(fn(*job), effect=None)


def _call(key: int, index: int):
    fn, args = _JOBS[key][index]
    return fn(*args)


def map_calls(
    fn: Callable, jobs: Sequence[tuple], *, workers: int | None = None, done=None
) -> list:
    """``[fn(*job) for job in jobs]`` over forked worker processes, in job order (the
    results must pickle; see the module docstring for the workers).

    ``done(i)``, optional: job ``i`` has finished (progress; called in this process, in the
    order the jobs finish)."""
    n = len(jobs)
    count = worker_count(workers, n)
    if count <= 1:
        out = []
        for i, job in enumerate(jobs):
            out.append(fn(*job))
            if done is not None:
                done(i)
        return out
    _preload()
    key = max(_JOBS, default=0) + 1
    _JOBS[key] = [(fn, tuple(job)) for job in jobs]
    results: list = [None] * n
    try:
        with ProcessPoolExecutor(max_workers=count, mp_context=mp.get_context("fork")) as pool:
            futures = {pool.submit(_call, key, i): i for i in range(n)}
            for future in as_completed(futures):
                i = futures[future]
                results[i] = future.result()
                if done is not None:
                    done(i)
    except Exception:  # no worker processes here (a sandbox, a broken pool): in this one
        return map_calls(fn, jobs, workers=1, done=done)
    finally:
        _JOBS.pop(key, None)
    return results


def map_trials(
    fn: Callable, jobs: Sequence[tuple], units, *, workers: int | None = None, done=None
):
    """``[fn(*job) for job in jobs]``, each a Trial of ``units[i]``, over worker processes.

    Parameters
    ----------
    fn : callable
        ``fn(*job) -> Trial`` (:func:`~slides.compare.diagnose.fit.scan_unit`,
        :func:`~slides.compare.diagnose.fit.fit_unit`).
    jobs : sequence of tuple
        Its arguments, one tuple per job.
    units : sequence of EffectUnit
        The unit of each job (its effect is put back into the returned trial).
    workers : int, optional
        See the module docstring.
    done : callable, optional
        As :func:`map_calls`.

    Returns
    -------
    list of Trial
        In the order of ``jobs``.
    """
    out = map_calls(_portable_call, [(fn, tuple(job)) for job in jobs], workers=workers, done=done)
    return [replace(t, effect=u.effect) for t, u in zip(out, units, strict=True)]
