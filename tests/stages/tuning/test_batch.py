"""Tuning many designs in one vectorised pass equals tuning them one at a time.

The batch runs every design's search steps as one array evaluation; its results must
be the one-at-a-time tuner's: the same gains and cut-offs (to rounding), the same
feasibility, reasons and evaluation counts. The designs are a
spread of ``configs/study-screw-lead.yaml`` (both clock pairs, DSC off and on, feasible
and infeasible), plus designs with limits no gain set meets (no stable tuning), with an
independent kxp, and with a tighter peak limit, so one batch mixes gain grids, hold
placements and limits.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slides import pipeline
from slides.io.readers.study import load_study
from slides.model.design import Machine
from slides.stages import tuning as tn
from slides.sweep.study import generate

ROOT = Path(__file__).resolve().parents[3]
STUDY = ROOT / "configs" / "study-screw-lead.yaml"


def _variant(machine: Machine, name: str, **tuning) -> Machine:
    data = machine.model_dump()
    data["name"] = f"{machine.name}-{name}"
    data["tuning"].update(tuning)
    return Machine.model_validate(data)


@pytest.fixture(scope="module")
def study_machines():
    """32 spread study cases and 8 variants with other limits (40 designs)."""
    study, base = load_study(STUDY)
    cases = [c.machine for c in generate(study, base) if c.machine is not None]
    picked = cases[:: len(cases) // 32][:32]
    extra = []
    for i, m in enumerate(picked[:8]):
        if i < 3:  # no gain set meets these limits: no stable tuning
            extra.append(_variant(m, "strict", speed_phase_margin_deg=89.0))
        elif i < 6:
            extra.append(_variant(m, "own-kxp", shared_kxp=False))
        else:
            extra.append(_variant(m, "flat", max_peak_db=0.1))
    return picked + extra


@pytest.fixture(scope="module")
def problems(study_machines):
    out = []
    for m in study_machines:
        built = pipeline.axis_model(m, "z"), pipeline.axis_model(m, "x")
        out.append(({"z": built[0].blocks, "x": built[1].blocks}, m.tuning))
    return out


def _axes(mt: tn.MachineTuning):
    return {n: (t.gains, t.cutoff_hz, t.reason) for n, t in mt.axes.items()}


def _check_same(single: tn.MachineTuning, batch: tn.MachineTuning, where: str) -> None:
    assert batch.reason == single.reason, where
    assert batch.limiting_axis == single.limiting_axis, where
    if single.shared_kxp is None:
        assert batch.shared_kxp is None, where
    else:
        np.testing.assert_allclose(batch.shared_kxp, single.shared_kxp, rtol=1e-9, err_msg=where)
    for n, t in single.axes.items():
        b = batch.axes[n]
        assert b.reason == t.reason, where
        assert (b.gains is None) == (t.gains is None), where  # the same feasibility
        if t.gains is None:
            continue
        for g in ("kxp", "kvp", "tn"):
            np.testing.assert_allclose(
                getattr(b.gains, g), getattr(t.gains, g), rtol=1e-9, err_msg=f"{where} {n} {g}"
            )
        assert abs(b.cutoff_hz - t.cutoff_hz) <= 1e-9 * t.cutoff_hz, where
        assert b.evaluations == t.evaluations, where


@pytest.mark.slow  # ~12 s: every design of a study tuned twice
def test_batch_tuning_equals_one_at_a_time_over_a_study(study_machines, problems):
    # nothing is kept between calls: each design alone, then all of them in one batch
    single = [tn.tune_machine(b, lim) for b, lim in problems]
    batch = tn.tune_machines(problems)
    assert len(batch) == len(single) == 40
    for m, s, b in zip(study_machines, single, batch, strict=True):
        _check_same(s, b, m.name)
    reasons = [t.reason for mt in single for t in mt.axes.values()]
    # the spread holds what it should: tuned axes and axes with no stable tuning
    assert any(r == "tuned" for r in reasons)
    assert sum(r.startswith("no stable tuning") for r in reasons) >= 3
    assert {mt.reason for mt in single} >= {"shared kxp", "independent kxp"}


def test_a_small_memory_budget_splits_the_work_not_the_results(problems):
    # a budget of 1 MiB cuts every vectorised step into many chunks of rows
    few = problems[:6] + problems[-3:]
    default = tn.tune_machines(few)
    tight = tn.tune_machines(few, memory_budget=2**20)
    for i, (a, b) in enumerate(zip(default, tight, strict=True)):
        _check_same(a, b, f"design {i}")


def test_batch_size_follows_the_memory_budget_not_the_study():
    assert tn.batch_size() == min(tn.MAX_BATCH, tn.MEMORY_BUDGET // 2 // tn.DESIGN_BYTES)
    assert tn.batch_size(2**20) == 1
    assert tn.batch_size(64 * 2**20) < tn.batch_size(256 * 2**20) <= tn.MAX_BATCH
    assert tn.batch_size(2**40) == tn.MAX_BATCH


def test_tune_axes_equals_tune_axis(problems):
    axes = [(d["x"], lim) for d, lim in problems[::8]]
    alone = [tn.tune_axis(b, lim) for b, lim in axes]
    together = tn.tune_axes(axes)
    for a, b in zip(alone, together, strict=True):
        assert (a.gains, a.cutoff_hz, a.reason, a.evaluations) == (
            b.gains,
            b.cutoff_hz,
            b.reason,
            b.evaluations,
        )


def test_a_failing_design_fails_alone(problems):
    # a search whose arithmetic raises gets its own exception; the others are tuned
    good = problems[:2]
    bad_blocks = {n: _Exploding(b) for n, b in problems[2][0].items()}
    out = tn.tune_machines([good[0], (bad_blocks, problems[2][1]), good[1]], return_exceptions=True)
    assert isinstance(out[1], ZeroDivisionError)
    for got, (b, lim) in zip((out[0], out[2]), good, strict=True):
        _check_same(tn.tune_machine(b, lim), got, "neighbour of a failure")
    with pytest.raises(ZeroDivisionError):
        tn.tune_machines([good[0], (bad_blocks, problems[2][1])])


class _Exploding:
    """Loop blocks whose plant cannot be evaluated (stands in for a model failure)."""

    def __init__(self, blocks):
        self._b = blocks

    def __getattr__(self, name):
        return getattr(self._b, name)

    def precompute(self, s):
        raise ZeroDivisionError("plant")


def test_evaluate_many_equals_evaluate(study_machines):
    # the pipeline's batch twin: the same records, designs with no stable tuning among them
    from slides.sweep.evaluate import flatten

    machines = study_machines[::9] + study_machines[-3:-1]
    many = pipeline.evaluate_many(machines)
    for m, got in zip(machines, many, strict=True):
        assert flatten(m, got) == flatten(m, pipeline.evaluate(m)), m.name


def test_designs_that_share_an_axis_share_its_search():
    # the study varies the x screw with z unchanged: one batch holds the z axis once (one
    # pool and one own search), the two x axes apart
    study, base = load_study(STUDY)
    cases = [c for c in generate(study, base) if c.machine is not None]
    by = {}
    for c in cases[:200]:
        z = c.machine.axes.z
        key = (z.screw.diameter, z.screw.lead, z.drive.speed_clock, z.drive.dsc)
        by.setdefault(key, []).append(c.machine)
    group = next(g for g in by.values() if len({m.axes.x.screw.diameter for m in g}) > 1)
    a, b = (
        group[0],
        next(m for m in group if m.axes.x.screw.diameter != group[0].axes.x.screw.diameter),
    )
    problems = [pipeline.tuning_problem(m) for m in (a, b)]
    bank, designs = tn.batch.gain_bank(problems)
    assert len(bank) == 3
    assert designs[0][0] == designs[1][0] and designs[0][1] != designs[1][1]
    # the shared axis is tuned alone as in each design alone (the same own search)
    together = tn.tune_machines(problems)
    for p, t in zip(problems, together, strict=True):
        _check_same(tn.tune_machine(*p), t, "shared z")


def test_a_row_reads_the_same_alone_and_among_many(problems):
    # numpy's complex product is not bitwise commutative, and an operator with a large
    # temporary on its right swaps the operands: a bank's row, and a closed loop, must
    # read the same in a chunk of one row as in a chunk of many (here > 256 KiB)
    from slides.model.design import Gains
    from slides.stages.closed_loop import closed_loops, default_omega
    from slides.stages.tuning.bank import Bank
    from slides.stages.tuning.grid import AxisPieces

    axes = [d[n] for d, _ in problems[:8] for n in ("z", "x")]
    lim = problems[0][1]
    pieces = [AxisPieces.on(b, default_omega(b)) for b in axes]
    bank = Bank(pieces, [lim] * len(axes), tn.MEMORY_BUDGET, dtype=complex)
    rng = np.random.default_rng(3)
    ax = rng.integers(0, len(axes), 64)
    j = np.array([tn.rigid_inertia(axes[a]) for a in ax])
    kvp = 2 * np.pi * j * np.exp(rng.uniform(np.log(20.0), np.log(120.0), ax.size))
    tns = np.exp(rng.uniform(np.log(2e-3), np.log(2e-2), ax.size))
    many = bank._limits(ax, kvp, tns)
    assert many.g.nbytes > 2**18
    for r in (0, 17, 63):
        one = bank._limits(ax[r : r + 1], kvp[r : r + 1], tns[r : r + 1])
        assert np.array_equal(one.g[0], many.g[r]) and np.array_equal(one.h[0], many.h[r])
        assert one.kup[0] == many.kup[r]
    # closed loops of one loop setting (the clocks and DSC of the first axis), many at once
    key = lambda b: (b.speed_period, b.position_period, b.dsc)  # noqa: E731
    same = [r for r in range(ax.size) if key(axes[ax[r]]) == key(axes[ax[0]])][:12]
    gains = [Gains(kxp=60.0, kvp=float(kvp[r]), tn=float(tns[r])) for r in same]
    blocks = [axes[ax[r]] for r in same]
    assert len(blocks) >= 4
    together = closed_loops(blocks, gains)
    for b, g, c in zip(blocks, gains, together, strict=True):
        alone = closed_loops([b], [g])[0]
        assert np.array_equal(alone.position_frf, c.position_frf) and alone.cutoff_hz == c.cutoff_hz
