"""One look for every figure: sizes, fonts, a colour-blind-safe palette, the grid, units
on every axis, autoscaled limits with a margin, and a legend placed where it hides no data.

Every plot builds its figure inside :func:`styled` and finishes each axes with
:func:`finish`; the checks a picture test makes (:func:`problems`) read the same
figure: data inside the limits, a label with a unit on every axis, no legend over a
data point or a line's vertex.
"""

from __future__ import annotations

import re
from contextlib import contextmanager

import numpy as np

#: Okabe & Ito's palette (Color Universal Design), safe for the common colour-vision
#: deficiencies; axis z, axis x, then the rest
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
AXIS_COLORS = {"z": PALETTE[0], "x": PALETTE[1]}
RC = {
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "axes.grid.which": "both",
    "grid.alpha": 0.3,
    "axes.xmargin": 0.02,
    "axes.ymargin": 0.06,
    "legend.framealpha": 0.85,
}
#: where a legend may go inside the axes, in the order tried
LEGEND_PLACES = (
    "upper right",
    "upper left",
    "lower left",
    "lower right",
    "center left",
    "center right",
    "lower center",
    "upper center",
)
#: how many times a legend that covers data everywhere may make headroom at the top
HEADROOM = 3
#: an axis label names its unit in square brackets: "frequency [Hz]", "phase [deg]"
UNIT = re.compile(r"\[[^\]]+\]")


@contextmanager
def styled():
    """The house style (:data:`RC`, :data:`PALETTE`) for the figures built inside."""
    from cycler import cycler

    from slides.io.plots.figures import pyplot

    plt = pyplot()
    with plt.rc_context({**RC, "axes.prop_cycle": cycler(color=PALETTE)}):
        yield plt


def hz_axis(ax, which: str = "x") -> None:
    """A log-frequency axis labelled in Hz (plain numbers at 1, 2, 5 per decade, not
    powers of ten); ``which``: the x or the y axis."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis = ax.xaxis if which == "x" else ax.yaxis
    (ax.set_xscale if which == "x" else ax.set_yscale)("log")
    axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())
    (ax.set_xlabel if which == "x" else ax.set_ylabel)("frequency [Hz]")


def _data_points(ax) -> np.ndarray:
    """Every data point of ``ax`` in display coordinates: lines' vertices and scatter
    offsets (not the spans, reference lines or texts)."""
    pts = []
    for line in ax.get_lines():
        xy = np.column_stack(line.get_data()).astype(float)
        if xy.size and not _is_reference(line, ax):
            pts.append(line.get_transform().transform(xy))
    for coll in ax.collections:
        offs = coll.get_offsets()
        if len(offs) and coll.get_label() != "_span":
            pts.append(coll.get_offset_transform().transform(np.asarray(offs, float)))
    if not pts:
        return np.zeros((0, 2))
    allp = np.vstack(pts)
    return allp[np.isfinite(allp).all(axis=1)]


def _is_reference(line, ax) -> bool:
    """A horizontal or vertical reference line drawn across the axes (axhline,
    axvline): its transform mixes data and axes coordinates."""
    return line.get_transform() in (ax.get_xaxis_transform(), ax.get_yaxis_transform())


def place_legend(ax, **kw) -> None:
    """The legend where it covers no data point: the first of :data:`LEGEND_PLACES` that
    is clear; where every place covers data, the y axis gets headroom at the top (up to
    :data:`HEADROOM` times, each a fifth of the span more) for a legend at the top; else
    the legend goes below the axes. Read on the figure's final layout."""
    handles, _ = ax.get_legend_handles_labels()
    if not handles:
        return
    fig = ax.figure
    for attempt in range(HEADROOM + 1):
        fig.tight_layout()
        fig.canvas.draw()
        pts = _data_points(ax)
        renderer = fig.canvas.get_renderer()
        for loc in LEGEND_PLACES if attempt == 0 else LEGEND_PLACES[:2] + ("upper center",):
            leg = ax.legend(loc=loc, **kw)
            box = leg.get_window_extent(renderer).expanded(1.02, 1.04)
            if not _inside(pts, box).any():
                return
        y0, y1 = ax.get_ylim()
        if ax.get_yscale() == "log":
            ax.set_ylim(y0, y1 * (y1 / y0) ** 0.2)
        else:
            ax.set_ylim(y0, y1 + 0.2 * (y1 - y0))
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, **kw)


def _inside(pts, box) -> np.ndarray:
    return (
        (pts[:, 0] >= box.x0)
        & (pts[:, 0] <= box.x1)
        & (pts[:, 1] >= box.y0)
        & (pts[:, 1] <= box.y1)
    )


def finish(ax, *, legend: bool = True, **legend_kw) -> None:
    """Autoscale ``ax`` to its data with the style's margin (no fixed limits that clip a
    curve), then place its legend clear of the data."""
    ax.relim(visible_only=True)
    ax.autoscale_view()
    if legend:
        place_legend(ax, **legend_kw)


def _within(v, lo, hi) -> bool:
    tol = 1e-9 * max(abs(lo), abs(hi), 1e-300)
    return bool(v.min() >= lo - tol and v.max() <= hi + tol)


def problems(fig) -> list[str]:
    """What a picture test refuses in ``fig`` (one line each): a data point outside its
    axes' limits, an axis without a label that names a unit, a legend over a data point.
    A polar axes' radial axis is exempt from the unit rule (its rings are labelled)."""
    fig.canvas.draw()
    out = []
    renderer = fig.canvas.get_renderer()
    for i, ax in enumerate(fig.axes):
        if not ax.get_visible() or not ax.has_data():
            continue
        name = ax.get_title() or f"axes {i}"
        polar = ax.name == "polar"
        x0, x1 = sorted(ax.get_xlim())
        y0, y1 = sorted(ax.get_ylim())
        for line in ax.get_lines():
            if _is_reference(line, ax) or polar:
                continue
            x, y = (np.asarray(v, float) for v in line.get_data())
            ok = np.isfinite(x) & np.isfinite(y)
            if ok.any() and not (_within(x[ok], x0, x1) and _within(y[ok], y0, y1)):
                out.append(f"{name}: line {line.get_label()!r} leaves the axes' limits")
        if not polar:
            if not UNIT.search(ax.get_ylabel() or ""):
                out.append(f"{name}: the y axis has no label with a unit ({ax.get_ylabel()!r})")
            # a shared x axis is labelled once, under the lowest of its axes
            xl = [a.get_xlabel() for a in ax.get_shared_x_axes().get_siblings(ax)]
            if not any(UNIT.search(t or "") for t in xl):
                out.append(f"{name}: the x axis has no label with a unit ({ax.get_xlabel()!r})")
        leg = ax.get_legend()
        if leg is not None:
            box = leg.get_window_extent(renderer)
            inside_axes = ax.get_window_extent(renderer)
            if box.overlaps(inside_axes):
                n = int(np.count_nonzero(_inside(_data_points(ax), box)))
                if n:
                    out.append(f"{name}: the legend covers {n} data point(s)")
    return out
