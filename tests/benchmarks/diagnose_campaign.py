"""Diagnosis campaign: ``slides diagnose`` on many independent hidden-effect data sets.

Run from the repository root::

    .venv/bin/python tests/benchmarks/diagnose_campaign.py --n 200 --seed 0 --workers 2 \\
        [--out DIR] [--classes none,torsion,...] [--timeout 900]

It plans ``--n`` cases with tests/campaign (truth models of other structure than the
library's, see tests/campaign/__init__.py), writes each into ``DIR/<case id>/`` (FRF CSVs,
manifest.yaml naming configs/hembrug100.yaml, truth.json), runs ``slides diagnose
configs/hembrug100.yaml DIR/<case>/manifest.yaml --json`` on each in a subprocess (as the
external check does), and prints the confusion matrix (truth class x first accepted effect),
the goal figures (tests/campaign/score.py GOALS), the diagnose wall times and every failing
case; the same goes to ``DIR/summary.json``. The case set is deterministic from ``--seed``
and cycles through the classes, so ``--n 30`` is a balanced subset of ``--n 200``.

Speed benchmark (issue 9's goal: <= 3 s median and <= 6 s max of ``slides diagnose`` per
12-FRF set)::

    .venv/bin/python tests/benchmarks/diagnose_campaign.py --speed [--n 12] [--seed 0]

plans ``--n`` (default 12, at least 10) sets of 12 FRFs (3 positions x the 4 FRF kinds)
with the generator ``tests/campaign/cases.py speed_plan`` (every class in turn, the
design's nominal values), runs them **one at a time** (1 worker: the quiet-machine
figure) and prints per set the verdict, right / wrong, never worse and the wall time,
then the median and the max against the goal.

A benchmark that prints figures, not a test (tests/compare/diagnose/test_diagnose_campaign.py asserts the
goals on 30 cases when SLIDES_CAMPAIGN=1). Importing this file does nothing.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
_BLAS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


#: Steps of the speed probe's loop (about 0.5 s on this machine when it runs fast)
PROBE_LOOPS = 10**7


def speed_probe() -> float:
    """Seconds a fixed pure-Python loop takes now: how fast the machine runs (best of 3)."""
    best = math.inf
    for _ in range(3):
        t = time.perf_counter()
        s = 0
        for i in range(PROBE_LOOPS):
            s += i
        best = min(best, time.perf_counter() - t)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, help="number of cases (default 200; --speed: 12)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2, help="diagnose processes at once")
    ap.add_argument("--out", type=Path, help="folder for the cases and summary.json")
    ap.add_argument("--classes", help="comma-separated class labels (default: all)")
    ap.add_argument("--timeout", type=float, default=900.0, help="per case [s]")
    ap.add_argument("--robust-share", type=float, default=0.2, help="share of robust cases")
    ap.add_argument("--spread", type=float, default=0.03, help="robust cases' nominal spread")
    ap.add_argument("--slides", help="command that runs the CLI (default: the venv's slides)")
    ap.add_argument("--generate-only", action="store_true", help="write the cases, run nothing")
    ap.add_argument(
        "--speed", action="store_true", help="the speed benchmark: 12-FRF sets, one at a time"
    )
    args = ap.parse_args(argv)
    if args.n is None:
        args.n = 12 if args.speed else 200

    # the generator's small dense problems are slowest with threaded BLAS on a shared
    # machine; diagnose itself gets the environment as it was
    saved = {k: os.environ.get(k) for k in _BLAS}
    for k in _BLAS:
        os.environ[k] = "1"
    sys.path.insert(0, str(ROOT / "tests"))
    from campaign import cases as cs
    from campaign import measure, run, score

    classes = args.classes.split(",") if args.classes else None
    if args.speed and args.n < 10:
        print("error: --speed: --n must be >= 10 sets", file=sys.stderr)
        return 2
    try:
        if args.speed:
            plan = cs.speed_plan(args.n, args.seed, classes=classes)
        else:
            plan = cs.plan(
                args.n,
                args.seed,
                classes=classes,
                robust_share=args.robust_share,
                spread=args.spread,
            )
    except ValueError as exc:
        print(f"error: --classes: {exc}", file=sys.stderr)
        return 2
    prefix = f"campaign-{'speed-' if args.speed else ''}{args.seed}-"
    out = args.out or Path(tempfile.mkdtemp(prefix=prefix))
    out.mkdir(parents=True, exist_ok=True)
    if args.speed:
        print(
            f"speed benchmark: {len(plan)} sets of 12 FRFs, generator tests/campaign/cases.py "
            f"speed_plan, seed {args.seed}, one at a time, in {out}",
            flush=True,
        )
    else:
        print(f"{len(plan)} cases in {out}", flush=True)

    def written():
        for c in plan:
            yield measure.write_case(c, out / c.id).parent

    if args.generate_only:
        for _ in written():
            pass
        return 0

    done = []

    def echo(v):
        done.append(v)
        print(
            f"[{len(done):>3}/{len(plan)}] {v['id']:<22} {v['seconds']:6.1f} s  "
            f"{'ok ' if not score.failed(v) else 'BAD'} {score.describe(v)}",
            flush=True,
        )

    if args.speed:  # every set written first: the timed runs do nothing else
        folders = list(written())
        probe_before = speed_probe()
        verdicts = run.run_all(
            folders,
            workers=1,
            timeout=args.timeout,
            command=args.slides,
            env=run.child_env(saved),
            echo=echo,
        )
        probe_after = speed_probe()
        summary = {
            "speed": score.speed_figures(verdicts),
            "probe_seconds": [probe_before, probe_after],
            "generator": "tests/campaign/cases.py speed_plan",
            "seed": args.seed,
            "sets": len(verdicts),
            "cases": verdicts,
        }
        (out / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
        print()
        print(
            score.format_speed(
                verdicts, f"Speed benchmark, {len(verdicts)} sets (seed {args.seed})"
            )
        )
        print(
            f"  machine speed probe: {probe_before:.3f} s before, {probe_after:.3f} s after "
            f"(a fixed {PROBE_LOOPS:.0e}-step Python loop; this machine's CPU speed was seen to "
            "vary 2x over minutes: compare figures taken at similar probes)"
        )
        print(f"\nsummary: {out / 'summary.json'}")
        return 0

    t0 = time.perf_counter()
    verdicts = run.run_all(
        written(),
        workers=args.workers,
        timeout=args.timeout,
        command=args.slides,
        env=run.child_env(saved),
        echo=echo,
    )
    wall = time.perf_counter() - t0
    exact = [v for v in verdicts if not v["robust"]]
    robust = [v for v in verdicts if v["robust"]]
    summary = {
        "n": len(verdicts),
        "seed": args.seed,
        "classes": classes,
        "robust_share": args.robust_share,
        "spread": args.spread,
        "wall_time": wall,
        "figures": {
            "nominal": score.figures(exact),
            "robust": score.figures(robust) if robust else None,
            "all": score.figures(verdicts),
        },
        "confusion": {f"{r} | {c}": n for (r, c), n in score.confusion(verdicts)[2].items()},
        "cases": verdicts,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")

    print(f"\nConfusion matrix, all {len(verdicts)} cases (rows: truth; columns: first accepted)")
    print(score.format_confusion(verdicts))
    print()
    print(
        score.format_figures(
            summary["figures"]["nominal"],
            f"Goals, {len(exact)} cases at the design's nominal values",
        )
    )
    if robust:
        print(
            score.format_figures(
                summary["figures"]["robust"],
                f"Robust, {len(robust)} cases with nominal values spread +/-{100 * args.spread:g} %",
            )
        )
    print(score.format_figures(summary["figures"]["all"], f"All {len(verdicts)} cases"))
    print("\nFailing cases (id, truth, structure/damping, what diagnose said)")
    print(score.format_failures(verdicts))
    print(f"\nsummary: {out / 'summary.json'}  (campaign wall time {wall / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
