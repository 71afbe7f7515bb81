"""The Pareto front of a ranking (``slides sweep``: ``pareto.png``)."""

from __future__ import annotations

from pathlib import Path

from slides.io.plots.figures import save_figure
from slides.io.plots.style import PALETTE, finish, place_legend, styled

#: front points labelled with their design (the rest of a long front is not)
LABELLED = 10


#: a field name's unit suffix -> the unit shown on the axis
SUFFIX_UNITS = (
    ("_um_per_n", "um/N"),
    ("_kvp", "N m s/rad"),
    ("_hours", "h"),
    ("_km", "km"),
    ("_per_s", "1/s"),
    ("_hz", "Hz"),
    ("_mm", "mm"),
    ("_ms", "ms"),
    ("_kg", "kg"),
    ("_n", "N"),
)


def axis_label(field: str) -> str:
    """``screw_diameter_sum_mm`` -> ``screw diameter sum [mm]`` (``[-]`` without a unit
    suffix: a ratio or a utilisation)."""
    for suffix, unit in SUFFIX_UNITS:
        if field.endswith(suffix):
            return f"{field[: -len(suffix)].replace('_', ' ')} [{unit}]"
    return f"{field.replace('_', ' ')} [-]"


def point_label(rec: dict) -> str:
    """A short name for a front point: its screws (``z40-10 x20-10``) where the record
    has them, else its name."""
    try:
        z = f"z{float(rec['z_diameter_mm']):g}-{float(rec['z_lead_mm']):g}"
        x = f"x{float(rec['x_diameter_mm']):g}-{float(rec['x_lead_mm']):g}"
    except (KeyError, TypeError, ValueError):
        return str(rec.get("name", "?"))
    return f"{z} {x}"


def build_pareto(ranking, *, title: str):
    """The figure of :func:`pareto_plot` (not saved)."""
    from slides.sweep.ranking import objective_value

    with styled() as plt:
        fig, ax = plt.subplots(figsize=(8, 5.2))
        obj = ranking.objective
        n = ranking.counts
        x, y = ranking.points["feasible"]
        ax.scatter(x, y, s=10, color="0.6", label=f"feasible ({n['feasible']})")
        xi, yi = ranking.points["infeasible"]
        if len(xi):
            ax.scatter(
                xi,
                yi,
                s=12,
                marker="x",
                color=PALETTE[1],
                alpha=0.5,
                label=f"infeasible ({n['infeasible']})",
            )
        px, py = ranking.points["pareto"]
        if len(px):
            ax.step(px, py, where="post", color=PALETTE[0], lw=1.5)
            ax.scatter(px, py, s=28, color=PALETTE[0], zorder=3, label=f"Pareto front ({len(px)})")
        # the front's first points labelled with their design, up and left of each point:
        # no design lies there (it would dominate the point)
        notes = []
        for rec in ranking.pareto[:LABELLED]:
            v = objective_value(rec, obj)
            if v is None or rec.get("cutoff_hz") is None:
                continue
            notes.append(
                ax.annotate(
                    f"{point_label(rec)}: {rec['cutoff_hz']:.1f} Hz",
                    (v, rec["cutoff_hz"]),
                    xytext=(-5, 4),
                    textcoords="offset points",
                    ha="right",
                    va="bottom",
                    fontsize=7,
                    color=PALETTE[0],
                )
            )
        ax.set_xlabel(
            f"{axis_label(obj)} ({'lower' if ranking.sense == 'min' else 'higher'} is better)"
        )
        ax.set_ylabel("machine cut-off [Hz]")
        ax.set_title(title)
        if not n["feasible"]:
            ax.text(
                0.5, 0.5, "no feasible design", transform=ax.transAxes, ha="center", fontsize=14
            )
        finish(ax, legend=False)
        _room_for(ax, notes)
        place_legend(ax)
        return fig


def _room_for(ax, notes) -> None:
    """Widen the x axis to the left until every label lies inside the axes."""
    fig = ax.figure
    for _ in range(3):
        fig.canvas.draw()
        box = ax.get_window_extent()
        left = min((n.get_window_extent().x0 for n in notes), default=box.x0)
        if left >= box.x0:
            return
        x0, x1 = ax.get_xlim()
        per_px = (x1 - x0) / box.width
        ax.set_xlim(x0 - (box.x0 - left + 4) * per_px, x1)


def pareto_plot(ranking, path: Path, *, title: str) -> Path:
    """Feasible designs (grey), the Pareto front (line, its first :data:`LABELLED`
    points named) and infeasible designs (x), every one of them, from the ranking's
    point arrays; the legend where it hides no point."""
    return save_figure(build_pareto(ranking, title=title), path)
