"""More delay never raises the tuned cut-off: the sign law of the delays.

A longer encoder delay or a slower current loop only adds phase lag to the loop, so the
best cut-off the tuner can reach cannot rise: whatever gains reach a cut-off with more
delay are also admissible with less (the margins and the peak move the other way).
The law is checked re-tuned, one delay at a time (+5 % encoder delay, -5 % current-loop
bandwidth), on the shipped designs and the study's best.

Where it fails today, the tuner is not at its optimum: the gains tuned for the design
with more delay, run on the nominal design, keep every tuning limit and give a higher
machine cut-off than the nominal tuning (the last test shows one such design). Those
cases are marked xfail(strict): they turn into failures as soon as the tuner finds the
optimum there, and the marks must then go.
"""

from __future__ import annotations

import pytest

from slides.analyses import robust as rb
from slides.analyses.explain import with_field
from slides.effects.registry import machine_from_data
from slides.io.readers.designs import load_machine
from slides.model import paths
from slides.pipeline import evaluate
from slides.pipeline.batch import evaluate_many

DESIGNS = (
    "hembrug100.yaml",
    "hembrug100-z40-8-x32-8.yaml",
    "hembrug100-z40-8-x20-8.yaml",
    "hembrug100-dsc-1k-16k.yaml",
    "examples/study-best.yaml",
)
#: (design, change) that break the law today, the tuner short of its optimum there
#: (seen 2026-12-25: +0.95 Hz, +1.06 Hz, +0.17 Hz, +0.30 Hz, +0.02 Hz, +0.09 Hz, +0.002 Hz)
KNOWN = {
    ("hembrug100-z40-8-x32-8.yaml", "z.encoder"),
    ("hembrug100-z40-8-x32-8.yaml", "z.current_loop"),
    ("hembrug100-z40-8-x32-8.yaml", "x.encoder"),
    ("hembrug100-z40-8-x32-8.yaml", "x.current_loop"),
    ("hembrug100-z40-8-x20-8.yaml", "z.current_loop"),
    ("hembrug100-dsc-1k-16k.yaml", "z.current_loop"),
    ("hembrug100-dsc-1k-16k.yaml", "x.encoder"),
}
#: the tuner's numerical tolerance on a cut-off (relative)
NOISE = 1e-5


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
    pytest.param(
        design,
        axis,
        kind,
        marks=[pytest.mark.xfail(strict=True, reason="the tuner is short of its optimum here")]
        if (design, f"{axis}.{kind}") in KNOWN
        else [],
        id=f"{design}-{axis}.{kind}",
    )
    for design in DESIGNS
    for axis in ("z", "x")
    for kind in ("encoder", "current_loop")
]


@pytest.fixture(scope="module")
def tuned(configs):
    """{(design, axis, kind): (nominal cut-off, cut-off with more delay)}, one batch."""
    keys, machines = [], []
    for design in DESIGNS:
        m = load_machine(configs / design)
        keys.append((design, None, None))
        machines.append(m)
        for axis in ("z", "x"):
            for kind in ("encoder", "current_loop"):
                keys.append((design, axis, kind))
                machines.append(_more_delay(m, axis, kind))
    res = dict(zip(keys, evaluate_many(machines), strict=True))
    return {
        k: (res[(k[0], None, None)].cutoff_hz, r.cutoff_hz) for k, r in res.items() if k[1]
    }


@pytest.mark.parametrize("design, axis, kind", CASES)
def test_more_delay_never_raises_the_cutoff(tuned, design, axis, kind):
    f0, f1 = tuned[(design, axis, kind)]
    assert f1 <= f0 * (1 + NOISE), f"{design}: {axis} {kind} +5 % delay: {f0:.3f} -> {f1:.3f} Hz"


@pytest.mark.xfail(strict=True, reason="the tuner is short of its optimum on this design")
def test_gains_tuned_with_more_delay_do_not_beat_the_nominal_tuning(configs):
    """On the nominal design, the gains tuned for +5 % z encoder delay keep every limit
    and would beat the nominal tuning: the nominal optimum is not the optimum."""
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
        and min(a.closed_loop.speed_margins.gain_margin_db, a.closed_loop.position_margins.gain_margin_db)
        >= t.gain_margin_db - 1e-6
        and a.closed_loop.peak_db <= t.max_peak_db + 1e-6
        for a in r.axes.values()
    )
    assert not (ok and r.cutoff_hz > nominal.cutoff_hz * (1 + NOISE)), (
        f"admissible gains give {r.cutoff_hz:.2f} Hz, the tuner {nominal.cutoff_hz:.2f} Hz"
    )
