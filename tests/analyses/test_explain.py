"""Explain a design (slides.analyses.explain, slides.stages.tuning.binding_limits)."""

from __future__ import annotations

import math

import pytest

from slides.analyses.explain import design_fields, design_with, explain, limited_by
from slides.io.readers.designs import load_machine
from slides.model.design import Gains, Machine
from slides.pipeline import evaluate
from slides.stages import tuning as tn
from slides.stages.closed_loop import closed_loop


@pytest.fixture(scope="module")
def explained(baseline):
    return explain(baseline)


def _value(cl, name: str) -> float:
    return {
        "speed_phase_margin": cl.speed_margins.phase_margin_deg,
        "speed_gain_margin": cl.speed_margins.gain_margin_db,
        "position_phase_margin": cl.position_margins.phase_margin_deg,
        "position_gain_margin": cl.position_margins.gain_margin_db,
        "peak": cl.peak_db,
    }[name]


def test_limited_by_names_a_real_limit_for_the_baseline(baseline, baseline_result):
    """The binding limit of each tuned axis is one of the tuner's limits; it holds at the
    tuned gains and fails at the reported kxp headroom, checked independently on the
    dense grid by closed_loop (not by binding_limits' own arithmetic)."""
    lb = limited_by(baseline_result)
    lim = baseline.tuning
    assert lb.cutoff_axis == baseline_result.cutoff_axis
    assert lb.kxp_axis == baseline_result.limiting_axis
    for name, a in lb.axes.items():
        b = a.binding
        assert b is not None and b.kxp is not None, a.sentence
        assert b.kxp.name in tn.LIMIT_NAMES
        assert all(v.ok for v in b.values)  # the tuned gains meet every limit
        ar = baseline_result.axes[name]
        g = ar.closed_loop.gains
        limit = {v.name: v.limit for v in b.values}[b.kxp.name]
        sign = -1.0 if b.kxp.name == "peak" else 1.0
        at = closed_loop(ar.blocks, g, omega=ar.closed_loop.omega)
        assert sign * (_value(at, b.kxp.name) - limit) >= 0
        pushed = Gains(kxp=g.kxp * b.kxp_headroom, kvp=g.kvp, tn=g.tn)
        over = closed_loop(ar.blocks, pushed, omega=ar.closed_loop.omega)
        assert sign * (_value(over, b.kxp.name) - limit) < 0
        assert not tn.within_limits(over, lim)
        assert f"{a.cutoff_hz:.1f} Hz" in a.sentence and name in a.sentence
        assert a.dynamics is not None and a.dynamics.kind
    assert lb.label == f"{lb.kxp_axis}:{lb.axes[lb.kxp_axis].limit_name}"
    assert f"{baseline_result.cutoff_hz:.1f} Hz" in lb.sentence


@pytest.mark.slow  # the module's explain() of the baseline: ~23 s
def test_top_elasticity_matches_an_independent_rerun(baseline, explained):
    """The top smooth elasticity predicts the cut-off of the design changed by explain's
    step (+5 %), evaluated on its own (pipeline.evaluate of a design built from the model
    dump, not through explain), within the tuner's smoothness goal (docs/benchmarks.md):
    10 % of the predicted change or 0.2 Hz (the elasticity is a secant over +-5 % of a
    continuous function, the exact optimum). The field is the top one explain calls smooth:
    a field flagged not smooth has a limit switch or a kink inside its step (at the baseline
    the speed-loop phase margin requirement, which binds at the optimum), and explain says
    its secant is no prediction. The printed change per +10 % extrapolates twice the
    secant's half-width; the suggestions re-evaluate +-10 % exactly (at the baseline the
    current loop's bandwidth: +0.62 Hz predicted, +0.40 Hz when last run), so that is not
    pinned here.
    """
    first = explained.sensitivities[0]
    assert all(
        abs(s.elasticity) <= abs(first.elasticity)
        for s in explained.sensitivities
        if s.elasticity is not None
    )
    top = next(s for s in explained.sensitivities if s.smooth and s.resolved)
    assert top.elasticity is not None and top.elasticity != 0.0
    fc0 = evaluate(baseline).cutoff_hz
    predicted10 = fc0 * (1.10**top.elasticity - 1.0)  # the elasticity as a power law
    assert top.cutoff_change_hz_per_10pct == pytest.approx(predicted10)
    data = baseline.model_dump()
    node = data
    *parents, last = top.field.split(".")
    for p in parents:
        node = node[int(p)] if isinstance(node, list) else node[p]
    node[last] = top.value * (1.0 + top.step)
    fc = evaluate(Machine.model_validate(data)).cutoff_hz
    predicted = fc0 * ((1.0 + top.step) ** top.elasticity - 1.0)
    tol = max(0.1 * abs(predicted), 0.2)
    assert abs((fc - fc0) - predicted) <= tol, (top.field, fc - fc0, predicted, tol)
    assert math.copysign(1, fc - fc0) == math.copysign(1, predicted)


@pytest.mark.slow  # the module's explain() of the baseline: ~23 s
def test_sensitivities_cover_every_numeric_field(baseline, explained):
    movable = {f.path for f in design_fields(baseline) if f.movable}
    listed = {s.field for s in explained.sensitivities}
    fixed = {f.path: f.why for f in explained.fixed}
    assert movable == listed | {p for p in fixed if p in movable}
    # a duty fraction alone breaks the sum of the fractions: listed, with the reason
    assert "sum to" in fixed["axes.z.duty.steps.0.fraction"]
    assert fixed["axes.z.drive.dsc"].startswith("a choice")
    assert fixed["tuning.shared_kxp"].startswith("a choice")
    s = next(s for s in explained.sensitivities if s.field == "axes.x.screw.diameter")
    assert s.value == pytest.approx(0.032) and s.unit == "m"  # SI
    # every constraint of both axes has its change; a thicker x screw changes x's
    assert len(s.constraints) == 18 and s.constraints["x.buckling"] < 0
    assert s.constraints["z.buckling"] == 0.0
    # the peak torque (the worse motor check here) does not enter the loop
    rated = next(s for s in explained.sensitivities if s.field == "axes.x.motor.peak_torque")
    assert rated.elasticity == 0.0 and rated.constraints["x.motor_torque"] < 0


@pytest.mark.slow  # the module's explain() of the baseline: ~23 s
def test_non_smooth_fields_are_flagged(explained):
    """A field whose +- designs switch an axis's binding limit is not smooth, and the
    kink names both sides."""
    for s in explained.sensitivities:
        if s.kink.startswith("-"):
            assert not s.smooth and "+5%" in s.kink
    flagged = [s for s in explained.sensitivities if not s.smooth]
    assert flagged, "the baseline has fields at a kink (tuning.position_phase_margin_deg)"


@pytest.mark.slow  # the module's explain() of the baseline: ~23 s
def test_suggestions_are_feasible_and_re_evaluated(baseline, explained):
    """Every suggestion, applied and run through the pipeline, raises the cut-off by
    what it says and keeps every constraint; they are ranked by that gain."""
    assert 1 <= len(explained.suggestions) <= 3
    fc0 = explained.machine_cutoff_hz
    gains = [g.gain_hz for g in explained.suggestions]
    assert gains == sorted(gains, reverse=True)
    for g in explained.suggestions:
        assert g.changes
        for c in g.changes:
            assert not c.field.startswith(("tuning.", "axes.z.constraints", "axes.x.constraints"))
            assert c.new_value != c.value
        res = evaluate(design_with(baseline, g))
        assert res.feasible
        assert res.cutoff_hz == pytest.approx(g.actual_cutoff_hz)
        assert res.cutoff_hz > fc0 * (1 + 1e-4)
        assert g.max_utilisation <= 1.0 + 1e-9


@pytest.mark.slow  # ~5 s: a second explain of the baseline
def test_explain_fields_glob(baseline):
    ex = explain(baseline, fields="axes.x.screw.*")
    assert ex.sensitivities and all(s.field.startswith("axes.x.screw.") for s in ex.sensitivities)


def _brute_force_levers(machine):
    """Every single lever: each part field (advised, not a model parameter) at -20, -10,
    -5, +5, +10, +20 %, every catalogue value of the screw diameters and leads, DSC on one
    axis or both, every supported clock pair, every mounting, every preload class."""
    import fnmatch

    from slides.analyses.explain import NOT_A_PART, _levers
    from slides.model import paths

    out = []
    for f in design_fields(machine):
        if not f.movable or not paths.advised(f.path):
            continue
        if any(fnmatch.fnmatchcase(f.path, g) for g in NOT_A_PART):
            continue
        entry = paths.find(f.path)
        if entry is not None and entry.series is not None and entry.series.relative_to is None:
            out += [{f.path: v} for v in entry.series.values if v != f.value]
        else:
            out += [{f.path: f.value * (1 + k)} for k in (-0.2, -0.1, -0.05, 0.05, 0.1, 0.2)]
    out += [c for kind, c in _levers(machine, []) if kind != "continuous step"]
    return out


@pytest.mark.slow  # ~1 min per design: a few hundred designs, then pairs of the best 15
@pytest.mark.parametrize("design", ["hembrug100.yaml", "examples/study-best.yaml"])
def test_top_suggestion_against_brute_force(design, configs):
    """The top suggestion reaches >= 0.98 x the best of a brute-force search over every
    single lever (above) and every pair of the 15 best singles (every pair of all levers
    would be ~10^5 designs)."""
    from slides.effects.registry import machine_from_data
    from slides.model import paths
    from slides.pipeline import evaluate_many

    baseline = load_machine(configs / design)
    explained = explain(baseline)
    singles = _brute_force_levers(baseline)
    built = []
    for c in singles:
        try:
            built.append((c, machine_from_data(paths.apply(baseline, c), source="bf")))
        except Exception:
            continue
    res = evaluate_many([m for _, m in built])
    ok = [(r.cutoff_hz, c) for (c, _), r in zip(built, res, strict=True)
          if not isinstance(r, Exception) and r.feasible and r.cutoff_hz is not None]
    ok.sort(key=lambda t: -t[0])
    best = [c for _, c in ok[:15]]
    pairs = [
        {**a, **b} for i, a in enumerate(best) for b in best[i + 1 :] if not set(a) & set(b)
    ]
    pres = evaluate_many([machine_from_data(paths.apply(baseline, c), source="bf") for c in pairs])
    top = max(
        [ok[0][0]]
        + [r.cutoff_hz for r in pres if not isinstance(r, Exception) and r.feasible and r.cutoff_hz]
    )
    got = explained.suggestions[0].actual_cutoff_hz
    print(f"\n{design}: top suggestion {got:.2f} Hz, brute force {top:.2f} Hz over {len(built)} singles, {len(pairs)} pairs")
    assert got >= 0.98 * top
