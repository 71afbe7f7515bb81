"""The Pareto front of a ranking (``slides sweep``: ``pareto.png``)."""

from __future__ import annotations

from pathlib import Path

from slides.io.plots.figures import pyplot, save_figure


def pareto_plot(ranking, path: Path, *, title: str) -> Path:
    """Feasible designs (grey), Pareto front (line) and infeasible designs (x), every
    one of them, from the ranking's point arrays."""
    from slides.sweep.ranking import objective_value

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.8))
    obj = ranking.objective
    n = ranking.counts
    # every design's point (the ranking's arrays: the records of the top designs only)
    x, y = ranking.points["feasible"]
    ax.scatter(x, y, s=10, color="0.6", label=f"feasible ({n['feasible']})")
    xi, yi = ranking.points["infeasible"]
    if len(xi):
        ax.scatter(
            xi,
            yi,
            s=12,
            marker="x",
            color="tab:red",
            alpha=0.5,
            label=f"infeasible ({n['infeasible']})",
        )
    px, py = ranking.points["pareto"]
    if len(px):
        ax.step(px, py, where="post", color="tab:blue", lw=1.5)
        ax.scatter(px, py, s=28, color="tab:blue", zorder=3, label=f"Pareto front ({len(px)})")
    if ranking.best:
        b = ranking.best
        ax.annotate(
            f"best: {b['name']} {b['cutoff_hz']:.1f} Hz",
            (objective_value(b, obj), b["cutoff_hz"]),
            xytext=(-8, -14),
            ha="right",
            textcoords="offset points",
            fontsize=8,
        )
    ax.set_xlabel(f"{obj} ({'lower' if ranking.sense == 'min' else 'higher'} is better)")
    ax.set_ylabel("machine cut-off [Hz]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    if not n["feasible"]:
        ax.text(0.5, 0.5, "no feasible design", transform=ax.transAxes, ha="center", fontsize=14)
    return save_figure(fig, path)
