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

from slides.io.plots.figures import save_figure
from slides.io.plots.style import PALETTE, finish, hz_axis, styled


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def unwrapped_phase(h) -> np.ndarray:
    """The phase [deg] unwrapped along frequency from the lowest point."""
    return np.degrees(np.unwrap(np.angle(h)))


def same_branch(measured_deg, model_deg) -> np.ndarray:
    """``model_deg`` moved by whole turns so that it lies within 180 deg of the
    measurement at the lowest frequency they share (both unwrapped along frequency)."""
    turns = np.round((measured_deg[0] - model_deg[0]) / 360.0)
    return model_deg + 360.0 * turns


def _unit_label(unit: str) -> str:
    return f"magnitude [dB re 1 {unit}]" if unit else "magnitude [dB re 1 SI unit]"


def build_overlay(f_err, *, title: str | None = None):
    """The figure of :func:`overlay` (not saved)."""
    coh = f_err.coherence
    with styled() as plt:
        rows = 3 if coh is not None else 2
        ratios = (3, 2, 1) if coh is not None else (3, 2)
        fig, axes = plt.subplots(
            rows, 1, figsize=(8.5, 6.8 if coh is not None else 6), sharex=True, height_ratios=ratios
        )
        am, ap = axes[0], axes[1]
        f = f_err.frequency
        am.plot(f, 20 * np.log10(np.abs(f_err.measured)), color="k", lw=1.0, label="measured")
        am.plot(f, 20 * np.log10(np.abs(f_err.model)), color=PALETTE[1], lw=1.2, label="model")
        pm = unwrapped_phase(f_err.measured)
        ap.plot(f, pm, color="k", lw=1.0)
        ap.plot(f, same_branch(pm, unwrapped_phase(f_err.model)), color=PALETTE[1], lw=1.2)
        am.set_ylabel(_unit_label(f_err.unit))
        ap.set_ylabel("phase [deg]")
        am.set_title(title or f"{f_err.id}: {f_err.input} -> {f_err.output}")
        if coh is not None:
            ac = axes[2]
            ac.plot(f, coh, color=PALETTE[0], lw=1.0)
            ac.set_ylabel("coherence [-]")
            ac.set_ylim(0.0, 1.05)
            hz_axis(ac)
        else:
            hz_axis(ap)
        finish(am)
        finish(ap, legend=False)
        return fig


def overlay(f_err, path, *, title: str | None = None) -> Path:
    """Bode plot of the measured FRF and the model (a :class:`~slides.compare.metrics.FrfError`):
    the magnitude in dB re 1 of the FRF's unit, both phases unwrapped along frequency
    and on one branch, and the coherence below where the data carry it."""
    return save_figure(build_overlay(f_err, title=title), path)


def build_residual(f_err, *, magnitude_limit_db: float = 2.0, phase_limit_deg: float = 20.0):
    """The figure of :func:`residual` (not saved)."""
    with styled() as plt:
        fig, (am, ap) = plt.subplots(2, 1, figsize=(8.5, 5.5), sharex=True)
        f = f_err.frequency
        e = np.log(f_err.model / f_err.measured)
        am.plot(f, 20 / np.log(10) * e.real, color=PALETTE[0], lw=1.0)
        ap.plot(f, np.degrees(np.angle(np.exp(1j * e.imag))), color=PALETTE[0], lw=1.0)
        for ax, lim in ((am, magnitude_limit_db), (ap, phase_limit_deg)):
            ax.axhline(0.0, color="k", lw=0.6)
            ax.axhline(lim, color="grey", lw=0.6, ls=":")
            ax.axhline(-lim, color="grey", lw=0.6, ls=":")
            for b in f_err.failing_bands:
                # shaded only over the data: a band's ends are cut to the measured points
                lo, hi = max(b.band.lo, f[0]), min(b.band.hi, f[-1])
                if hi > lo:
                    ax.axvspan(lo, hi, color=PALETTE[1], alpha=0.12, lw=0, label="_span")
        am.set_ylabel("magnitude error [dB]")
        ap.set_ylabel("phase error [deg]")
        hz_axis(ap)
        n = len(f_err.failing_bands)
        am.set_title(
            f"{f_err.id}: model / measured ({n} failing band{'s' if n != 1 else ''} shaded)"
        )
        for ax in (am, ap):
            finish(ax, legend=False)
        ap.set_xlim(f[0], f[-1])
        return fig


def residual(
    f_err, path, *, magnitude_limit_db: float = 2.0, phase_limit_deg: float = 20.0
) -> Path:
    """Residual Bode plot: model / measured in dB and deg, failing bands shaded over the data."""
    return save_figure(
        build_residual(
            f_err, magnitude_limit_db=magnitude_limit_db, phase_limit_deg=phase_limit_deg
        ),
        path,
    )


def build_peaks(matches):
    """The figure of :func:`peaks` (not saved)."""
    rows = [m for m in matches if m.x_position is not None]
    axes = sorted({m.axis for m in rows}, key="zx".index) or ["z"]
    with styled() as plt:
        fig, subs = plt.subplots(1, len(axes), figsize=(5.5 * len(axes), 4.8), squeeze=False)
        for ax, name in zip(subs[0], axes, strict=True):
            sel = [m for m in rows if m.axis == name]
            # each peak at its own measurement's slide position
            pos = np.array([(m.x_position if name == "x" else m.z_position) * 1e3 for m in sel])
            fm = np.array([m.frequency for m in sel])
            ax.plot(pos, fm, "o", color="k", ms=4, label="measured")
            paired = [i for i, m in enumerate(sel) if m.partner]
            if paired:
                ax.plot(
                    pos[paired],
                    [sel[i].model_frequency for i in paired],
                    "x",
                    color=PALETTE[1],
                    label="model partner",
                )
            lone = [i for i, m in enumerate(sel) if not m.partner]
            if lone:
                ax.plot(
                    pos[lone], fm[lone], "o", mfc="none", mec=PALETTE[4], ms=9, label="no partner"
                )
            hz_axis(ax, "y")
            ax.set_xlabel(f"{name} slide position [mm]")
            ax.set_title(f"{name} axis excited")
            finish(ax)
        return fig


def peaks(matches, path) -> Path:
    """Measured peaks (dots) and their model partners (crosses) against the slide position
    of each peak's own measurement."""
    return save_figure(build_peaks(matches), path)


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
