"""The Pareto front of a ranking (``slides sweep``: ``pareto.png``)."""

from __future__ import annotations

from pathlib import Path

from slides.io.plots.figures import pyplot, save_figure


def pareto_plot(ranking, path: Path, *, title: str) -> Path:
    """Feasible designs (grey), Pareto front (line) and infeasible designs (x)."""
    from slides.sweep.ranking import objective_value

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.8))
    obj = ranking.objective

    def pts(recs):
        xs, ys = [], []
        for r in recs:
            v = objective_value(r, obj)
            if v is not None and r.get("cutoff_hz") is not None:
                xs.append(v)
                ys.append(r["cutoff_hz"])
        return xs, ys

    x, y = pts(ranking.feasible)
    ax.scatter(x, y, s=10, color="0.6", label=f"feasible ({len(ranking.feasible)})")
    xi, yi = pts(ranking.infeasible)
    if xi:
        ax.scatter(
            xi,
            yi,
            s=12,
            marker="x",
            color="tab:red",
            alpha=0.5,
            label=f"infeasible ({len(ranking.infeasible)})",
        )
    px, py = pts(ranking.pareto)
    if px:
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
    if not ranking.feasible:
        ax.text(0.5, 0.5, "no feasible design", transform=ax.transAxes, ha="center", fontsize=14)
    return save_figure(fig, path)
