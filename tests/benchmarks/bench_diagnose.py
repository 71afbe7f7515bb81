"""Benchmark of ``slides diagnose``: a script that prints figures, not a timed test.

Run from the repository root::

    .venv/bin/python tests/benchmarks/bench_diagnose.py [--repeats 1] [--real]

It writes the synthetic nine-FRF data sets of tests/compare/synthetic.py (3 z positions
x {torque -> motor speed, motor angle -> slide position, torque -> tool acceleration},
220 points, 1 % noise) into a temporary folder and prints, per hidden case, the wall time
of :func:`slides.compare.diagnose.diagnose` (every registered effect a candidate), the
rounds, the accepted units and the error before and after. ``--real`` also times the
shipped Hembrug peaks (Appendix A, Table 3.3). The goal is below 30 s per nine-FRF set.

Importing this file does nothing (pytest imports it for ``--doctest-modules``).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "configs" / "hembrug100-measured.yaml"
HEMBRUG = ROOT / "configs" / "measurements" / "hembrug100" / "manifest.yaml"


def _synthetic():
    spec = importlib.util.spec_from_file_location(
        "bench_synthetic", ROOT / "tests/compare/synthetic.py"
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def _run(machine, measurements, repeats: int):
    from slides.compare.diagnose import diagnose

    times, d = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        d = diagnose(machine, measurements)
        times.append(time.perf_counter() - t0)
    return min(times), d


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--real", action="store_true", help="also the Hembrug Appendix A peaks")
    args = ap.parse_args()

    from slides.io.readers.designs import load_machine
    from slides.io.readers.manifest import load_measurements

    syn = _synthetic()
    machine = load_machine(DESIGN)
    print(
        f"{'case':<18} {'FRFs':>4} {'time [s]':>9} {'rounds':>6}  error before -> after   accepted"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for name in syn.CASES:
            ds = syn.write(Path(tmp) / name, syn.case(name), design=DESIGN)
            ms = load_measurements(ds.manifest)
            t, d = _run(machine, ms, args.repeats)
            acc = ", ".join(c.label for c in d.accepted) or "-"
            print(
                f"{name:<18} {len(ms.frfs):>4} {t:9.1f} {len(d.rounds):>6}  "
                f"{d.before.value:6.2f} -> {d.after.value:5.2f} {d.before.unit}   {acc}"
            )
    if args.real:
        ms = load_measurements(HEMBRUG)
        t, d = _run(machine, ms, args.repeats)
        acc = ", ".join(c.label for c in d.accepted) or "-"
        print(
            f"{'hembrug peaks':<18} {len(ms.peak_tables[0].peaks):>4} {t:9.1f} {len(d.rounds):>6}  "
            f"{d.before.value:6.2f} -> {d.after.value:5.2f} {d.before.unit}   {acc}"
        )
