"""The cutting figures (issue 25): the disturbance plot marks the true maximum with its
value; the polar plot's rings are labelled in um; the figures the lobes, spindle and
disturbance commands build pass the picture checks."""

from __future__ import annotations

import re

import numpy as np
import pytest
from typer.testing import CliRunner

from slides.analyses.disturbance import machine_disturbance
from slides.analyses.tracking import track_axis
from slides.cli import app
from slides.io.plots.cutting import build_disturbance, build_tracking
from slides.io.plots.style import problems


@pytest.fixture(scope="module")
def dist(baseline_result):
    return machine_disturbance(baseline_result, point="slide")["z"]


def test_disturbance_marks_the_true_maximum_with_its_value(dist):
    fig = build_disturbance([("baseline", dist)])
    assert problems(fig) == []
    mag = fig.axes[0]
    marks = [ln for ln in mag.get_lines() if "maximum" in ln.get_label()]
    assert len(marks) == 1
    f, db = marks[0].get_xdata()[0], marks[0].get_ydata()[0]
    grid_db = 20 * np.log10(np.abs(dist.compliance))
    # the marked point is the curve's global maximum (refined between grid points: at
    # least the grid's largest value, within 0.1 dB of it), at the grid maximum's place
    assert grid_db.max() - 1e-9 <= db <= grid_db.max() + 0.1
    i = int(np.argmax(grid_db))
    assert dist.frequency_hz[i - 1] <= f <= dist.frequency_hz[i + 1]
    value = float(re.search(r"maximum ([0-9.eE+-]+) um/N", marks[0].get_label()).group(1))
    assert value == pytest.approx(10 ** (db / 20) * 1e6, rel=2e-3)


def test_tracking_rings_are_labelled_in_um(baseline_result):
    res = track_axis(
        baseline_result.axes["z"], radius=5e-3, eccentricity=100e-6, spindle_speed=188.0
    )
    fig = build_tracking([res])
    assert problems(fig) == []
    pol = fig.axes[0]
    labels = [t.get_text() for t in pol.get_yticklabels() if t.get_text()]
    assert "R" in labels and sum(lab.endswith(" um") for lab in labels) >= 3
    # each ring stands for its deviation: plotted radius R + k (r - R)
    k = 0.25 * 5e-3 / 100e-6
    for r, lab in zip(pol.get_yticks(), pol.get_yticklabels(), strict=True):
        text = lab.get_text()
        if text.endswith(" um"):
            assert r * 1e-6 == pytest.approx(5e-3 + k * float(text[:-3]) * 1e-6, rel=1e-9)


@pytest.fixture
def captured(monkeypatch):
    """The figures a command builds, taken at the save (nothing is written)."""
    from slides.io.plots import cutting

    figs = []

    def keep(fig, path, **_):
        figs.append(fig)
        return path

    monkeypatch.setattr(cutting, "save_figure", keep)
    return figs


@pytest.mark.parametrize(
    "command",
    [
        ["lobes", "hembrug100.yaml"],
        ["spindle", "hembrug100.yaml"],
        ["disturbance", "hembrug100.yaml", "--axis", "x"],
    ],
)
def test_the_cutting_commands_figures_pass_the_picture_checks(command, captured, configs, tmp_path):
    args = [command[0], str(configs / command[1]), *command[2:], "--plot", str(tmp_path / "f.png")]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.output
    assert len(captured) == 1
    assert problems(captured[0]) == []
