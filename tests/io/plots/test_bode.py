"""The Bode figure of ``slides run --plot`` (issue 25: both loops' magnitude and phase,
nothing clipped, the margins marked), inspected as a figure."""

from __future__ import annotations

import numpy as np
import pytest

from slides.io.plots.bode import build_bode, phase_crossover
from slides.io.plots.style import problems


@pytest.fixture(scope="module")
def fig(baseline_result):
    return build_bode(baseline_result)


def test_the_figure_passes_the_picture_checks(fig):
    assert problems(fig) == []


def test_both_loops_magnitude_and_phase_of_both_axes(fig):
    closed_mag, open_mag, closed_ph, open_ph = fig.axes
    labels = [ln.get_label() for ln in closed_mag.get_lines()]
    for axis in ("z", "x"):
        assert any(lab.startswith(f"{axis} position loop") for lab in labels)
        assert f"{axis} speed loop" in labels
    # the phase of every loop unwrapped: no step larger than 180 deg between points
    for ax in (closed_ph, open_ph):
        for line in ax.get_lines():
            y = np.asarray(line.get_ydata(), float)
            if y.size > 2:
                assert np.max(np.abs(np.diff(y))) <= 180.0 + 1e-9


def test_the_margins_are_marked_where_the_closed_loop_reads_them(fig, baseline_result):
    _, open_mag, _, open_ph = fig.axes
    marks = [ln for ln in open_mag.get_lines() if ln.get_marker() == "o"]
    for name, a in baseline_result.axes.items():
        cl = a.closed_loop
        for m in (cl.position_margins, cl.speed_margins):
            # a crossover marker at 0 dB at the crossover the margins report
            assert any(
                abs(ln.get_xdata()[0] / m.crossover_hz - 1) < 1e-9 and ln.get_ydata()[0] == 0.0
                for ln in marks
            ), (name, m.crossover_hz)
        # the phase-margin bar spans the reported phase margin
        bars = [ln for ln in open_ph.get_lines() if len(ln.get_xdata()) == 2]
        pm = cl.position_margins.phase_margin_deg
        assert any(abs(abs(np.diff(ln.get_ydata())[0]) - pm) < 0.5 for ln in bars), pm


def test_the_phase_crossover_sets_the_gain_margin(baseline_result):
    cl = baseline_result.axes["z"].closed_loop
    f180, mag = phase_crossover(cl.omega, cl.position_open)
    assert -mag == pytest.approx(cl.position_margins.gain_margin_db, abs=0.05)
