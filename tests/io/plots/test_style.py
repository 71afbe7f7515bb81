"""The picture checks themselves (slides.io.plots.style.problems) and the legend placement:
each refusal is shown on a figure made to break it, so a check that cannot fail is caught."""

from __future__ import annotations

import numpy as np

from slides.io.plots.style import finish, hz_axis, place_legend, problems, styled


def _figure(label_y="magnitude [dB]"):
    with styled() as plt:
        fig, ax = plt.subplots(figsize=(6, 4))
        f = np.geomspace(1, 1000, 200)
        ax.plot(f, -20 * np.log10(1 + f / 50), label="a curve")
        ax.set_ylabel(label_y)
        hz_axis(ax)
        return fig, ax


def test_a_clean_figure_has_no_problems():
    fig, ax = _figure()
    finish(ax)
    assert problems(fig) == []


def test_a_clipped_curve_is_refused():
    fig, ax = _figure()
    finish(ax)
    ax.set_ylim(-20, 5)  # the curve falls to about -26 dB
    assert any("leaves the axes' limits" in p for p in problems(fig))


def test_an_axis_without_a_unit_is_refused():
    fig, ax = _figure(label_y="magnitude")
    finish(ax)
    assert any("no label with a unit" in p for p in problems(fig))


def test_a_legend_over_the_data_is_refused_and_placement_avoids_it():
    with styled() as plt:
        fig, ax = plt.subplots(figsize=(6, 4))
        x = np.linspace(0, 1, 400)
        ax.plot(x, x, label="rising line")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(loc="center")  # on the diagonal
        assert any("legend covers" in p for p in problems(fig))
        place_legend(ax)
        assert problems(fig) == []


def test_a_legend_finds_headroom_when_the_data_fill_the_axes():
    with styled() as plt:
        fig, ax = plt.subplots(figsize=(5, 3.5))
        x = np.linspace(0, 4 * np.pi, 600)
        for k in range(4):  # curves through every corner and edge
            ax.plot(x, np.sin(x + k), label=f"a long legend entry number {k}")
        ax.set_xlabel("angle [rad]")
        ax.set_ylabel("value [-]")
        finish(ax)
        assert problems(fig) == []
