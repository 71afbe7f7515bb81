"""Differential evolution over a study finds the best grid case of a small space."""

from slides.io.readers.study import load_study
from slides.io.studies import collect, run_group, search_file
from slides.sweep.search import dimensions, score


def test_search_matches_grid_optimum(tmp_path, mini_study):
    (g,) = collect([mini_study])[0]
    grid = run_group(g, tmp_path / "r", progress=False, workers=1).ranking.best
    res = search_file(mini_study, workers=1, grid_best=grid)
    assert res.best is not None
    # 8 designs: the search must find the grid's best, and visit no design twice
    assert res.best["cutoff_hz"] == grid["cutoff_hz"]
    assert res.improvement_hz == 0.0
    assert res.evaluations == res.unique_designs <= 8


def test_dimensions_and_score(mini_study):
    study, _ = load_study(mini_study)
    dims = dimensions(study)
    assert [d.kind for d in dims] == ["index", "index", "index"]
    cont = dimensions(study, continuous=True)
    assert cont[0].kind == "continuous" and cont[0].unit == "mm" and cont[0].low == 20
    assert cont[2].kind == "index"  # booleans stay discrete
    feasible = {"status": "feasible", "cutoff_hz": 50.0}
    infeasible = {"status": "infeasible", "cutoff_hz": 90.0, "z_mass_ratio_utilisation": 1.2}
    assert score(feasible) < score(infeasible) < score({"status": "failed"})
