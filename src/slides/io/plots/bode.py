"""Bode plot of a machine's loops (``slides run --plot``): the closed loops with the
cut-off, and the open loops with their margins.

Left, the closed position and speed loops of each axis (magnitude and phase, the phase
unwrapped from the lowest frequency), the cut-off marked on the position loop, over the
band that matters (to :data:`BAND` times the axis's highest cut-off or crossover). Right,
the open position and speed loops with the margins the tuner keeps (thesis §4.1): the
gain crossover (|L| = 0 dB), the phase margin there (a bar from -180 deg up to the
loop's phase) and the gain margin at the phase crossover that sets it (a bar from |L|
up to 0 dB). Nothing is clipped: every axis is autoscaled with a margin.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from slides.io.plots.figures import save_figure
from slides.io.plots.style import AXIS_COLORS, finish, hz_axis, styled

#: the plotted band ends at this multiple of the highest cut-off or crossover of an axis
BAND = 8.0


def _db(h):
    return 20 * np.log10(np.abs(h))


def _phase(h):
    """The phase [deg], unwrapped along frequency from the lowest point."""
    return np.degrees(np.unwrap(np.angle(h)))


def phase_crossover(omega, loop):
    """(frequency [Hz], |L| [dB]) where ``loop`` crosses the negative real axis with the
    largest magnitude (the crossing that sets the gain margin), interpolated between
    grid points; None where it never crosses."""
    z = np.asarray(loop)
    cross = np.flatnonzero((np.sign(z.imag[:-1]) != np.sign(z.imag[1:])) & (z.real[:-1] < 0))
    if not cross.size:
        return None
    t = z.imag[cross] / (z.imag[cross] - z.imag[cross + 1])
    mag = np.abs(z[cross]) * (1 - t) + np.abs(z[cross + 1]) * t
    i = int(np.argmax(mag))
    f = omega[cross[i]] * (1 - t[i]) + omega[cross[i] + 1] * t[i]
    return f / (2 * np.pi), 20 * np.log10(mag[i])


def build_bode(result):
    """The figure of :func:`bode_machine` (not saved)."""
    with styled() as plt:
        fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True, height_ratios=(3, 2))
        (cm, om), (cp, op) = axes
        drawn = False
        for name, a in result.axes.items():
            cl = a.closed_loop
            if cl is None:
                continue
            drawn = True
            color = AXIS_COLORS.get(name, "k")
            # the band that matters: up to BAND times the highest cut-off or crossover
            # (beyond it the hold's zeros and the delays' phase swamp the scale)
            top = max(
                x
                for x in (
                    cl.cutoff_hz,
                    cl.position_margins.crossover_hz,
                    cl.speed_margins.crossover_hz,
                    1.0,
                )
                if x and np.isfinite(x)
            )
            keep = cl.omega / (2 * np.pi) <= BAND * top
            cl = replace(
                cl,
                **{
                    n: np.asarray(getattr(cl, n))[keep]
                    for n in ("omega", "position_frf", "speed_frf", "position_open", "speed_open")
                },
            )
            f = cl.omega / (2 * np.pi)
            cut = f" (cut-off {cl.cutoff_hz:.1f} Hz)" if cl.cutoff_hz else " (no cut-off)"
            cm.plot(f, _db(cl.position_frf), color=color, label=f"{name} position loop{cut}")
            cm.plot(f, _db(cl.speed_frf), color=color, ls=":", label=f"{name} speed loop")
            cp.plot(f, _phase(cl.position_frf), color=color)
            cp.plot(f, _phase(cl.speed_frf), color=color, ls=":")
            if cl.cutoff_hz:
                fc = cl.cutoff_hz
                cm.plot(
                    [fc],
                    [np.interp(np.log(fc), np.log(f), _db(cl.position_frf))],
                    "o",
                    color=color,
                    ms=5,
                )
            for loop, margins, ls, what in (
                (cl.position_open, cl.position_margins, "-", "position"),
                (cl.speed_open, cl.speed_margins, ":", "speed"),
            ):
                mag, ph = _db(loop), _phase(loop)
                label = (
                    f"{name} open {what} loop: PM {margins.phase_margin_deg:.1f} deg, "
                    f"GM {margins.gain_margin_db:.1f} dB"
                )
                om.plot(f, mag, color=color, ls=ls, label=label)
                op.plot(f, ph, color=color, ls=ls)
                wc = margins.crossover_hz
                if wc and np.isfinite(wc) and f[0] <= wc <= f[-1]:
                    p_c = np.interp(np.log(wc), np.log(f), ph)
                    # the branch of -180 deg nearest the loop's phase at crossover
                    ref = -180.0 + 360.0 * np.round((p_c + 180.0) / 360.0)
                    om.plot([wc], [0.0], "o", color=color, ms=5)
                    op.plot([wc, wc], [ref, p_c], color=color, lw=2.5, solid_capstyle="butt")
                    op.plot([wc], [p_c], "o", color=color, ms=4)
                pc = phase_crossover(cl.omega, loop)
                if pc is not None and np.isfinite(margins.gain_margin_db):
                    f180, m180 = pc
                    om.plot([f180, f180], [m180, 0.0], color=color, lw=2.5, solid_capstyle="butt")
                    om.plot([f180], [m180], "s", color=color, ms=4)
        for ax in (cm, om):
            ax.axhline(0.0, color="0.3", lw=0.6)
        cm.axhline(-3.0, color="0.3", lw=0.6, ls="--")
        cp.axhline(-180.0, color="0.3", lw=0.6, ls="--")
        cm.set_ylabel("closed loop [dB]")
        cp.set_ylabel("closed-loop phase [deg]")
        om.set_ylabel("open loop |L| [dB]")
        op.set_ylabel("open-loop phase [deg]")
        for ax in (cp, op):
            hz_axis(ax)
        cm.set_title(f"{result.machine.name}: closed loops (cut-off: -3 dB or -180 deg)")
        om.set_title("open loops: crossover (o), phase margin and gain margin (bars)")
        if drawn:
            for ax in (cm, om):
                finish(ax)
            for ax in (cp, op):
                finish(ax, legend=False)
        else:
            cm.text(
                0.5, 0.5, "no closed loop (no stable tuning)", transform=cm.transAxes, ha="center"
            )
        return fig


def bode_machine(result, path: Path) -> Path:
    """Write :func:`build_bode` of ``result`` to ``path``."""
    return save_figure(build_bode(result), path)
