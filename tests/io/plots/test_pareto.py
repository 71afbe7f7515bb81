"""The Pareto figure of ``slides sweep`` (issue 25): the front's points named, the legend
clear of every point, units on both axes."""

from __future__ import annotations

import pytest

from slides.io.plots.pareto import LABELLED, axis_label, build_pareto, point_label
from slides.io.plots.style import problems
from slides.sweep.ranking import rank_sorted


def _rec(i, zd, xd, fc, status="feasible"):
    return {
        "name": f"case-{i}",
        "key": f"k{i}",
        "status": status,
        "cutoff_hz": fc,
        "z_diameter_mm": zd,
        "z_lead_mm": 10,
        "x_diameter_mm": xd,
        "x_lead_mm": 10,
    }


@pytest.fixture(scope="module")
def ranking():
    recs = [
        _rec(i, zd, xd, 30 + zd + 0.5 * xd - 0.01 * zd * xd + (i % 7))
        for i, (zd, xd) in enumerate(
            (z, x) for z in (16, 20, 25, 32, 40, 50) for x in (16, 20, 25, 32)
        )
    ]
    recs.sort(key=lambda r: -r["cutoff_hz"])
    return rank_sorted(lambda: iter(recs), top=None)


def test_the_front_is_named_and_the_legend_hides_no_point(ranking):
    fig = build_pareto(ranking, title="a study")
    assert problems(fig) == []
    ax = fig.axes[0]
    notes = [t.get_text() for t in ax.texts if " Hz" in t.get_text()]
    assert len(notes) == min(LABELLED, len(ranking.pareto))
    assert {n.split(":")[0] for n in notes} == {point_label(r) for r in ranking.pareto[:LABELLED]}
    # every label inside the axes
    fig.canvas.draw()
    box = ax.get_window_extent()
    for t in ax.texts:
        e = t.get_window_extent()
        assert e.x0 >= box.x0 - 1 and e.x1 <= box.x1 + 1


def test_axis_labels_name_the_unit():
    assert axis_label("screw_diameter_sum_mm") == "screw diameter sum [mm]"
    assert axis_label("compliance_peak_um_per_n") == "compliance peak [um/N]"
    assert axis_label("z_kxp_per_s") == "z kxp [1/s]"
    assert axis_label("z_mass_ratio") == "z mass ratio [-]"
