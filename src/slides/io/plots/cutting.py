"""Plots of the cutting analyses (matplotlib, Agg): dynamic compliance, spindle map, eccentric turning."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slides.io.plots.figures import pyplot, save_figure
from slides.io.plots.style import PALETTE, finish, hz_axis, place_legend, styled

COLORS = PALETTE[:4]
REGION_COLORS = {"suppressed": "0.92", "peak": "#cfe2ff", "plant_following": "#fff2cc"}


def _db(h):
    return 20 * np.log10(np.abs(h))


def build_disturbance(results, *, title: str = ""):
    """The figure of :func:`plot_disturbance` (not saved)."""
    with styled() as plt:
        fig, (am, ap) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, height_ratios=(2, 1))
        first = results[0][1]
        sm = first.sampled_summary
        for name, (lo, hi) in (
            ("suppressed", sm.suppressed),
            ("peak", sm.peak_band),
            ("plant_following", sm.plant_following),
        ):
            am.axvspan(lo, hi, color=REGION_COLORS[name], zorder=0, lw=0, label="_span")
            am.text(
                np.sqrt(lo * hi),
                0.97,
                name.replace("_", "-"),
                transform=am.get_xaxis_transform(),
                ha="center",
                va="top",
                fontsize=7,
                color="0.35",
            )
        # the magnitude axis spans the closed-loop curves; the open-loop plant (which
        # grows without bound towards DC) is drawn where it lies within that span
        closed = np.concatenate([np.r_[_db(d.compliance), _db(d.continuous)] for _, d in results])
        lo_db, hi_db = closed.min(), closed.max()
        pad = 0.06 * (hi_db - lo_db)
        for (label, d), color in zip(results, PALETTE, strict=False):
            f = d.frequency_hz
            am.plot(f, _db(d.compliance), color=color, lw=1.6, label=f"{label}: sampled cascade")
            am.plot(f, _db(d.continuous), color=color, lw=1.0, ls="--", label=f"{label}: eq. 2.11")
            plant = _db(d.plant)
            plant = np.where((plant >= lo_db - pad) & (plant <= hi_db + pad), plant, np.nan)
            am.plot(f, plant, color=color, lw=0.8, ls=":", label=f"{label}: open-loop plant")
            # the global maximum (the summary's, refined between grid points), its value
            top = d.sampled_summary.peak
            am.plot(
                [top.frequency_hz],
                [top.db],
                "o",
                color=color,
                ms=6,
                label=f"{label}: maximum {top.um_per_n:.3g} um/N at {top.frequency_hz:.0f} Hz",
            )
            pk = d.sampled_summary.axial_peak
            if abs(pk.frequency_hz / top.frequency_hz - 1) > 0.01:  # the axial mode's, apart
                am.plot(
                    [pk.frequency_hz],
                    [pk.db],
                    "^",
                    color=color,
                    ms=5,
                    label=f"{label}: axial-mode peak {pk.um_per_n:.3g} um/N "
                    f"at {pk.frequency_hz:.0f} Hz",
                )
            ap.plot(f, np.degrees(np.unwrap(np.angle(d.compliance))), color=color, lw=1.2)
            ap.plot(f, np.degrees(np.unwrap(np.angle(d.continuous))), color=color, lw=0.8, ls="--")
        for db, um in ((-140, "0.1"), (-160, "0.01"), (-180, "0.001"), (-200, "0.0001")):
            if lo_db - pad <= db <= hi_db + pad:
                am.axhline(db, color="0.6", lw=0.5)  # Table 4.4
                am.text(
                    0.995,
                    db + 0.5,
                    f"{um} um/N",
                    fontsize=6,
                    color="0.4",
                    ha="right",
                    transform=am.get_yaxis_transform(),
                )
        am.set_ylabel("compliance [dB re 1 m/N]")
        ap.set_ylabel("phase [deg]")
        hz_axis(ap)
        am.set_title(
            title
            or f"load-side disturbance rejection, axis {first.axis} ({first.point}); "
            f"regions of {results[0][0]} (sampled)",
        )
        finish(am, fontsize=7)
        finish(ap, legend=False)
        return fig


def plot_disturbance(results, path: Path, *, title: str = "") -> Path:
    """Compliance magnitude (dB re 1 m/N) and phase of ``[(label, DisturbanceResult), ...]``.

    Sampled cascade solid, thesis eq. 2.11 dashed, open-loop plant dotted (fig. 2.19);
    the regions of the first result shaded, the true maximum of each curve marked with
    its value (and the axial mode's peak where it lies elsewhere).
    """
    return save_figure(build_disturbance(results, title=title), path)


def build_spindle(smap, *, disturbance=None, title: str = ""):
    """The figure of :func:`plot_spindle` (not saved)."""
    with styled() as plt:
        return _spindle(plt, smap, disturbance, title)


def _spindle(plt, smap, disturbance, title):
    rows = 2 if disturbance is not None else 1
    fig, axes = plt.subplots(rows, 1, figsize=(8.5, 3.6 * rows + 0.6), squeeze=False)
    ax = axes[0, 0]
    rpm = smap.rpm
    ax.plot(rpm, smap.error * 1e6, color=PALETTE[0], lw=1.3, label="magnitude sum")
    ax.plot(rpm, smap.rms * 1e6, color=PALETTE[0], lw=0.8, ls=":", label="RMS")
    ax.axhline(smap.threshold * 1e6, color=PALETTE[1], lw=0.8, ls="--", label="threshold")
    to_rpm = 60 / (2 * np.pi)
    for i, (lo, hi) in enumerate(smap.windows):
        ax.axvspan(
            lo * to_rpm,
            hi * to_rpm,
            color=PALETTE[2],
            alpha=0.2,
            lw=0,
            label="recommended" if i == 0 else "_span",
        )
    ax.set_xlabel("spindle speed [rpm]")
    ax.set_ylabel("slide error [um]")
    ax.set_yscale("log")
    finish(ax, fontsize=7)
    ax.set_title(
        title
        or f"N = {smap.interruptions}, F0 = {smap.force:g} N, d = {smap.contact:g}: slide error"
    )
    if disturbance is not None:
        bx = axes[1, 0]
        d = disturbance
        bx.plot(d.frequency_hz, _db(d.compliance), color="k", lw=1.2, label="compliance")
        for i, band in enumerate(smap.avoid_bands):
            bx.axvspan(
                *band,
                color=REGION_COLORS["peak"],
                lw=0,
                label="avoided (high compliance)" if i == 0 else "_span",
            )
        n = np.arange(1, len(smap.coefficients) + 1)
        for speed, color, lab in (
            (smap.best_speed, PALETTE[2], "best"),
            (smap.worst_speed, PALETTE[1], "worst"),
        ):
            fh = n * smap.interruptions * speed / (2 * np.pi)
            keep = (fh <= d.frequency_hz[-1]) & (np.abs(smap.coefficients) > 0)
            vals = _db(d.at(2 * np.pi * fh[keep]))
            bx.plot(
                fh[keep],
                vals,
                "v",
                color=color,
                ms=4,
                label=f"{lab}: {speed * to_rpm:.0f} rpm harmonics",
            )
        hz_axis(bx)
        bx.set_ylabel("compliance [dB re 1 m/N]")
        finish(bx, fontsize=7)
    return fig


def plot_spindle(smap, path: Path, *, disturbance=None, title: str = "") -> Path:
    """Slide error vs spindle speed with the threshold and the recommended windows; below,
    the compliance with the avoided band and the harmonics of the best and worst speeds."""
    return save_figure(build_spindle(smap, disturbance=disturbance, title=title), path)


def build_tracking(results, *, exaggeration: float | None = None):
    """Eccentric turning: polar plot of the contour with the radial error exaggerated
    (fig. 4.15), roundness error vs angle (fig. 4.16), tracking error vs time (fig. 4.14).

    The polar radius is ``R + k (r(theta) - R)``: the eccentricity and the error are
    magnified ``k`` times (default: the eccentricity becomes a quarter of the radius).
    """
    plt = pyplot()
    first = results[0]
    r0, e0 = first.radius, max(first.eccentricity, 1e-12)
    k = exaggeration or 0.25 * r0 / e0
    fig = plt.figure(figsize=(12, 5.2))
    pol = fig.add_subplot(1, 3, 1, projection="polar")
    dev = fig.add_subplot(1, 3, 2)
    err = fig.add_subplot(1, 3, 3)
    th = first.setpoint.theta
    close = np.r_[th, th[:1]]

    def ring(r):
        return np.r_[r, r[:1]]

    pol.plot(
        close,
        ring(r0 + k * (first.setpoint.radial - r0)) * 1e6,
        color="k",
        lw=1.0,
        ls="--",
        label="setpoint",
    )
    for res, color in zip(results, COLORS, strict=False):
        a = res.actual
        pol.plot(close, ring(r0 + k * (a.radial - r0)) * 1e6, color=color, lw=1.2, label=res.label)
        c = a.circle
        pol.plot([c.angle], [k * c.eccentricity * 1e6], "o", color=color, ms=4)
        dev.plot(
            np.degrees(a.theta),
            a.deviation * 1e6,
            color=color,
            lw=1.2,
            label=f"{res.label}: {a.roundness * 1e6:.3f} um p-p",
        )
        err.plot(res.time * 1e3, res.tracking_error * 1e6, color=color, lw=1.2, label=res.label)
    sc = first.setpoint.circle
    pol.plot([sc.angle], [k * sc.eccentricity * 1e6], "ko", ms=4)
    pol.set_title(
        f"contour, radial error x{k:.0f} (fig. 4.15)\nrings: deviation from R = "
        f"{r0 * 1e3:g} mm\ndashed: setpoint; dots: circle midpoints",
        fontsize=9,
    )
    rmax = r0 + 1.6 * k * e0
    pol.set_rlim(0, rmax * 1e6)
    # rings labelled with the radial deviation from R they stand for, in um (the plotted
    # radius is R + k (r - R))
    from matplotlib.ticker import MaxNLocator

    dev_lo, dev_hi = -r0 / k, (rmax - r0) / k
    steps = MaxNLocator(nbins=8, steps=[1, 2, 2.5, 5, 10]).tick_values(dev_lo * 1e6, dev_hi * 1e6)
    steps = steps[(steps > dev_lo * 1e6) & (steps < dev_hi * 1e6)]
    pol.set_rticks((r0 + k * steps * 1e-6) * 1e6)
    pol.set_yticklabels([f"{v:+g} um" if v else "R" for v in steps], fontsize=7)
    pol.set_rlabel_position(112.5)
    dev.set_xlabel("workpiece angle [deg]")
    dev.set_ylabel("deviation from least-squares circle [um]")
    dev.set_title("roundness error (fig. 4.16)", fontsize=9)
    dev.grid(alpha=0.3)
    err.set_xlabel("time [ms] (one revolution)")
    err.set_ylabel("setpoint - actual [um]")
    err.set_title(f"tracking error at {first.spindle_speed:g} rad/s (fig. 4.14)", fontsize=9)
    err.grid(alpha=0.3)
    for ax in (dev, err):
        finish(ax, fontsize=7)
    return fig


def plot_tracking(results, path: Path, *, exaggeration: float | None = None) -> Path:
    """Write :func:`build_tracking` of ``results`` to ``path``."""
    return save_figure(build_tracking(results, exaggeration=exaggeration), path)


def build_lobes(result, *, title: str = "", max_drawn: int = 40):
    """The figure of :func:`plot_lobes` (not saved)."""
    with styled() as plt:
        return _lobes(plt, result, title, max_drawn)


def _lobes(plt, result, title, max_drawn):
    lb = result.lobes
    rpm = 30.0 / np.pi
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8.5, 7.6), height_ratios=(3, 2))
    lo, hi = lb.grid[0], lb.grid[-1]
    fin = np.isfinite(lb.depth)
    env = np.where(np.isfinite(lb.envelope), lb.envelope, np.nan) * 1e3
    ceiling = 1.25 * (np.nanmax(env) if np.isfinite(env).any() else lb.min_depth * 1e3)
    # the lobes that reach the speed range, the lowest numbers first, each drawn up to the
    # plot's ceiling (a lobe rises without bound at its ends)
    drawn = 0
    for row in lb.speed:
        keep = fin & (row >= lo) & (row <= hi)
        if keep.any() and drawn < max_drawn:
            depth = lb.depth[keep] * 1e3
            ax.plot(row[keep] * rpm, np.where(depth <= ceiling, depth, np.nan), color="0.6", lw=0.5)
            drawn += 1
    ax.fill_between(lb.grid * rpm, 0, env, color=PALETTE[2], alpha=0.18, lw=0, label="stable")
    ax.plot(lb.grid * rpm, env, color=PALETTE[2], lw=1.4, label="stability limit")
    ax.axhline(
        lb.min_depth * 1e3,
        color=PALETTE[1],
        ls="--",
        lw=0.9,
        label=f"stable at every speed: {lb.min_depth * 1e3:.3g} mm ({lb.min_depth_hz:.0f} Hz)",
    )
    for s, d in lb.pockets(3):
        ax.plot(s * rpm, d * 1e3, "v", color=PALETTE[0], ms=6)
        ax.annotate(
            f"{s * rpm:.0f} rpm",
            (s * rpm, d * 1e3),
            textcoords="offset points",
            xytext=(4, 4),
            fontsize=7,
        )
    ax.set_xlim(lo * rpm, hi * rpm)
    ax.set_ylim(0, ceiling)
    ax.set_xlabel("spindle speed [rpm]")
    ax.set_ylabel("limiting depth of cut [mm]")
    place_legend(ax, fontsize=7)
    ax.set_title(
        title
        or f"{result.source} {result.axis} ({result.point}): K = {lb.stiffness * 1e-6:.0f} N/mm^2,"
        f" mu = {result.orientation:g}"
    )
    f = lb.omega / (2 * np.pi)
    bx.plot(f, lb.compliance.real * 1e6, color=PALETTE[0], lw=1.1, label="Re G")
    bx.plot(f, lb.compliance.imag * 1e6, color=PALETTE[4], lw=1.0, label="Im G")
    bx.axvline(lb.min_depth_hz, color=PALETTE[1], ls="--", lw=0.8, label="most critical chatter")
    bx.axhline(0.0, color="k", lw=0.5)
    hz_axis(bx)
    bx.set_xlabel("chatter frequency [Hz]")
    bx.set_ylabel("oriented compliance [um/N]")
    finish(bx, fontsize=7)
    return fig


def plot_lobes(result, path: Path, *, title: str = "", max_drawn: int = 40) -> Path:
    """Stability lobes (depth of cut vs spindle speed, stable region shaded) and, below,
    the real and imaginary parts of the oriented FRF with the chatter band."""
    return save_figure(build_lobes(result, title=title, max_drawn=max_drawn), path)
