"""The guaranteed cut-off (slides.analyses.robust) and tolerances as design data.

The search is checked against an independent reference minimum:
2000 machines drawn uniformly in the box, every corner, and a multistart local search
(scipy's bounded Powell from the five best of those), on the baseline and on the study's
best design (results/study-screw-lead rank 1). The guarantee must not lie above the
reference and lie within 2 % of it.
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from slides.analyses import robust as rb
from slides.cli import app
from slides.errors import ValidationError
from slides.io.readers.designs import load_box, load_machine, load_tolerances, load_with_box
from slides.model import tolerances as tol
from slides.pipeline import evaluate
from slides.pipeline.batch import evaluate_many

ROOT = Path(__file__).resolve().parents[2]
BEST = ROOT / "configs" / "examples" / "study-best.yaml"
runner = CliRunner()


# --------------------------------------------------------------------------- tolerances
def test_band_forms_parse_to_si():
    rules = tol.parse(
        {
            "axes.*.stiffness.nut.stiffness": {"minus": "20 %", "plus": "10 %", "source": "s"},
            "axes.z.masses.slide": "3 %",
            "axes.*.drive.position_feedback_delay": {"minus": "0 s", "plus": "0.2 ms"},
            "axes.x.masses.slide": "2 kg",
        }
    )
    bands = {r.pattern: r.band for r in rules}
    assert bands["axes.*.stiffness.nut.stiffness"] == tol.Band(0.2, 0.1, True, "s")
    assert bands["axes.z.masses.slide"] == tol.Band(0.03, 0.03, True)
    d = bands["axes.*.drive.position_feedback_delay"]
    assert not d.relative and d.minus == 0.0 and d.plus == pytest.approx(2e-4)
    assert bands["axes.x.masses.slide"] == tol.Band(2.0, 2.0, False)
    assert tol.parse("none") is None


@pytest.mark.parametrize(
    "section, says",
    [
        ({"axes.*.stifness.nut": "5 %"}, "names no design field"),
        ({"axes.z.masses.slide": {"minus": "5 %", "plus": "1 kg"}}, "both in %"),
        ({"axes.z.masses.slide": {"minus": "5 %"}}, "expected {minus"),
        ({"axes.z.masses.slide": "-2 kg"}, ">= 0"),
        ({"axes.z.masses.slide": "150 %"}, "below 100 %"),
        ({"axes.z.masses.slide": "5 m"}, "kg"),
        ({"name": "5 %"}, "under axes"),
        ([1, 2], "expected a mapping"),
    ],
)
def test_bad_bands_are_one_line_errors(section, says):
    with pytest.raises(ValidationError) as err:
        tol.parse(section, source="d.yaml")
    assert says in err.value.line() and "\n" not in err.value.line()


def test_resolve_on_the_design(configs):
    m = load_machine(configs / "hembrug100.yaml")
    box = tol.resolve(m, tol.parse({"axes.*.masses.slide": "3 %", "axes.z.masses.slide": "1 kg"}))
    by = {t.field: t for t in box}
    assert by["axes.x.masses.slide"].low == pytest.approx(119 * 0.97)
    assert (by["axes.z.masses.slide"].low, by["axes.z.masses.slide"].high) == (348.0, 350.0)
    with pytest.raises(ValidationError, match="names no numeric field"):
        tol.resolve(m, tol.parse({"axes.z.screw.root_diameter": "1 %"}))  # unset in the design


def test_defaults_name_their_sources(configs):
    m = load_machine(configs / "hembrug100.yaml")
    box = tol.resolve(m, tol.DEFAULTS)
    # the field catalogue's bands: screw lead (ISO 3408-3), nut and bearing rigidity, damping
    assert {t.field.split(".", 2)[2] for t in box} == {
        "screw.lead",
        "stiffness.nut.stiffness",
        "stiffness.bearings",
        "stiffness.damping_per_nut_stiffness",
    }
    assert len(box) == 8 and all(t.source for t in box)
    assert all(t.low < t.value < t.high for t in box)


def test_design_file_section_defaults_and_none(tmp_path, configs):
    # the nominal design never reads the section; without one, --robust takes the defaults
    assert load_tolerances(configs / "hembrug100.yaml") is tol.DEFAULTS
    off = tmp_path / "off.yaml"
    off.write_text(f"extends: {configs / 'hembrug100.yaml'}\ntolerances: none\n")
    assert load_tolerances(off) is None
    assert load_box(off, load_machine(off)) == ()
    assert load_machine(off) == load_machine(configs / "hembrug100.yaml").model_copy(
        update={"name": load_machine(off).name}
    )
    assert load_with_box(BEST) == (load_machine(BEST), load_box(BEST, load_machine(BEST)))
    fields = {t.field for t in load_box(BEST, load_machine(BEST))}
    assert "axes.z.stiffness.damping_per_nut_stiffness" in fields
    assert "axes.x.stiffness.damping_per_nut_stiffness" not in fields


# --------------------------------------------------------------------------- the search
def _brute(f, n, samples=4000, seed=0):
    rng = np.random.default_rng(seed)
    pts = np.vstack([rng.random((samples, n)), np.array(list(itertools.product((0.0, 1.0), repeat=n)))])
    return float(np.min(f(pts)[:, 0]))


@pytest.mark.parametrize(
    "name, fun",
    [
        ("corner", lambda u: (u @ np.array([1.0, -2.0, 0.5, 0.0]))[:, None]),
        ("interior", lambda u: (((u - np.array([0.3, 0.7, 0.5, 0.9])) ** 2).sum(1) - 1.0)[:, None]),
        # a valley along a diagonal: no single field's ends show it
        ("valley", lambda u: (-np.exp(-30 * (u[:, 0] - u[:, 1]) ** 2) + 0.1 * u[:, 2])[:, None]),
    ],
)
def test_search_min_not_above_brute_force(name, fun):
    [(v, u)], n_eval, _ = rb.search_min(fun, 4)
    ref = _brute(fun, 4)
    assert v <= ref + 1e-3 * max(1.0, abs(ref)), (name, v, ref)
    assert fun(u[None])[0, 0] == pytest.approx(v)
    assert n_eval < 4000


# --------------------------------------------------------------------------- the figures
def _small_box(machine):
    return tol.resolve(
        machine,
        tol.parse({"axes.z.stiffness.nut.stiffness": {"minus": "20 %", "plus": "10 %"}, "axes.z.masses.slide": "3 %"}),
    )


@pytest.mark.slow  # ~6 s: two slides run --robust on a one-field box
def test_robust_cli_json_fields(tmp_path, configs):
    d = tmp_path / "small.yaml"
    d.write_text(
        f"extends: {configs / 'hembrug100.yaml'}\n"
        "tolerances:\n  axes.z.stiffness.nut.stiffness: {minus: 20 %, plus: 10 %}\n"
    )
    res = runner.invoke(app, ["run", str(d), "--robust", "--json"])
    assert res.exit_code == 0, res.output
    r = json.loads(res.output)["robust"]
    nominal = evaluate(load_machine(configs / "hembrug100.yaml")).cutoff_hz
    assert r["nominal_cutoff_hz"] == pytest.approx(nominal)
    assert [t["field"] for t in r["tolerances"]] == ["axes.z.stiffness.nut.stiffness"]
    assert {"field", "low", "high"} <= set(r["tolerances"][0])
    rt, ng = r["retuned"], r["nominal_gains"]
    assert 0 < rt["cutoff_hz"] <= nominal + 1e-9
    assert set(rt["worst_at"]) == {"axes.z.stiffness.nut.stiffness"}
    assert isinstance(ng["stable"], bool) and isinstance(ng["violations"], list)
    assert ng["cutoff_hz"] <= nominal + 1e-9
    # the worst machine, re-evaluated on its own, has the reported cut-off
    machine = load_machine(d)
    worst = rb.machines_at(machine, (), np.zeros((1, 0)), extra=rt["worst_at"])[0]
    assert evaluate(worst).cutoff_hz == pytest.approx(rt["cutoff_hz"], rel=1e-9)
    text = runner.invoke(app, ["run", str(d), "--robust"])
    assert "guaranteed cut-off over the tolerances (1 field)" in text.output


def test_nominal_gains_are_the_nominal_tuning(configs):
    m = load_machine(configs / "hembrug100.yaml")
    base = evaluate(m)
    ng = rb.nominal_gains(m, _small_box(m), rb.gains_of(base))
    for n, a in base.axes.items():
        g = a.closed_loop.gains
        assert ng.gains[n] == {"kxp": g.kxp, "kvp": g.kvp, "tn": g.tn}
    # each limit's worst over the box is no better than at the nominal machine
    for c in ng.limits:
        if c.name.endswith("peak_db"):
            assert c.worst >= c.nominal - 1e-9
        else:
            assert c.worst <= c.nominal + 1e-9


# --------------------------------------------------------------------------- the reference
SIX = {
    "axes.*.stiffness.nut.stiffness": {"minus": "20 %", "plus": "10 %"},
    "axes.*.masses.slide": "3 %",
    "axes.z.stiffness.damping_per_nut_stiffness": "30 %",
    "axes.z.drive.position_feedback_delay": {"minus": "0 %", "plus": "10 %"},
}


def _reference(machine, box, f, samples=2000, seed=1):
    """min of ``f`` (u -> values) from uniform samples, every corner and Powell from the
    three best points (scipy, independent of the search under test)."""
    from scipy.optimize import minimize

    n = len(box)
    rng = np.random.default_rng(seed)
    pts = np.vstack([rng.random((samples, n)), np.array(list(itertools.product((0.0, 1.0), repeat=n)))])
    vals = f(pts)
    best = float(vals.min())
    for i in np.argsort(vals)[:3]:
        r = minimize(
            lambda u: float(f(np.clip(u, 0, 1)[None])[0]),
            pts[i],
            method="Powell",
            bounds=[(0.0, 1.0)] * n,
            options={"maxfev": 60, "xtol": 1e-3, "ftol": 1e-6},
        )
        best = min(best, float(r.fun))
    return best


def _retuned_cutoffs(machine, box):
    def f(points):
        res = []
        ms = rb.machines_at(machine, box, points)
        for a in range(0, len(ms), 256):
            res.extend(evaluate_many(ms[a : a + 256]))
        return np.array([0.0 if isinstance(r, Exception) or r.cutoff_hz is None else r.cutoff_hz for r in res])

    return f


#: History: until 2026-12-25 the tuner had a pit in the study-best box (u = 0.239, 0.440,
#: 0.494, 0.983, 0.415, 0.994 in the fields of SIX: 82.75 Hz, where moving any single
#: field gave 88-92 Hz and a neighbour's gains, run there, kept every limit and gave
#: 90.42 Hz; the pool's 7 kvp places missed the ridge below a knife edge), and at the
#: baseline box the uniform sample found a machine 0.08 % below the search's. Both tests
#: below were strict xfails then; with the finer pool and the kxp-limit start
#: (docs/tuning.md) the machine gives 90.42 Hz and both hold.

_REFERENCES: dict = {}


def _retuned_reference(design, configs):
    """(guarantee, reference) of the retuned figure, computed once per design."""
    if design not in _REFERENCES:
        m = load_machine(configs / design)
        box = tol.resolve(m, tol.parse(SIX))
        assert len(box) == 6
        got = rb.retuned(m, box)
        ref = _reference(m, box, _retuned_cutoffs(m, box))
        print(f"\n{design}: guarantee {got.value:.3f} Hz, reference {ref:.3f} Hz, {got.evaluations} machines")
        _REFERENCES[design] = (got.value, ref)
    return _REFERENCES[design]


@pytest.mark.slow
@pytest.mark.parametrize(
    "design",
    [
        "hembrug100.yaml",
        "examples/study-best.yaml",
    ],
)
def test_guarantee_within_2_percent_of_reference(design, configs):
    got, ref = _retuned_reference(design, configs)
    assert got >= 0.98 * ref
    assert got <= 1.02 * ref


@pytest.mark.slow
@pytest.mark.parametrize("design", ["hembrug100.yaml", "examples/study-best.yaml"])
def test_guarantee_not_above_reference(design, configs):
    """The search finds a machine at least as low as the reference's (it is a guarantee:
    a worst case above one the sample found would promise too much)."""
    got, ref = _retuned_reference(design, configs)
    assert got <= ref + 1e-9 * ref


@pytest.mark.slow
@pytest.mark.parametrize("design", ["hembrug100.yaml", "examples/study-best.yaml"])
def test_nominal_gains_against_reference_minimum(design, configs):
    """The worst cut-off among stable machines under the nominal gains (no tuner in the
    loop), against the same reference."""
    m = load_machine(configs / design)
    box = tol.resolve(m, tol.parse(SIX))
    base = evaluate(m)
    ng = rb.nominal_gains(m, box, rb.gains_of(base))
    fixed = {f"axes.{n}.controller": g for n, g in rb.gains_of(base).items()}

    def stable_cut(points):
        out = []
        for r in evaluate_many(rb.machines_at(m, box, points, extra=fixed)):
            ok = not isinstance(r, Exception) and all(a.closed_loop.stable for a in r.axes.values())
            out.append(r.cutoff_hz if ok and r.cutoff_hz is not None else math.inf)
        return np.array(out)

    ref = _reference(m, box, stable_cut)
    print(f"\n{design}: nominal gains {ng.cutoff_hz:.3f} Hz, reference {ref:.3f} Hz")
    assert ng.stable
    assert ng.cutoff_hz <= ref + 1e-9 * ref
    assert ng.cutoff_hz >= 0.98 * ref
