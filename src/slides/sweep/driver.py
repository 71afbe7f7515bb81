"""The driver: evaluate cases in-process, in a local process pool, or on Dask.

All three go through one ``submit batches -> as they complete -> store`` loop, so a
case is recorded the moment its batch returns and results do not depend on the
engine. Ctrl-C stops submitting, cancels what is queued and leaves every finished
case in the store.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass

from slides.errors import SlidesError
from slides.sweep.cases import Case
from slides.sweep.evaluate import evaluate_batch
from slides.sweep.store import CaseStore


class Interrupted(SlidesError):
    code = "E130"
    exit_code = 130


@dataclass(frozen=True)
class RunStats:
    total: int
    from_store: int
    evaluated: int
    invalid: int
    seconds: float
    duplicates: tuple[str, ...] = ()

    @property
    def rate(self) -> float:
        return self.evaluated / self.seconds if self.seconds > 0 else float("nan")


class _Serial:
    def submit(self, fn, arg):
        class _Done:
            def __init__(self, v):
                self.v = v

            def result(self):
                return self.v

        return _Done(fn(arg))

    def shutdown(self, cancel=False):
        pass


class _Pool:
    def __init__(self, workers: int):
        import multiprocessing as mp

        self.ex = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("fork"))

    def submit(self, fn, arg):
        return self.ex.submit(fn, arg)

    def shutdown(self, cancel=False):
        self.ex.shutdown(wait=not cancel, cancel_futures=cancel)


class _Dask:
    def __init__(self, workers: int | None, scheduler: str | None):
        from dask.distributed import Client, LocalCluster

        if scheduler:
            self.cluster = None
            self.client = Client(scheduler, timeout=30)
        else:
            self.cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
            self.client = Client(self.cluster)

    def submit(self, fn, arg):
        return self.client.submit(fn, arg, pure=False)

    def shutdown(self, cancel=False):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _engine(workers: int, dask_workers: int | None, scheduler: str | None):
    if scheduler or dask_workers:
        return _Dask(dask_workers, scheduler)
    if workers > 1:
        return _Pool(workers)
    return _Serial()


def _done(fut) -> bool:
    return fut.done() if hasattr(fut, "done") else True


def run_cases(
    cases: list[Case],
    store: CaseStore,
    *,
    workers: int = 1,
    dask_workers: int | None = None,
    scheduler: str | None = None,
    batch: int | None = None,
    progress: bool = True,
    label: str = "",
) -> RunStats:
    """Evaluate every case not yet in ``store``; record each as it finishes."""
    t0 = time.perf_counter()
    have = store.keys()
    seen: dict[str, str] = {}
    todo, invalid, from_store, dups = [], 0, 0, []
    for c in cases:
        if c.key in seen:
            dups.append(f"{c.label} = {seen[c.key]}")
            continue
        seen[c.key] = c.label
        if c.key in have:
            from_store += 1
        elif c.machine is None:
            store.put(c.key, {"name": c.label, "status": "failed", "reason": c.error, **_vars(c)})
            invalid += 1
        else:
            todo.append(c)
    meta = {c.key: _vars(c) for c in todo}
    for d in dups:  # "label = first label": the first keeps the record, the rest are aliases
        alias, first = d.split(" = ", 1)
        key = next((c.key for c in todo if c.label == first), None)
        if key is not None:
            meta[key]["aliases"] = ", ".join(filter(None, [meta[key].get("aliases"), alias]))
    payloads = [(c.key, c.label, c.machine.model_dump(mode="json")) for c in todo]
    if batch is None:
        # in-process: every case is committed the moment it finishes; workers return
        # small batches (a batch is recorded when it returns) to amortise scheduling
        batch = 8 if (dask_workers or scheduler) else (4 if workers > 1 else 1)
    batches = [payloads[i : i + batch] for i in range(0, len(payloads), batch)]
    bar = None
    if progress and payloads:
        from tqdm import tqdm

        tqdm.monitor_interval = 0
        bar = tqdm(
            total=len(payloads),
            unit="case",
            file=sys.stderr,
            desc=label or "sweep",
            dynamic_ncols=True,
            mininterval=0.5,
        )
    engine = _engine(workers, dask_workers, scheduler) if payloads else _Serial()
    evaluated = 0
    try:
        inflight = []
        queue = iter(batches)
        limit = max(2, 2 * max(workers, dask_workers or 1))
        while True:
            while len(inflight) < limit:
                nxt = next(queue, None)
                if nxt is None:
                    break
                inflight.append(engine.submit(evaluate_batch, nxt))
            if not inflight:
                break
            if isinstance(engine, _Pool):
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
            elif isinstance(engine, _Dask):
                from dask.distributed import wait as dwait

                done = dwait(inflight, return_when="FIRST_COMPLETED").done
            else:
                done = list(inflight)
            for fut in done:
                inflight.remove(fut)
                for key, rec in fut.result():
                    rec.update(meta.get(key, {}))
                    store.put(key, rec)
                    evaluated += 1
                    if bar is not None:
                        bar.update(1)
    except KeyboardInterrupt:
        engine.shutdown(cancel=True)
        if bar is not None:
            bar.close()
        raise Interrupted(
            f"interrupted: {len(store)} cases are in the store; run the same command again to resume",
            source=str(store.path),
        ) from None
    engine.shutdown()
    if bar is not None:
        bar.close()
    return RunStats(
        len(seen), from_store, evaluated, invalid, time.perf_counter() - t0, tuple(dups)
    )


def _vars(c: Case) -> dict:
    return {f"var:{k}": v for k, v in c.variables.items()}
