"""Plots of a comparison (matplotlib, Agg): FRF overlays, residual Bode plots, peaks.

* :func:`overlay`: measured and model FRF (magnitude, phase) on one Bode plot;
* :func:`residual`: magnitude error [dB] and phase error [deg] against frequency, the
  failing bands shaded (limits of :class:`slides.compare.Options`);
* :func:`peaks`: measured peak frequencies against the excited slide's position, with
  their model partners;
* :func:`write_all`: all of them for a :class:`~slides.compare.metrics.CompareResult`
  (:func:`file_names`: which files, to check them before the work).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from slides.io.plots.figures import pyplot, save_figure


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def overlay(f_err, path, *, title: str | None = None) -> Path:
    """Bode plot of the measured FRF and the model (a :class:`~slides.compare.metrics.FrfError`)."""
    plt = pyplot()
    fig, (am, ap) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    f = f_err.frequency
    am.semilogx(f, 20 * np.log10(np.abs(f_err.measured)), color="k", lw=1.0, label="measured")
    am.semilogx(f, 20 * np.log10(np.abs(f_err.model)), color="tab:red", lw=1.2, label="model")
    ap.semilogx(f, np.degrees(np.angle(f_err.measured)), color="k", lw=1.0)
    ap.semilogx(f, np.degrees(np.angle(f_err.model)), color="tab:red", lw=1.2)
    am.set_ylabel("magnitude [dB SI]")
    ap.set_ylabel("phase [deg]")
    ap.set_ylim(-185, 185)
    ap.set_xlabel("frequency [Hz]")
    am.legend(fontsize=8)
    am.set_title(title or f"{f_err.id}: {f_err.input} -> {f_err.output}")
    return save_figure(fig, path)


def residual(
    f_err, path, *, magnitude_limit_db: float = 2.0, phase_limit_deg: float = 20.0
) -> Path:
    """Residual Bode plot: model / measured in dB and deg, failing bands shaded."""
    plt = pyplot()
    fig, (am, ap) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    f = f_err.frequency
    e = np.log(f_err.model / f_err.measured)
    am.semilogx(f, 20 / np.log(10) * e.real, color="tab:blue", lw=1.0)
    ap.semilogx(f, np.degrees(np.angle(np.exp(1j * e.imag))), color="tab:blue", lw=1.0)
    for ax, lim in ((am, magnitude_limit_db), (ap, phase_limit_deg)):
        ax.axhline(0.0, color="k", lw=0.6)
        ax.axhline(lim, color="grey", lw=0.6, ls=":")
        ax.axhline(-lim, color="grey", lw=0.6, ls=":")
        for b in f_err.failing_bands:
            ax.axvspan(b.band.lo, b.band.hi, color="tab:red", alpha=0.12, lw=0)
    am.set_ylabel("magnitude error [dB]")
    ap.set_ylabel("phase error [deg]")
    ap.set_xlabel("frequency [Hz]")
    n = len(f_err.failing_bands)
    am.set_title(f"{f_err.id}: model / measured ({n} failing band{'s' if n != 1 else ''} shaded)")
    return save_figure(fig, path)


def peaks(matches, path) -> Path:
    """Measured peaks (dots) and their model partners (crosses) against slide position."""
    plt = pyplot()
    rows = [m for m in matches if m.x_position is not None]
    axes = sorted({m.axis for m in rows}, key="zx".index) or ["z"]
    fig, subs = plt.subplots(1, len(axes), figsize=(5 * len(axes), 4.5), squeeze=False)
    for ax, name in zip(subs[0], axes, strict=True):
        sel = [m for m in rows if m.axis == name]
        pos = np.array([(m.x_position if name == "x" else m.z_position) * 1e3 for m in sel])
        fm = np.array([m.frequency for m in sel])
        ax.semilogy(pos, fm, "o", color="k", ms=4, label="measured")
        paired = [i for i, m in enumerate(sel) if m.partner]
        if paired:
            ax.semilogy(
                pos[paired],
                [sel[i].model_frequency for i in paired],
                "x",
                color="tab:red",
                label="model partner",
            )
        lone = [i for i, m in enumerate(sel) if not m.partner]
        if lone:
            ax.semilogy(
                pos[lone], fm[lone], "o", mfc="none", mec="tab:orange", ms=9, label="no partner"
            )
        ax.set_xlabel(f"{name} slide position [mm]")
        ax.set_ylabel("frequency [Hz]")
        ax.set_title(f"{name} axis excited")
        ax.legend(fontsize=8)
    return save_figure(fig, path)


def file_names(frf_ids, *, peaks: bool = True) -> list[str]:
    """The files :func:`write_all` writes for these FRF ids (to check them before work)."""
    out = [f"{_safe(i)}_{kind}.png" for i in frf_ids for kind in ("overlay", "residual")]
    return out + (["peaks.png"] if peaks else [])


def write_all(result, folder) -> dict[str, list[Path]]:
    """Overlay and residual plots of every FRF, and the peaks plot, into ``folder``.

    The folder is created if missing (the command checked it first with
    :func:`slides.files.check_folder`). Returns ``{frf id or "peaks": [paths]}``.
    """
    from slides.files import make_folder

    folder = make_folder(folder, what="--plots")
    out: dict[str, list[Path]] = {}
    opts = result.options
    for f in result.frfs:
        overlay_name, residual_name = file_names([f.id], peaks=False)
        out[f.id] = [
            overlay(f, folder / overlay_name),
            residual(
                f,
                folder / residual_name,
                magnitude_limit_db=opts.magnitude_limit_db,
                phase_limit_deg=opts.phase_limit_deg,
            ),
        ]
    if any(m.x_position is not None for m in result.modes):
        out["peaks"] = [peaks(result.modes, folder / "peaks.png")]
    return out
