"""The driver: evaluate cases in-process, in a local process pool, or on Dask.

All three go through one ``submit batches -> as they complete -> store`` loop, so a
case is recorded the moment its batch returns and results do not depend on the
engine. A batch's designs are tuned in one vectorised pass
(:func:`slides.sweep.evaluate.evaluate_batch`): each engine (in-process, every pool or
Dask worker) gets batches of up to :func:`slides.stages.tuning.batch_size` designs,
the size set by a memory budget (``memory_budget``: ``slides sweep --memory-budget``,
else the environment variable ``SLIDES_MEMORY_BUDGET``, e.g. ``512MB``, else
:data:`slides.stages.tuning.MEMORY_BUDGET`, 256 MiB), never by the size of the study.
Ctrl-C or SIGTERM stops submitting, cancels what is queued, stops the workers and
leaves every finished case in the store (exit 130 or 143).

Workers never outlive the sweep: a pool worker asks the kernel for SIGKILL when its
parent dies (Linux ``prctl(PR_SET_PDEATHSIG)``) and also watches its parent's pid (any
POSIX system), so a ``kill -9`` of ``slides sweep`` leaves no process computing. Dask's
local workers exit with their parent by themselves (distributed's parent-alive pipe).
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import json
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Collection, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from slides.errors import SlidesError, StoreError, ValidationError
from slides.sweep.cases import Case
from slides.sweep.evaluate import evaluate_batch
from slides.sweep.progress import WarmEta
from slides.sweep.store import CaseStore


class Interrupted(SlidesError):
    """The sweep was stopped (Ctrl-C: exit 130, SIGTERM: 143); finished cases are stored."""

    code = "E150"
    exit_code = 130


class SchedulerError(SlidesError):
    """The Dask scheduler given by ``--scheduler`` cannot be reached."""

    code = "E140"


#: the cgroup v2 hierarchy, where ``cpu.max`` holds a CPU quota ("max 100000": none;
#: "200000 100000": two CPUs' worth of time per period)
CGROUP_ROOT = Path("/sys/fs/cgroup")
#: this process's cgroup (the line ``0::/PATH``)
PROC_CGROUP = Path("/proc/self/cgroup")
#: workers by default: one per usable CPU, at most this many
DEFAULT_MAX_WORKERS = 8


def _cgroup_cpus() -> int | None:
    """Whole CPUs the cgroup v2 quota allows (the smallest ``cpu.max`` from the root of
    the hierarchy down to this process's cgroup, rounded down, at least 1), or None
    when no quota is set or none can be read."""
    rel = ""
    with contextlib.suppress(OSError, UnicodeDecodeError):
        for line in PROC_CGROUP.read_text().splitlines():
            if line.startswith("0::"):
                rel = line[3:].strip().strip("/")
    folders = [CGROUP_ROOT]
    for part in [p for p in rel.split("/") if p and p != ".."]:
        folders.append(folders[-1] / part)
    best = None
    for folder in folders:
        try:
            quota, period = (folder / "cpu.max").read_text().split()[:2]
            cpus = max(1, int(quota) // int(period)) if quota != "max" else None
        except (OSError, ValueError, UnicodeDecodeError, ZeroDivisionError):
            continue  # no such file, "max", or not a cgroup v2 quota
        if cpus is not None:
            best = cpus if best is None else min(best, cpus)
    return best


def usable_cpus() -> int:
    """CPUs this process may use: its CPU affinity (``os.sched_getaffinity``, where the
    system has it) and the cgroup v2 quota (:func:`_cgroup_cpus`); never
    ``os.cpu_count()`` alone, which counts the machine's CPUs, not this container's."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    quota = _cgroup_cpus()
    return max(1, n if quota is None else min(n, quota))


def cap_workers(requested: int, *, what: str = "--workers") -> tuple[int, str | None]:
    """(workers to start, a note or None) for ``requested`` local processes: 0 means one
    per usable CPU (at most :data:`DEFAULT_MAX_WORKERS`); more than :func:`usable_cpus`
    is capped there, with a one-line note saying so. Negative is a ValidationError."""
    if requested < 0:
        raise ValidationError(f"expected 0 (one per CPU) or more, got {requested}", field=what)
    cpus = usable_cpus()
    if requested == 0:
        return min(cpus, DEFAULT_MAX_WORKERS), None
    if requested > cpus:
        return cpus, (f"note: {what} {requested} capped at {cpus}, the CPUs this process may use")
    return requested, None


#: seconds between a pool worker's checks that its parent is alive (the portable fallback)
PARENT_POLL = 0.5
_PR_SET_PDEATHSIG = 1


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(PARENT_POLL)
        if os.getppid() != parent:
            os._exit(1)


def worker_init(parent: int) -> None:
    """Pool worker initializer: die with the sweep process ``parent``.

    SIGTERM gets its default action back (a forked worker inherits the sweep's
    handler), the kernel is asked to SIGKILL the worker when its parent dies (Linux),
    and a daemon thread exits the worker when its parent pid changes (any POSIX
    system, and the race of a parent that died before ``prctl``).
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL))
    if os.getppid() != parent:
        os._exit(1)
    threading.Thread(
        target=_watch_parent, args=(parent,), daemon=True, name="slides-parent-watch"
    ).start()


def check_scheduler(address: str, *, timeout: float = 5.0) -> None:
    """Connect to the Dask scheduler at ``address`` once, within ``timeout`` seconds;
    :class:`SchedulerError` (one line) when it is malformed or unreachable."""
    from dask.distributed import Client

    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise SchedulerError(
            f"cannot reach the Dask scheduler within {timeout:g} s ({why}); "
            "expected a running scheduler at tcp://HOST:PORT",
            field="--scheduler",
            source=address,
        ) from None
    client.close()


#: batches per engine worker at least, so progress, interrupts and load balance stay fine
#: (4: a batch is big enough that designs sharing an axis share its search)
BATCHES_PER_WORKER = 4


def parse_memory_budget(text: str, *, field: str = "--memory-budget") -> int:
    """A memory size in bytes from ``268435456``, ``256MB``, ``256 MiB`` or ``1GB``.

    At least 1 MiB and at most this machine's physical memory (a batch that large
    would not fit); anything else is a :class:`ValidationError` naming ``field``.
    """
    from slides.errors import ValidationError

    try:
        top = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        top = 2**40
    units = {"": 1, "b": 1, "kb": 10**3, "mb": 10**6, "gb": 10**9}
    units.update(kib=2**10, mib=2**20, gib=2**30)
    text = str(text).strip()
    num = text.rstrip("bBkKmMgGiI ")
    unit = text[len(num) :].strip().lower()
    try:
        value = float(num) * units[unit]
    except (ValueError, KeyError):
        value = float("nan")
    if not (math.isfinite(value) and 2**20 <= value <= top):
        raise ValidationError(
            f"expected a memory size from 1 MiB to this machine's {top / 2**30:.0f} GiB, "
            f"such as 256MB, got {text!r}",
            field=field,
        )
    return int(value)


def memory_budget_from_env(default: int | None = None) -> int | None:
    """``SLIDES_MEMORY_BUDGET`` (:func:`parse_memory_budget`), else ``default``."""
    text = os.environ.get("SLIDES_MEMORY_BUDGET", "").strip()
    return parse_memory_budget(text, field="SLIDES_MEMORY_BUDGET") if text else default


def batch_for(todo: int, workers: int, memory_budget: int | None = None) -> int:
    """Cases per submitted batch: the memory budget's tuning batch
    (:func:`slides.stages.tuning.batch_size`), fewer when the study is small enough that
    each worker would otherwise get fewer than :data:`BATCHES_PER_WORKER` batches."""
    from slides.stages.tuning import MEMORY_BUDGET, batch_size

    cap = batch_size(MEMORY_BUDGET if memory_budget is None else memory_budget)
    want = math.ceil(todo / (BATCHES_PER_WORKER * max(1, workers)))
    return max(1, min(cap, want))


@dataclass(frozen=True)
class RunStats:
    total: int
    from_store: int
    evaluated: int
    invalid: int
    seconds: float
    #: the first :data:`DUPLICATES_SHOWN` duplicates, "label = first label"
    duplicates: tuple[str, ...] = ()
    n_duplicates: int = 0
    #: the distinct keys of the cases run (what a ranking of this run ranks)
    keys: Collection[str] = field(default=(), repr=False, compare=False)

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

    def shutdown(self, cancel=False, futures=()):
        pass


class _Pool:
    def __init__(self, workers: int):
        import multiprocessing as mp

        self.ex = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=mp.get_context("fork"),
            initializer=worker_init,
            initargs=(os.getpid(),),
        )

    def submit(self, fn, arg):
        return self.ex.submit(fn, arg)

    def shutdown(self, cancel=False, futures=()):
        if not cancel:
            self.ex.shutdown(wait=True)
            return
        # interrupted: drop what is queued and stop the workers now (a batch in a worker
        # would otherwise run to its end after the sweep has said it stopped)
        procs = list((getattr(self.ex, "_processes", None) or {}).values())
        self.ex.shutdown(wait=False, cancel_futures=True)
        if hasattr(self.ex, "terminate_workers"):  # Python >= 3.14
            self.ex.terminate_workers()
        for proc in procs:
            with contextlib.suppress(OSError, ValueError):
                proc.terminate()
        for proc in procs:
            with contextlib.suppress(OSError, ValueError, AssertionError):
                proc.join(timeout=5)


class _Dask:
    def __init__(self, workers: int | None, scheduler: str | None):
        from dask.distributed import Client, LocalCluster

        if scheduler:
            self.cluster = None
            self.client = Client(scheduler, timeout=30)  # reachable: check_scheduler ran
        else:
            self.cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
            self.client = Client(self.cluster)

    def submit(self, fn, arg):
        return self.client.submit(fn, arg, pure=False)

    def shutdown(self, cancel=False, futures=()):
        if cancel and futures:
            with contextlib.suppress(Exception):
                self.client.cancel(list(futures))
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


class _Terminate:
    """SIGTERM raises KeyboardInterrupt in the main thread, so a ``kill`` (or a job
    scheduler's stop) takes the same path as Ctrl-C; remembers which signal came."""

    def __init__(self):
        self.signum = int(signal.SIGINT)
        self._saved: dict | None = None

    @property
    def what(self) -> str:
        return "terminated (SIGTERM)" if self.signum == signal.SIGTERM else "interrupted"

    def _handle(self, signum, frame):
        self.signum = signum
        raise KeyboardInterrupt

    def install(self) -> None:
        if threading.current_thread() is threading.main_thread():
            self._saved = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}
            signal.signal(signal.SIGTERM, self._handle)

    def ignore(self) -> None:
        if self._saved is not None:
            for s in self._saved:
                signal.signal(s, signal.SIG_IGN)

    def restore(self) -> None:
        if self._saved is not None:
            for s, handler in self._saved.items():
                if handler is not None:
                    signal.signal(s, handler)
            self._saved = None


def _engine(workers: int, dask_workers: int | None, scheduler: str | None):
    if scheduler or dask_workers:
        return _Dask(dask_workers, scheduler)
    if workers > 1:
        return _Pool(workers)
    return _Serial()


def _done(fut) -> bool:
    return fut.done() if hasattr(fut, "done") else True


#: cases classified at a time (stored already? a duplicate? an invalid design?) and
#: sorted so that designs sharing an axis share a batch; only one window's designs are in
#: memory at once (some 25 kB each), whatever the size of the study
WINDOW = 1024
#: duplicate designs a sweep names (the rest are counted)
DUPLICATES_SHOWN = 20


class _Plan:
    """Which cases of a stream to evaluate, a window at a time.

    Remembers each distinct key seen (the one per-case cost: a dict of 16-character
    keys, about 100 bytes a case), whether this run evaluates it, and the labels and
    variables of the cases classified but not yet recorded.
    """

    def __init__(self, store: CaseStore):
        self.store = store
        self.seen: dict[str, bool] = {}  # key -> evaluated by this run
        self.pending: dict[str, tuple[str, dict]] = {}  # key -> (label, extra record fields)
        self.duplicates: list[str] = []
        self.n_duplicates = self.from_store = self.invalid = self.todo = self.classified = 0

    def classify(self, chunk: list[Case]) -> list[Case]:
        """The cases of ``chunk`` to evaluate; the others are counted (stored already),
        recorded (invalid designs) or named as duplicates of their first case."""
        self.classified += len(chunk)
        firsts, dups, labels = [], [], {}
        for c in chunk:
            if c.key in self.seen or c.key in labels:
                dups.append(c)
            else:
                labels[c.key] = c.label
                firsts.append(c)
        have = self.store.have(c.key for c in firsts)
        todo, invalid = [], []
        for c in firsts:
            self.seen[c.key] = False
            if c.key in have:
                self.from_store += 1
            elif c.machine is None:
                invalid.append(
                    (c.key, {"name": c.label, "status": "failed", "reason": c.error, **_vars(c)})
                )
            else:
                self.seen[c.key] = True
                self.pending[c.key] = (c.label, _vars(c))
                todo.append(c)
        if invalid:
            self.store.put_many(invalid)
            self.invalid += len(invalid)
        for c in dups:  # "label = first label": the first keeps the record, the rest are aliases
            pending = self.pending.get(c.key)
            first = labels.get(c.key) or (pending[0] if pending else self.store.label(c.key))
            self.n_duplicates += 1
            if len(self.duplicates) < DUPLICATES_SHOWN:
                self.duplicates.append(f"{c.label} = {first}")
            if not self.seen[c.key]:
                continue  # the first came from the store: its record is as it was
            if pending is not None:
                extra = pending[1]
                extra["aliases"] = ", ".join(filter(None, [extra.get("aliases"), c.label]))
            else:  # the first is recorded already (an earlier window)
                self.store.add_alias(c.key, c.label)
        self.todo += len(todo)
        return todo


def _windows(cases: Iterable[Case]) -> Iterator[tuple[list[Case], bool]]:
    """(up to :data:`WINDOW` cases, whether they are the last), pulled lazily."""
    it = iter(cases)
    chunk = list(itertools.islice(it, WINDOW))
    while chunk:
        peek = list(itertools.islice(it, 1))  # one case ahead, not a window
        yield chunk, not peek
        chunk = peek + list(itertools.islice(it, WINDOW - 1)) if peek else []


def run_cases(
    cases: Iterable[Case],
    store: CaseStore,
    *,
    workers: int = 1,
    dask_workers: int | None = None,
    scheduler: str | None = None,
    batch: int | None = None,
    progress: bool = True,
    label: str = "",
    memory_budget: int | None = None,
    total: int | None = None,
) -> RunStats:
    """Evaluate every case not yet in ``store``; record each batch as it finishes.

    ``cases`` is any iterable (a generator, a :class:`~slides.sweep.study.StudyCases`):
    it is read :data:`WINDOW` cases at a time, as the engines need them, never whole;
    ``total`` (default ``len(cases)`` when it has one) sizes the progress bar and the
    batches. ``batch`` cases go to an engine at a time (default :func:`batch_for`);
    each batch's tuning runs vectorised within ``memory_budget`` [bytes] (default
    ``SLIDES_MEMORY_BUDGET`` or :data:`slides.stages.tuning.MEMORY_BUDGET`).
    """
    memory_budget = memory_budget or memory_budget_from_env()
    # local processes never outnumber the CPUs (the CLI says so when it caps them)
    workers = min(max(1, workers), usable_cpus())
    if dask_workers and not scheduler:
        dask_workers = min(dask_workers, usable_cpus())
    if total is None and hasattr(cases, "__len__"):
        total = len(cases)
    t0 = time.perf_counter()
    plan = _Plan(store)
    n_engines = (dask_workers or 2) if scheduler else (dask_workers or workers)
    bar = eta = None

    def batches() -> Iterator[list]:
        nonlocal batch, bar, eta
        for chunk, last in _windows(cases):
            todo = plan.classify(chunk)
            if bar is not None:
                bar.total = plan.todo + max(0, (total or 0) - plan.classified)
                eta.total = bar.total
                bar.refresh()
            if not todo:
                continue
            # the validated design itself (a frozen model pickles as it is): no
            # re-validation; designs that share an axis go to the same batch, where they
            # share its searches (slides.stages.tuning.tune_machines): the order of
            # evaluation, never a result
            payloads = [(c.key, c.label, c.machine) for c in sorted(todo, key=_sharing_key)]
            del todo, chunk
            if batch is None:
                # a batch is recorded when it returns: big enough to vectorise the tuning,
                # small enough that every worker gets several (progress, interrupts)
                size = len(payloads) if last and plan.classified <= WINDOW else (total or 0)
                batch = batch_for(max(size, len(payloads)), n_engines, memory_budget)
            if bar is None and progress:
                from tqdm import tqdm

                tqdm.monitor_interval = 0
                bar = tqdm(
                    total=plan.todo + max(0, (total or 0) - plan.classified),
                    unit="case",
                    file=sys.stderr,
                    desc=label or "sweep",
                    dynamic_ncols=True,
                    mininterval=0.5,
                    # the ETA is WarmEta's (the rate after the first batch), not tqdm's
                    bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} "
                    "[{elapsed}, {rate_fmt}{postfix}]",
                )
                eta = WarmEta(bar.total)
            for a in range(0, len(payloads), batch):
                yield payloads[a : a + batch]

    task = functools.partial(evaluate_batch, memory_budget=memory_budget)
    evaluated = 0
    inflight: list = []
    stop = _Terminate()
    engine = None
    try:
        stop.install()  # SIGTERM is handled like Ctrl-C (before any worker is started)
        queue = batches()
        # a serial engine evaluates a batch when it is submitted: one at a time, so each is
        # recorded as it finishes (a kill loses at most the batch under way)
        limit = 1
        while True:
            while len(inflight) < limit:
                nxt = next(queue, None)
                if nxt is None:
                    break
                if engine is None:  # started with the first batch: none for a resumed sweep
                    engine = _engine(workers, dask_workers, scheduler)
                    if not isinstance(engine, _Serial):
                        limit = max(2, 2 * max(workers, dask_workers or 1))
                inflight.append(engine.submit(task, nxt))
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
                recs = fut.result()
                for key, rec in recs:
                    rec.update(plan.pending.pop(key, ("", {}))[1])
                store.put_many(recs)  # one transaction: the whole batch, or none of it
                evaluated += len(recs)
                if bar is not None:
                    eta.update(bar.n + len(recs))
                    bar.set_postfix_str(eta.text(), refresh=False)
                    bar.update(len(recs))
        if engine is not None:
            engine.shutdown()
    except StoreError:  # a full disk: stop the workers; the store keeps what it holds
        if engine is not None:
            engine.shutdown(cancel=True, futures=inflight)
        if bar is not None:
            bar.close()
        raise
    except KeyboardInterrupt:
        stop.ignore()  # a second signal must not cut the clean-up short
        if engine is not None:
            engine.shutdown(cancel=True, futures=inflight)
        if bar is not None:
            bar.close()
        exc = Interrupted(
            f"{stop.what}: {len(store)} cases are in the store; run the same command again "
            "to resume",
            source=str(store.path),
        )
        exc.exit_code = 128 + stop.signum
        raise exc from None
    finally:
        stop.restore()
    if bar is not None:
        bar.close()
    return RunStats(
        len(plan.seen),
        plan.from_store,
        evaluated,
        plan.invalid,
        time.perf_counter() - t0,
        tuple(plan.duplicates),
        plan.n_duplicates,
        keys=plan.seen,
    )


def _sharing_key(c: Case) -> tuple:
    """Cases with equal limits, effects and axes (the last axis first, then the others)
    sort together: a study that varies both axes is grouped by one and then the other."""
    m = c.machine
    dump = m.model_dump(mode="json", exclude={"name", "description"})
    axes = dump.pop("axes")
    head = json.dumps(dump, sort_keys=True)
    return (head, *(json.dumps(axes[n], sort_keys=True) for n in reversed(list(axes))))


def _vars(c: Case) -> dict:
    return {f"var:{k}": v for k, v in c.variables.items()}
