"""Sweep throughput on configs/study-screw-lead.yaml (a script that prints figures).

Reports tuned machine designs per second serial and with 2 workers, the scaling, and
the per-case overhead (generation + validation + hashing, store writes) as a share of
the evaluation time. Run: ``python tests/benchmarks/bench_sweep.py [N]`` (N cases,
default 240, a deterministic spread over the study).
"""

from __future__ import annotations


def main() -> None:
    import sys
    import tempfile
    import time
    from pathlib import Path

    from slides.io.readers.study import load_study
    from slides.sweep.driver import run_cases
    from slides.sweep.store import CaseStore
    from slides.sweep.study import generate

    n = int(sys.argv[1]) if len(sys.argv) > 1 else 240
    study, base = load_study("configs/study-screw-lead.yaml")
    t0 = time.perf_counter()
    cases = list(generate(study, base))
    t_gen = (time.perf_counter() - t0) / len(cases)
    step = max(1, len(cases) // n)
    sample = cases[::step][:n]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, workers in (("serial", 1), ("2 workers", 2)):
            with CaseStore(Path(tmp) / f"{workers}.sqlite", "bench") as store:
                st = run_cases(sample, store, workers=workers, progress=False)
            rows.append((label, st.evaluated, st.seconds, st.rate))
        with CaseStore(Path(tmp) / "w.sqlite", "bench") as store:
            rec = {"name": "x", "status": "feasible", "cutoff_hz": 50.0}
            t0 = time.perf_counter()
            for i in range(500):
                store.put(f"k{i}", rec)
            t_store = (time.perf_counter() - t0) / 500
    t_eval = rows[0][2] / rows[0][1]
    print(f"study-screw-lead: {len(sample)} of {len(cases)} cases\n")
    for label, k, sec, rate in rows:
        print(f"{label:10s} {k:5d} designs in {sec:6.1f} s  = {rate:6.1f} tuned designs/s")
    print(f"scaling 1 -> 2 workers: {rows[1][3] / rows[0][3]:.2f}x")
    print(
        f"per case: evaluation {t_eval * 1e3:.1f} ms, generation+validation+hash "
        f"{t_gen * 1e3:.2f} ms, store write {t_store * 1e3:.2f} ms "
        f"-> overhead {(t_gen + t_store) / t_eval * 100:.1f} % of the evaluation"
    )


if __name__ == "__main__":
    main()
