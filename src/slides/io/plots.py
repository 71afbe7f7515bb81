"""Plots (matplotlib, Agg): Bode plots of the closed loops, Pareto fronts.

Every plot is written by :func:`save_figure`: the format follows the extension
(:data:`slides.io.outputs.PLOT_SUFFIXES`: ``.png``, ``.pdf``, ``.svg``) and the file is
written atomically (:func:`slides.files.atomic_open`), so a failed write leaves an
existing file intact.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path, *, dpi: int = 110) -> Path:
    """Lay out, write ``fig`` atomically and close it; returns the path.

    The format is the extension's (``.png``, ``.pdf``, ``.svg``; 110 dpi for PNG). A
    name without a supported extension is an :class:`~slides.errors.OutputFileError`
    (commands check it before any work with :func:`slides.io.outputs.check_plot`).
    """
    from slides.errors import OutputFileError
    from slides.files import atomic_open
    from slides.io.outputs import PLOT_SUFFIXES

    plt = pyplot()
    path = Path(path)
    try:
        suffix = path.suffix.lower()
        if suffix not in PLOT_SUFFIXES:
            raise OutputFileError(
                f"expected a file name ending in {' or '.join(PLOT_SUFFIXES)}", source=str(path)
            )
        fig.tight_layout()
        try:
            with atomic_open(path, "wb") as f:
                fig.savefig(f, format=suffix[1:], dpi=dpi)
        except OSError as exc:
            raise OutputFileError(f"cannot write ({exc.strerror})", source=str(path)) from None
    finally:
        plt.close(fig)
    return path


def bode_machine(result, path: Path) -> Path:
    """Closed position loop and closed speed loop of both axes, with the cut-off marked."""
    plt = pyplot()
    fig, (am, ap) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    colors = {"z": "tab:blue", "x": "tab:red"}
    for name, a in result.axes.items():
        cl = a.closed_loop
        if cl is None:
            continue
        f = cl.omega / (2 * np.pi)
        am.semilogx(
            f,
            20 * np.log10(np.abs(cl.position_frf)),
            color=colors[name],
            label=f"{name} position loop",
        )
        am.semilogx(
            f,
            20 * np.log10(np.abs(cl.speed_frf)),
            color=colors[name],
            ls=":",
            label=f"{name} speed loop",
        )
        ap.semilogx(f, np.degrees(np.unwrap(np.angle(cl.position_frf))), color=colors[name])
        if cl.cutoff_hz:
            am.axvline(cl.cutoff_hz, color=colors[name], lw=0.8, ls="--")
            am.annotate(
                f"{name}: {cl.cutoff_hz:.1f} Hz",
                (cl.cutoff_hz, -3),
                color=colors[name],
                xytext=(4, 6 if name == "z" else -14),
                textcoords="offset points",
            )
    am.axhline(-3, color="k", lw=0.6)
    ap.axhline(-180, color="k", lw=0.6)
    am.set_ylim(-30, 10)
    ap.set_ylim(-400, 20)
    am.set_ylabel("magnitude [dB]")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [Hz]")
    am.set_title(f"{result.machine.name}: closed loops (cut-off: -3 dB or -180 deg)")
    if am.get_legend_handles_labels()[0]:
        am.legend(fontsize=8, loc="lower left")
    else:
        am.text(0.5, 0.5, "no closed loop (no stable tuning)", transform=am.transAxes, ha="center")
    for ax in (am, ap):
        ax.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)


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
