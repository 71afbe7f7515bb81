"""Benchmark of the closed-loop stage: a script that prints figures, not a timed test.

Run from the repository root::

    .venv/bin/python tests/benchmarks/bench_closed_loop.py [--repeats 10]

It pins itself to one core and one BLAS thread, then prints

* the median time to auto-tune one axis (``slides.stages.tuning.tune_axis``) for the
  baseline z and x axes (500 Hz / 8 kHz, no DSC) and the 1 kHz / 16 kHz DSC variant;
* the wall time of ``slides.io.table41.compute_files("configs")`` (``slides table``);
* tuned machine designs per second through ``slides.pipeline.evaluate``;
* the time of one closed-loop evaluation on the default grid, vectorised
  (``closed_loop``) against the python-control peer (``slides.verify.peer``).

Importing this file does nothing (pytest imports it for ``--doctest-modules``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"


def _times(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _fmt(seconds: float) -> str:
    if seconds >= 1.0:
        return f"{seconds:8.2f} s "
    if seconds >= 1e-3:
        return f"{seconds * 1e3:8.2f} ms"
    return f"{seconds * 1e6:8.1f} us"


def run(repeats: int) -> list[tuple[str, str, str]]:
    """All figures as ``(what, value, note)`` rows."""
    import numpy as np

    from slides.io.readers.designs import load_machine
    from slides.io.table41 import compute_files
    from slides.pipeline import evaluate
    from slides.stages.closed_loop import closed_loop, cutoff, default_omega, position_loops
    from slides.stages.tuning import tune_axis
    from slides.verify.peer import DEFAULT_PADE_ORDER, peer_closed_loop

    rows = []
    base = load_machine(CONFIGS / "hembrug100.yaml")
    dsc = load_machine(CONFIGS / "hembrug100-dsc-1k-16k.yaml")
    res_base, res_dsc = evaluate(base), evaluate(dsc)

    # 1. auto-tuning one axis
    for label, machine, res in (
        ("500 Hz/8 kHz", base, res_base),
        ("DSC 1 kHz/16 kHz", dsc, res_dsc),
    ):
        for axis in ("z", "x"):
            blocks = res.axes[axis].blocks
            t = _times(lambda b=blocks, m=machine: tune_axis(b, m.tuning), repeats)
            rows.append(
                (f"tune_axis {axis} {label}", _fmt(statistics.median(t)), f"median of {repeats}")
            )

    # 2. Table 4.1 (library twin of `slides table`), once: it is the long one
    t0 = time.perf_counter()
    table = compute_files(CONFIGS)
    rows.append(
        ("table41.compute_files('configs')", _fmt(time.perf_counter() - t0), f"{len(table)} rows")
    )

    # 3. tuned designs per second through the whole pipeline
    t = _times(lambda: evaluate(base), repeats)
    rows.append(
        (
            "pipeline.evaluate(baseline)",
            f"{1.0 / statistics.median(t):8.2f} /s",
            f"median {_fmt(statistics.median(t)).strip()}, both axes tuned",
        )
    )

    # 4. one closed-loop evaluation on the default grid: vectorised vs python-control
    a = res_base.axes["z"]
    blocks, gains = a.blocks, a.closed_loop.gains
    omega = default_omega(blocks)
    s = 1j * omega

    def core():
        pre = blocks.precompute(s)
        tp = position_loops(blocks, pre, s, gains.kvp, gains.tn, gains.kxp)[3]
        return cutoff(tp, omega)

    t_core = statistics.median(_times(core, 5 * repeats))
    t_full = statistics.median(_times(lambda: closed_loop(blocks, gains, omega=omega), repeats))
    t_peer = statistics.median(
        _times(lambda: peer_closed_loop(a.mechanics, blocks, gains=gains, omega=omega), repeats)
    )
    n = omega.size
    rows.append(
        (f"vectorised FRF + cut-off, z, {n} pts", _fmt(t_core), "precompute+position_loops")
    )
    rows.append((f"closed_loop(), z, {n} pts", _fmt(t_full), "+ margins, Nyquist verdicts"))
    rows.append(
        (f"python-control peer, z, {n} pts", _fmt(t_peer), f"Padé order {DEFAULT_PADE_ORDER}")
    )
    rows.append(("speed-up peer / vectorised FRF", f"{t_peer / t_core:8.0f} x", ""))
    rows.append(("speed-up peer / closed_loop()", f"{t_peer / t_full:8.1f} x", ""))
    np.testing.assert_allclose(  # the race is only fair if both compute the same thing
        peer_closed_loop(a.mechanics, blocks, gains=gains, omega=omega).cutoff_hz,
        core()[0],
        atol=1.0,
    )
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10, help="runs per median (>= 10)")
    args = parser.parse_args(argv)
    rows = run(max(args.repeats, 10))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    print(f"{'benchmark':<{w0}}  {'value':>{w1}}  note")
    print(f"{'-' * w0}  {'-' * w1}  ----")
    for what, value, note in rows:
        print(f"{what:<{w0}}  {value:>{w1}}  {note}")


if __name__ == "__main__":
    import os

    # one core, one BLAS thread: set before numpy is imported (inside run())
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    main()
