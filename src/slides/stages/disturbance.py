"""Load-side disturbance rejection: the dynamic compliance cutting force -> slide position.

Two models of one axis at its (tuned) gains:

(a) **Thesis, continuous** (§2.3.2, eq. 2.11-2.16, after [21]): the two-mass plant of
    fig. 1.18 in its translational equivalent (force ``F1 = T 2 pi / l`` on the
    equivalent rotary mass ``m1``, shaft position ``x1 = phi l / (2 pi)``, disturbing
    force ``F2`` on the slide mass ``m2``, slide position ``x2``), a continuous PI speed
    loop on ``dx1/dt`` and a P position loop on ``x2``, no delays, holds, filters or
    current loop. :func:`thesis_compliance`.

(b) **Sampled** (:func:`sampled_compliance`): the same cascade through the blocks of
    :mod:`slides.stages.closed_loop` (speed-clock delay and hold, current-setpoint
    filters, closed current loop, discrete PI, backward-difference speed measurement
    with its delay, the position controller's delay and hold at ``Tp`` or DSC, the
    linear encoder's feedback delay), with the force entering the plant at the slide
    as a second input.

Eq. 2.16 as printed
-------------------
The thesis prints ``L = (k_vp + k_vi) / s (G11 s + G21 k_px)``. ``k_vp`` [N s/m] and
``k_vi`` [N/m] cannot be added, and a PI speed controller is ``k_vp + k_vi / s``; the
numerator of eq. 2.11 carries ``(k_vp s + k_vi) = s (k_vp + k_vi / s)``, i.e. the PI
times the ``s`` that turns ``x1`` into the measured speed. The loop gain of the cascade
broken at the torque is therefore

    ``L = (k_vp + k_vi / s) (G11 s + G21 k_px)``

(speed feedback ``s x1`` through ``G11``, position feedback ``k_px x2`` through ``G21``;
:func:`thesis_loop`). The printed form is not a typesetting variant of a meaningful
loop (it is dimensionally inconsistent), so no function reproduces it. With this
``L`` eq. 2.11 is exact for the continuous cascade; the tests check it against an
independent python-control interconnection. ``G11 G23 - G13 G21 = 1 / aa`` (a 2 x 2
receptance determinant of a free-free two-mass system), so eq. 2.11 is also
``(G23 + (k_vp s + k_vi) / aa) / (1 + L)``.

Gains in the thesis's frame
---------------------------
slides' gains are rotational: ``kvp`` [N m s/rad] from motor-speed error [rad/s] to
torque [N m], ``Tn`` [s], ``kxp`` [1/s] from slide-position error [m] to a linear speed
setpoint [m/s] (turned into a motor-speed setpoint by ``2 pi / l``). With ``F1 = g T``
and ``x1 = phi / g``, ``g = 2 pi / l``: ``k_vp = g^2 kvp`` [N s/m],
``k_vi = k_vp / Tn`` [N/m], ``k_px = kxp`` [1/s] (:func:`translational_gains`).

The two-input plant
-------------------
The loop sees the plant through ``blocks.plant.angle(s)`` (torque -> motor angle) and
``blocks.plant.slide(s)`` (motor angle -> slide), exactly as ``closed_loop`` does. For
the force input:

* two-mass plant (with or without the modal extension eq. 1.36): the slide hangs on
  the axial chain at the shaft, ``m2 s^2 x2 = F2 - (c s + k)(x2 - x1)``, so
  ``x2 = Ys F2 + slide(s) phi`` with the blocked-shaft slide compliance
  ``Ys = 1 / (m2 s^2 + c s + k)``; by reciprocity (Maxwell-Betti) force -> motor angle
  equals torque -> slide position, ``angle(s) slide(s)`` [rad/N = m/(N m)]. For the
  bare two-mass plant these are eq. 2.14/2.15 (times ``g``): ``phi / F2 = g G13``,
  ``x2 / F2 = G23``. Modes of the modal extension act at the motor only (no slide
  participation), so the relations hold for them too.
* structural plants (:class:`slides.effects.torsion.DrivePlant`: torsional screw,
  tool mode, friction): the force column is solved from the assembled mass, damping
  and stiffness matrices of the whole axis, with the force at the slide or at the
  tool degree of freedom.
* a dead time on the torque (current-loop effect) acts on the torque input only; the
  force columns come from the plant inside it.

Closing the loop
----------------
With the setpoint zero the torque is ``T = -(K_phi phi + K_x x2)``,
``K_phi = A C_v S`` (actuator, discrete PI, speed sensor) and
``K_x = A C_v g kxp H_p fb`` (position controller with its hold ``H_p`` -- 1 with DSC
-- and the encoder delay ``fb``). For the response ``y`` at the load point:

    ``y / F = y_F - y_T (K_phi phi_F + K_x x_F) / (1 + K_phi phi_T + K_x x_T)``

and ``1 + K_phi phi_T + K_x x_T = (1 + L_v)(1 + L_p)`` with the speed and position
open loops of ``closed_loop``. For continuous blocks (clocks -> infinity, delays -> 0,
ideal current loop) this is eq. 2.11.

Regions (thesis fig. 2.19)
--------------------------
On the frequency grid, for a compliance ``C`` and the open-loop plant compliance ``P``
at the same point:

* axial-mode peak: the local maximum of ``|C|`` nearest (in log frequency) to the
  plant's structural resonance (eq. 1.33); the global maximum is reported as well;
* region 2, "peak": the contiguous band around the axial-mode peak where
  ``|C| >= |C_peak| - band_db`` (default 6 dB: at least half the peak compliance);
* region 1, "suppressed": below region 2 (the control loop sets the compliance; in
  the sampled loop it can hold a hump near the position loop's bandwidth, where the
  delays and holds of the position loop lift the compliance -- the global peak and the
  high-compliance bands below report it);
* region 3, "plant-following": above region 2; its *threshold* ``follow_hz`` is the
  lowest frequency above the axial-mode peak from which ``|20 log10 |C / P|| <=
  follow_db`` (default 1 dB) up to the end of the grid: from there on the control no
  longer matters and the compliance is the plant's (for the two-mass plant
  ``1 / (m2 w^2)``);
* high-compliance bands: every frequency interval where ``|C|`` is within ``band_db``
  of the *global* peak (the axial-mode band and any other hump that high); these are
  what spindle harmonics should avoid (:mod:`slides.stages.spindle`).

Compliance in dB is re 1 m/N (Table 4.4: -140 dB = 0.1 um/N).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from slides.errors import ModelError
from slides.model.design import Gains
from slides.physics import control_blocks as cb
from slides.physics import drive
from slides.stages.closed_loop import LoopBlocks
from slides.stages.mechanics import AxisMechanics

if TYPE_CHECKING:  # the pipeline imports the stages, not the other way round
    from slides.pipeline import AxisResult, MachineResult

#: defaults of the region definitions (module docstring)
BAND_DB = 6.0
FOLLOW_DB = 1.0
#: low-frequency reference for "rejects low-frequency disturbances" (§4.3) [Hz]
REFERENCE_HZ = 10.0


# --- (a) the thesis's continuous model, eq. 2.11-2.16 ------------------------------------
def thesis_plant(s, *, m1, m2, k, c) -> dict[str, np.ndarray]:
    """Eq. 2.12-2.15: receptances of the free two-mass drive (fig. 1.18) [m/N].

    Parameters
    ----------
    s : array_like
        Complex frequency [rad/s], nonzero.
    m1 : float
        Equivalent rotary mass, eq. 1.31 [kg].
    m2 : float
        Translating mass [kg].
    k : float
        Axial stiffness [N/m].
    c : float
        Nut damping [N s/m].

    Returns
    -------
    dict
        ``aa`` (eq. 2.12) [kg^2/s^4], ``G11 = x1/F1`` (2.13), ``G21 = x2/F1`` and
        ``G13 = x1/F2`` (2.14), ``G23 = x2/F2`` (2.15) [m/N].

    Examples
    --------
    >>> g = thesis_plant(2j * np.pi * 1e-3, m1=1500.0, m2=350.0, k=1.6e8, c=1.5e4)
    >>> round(float(abs(g["G23"] * (2j * np.pi * 1e-3) ** 2 * 1850.0)), 6)  # rigid body
    1.0
    """
    s = np.asarray(s, complex)
    aa = m1 * m2 * s**4 + c * (m1 + m2) * s**3 + k * (m1 + m2) * s**2
    g21 = (c * s + k) / aa
    return {
        "aa": aa,
        "G11": (m2 * s**2 + c * s + k) / aa,
        "G21": g21,
        "G13": g21,
        "G23": (m1 * s**2 + c * s + k) / aa,
    }


def translational_gains(*, kvp, tn, kxp, lead) -> tuple[float, float, float]:
    """slides' rotational gains in the thesis's translational frame.

    Parameters
    ----------
    kvp : float
        Speed-loop proportional gain [N m s/rad].
    tn : float
        Speed-loop reset time [s].
    kxp : float
        Position-loop gain [1/s].
    lead : float
        Screw lead [m].

    Returns
    -------
    k_vp, k_vi, k_px : float
        ``(2 pi / l)^2 kvp`` [N s/m], ``k_vp / Tn`` [N/m], ``kxp`` [1/s].

    Examples
    --------
    >>> kvp, kvi, kpx = translational_gains(kvp=1.0, tn=0.01, kxp=90.0, lead=2 * np.pi)
    >>> (kvp, kvi, kpx)
    (1.0, 100.0, 90.0)
    """
    g = 2 * np.pi / lead
    k_vp = g * g * kvp
    return float(k_vp), float(k_vp / tn), float(kxp)


def thesis_loop(s, *, m1, m2, k, c, kvp, kvi, kxp):
    """Eq. 2.16 corrected: ``L = (k_vp + k_vi / s)(G11 s + G21 k_px)`` [-].

    The printed ``(k_vp + k_vi) / s`` is dimensionally inconsistent (module docstring).
    Gains in the translational frame (:func:`translational_gains`): ``kvp`` [N s/m],
    ``kvi`` [N/m], ``kxp`` [1/s].
    """
    s = np.asarray(s, complex)
    g = thesis_plant(s, m1=m1, m2=m2, k=k, c=c)
    return (kvp + kvi / s) * (g["G11"] * s + g["G21"] * kxp)


def thesis_compliance(s, *, m1, m2, k, c, kvp, kvi, kxp):
    """Eq. 2.11 with the corrected eq. 2.16: slide force -> slide position [m/N].

    Parameters
    ----------
    s : array_like
        Complex frequency [rad/s], nonzero.
    m1, m2, k, c : float
        Two-mass parameters [kg], [kg], [N/m], [N s/m].
    kvp, kvi, kxp : float
        Translational gains [N s/m], [N/m], [1/s] (:func:`translational_gains`).

    Returns
    -------
    ndarray
        ``TF_dr = (G23 + (k_vp s + k_vi)(G11 G23 - G13 G21)) / (1 + L)`` [m/N].

    Notes
    -----
    At low frequency ``TF_dr -> (1 + k_vi / k) s / (k_vi k_px)``: the integral action
    rejects a static force completely, and the compliance rises at +20 dB/decade with
    ``1 / (k_vi k_px)``; above the axial mode it follows the plant, ``G23 -> 1/(m2 s^2)``.

    Examples
    --------
    >>> s = 2j * np.pi * 0.01
    >>> c = thesis_compliance(s, m1=1500.0, m2=350.0, k=1.6e8, c=1.5e4,
    ...                       kvp=2e5, kvi=3e7, kxp=90.0)
    >>> round(float(abs(c) / abs((1 + 3e7 / 1.6e8) * s / (3e7 * 90.0))), 3)
    1.0
    """
    s = np.asarray(s, complex)
    g = thesis_plant(s, m1=m1, m2=m2, k=k, c=c)
    loop = (kvp + kvi / s) * (g["G11"] * s + g["G21"] * kxp)
    num = g["G23"] + (kvp * s + kvi) * (g["G11"] * g["G23"] - g["G13"] * g["G21"])
    return num / (1.0 + loop)


# --- (b) the sampled cascade with a force input ---------------------------------------------
def _structural(plant):
    """The plant inside any input-side wrapper (a torque dead time keeps it as ``inner``)."""
    seen = 0
    while getattr(plant, "inner", None) is not None and seen < 8:
        plant, seen = plant.inner, seen + 1
    return plant


def has_tool(plant) -> bool:
    """True when ``plant`` models the tool separately from the slide (a tool mode).

    The tool then follows the slide through its own transfer (``plant.tool(s)``); a
    tool mode of zero modal mass still does (tool_structure effect), but it has no
    degree of freedom a force could act on (:func:`has_tool_dof`).
    """
    inner = _structural(plant)
    spec = getattr(inner, "spec", None)
    return hasattr(inner, "tool") and getattr(spec, "tool", None) is not None


def has_tool_dof(plant) -> bool:
    """True when the tool is a degree of freedom with mass (a force can act on it)."""
    return has_tool(plant) and _structural(plant).spec.tool.mass_fraction > 0


def _matrix_columns(plant, s, point: str):
    """Force column of a structural plant from its assembled matrices.

    Coordinates are angle-equivalent (``q = g x`` for a translating DOF), so a force
    ``F`` there is the generalised force ``F / g`` and the displacement ``q / g``.
    """
    spec = plant.spec
    g = spec.g
    a = plant.assembled()
    nut = spec.substructure_a()["nut"]
    n = a["mass"].shape[0]
    _, mt = spec.slide_and_tool_masses()
    tool = n - 1 if mt > 0 else nut
    at = tool if point == "tool" else nut
    ss = np.asarray(s, complex).ravel()
    z = (
        a["mass"][None] * (ss * ss)[:, None, None]
        + a["damping"][None] * ss[:, None, None]
        + a["stiffness"][None]
    )
    rhs = np.zeros((ss.size, n, 1), complex)
    rhs[:, at, 0] = 1.0 / g
    x = np.linalg.solve(z, rhs)[..., 0]
    shape = np.shape(s)
    return (
        x[:, a["motor"]].reshape(shape),
        (x[:, nut] / g).reshape(shape),
        (x[:, tool] / g).reshape(shape),
    )


def plant_columns(plant, mech: AxisMechanics, s, *, point: str = "slide") -> dict:
    """The two-input plant at ``s``: motor torque and a force at ``point`` in.

    Parameters
    ----------
    plant : PlantResult
        The loop's plant (``blocks.plant``).
    mech : AxisMechanics
        Lumped parameters (``m2``, ``k``, ``c`` for the blocked-shaft slide compliance).
    s : array_like
        Complex frequency [rad/s].
    point : {"slide", "tool"}
        Where the force acts and the output is read. ``"tool"`` without a tool degree of
        freedom (no tool model, or one of zero modal mass) is the slide.

    Returns
    -------
    dict
        ``phi_T`` [rad/(N m)], ``x_T`` [m/(N m)], ``y_T`` [m/(N m)] (response at the load
        point), ``phi_F`` [rad/N], ``x_F`` [m/N], ``y_F`` [m/N].
    """
    if point not in ("slide", "tool"):
        raise ValueError(f"point must be 'slide' or 'tool', got {point!r}")
    s = np.asarray(s, complex)
    phi_t = plant.angle(s)
    x_t = phi_t * plant.slide(s)
    inner = _structural(plant)
    if hasattr(inner, "assembled") and getattr(inner, "spec", None) is not None:
        use = point if has_tool_dof(plant) else "slide"
        phi_f, x_f, y_f = _matrix_columns(inner, s, use)
        # tool per torque: the loop's torque -> slide times the structural tool/slide ratio
        # (a torque dead time around the plant then acts on both alike)
        y_t = x_t * (inner.tool(s) / (inner.angle(s) * inner.slide(s))) if use == "tool" else x_t
    else:
        phi_f = inner.angle(s) * inner.slide(s)  # reciprocity: = torque -> slide
        ys = 1.0 / (mech.m2 * s * s + mech.c * s + mech.k)
        x_f = ys + inner.slide(s) * phi_f
        y_f, y_t = x_f, x_t
    return {"phi_T": phi_t, "x_T": x_t, "y_T": y_t, "phi_F": phi_f, "x_F": x_f, "y_F": y_f}


def loop_operators(blocks: LoopBlocks, gains: Gains, s) -> tuple[np.ndarray, np.ndarray]:
    """Feedback from motor angle and slide position to motor torque, ``T = -(K_phi phi + K_x x2)``.

    Parameters
    ----------
    blocks : LoopBlocks
        Clocks, delays, filters and current loop of the axis.
    gains : Gains
        ``kxp`` [1/s], ``kvp`` [N m s/rad], ``tn`` [s].
    s : array_like
        Complex frequency [rad/s].

    Returns
    -------
    k_phi : ndarray
        ``A C_v S`` [N m/rad]: actuator, discrete PI, speed sensor.
    k_x : ndarray
        ``A C_v g kxp H_p fb`` [N m/m]: the position controller with its hold (no DSC;
        with DSC the hold sits on the setpoint, outside the loop) and the encoder delay.
    """
    s = np.asarray(s, complex)
    pre = blocks.precompute(s)
    acv = blocks.actuator(s) * cb.discrete_pi(s, gains.kvp, gains.tn, blocks.speed_period)
    k_phi = acv * blocks.speed_sensor(s)
    k_x = acv * blocks.g * gains.kxp * pre["fb"]
    if not blocks.dsc:
        k_x = k_x * pre["hold_p"]
    return k_phi, k_x


def sampled_compliance(
    blocks: LoopBlocks, mech: AxisMechanics, gains: Gains, s, *, point: str = "slide"
):
    """Force at ``point`` -> displacement at ``point`` through the sampled cascade [m/N].

    See the module docstring, "Closing the loop". ``s`` must avoid 0 and the multiples
    of the clock frequencies (the discrete integrator and the holds are singular there).
    """
    p = plant_columns(blocks.plant, mech, s, point=point)
    k_phi, k_x = loop_operators(blocks, gains, s)
    one_l = 1.0 + k_phi * p["phi_T"] + k_x * p["x_T"]
    return p["y_F"] - p["y_T"] * (k_phi * p["phi_F"] + k_x * p["x_F"]) / one_l


def open_loop_compliance(blocks: LoopBlocks, mech: AxisMechanics, s, *, point: str = "slide"):
    """The plant's own compliance at ``point`` (motor torque zero, free rotor) [m/N]."""
    return plant_columns(blocks.plant, mech, s, point=point)["y_F"]


# --- figures of merit ---------------------------------------------------------------------
@dataclass(frozen=True)
class Peak:
    """A compliance maximum: frequency [Hz] and magnitude [m/N]."""

    frequency_hz: float
    compliance: float

    @property
    def db(self) -> float:
        """Magnitude in dB re 1 m/N (Table 4.4)."""
        return float(20 * np.log10(self.compliance))

    @property
    def um_per_n(self) -> float:
        return self.compliance * 1e6


def _refined(f, db, i) -> Peak:
    """Parabola through grid point ``i`` and its neighbours (uniform in log f)."""
    if i <= 0 or i >= len(f) - 1:
        return Peak(float(f[i]), float(10 ** (db[i] / 20)))
    y0, y1, y2 = db[i - 1], db[i], db[i + 1]
    curv = y0 - 2 * y1 + y2
    if curv >= 0:
        return Peak(float(f[i]), float(10 ** (y1 / 20)))
    delta = 0.5 * (y0 - y2) / curv
    step = np.log(f[i + 1] / f[i]) if delta > 0 else np.log(f[i] / f[i - 1])
    return Peak(
        float(f[i] * np.exp(delta * step)), float(10 ** ((y1 - (y0 - y2) ** 2 / (8 * curv)) / 20))
    )


@dataclass(frozen=True)
class ComplianceSummary:
    """Peaks, regions and reference values of one compliance curve (module docstring).

    Attributes
    ----------
    peak : Peak
        Global maximum on the grid.
    axial_peak : Peak
        The local maximum nearest the plant's structural resonance.
    suppressed, peak_band, plant_following : tuple of float
        Region bounds ``(low, high)`` [Hz].
    follow_hz : float or None
        Plant-following threshold [Hz] (None if the curve never settles on the plant).
    reference_hz, reference_compliance : float
        The low-frequency reference [Hz] and ``|C|`` there [m/N].
    high_bands : tuple of (float, float)
        Intervals where ``|C|`` is within ``band_db`` of the global peak [Hz].
    band_db, follow_db : float
        The definitions used [dB].
    """

    peak: Peak
    axial_peak: Peak
    suppressed: tuple[float, float]
    peak_band: tuple[float, float]
    plant_following: tuple[float, float]
    follow_hz: float | None
    reference_hz: float
    reference_compliance: float
    high_bands: tuple
    band_db: float
    follow_db: float

    def to_dict(self) -> dict:
        return {
            "peak_hz": self.peak.frequency_hz,
            "peak_um_per_n": self.peak.um_per_n,
            "peak_db": self.peak.db,
            "axial_peak_hz": self.axial_peak.frequency_hz,
            "axial_peak_um_per_n": self.axial_peak.um_per_n,
            "axial_peak_db": self.axial_peak.db,
            "regions_hz": {
                "suppressed": list(self.suppressed),
                "peak": list(self.peak_band),
                "plant_following": list(self.plant_following),
            },
            "plant_following_threshold_hz": self.follow_hz,
            "high_compliance_bands_hz": [list(b) for b in self.high_bands],
            "reference_hz": self.reference_hz,
            "reference_um_per_n": self.reference_compliance * 1e6,
            "reference_db": float(20 * np.log10(self.reference_compliance)),
            "band_db": self.band_db,
            "follow_db": self.follow_db,
        }


def summarize(
    omega,
    compliance,
    plant,
    *,
    resonance_hz: float,
    band_db: float = BAND_DB,
    follow_db: float = FOLLOW_DB,
    reference_hz: float = REFERENCE_HZ,
) -> ComplianceSummary:
    """Peaks and regions of ``compliance`` on a log grid ``omega`` (module docstring).

    Parameters
    ----------
    omega : array_like
        Ascending, log-spaced frequencies [rad/s].
    compliance, plant : array_like
        Closed-loop and open-loop compliance on ``omega`` [m/N].
    resonance_hz : float
        The plant's structural resonance (eq. 1.33) [Hz], to find the axial-mode peak.
    band_db : float
        Region 2 is where ``|C|`` is within ``band_db`` of the axial-mode peak [dB].
    follow_db : float
        Region 3's threshold: ``|C / P|`` within ``follow_db`` of 1 from there on [dB].
    reference_hz : float
        Low-frequency reference [Hz] (interpolated in log-log).
    """
    f = np.asarray(omega, float) / (2 * np.pi)
    mag = np.abs(np.asarray(compliance))
    db = 20 * np.log10(mag)
    i_glob = int(np.argmax(db))
    inner = np.flatnonzero((db[1:-1] >= db[:-2]) & (db[1:-1] > db[2:])) + 1
    if inner.size:
        i_ax = int(inner[np.argmin(np.abs(np.log(f[inner] / resonance_hz)))])
    else:
        i_ax = i_glob
    ax = _refined(f, db, i_ax)
    floor = ax.db - band_db
    lo = i_ax
    while lo > 0 and db[lo - 1] >= floor:
        lo -= 1
    hi = i_ax
    while hi < len(f) - 1 and db[hi + 1] >= floor:
        hi += 1

    def edge(i, j, level):  # interpolate the crossing of `level` between grid points i, j
        if db[i] == db[j]:
            return float(f[i])
        t = (level - db[i]) / (db[j] - db[i])
        return float(np.exp(np.log(f[i]) + np.clip(t, 0, 1) * np.log(f[j] / f[i])))

    def band(a, b, level):  # grid run a..b widened to the crossings
        return (
            float(f[0]) if a == 0 else edge(a - 1, a, level),
            float(f[-1]) if b == len(f) - 1 else edge(b, b + 1, level),
        )

    f_lo, f_hi = band(lo, hi, floor)
    glob = _refined(f, db, i_glob)
    high = np.r_[False, db >= glob.db - band_db, False].astype(int)
    starts, ends = np.flatnonzero(np.diff(high) == 1), np.flatnonzero(np.diff(high) == -1) - 1
    bands = tuple(band(a, b, glob.db - band_db) for a, b in zip(starts, ends, strict=True))
    ratio = np.abs(db - 20 * np.log10(np.abs(np.asarray(plant))))
    off = np.flatnonzero((ratio > follow_db) & (np.arange(len(f)) >= i_ax))
    if off.size == 0:
        follow = float(f[i_ax])
    elif off[-1] == len(f) - 1:
        follow = None
    else:
        follow = float(f[off[-1] + 1])
    ref = float(np.exp(np.interp(np.log(reference_hz), np.log(f), np.log(mag))))
    return ComplianceSummary(
        peak=glob,
        axial_peak=ax,
        suppressed=(float(f[0]), f_lo),
        peak_band=(f_lo, f_hi),
        plant_following=(f_hi, float(f[-1])),
        follow_hz=follow,
        reference_hz=float(reference_hz),
        reference_compliance=ref,
        high_bands=bands,
        band_db=float(band_db),
        follow_db=float(follow_db),
    )


# --- the stage ------------------------------------------------------------------------------
def default_omega(blocks: LoopBlocks, n: int = 2000):
    """Log grid from 1 Hz to just below half the speed clock [rad/s] (avoids its multiples)."""
    return 2 * np.pi * np.geomspace(1.0, 0.499 / blocks.speed_period, n)


@dataclass(frozen=True)
class DisturbanceResult:
    """Dynamic compliance of one axis, sampled and thesis-continuous, at its gains.

    Attributes
    ----------
    axis : str
    point : str
        ``"slide"`` or ``"tool"`` (force in and displacement out there).
    gains : Gains
    omega : ndarray
        Frequencies [rad/s].
    compliance : ndarray
        Sampled cascade, complex [m/N].
    continuous : ndarray
        Thesis eq. 2.11 (corrected), same gains, two-mass slide, complex [m/N].
    plant : ndarray
        Open-loop compliance at ``point`` [m/N] ("plant transfer function", fig. 2.19).
    sampled_summary, continuous_summary : ComplianceSummary
    resonance_hz : float
        Structural resonance of the two-mass plant, eq. 1.33 [Hz].
    blocks, mechanics
        What :meth:`at` evaluates with.
    """

    axis: str
    point: str
    gains: Gains
    omega: np.ndarray
    compliance: np.ndarray
    continuous: np.ndarray
    plant: np.ndarray
    sampled_summary: ComplianceSummary
    continuous_summary: ComplianceSummary
    resonance_hz: float
    blocks: LoopBlocks = field(repr=False)
    mechanics: AxisMechanics = field(repr=False)

    def at(self, omega):
        """The sampled compliance at any ``omega`` [rad/s] (below half the speed clock)."""
        s = 1j * np.asarray(omega, float)
        return sampled_compliance(self.blocks, self.mechanics, self.gains, s, point=self.point)

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)

    def to_dict(self) -> dict:
        return {
            "axis": self.axis,
            "point": self.point,
            "gains": {"kxp": self.gains.kxp, "kvp": self.gains.kvp, "tn": self.gains.tn},
            "structural_resonance_hz": self.resonance_hz,
            "sampled": self.sampled_summary.to_dict(),
            "continuous_eq_2_11": self.continuous_summary.to_dict(),
        }


def axis_disturbance(
    axis: AxisResult,
    *,
    omega=None,
    point: str = "slide",
    gains: Gains | None = None,
    band_db: float = BAND_DB,
    follow_db: float = FOLLOW_DB,
    reference_hz: float = REFERENCE_HZ,
) -> DisturbanceResult:
    """Load-side disturbance rejection of one evaluated axis (``MachineResult.axes[name]``).

    Parameters
    ----------
    axis : AxisResult
        An axis of :func:`slides.pipeline.evaluate` with a closed loop.
    omega : array_like, optional
        Frequencies [rad/s]; default :func:`default_omega`.
    point : {"slide", "tool"}
        Load and response point; ``"tool"`` needs a tool model (else it is the slide).
    gains : Gains, optional
        Override the axis's tuned or given gains.
    band_db, follow_db, reference_hz : float
        Region definitions and the low-frequency reference (:func:`summarize`).

    Raises
    ------
    ModelError
        The axis has no closed loop (no stable tuning).
    """
    if gains is None:
        if axis.closed_loop is None:
            raise ModelError(
                "no closed loop to reject disturbances with (no stable tuning)",
                field=f"axes.{axis.name}",
            )
        gains = axis.closed_loop.gains
    blocks, mech = axis.blocks, axis.mechanics
    omega = default_omega(blocks) if omega is None else np.asarray(omega, float)
    s = 1j * omega
    comp = sampled_compliance(blocks, mech, gains, s, point=point)
    plant = open_loop_compliance(blocks, mech, s, point=point)
    kvp, kvi, kpx = translational_gains(kvp=gains.kvp, tn=gains.tn, kxp=gains.kxp, lead=mech.lead)
    cont = thesis_compliance(
        s, m1=mech.m1, m2=mech.m2, k=mech.k, c=mech.c, kvp=kvp, kvi=kvi, kxp=kpx
    )
    two_mass = thesis_plant(s, m1=mech.m1, m2=mech.m2, k=mech.k, c=mech.c)["G23"]
    fr = float(drive.structural_resonance_frequency(mech.k, mech.m1, mech.m2))
    opts = {
        "resonance_hz": fr,
        "band_db": band_db,
        "follow_db": follow_db,
        "reference_hz": reference_hz,
    }
    return DisturbanceResult(
        axis=axis.name,
        point=point if (point == "slide" or has_tool_dof(blocks.plant)) else "slide",
        gains=gains,
        omega=omega,
        compliance=comp,
        continuous=cont,
        plant=plant,
        sampled_summary=summarize(omega, comp, plant, **opts),
        continuous_summary=summarize(omega, cont, two_mass, **opts),
        resonance_hz=fr,
        blocks=blocks,
        mechanics=mech,
    )


def machine_disturbance(result: MachineResult, **kwargs) -> dict[str, DisturbanceResult]:
    """:func:`axis_disturbance` for every axis of an evaluated machine, ``{"z": ..., "x": ...}``."""
    return {name: axis_disturbance(a, **kwargs) for name, a in result.axes.items()}
