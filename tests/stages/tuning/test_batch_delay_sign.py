"""More delay never raises the tuned cut-off: the sign law of the delays.

A longer encoder delay or a slower current loop only adds phase lag to the loop, so the
best cut-off the tuner can reach cannot rise: whatever gains reach a cut-off with more
delay are also admissible with less (the margins and the peak move the other way).
The law is checked re-tuned, one delay at a time (+5 % encoder delay, -5 % current-loop
bandwidth), on the shipped designs and the study's best, and (slow) on 16 held-out
designs of the study's space (:func:`slides.verify.heldout.study_designs`, seed 11).

Where the law fails, the tuner is not at its optimum: the gains tuned for the design
with more delay, run on the nominal design, keep every tuning limit and give a higher
machine cut-off than the nominal tuning. Before the tuner searched from the limiting
axis's kxp limit (``batch._edges``) that was so on hembrug100-z40-8-x32-8 by 2.1 % (the
last test), and in 7 of the 20 cases here by up to 2.3 %. The tolerance is the tuner's
stated optimality, :data:`TOLERANCE` (docs/tuning.md; the goal the brute-force benchmark
checks): its remaining local misses, measured on 64 held-out cases, are up to 0.3 %.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from slides.analyses import robust as rb
from slides.analyses.explain import with_field
from slides.effects.registry import machine_from_data
from slides.io.readers.designs import load_machine
from slides.model import paths
from slides.pipeline import evaluate
from slides.pipeline.batch import evaluate_many
from slides.verify import heldout

DESIGNS = (
    "hembrug100.yaml",
    "hembrug100-z40-8-x32-8.yaml",
    "hembrug100-z40-8-x20-8.yaml",
    "hembrug100-dsc-1k-16k.yaml",
    "examples/study-best.yaml",
)
#: the tuner's stated optimality on a machine cut-off (relative; docs/tuning.md, and the
#: 0.995 goal of tests/benchmarks/bench_tuner.py against brute force)
TOLERANCE = 5e-3


def _more_delay(machine, axis: str, kind: str):
    d = machine.axis(axis).drive
    if kind == "encoder":
        return with_field(
            machine, f"axes.{axis}.drive.position_feedback_delay", d.position_feedback_delay * 1.05
        )
    return with_field(
        machine, f"axes.{axis}.drive.current_loop.bandwidth", d.current_loop.bandwidth / 1.05
    )


CASES = [
    pytest.param(design, axis, kind, id=f"{design}-{axis}.{kind}")
    for design in DESIGNS
    for axis in ("z", "x")
    for kind in ("encoder", "current_loop")
]


def _with_more_delay(named):
    """``{(name, axis, kind): (nominal cut-off, cut-off with more delay)}`` of the named
    machines ``[(name, machine)]``, each delay changed alone, all in one batch."""
    keys, machines = [], []
    for name, m in named:
        keys.append((name, None, None))
        machines.append(m)
        for axis in ("z", "x"):
            for kind in ("encoder", "current_loop"):
                keys.append((name, axis, kind))
                machines.append(_more_delay(m, axis, kind))
    res = dict(zip(keys, evaluate_many(machines), strict=True))
    return {k: (res[(k[0], None, None)].cutoff_hz, r.cutoff_hz) for k, r in res.items() if k[1]}


@pytest.fixture(scope="module")
def tuned(configs):
    """:func:`_with_more_delay` of the shipped designs."""
    return _with_more_delay([(d, load_machine(configs / d)) for d in DESIGNS])


@pytest.mark.parametrize("design, axis, kind", CASES)
def test_more_delay_never_raises_the_cutoff(tuned, design, axis, kind):
    f0, f1 = tuned[(design, axis, kind)]
    assert f1 <= f0 * (1 + TOLERANCE), (
        f"{design}: {axis} {kind} +5 % delay: {f0:.3f} -> {f1:.3f} Hz"
    )


@pytest.mark.slow
def test_more_delay_never_raises_the_cutoff_on_held_out_designs():
    """The law on 16 held-out designs (no torsion: most of those have no stable tuning
    in the study's box), 4 changes each, one batch."""
    base = load_machine(Path(__file__).resolve().parents[3] / "configs" / "hembrug100.yaml")
    designs = [d for d in heldout.study_designs(base, 30, 11) if "torsion" not in d[0]][:16]
    bad = [
        f"{k[0]} {k[1]}.{k[2]}: {f0:.3f} -> {f1:.3f} Hz"
        for k, (f0, f1) in _with_more_delay(designs).items()
        if f0 is not None and f1 is not None and f1 > f0 * (1 + TOLERANCE)
    ]
    assert len(designs) == 16 and not bad, bad


def test_gains_tuned_with_more_delay_do_not_beat_the_nominal_tuning(configs):
    """On the nominal design, the gains tuned for +5 % z encoder delay, which keep every
    limit there, do not beat the nominal tuning (they did by 2.1 % while the tuner did
    not search from z's kxp limit, which binds the machine on this design)."""
    m = load_machine(configs / "hembrug100-z40-8-x32-8.yaml")
    nominal = evaluate(m)
    other = evaluate(_more_delay(m, "z", "encoder"))
    fixed = {f"axes.{n}.controller": g for n, g in rb.gains_of(other).items()}
    r = evaluate(machine_from_data(paths.apply(m, fixed), source="test"))
    t = m.tuning
    ok = all(
        a.closed_loop.stable
        and a.closed_loop.speed_margins.phase_margin_deg >= t.speed_phase_margin_deg - 1e-6
        and a.closed_loop.position_margins.phase_margin_deg >= t.position_phase_margin_deg - 1e-6
        and min(
            a.closed_loop.speed_margins.gain_margin_db,
            a.closed_loop.position_margins.gain_margin_db,
        )
        >= t.gain_margin_db - 1e-6
        and a.closed_loop.peak_db <= t.max_peak_db + 1e-6
        for a in r.axes.values()
    )
    assert not (ok and r.cutoff_hz > nominal.cutoff_hz * (1 + TOLERANCE)), (
        f"admissible gains give {r.cutoff_hz:.2f} Hz, the tuner {nominal.cutoff_hz:.2f} Hz"
    )
