"""Bode plot of a machine's closed loops (``slides run --plot``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slides.io.plots.figures import pyplot, save_figure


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
