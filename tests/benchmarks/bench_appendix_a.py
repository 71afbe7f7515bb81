"""Benchmark of the real-data diagnosis (thesis Appendix A): prints figures, times nothing.

Run from the repository root::

    .venv/bin/python tests/benchmarks/bench_appendix_a.py [--repeats 1] [--profile N]

It runs ``slides diagnose configs/hembrug100.yaml configs/measurements/hembrug100/manifest.yaml``
as a library call (:func:`slides.compare.diagnose.diagnose`, every registered effect a
candidate) and prints the wall time, the CPU time of this process and of the worker
processes it waited for, the number of model evaluations, the peak matcher's share of them
and the verdict. ``--profile N`` runs it once more in one process under cProfile and prints
the N functions with the largest cumulative time (worker processes are not profiled, so
the profiled run sets ``SLIDES_WORKERS=1``). The goal is 8 s of wall time.

Importing this file does nothing (pytest imports it for ``--doctest-modules``).
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "configs" / "hembrug100.yaml"
MANIFEST = ROOT / "configs" / "measurements" / "hembrug100" / "manifest.yaml"


def _cpu() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + kids.ru_utime


def _once(machine, measurements):
    from slides.compare import modes as md
    from slides.compare import residuals as rsd
    from slides.compare.diagnose import diagnose

    counts = {"evaluations": 0, "peak_part": 0.0, "evaluate": 0.0, "plant": 0.0}
    evaluate, peak_part = rsd.Objective._evaluate, rsd.Objective._peak_part
    grid = md._line_grid

    def timed_grid(*a, **k):
        t0 = time.perf_counter()
        try:
            return grid(*a, **k)
        finally:
            counts["plant"] += time.perf_counter() - t0

    def timed_evaluate(self, values):
        counts["evaluations"] += 1
        t0 = time.perf_counter()
        try:
            return evaluate(self, values)
        finally:
            counts["evaluate"] += time.perf_counter() - t0

    def timed_peaks(self, models):
        t0 = time.perf_counter()
        try:
            return peak_part(self, models)
        finally:
            counts["peak_part"] += time.perf_counter() - t0

    rsd.Objective._evaluate, rsd.Objective._peak_part = timed_evaluate, timed_peaks
    md._line_grid = timed_grid
    try:
        c0, t0 = _cpu(), time.perf_counter()
        d = diagnose(machine, measurements)
        return time.perf_counter() - t0, _cpu() - c0, counts, d
    finally:
        rsd.Objective._evaluate, rsd.Objective._peak_part = evaluate, peak_part
        md._line_grid = grid


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--profile", type=int, default=0, help="also profile; print N rows")
    args = ap.parse_args()

    from slides.io.comparisons import load

    machine, measurements = load(DESIGN, MANIFEST)
    workers = os.environ.get("SLIDES_WORKERS", "default")
    for i in range(args.repeats):
        wall, cpu, counts, d = _once(machine, measurements)
        print(
            f"run {i + 1}: wall {wall:.1f} s, CPU {cpu:.1f} s (workers: {workers}); "
            f"{counts['evaluations']} model evaluations in this process, "
            f"{counts['evaluate']:.1f} s, of which peak likelihood {counts['peak_part']:.1f} s "
            f"(poles and one response per model inside it: {counts['plant']:.1f} s)"
        )
    print(
        f"error {d.before.value:.2f} -> {d.after.value:.2f} {d.after.unit}; accepted: "
        + (", ".join(c.label for c in d.accepted) or "none")
    )
    for u in d.unexplained:
        print(f"  {u.text}")
    if args.profile:
        import cProfile
        import pstats

        os.environ["SLIDES_WORKERS"] = "1"
        from slides.compare.diagnose import diagnose

        prof = cProfile.Profile()
        prof.enable()
        diagnose(machine, measurements)
        prof.disable()
        pstats.Stats(prof).sort_stats("cumulative").print_stats(args.profile)
