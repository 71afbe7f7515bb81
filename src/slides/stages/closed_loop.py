"""Closed-loop stage: the sampled P-PI cascade of one axis in the frequency domain.

Thesis §2.3.1, fig. 2.16 (Sinumerik 840D sl): a discrete PI speed loop at ``Tv`` [s]
with the closed current loop (eq. 2.4), a P position loop ``kxp`` [1/s] at ``Tp`` [s] or
with DSC, exact delays; ``omega`` [rad/s]. The gain-independent blocks are
:class:`slides.plant.loop.LoopBlocks`; a force at the slide or the tool enters the same
cascade in :func:`sampled_compliance`. Every function broadcasts over gain arrays. The
signal chain: ``docs/closed-loop.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slides import kept
from slides.model.design import Gains
from slides.physics import control_blocks as cb
from slides.plant.loop import SHARED_GRID_POINTS, LoopBlocks


# --- loops, broadcasting over gains -----------------------------------------------------
def speed_open_loop(blocks: LoopBlocks, pre, s, kvp, tn):
    """L_v = C_v * actuator * plant * speed sensor, shape ``broadcast(kvp, tn) + s``."""
    c = cb.discrete_pi(
        s, np.asarray(kvp)[..., None], np.asarray(tn)[..., None], blocks.speed_period
    )
    return c, c * pre["apm"]


def _over(x, den):
    """``x / den`` for complex arrays as ``x conj(den) / |den|^2``: a complex product and
    a real reciprocal, several times faster than numpy's complex division."""
    # np.multiply, not ``x * den.conj()``: with a large temporary on the right numpy
    # swaps the operands, and its complex product is not bitwise commutative, so a loop
    # would read differently in a batch of many than alone
    out = np.multiply(x, den.conj())
    out *= 1.0 / (den.real * den.real + den.imag * den.imag)
    return out


def speed_stage(blocks: LoopBlocks, pre, s, kvp, tn, *, with_tv: bool = True):
    """Speed loop pieces: ``(L_v, T_v, V)``; V maps a linear speed setpoint to the slide
    (``with_tv=False``: T_v is None, not computed)."""
    c, lv = speed_open_loop(blocks, pre, s, kvp, tn)
    cap = c * pre["ap"]
    one_lv = 1.0 + lv
    # linear speed setpoint [m/s] -> slide [m]
    v = _over(cap * pre["slide"], one_lv)
    tv = _over(cap * s, one_lv) if with_tv else None  # speed setpoint [rad/s] -> motor speed
    return lv, tv, v


def _position_open(blocks: LoopBlocks, pre, v, kxp):
    """(forward path through the P controller, open position loop ``L_p``)."""
    fwd = blocks.hold_in_loop(np.asarray(kxp)[..., None] * v, pre)
    return fwd, fwd * pre["fb"]


def position_stage(blocks: LoopBlocks, pre, v, kxp):
    """Open and closed position loop ``(L_p, T_p)`` from the speed stage's ``V``."""
    fwd, lp = _position_open(blocks, pre, v, kxp)
    tp = blocks.hold_on_setpoint(_over(fwd, 1.0 + lp), pre)
    return lp, tp


def position_stage_m2(blocks: LoopBlocks, pre, v, kxp):
    """``(L_p, |T_p|^2)``: :func:`position_stage` where only the closed loop's magnitude
    is needed (no complex quotient)."""
    fwd, lp = _position_open(blocks, pre, v, kxp)
    den = 1.0 + lp
    m2 = fwd.real * fwd.real + fwd.imag * fwd.imag
    m2 /= den.real * den.real + den.imag * den.imag
    if blocks.dsc:  # the NC setpoint's hold, outside the loop
        h = pre["hold_p"]
        m2 *= h.real * h.real + h.imag * h.imag
    return lp, m2


def position_loops(blocks: LoopBlocks, pre, s, kvp, tn, kxp):
    """Open and closed position loops and the closed speed loop.

    Returns ``(L_v, T_v, L_p, T_p)`` where ``T_v`` is motor speed / speed setpoint
    and ``T_p`` slide position / position setpoint.
    """
    lv, tv, v = speed_stage(blocks, pre, s, kvp, tn)
    lp, tp = position_stage(blocks, pre, v, kxp)
    return lv, tv, lp, tp


# --- figures of merit, vectorised over the leading axes ---------------------------------
def margins(loop, omega):
    """Phase margin [deg], gain margin [dB] and crossover [Hz] of open loops ``loop``.

    The phase margin is the smallest distance to -180 deg over *all* gain crossovers;
    the gain margin the smallest over all crossings of the negative real axis. No
    crossover gives +inf. Only the grid intervals holding a crossing are interpolated
    (linear in log magnitude), so the cost is a few comparisons per point.
    """
    loop = np.asarray(loop)
    shape = loop.shape[:-1]
    if not shape:
        pm, gm, wc = margins(loop[None], omega)
        return pm[0], gm[0], wc[0]
    # rows x points, every crossing found by its flat index (one index array, not one
    # per axis): the same values as per-axis indexing, with less work per crossing
    n = loop.shape[-1]
    flat = np.ascontiguousarray(loop.reshape(-1, n))
    rows = flat.shape[0]
    # the real and imaginary parts as contiguous arrays: one copy, then every
    # comparison below runs on contiguous memory (several times faster than on the
    # strided views .real and .imag)
    re, im = np.ascontiguousarray(
        np.moveaxis(flat.view(flat.real.dtype).reshape(rows, n, 2), -1, 0)
    )
    m2 = re * re + im * im
    tiny = np.finfo(loop.real.dtype).tiny  # for the logarithms at the crossings
    above = m2 >= 1.0
    cross = above[:, :-1] != above[:, 1:]
    pm = np.full(rows, np.inf)
    wc = np.full(rows, np.nan)
    at = np.flatnonzero(cross)
    if at.size:
        row, i = np.divmod(at, n - 1)
        k = row * n + i  # flat index of the point before the crossing
        m2f, lf = m2.ravel(), flat.ravel()
        a = np.log(np.maximum(m2f[k], tiny))
        b = np.log(np.maximum(m2f[k + 1], tiny))
        f = a / (a - b)
        l0 = lf[k]
        lc = l0 + f * (lf[k + 1] - l0)
        d = np.pi - np.abs(np.angle(lc))
        w = omega[i] * (omega[i + 1] / omega[i]) ** f
        # the crossings come row by row (flat order): one reduction per row's run
        first, start = _runs(row)
        pm[first] = np.minimum.reduceat(d, start)
        # first crossover: the smallest frequency per row
        wc[first] = np.minimum.reduceat(w, start)
    neg = re < 0
    up = im >= 0
    pc = up[:, :-1] != up[:, 1:]
    pc &= neg[:, :-1] & neg[:, 1:]
    worst = np.zeros(rows)
    at = np.flatnonzero(pc)
    if at.size:
        row, i = np.divmod(at, n - 1)
        k = row * n + i
        lf, m2f = flat.ravel(), m2.ravel()
        ia, ib = lf[k].imag, lf[k + 1].imag
        f = ia / (ia - ib)
        la, lb = np.log(np.maximum(m2f[k], tiny)), np.log(np.maximum(m2f[k + 1], tiny))
        mag = np.exp(0.5 * (la + f * (lb - la)))
        first, start = _runs(row)
        worst[first] = np.maximum(0.0, np.maximum.reduceat(mag, start))
    with np.errstate(divide="ignore"):
        gm = -20 * np.log10(worst)
    return np.degrees(pm).reshape(shape), gm.reshape(shape), (wc / (2 * np.pi)).reshape(shape)


_ZERO = np.zeros(1, np.intp)


def _runs(row):
    """(row of each run, start of each run) of a sorted index array ``row``."""
    start = np.flatnonzero(row[1:] != row[:-1])
    start += 1
    start = np.concatenate((_ZERO, start))
    return row[start], start


def peak_db(mag_db):
    """Largest magnitude [dB] along the last axis, refined by a parabola through the
    maximum and its neighbours (the grids are uniform in log frequency), so a sharp
    resonance between two grid points is not under-read."""
    return _vertex(_around_max(np.asarray(mag_db)))


def _around_max(a):
    """Along the last axis: the neighbours of the maximum and the maximum, ``(a[i-1],
    a[i], a[i+1], a[j])`` with ``j`` the argmax and ``i`` it kept off the ends."""
    j = np.argmax(a, axis=-1)[..., None]
    i = np.clip(j, 1, a.shape[-1] - 2)
    return np.take_along_axis(a, np.concatenate((i - 1, i, i + 1, j), -1), -1)


def _vertex(y):
    """max(y[3], the vertex of the parabola through y[0], y[1], y[2]) where the vertex
    lies between y[0] and y[2]; a vertex outside (a curvature that is rounding noise on
    a flat top, or a maximum at the end of the grid) is not an interpolation."""
    y0, y1, y2, top = y[..., 0], y[..., 1], y[..., 2], y[..., 3]
    curv = y0 - 2 * y1 + y2
    inside = (curv < 0) & (np.abs(y0 - y2) <= -2 * curv)
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(inside, y1 - (y0 - y2) ** 2 / (8 * curv), y1)
    return np.maximum(top, np.where(np.isfinite(vertex), vertex, y1))


def peak_m2(m2):
    """:func:`peak_db` of ``10 log10(m2)`` for squared magnitudes ``m2`` (the logarithm
    taken only at each row's maximum and its neighbours)."""
    m2 = np.asarray(m2)
    tiny = np.finfo(m2.dtype).tiny
    return _vertex(10 * np.log10(np.maximum(_around_max(m2), tiny)))


#: |T|^2 at -3 dB
_M2_3DB = 10.0 ** (-0.3)


def unwrapped_below(z):
    """Branch index ``k`` of the unwrapped phase of ``z`` along the last axis (the
    unwrapped phase is ``angle(z) + 2 pi k``), without an arctangent per point.

    Consecutive points are joined the short way round (the rule of ``np.unwrap``): a
    step that turns clockwise from the lower to the upper half-plane passes -180 deg
    (k falls by one), a counter-clockwise step from the upper to the lower half-plane
    passes +180 deg (k rises by one).
    """
    re, im = z.real, z.imag
    up = im >= 0
    turn = re[..., :-1] * im[..., 1:] - im[..., :-1] * re[..., 1:]
    down = ~up[..., :-1] & up[..., 1:] & (turn < 0)
    rise = up[..., :-1] & ~up[..., 1:] & (turn > 0)
    k = np.zeros(z.shape, np.int16)
    np.cumsum(rise.astype(np.int16) - down, axis=-1, out=k[..., 1:])
    return k


def cutoff(closed, omega):
    """Cut-off [Hz]: first crossing of -3 dB or -180 deg (thesis §4.1); NaN if none.

    Also returns the peak magnitude [dB] over ``omega``. The phase is unwrapped from
    DC (:func:`unwrapped_below`); logarithms and angles are taken only at the two
    points around each crossing and around the peak.
    """
    closed = np.asarray(closed)
    m2 = closed.real * closed.real + closed.imag * closed.imag
    return cutoff_frequency(closed, omega, m2), peak_m2(m2)


def cutoff_frequency(closed, omega, m2=None):
    """The cut-off [Hz] of :func:`cutoff` alone (``m2``: ``|closed|^2`` if computed)."""
    closed = np.asarray(closed)
    if m2 is None:
        m2 = closed.real * closed.real + closed.imag * closed.imag
    bad, k = _past_cutoff(closed, m2)
    idx = np.argmax(bad, axis=-1)
    has = bad.any(axis=-1) & (idx > 0)
    i1 = np.clip(idx, 1, None)[..., None]
    i0 = i1 - 1
    both = np.concatenate((i0, i1), -1)
    zz = np.take_along_axis(closed, both, -1)
    kk = np.take_along_axis(k, both, -1)
    tiny = np.finfo(m2.dtype).tiny
    mag = 10 * np.log10(np.maximum(np.take_along_axis(m2, both, -1), tiny))
    ph = np.angle(zz) + 2 * np.pi * kk
    m0, m1, p0, p1 = mag[..., 0], mag[..., 1], ph[..., 0], ph[..., 1]
    lw = np.log(omega)
    w0, w1 = lw[i0[..., 0]], lw[i1[..., 0]]
    with np.errstate(divide="ignore", invalid="ignore"):
        fm = np.where(m1 < -3.0, (m0 + 3.0) / (m0 - m1), np.inf)
        fp = np.where(p1 < -np.pi, (p0 + np.pi) / (p0 - p1), np.inf)
    f = np.clip(np.minimum(fm, fp), 0.0, 1.0)
    wcut = np.exp(w0 + f * (w1 - w0))
    return np.where(has, wcut / (2 * np.pi), np.nan)


def _past_cutoff(closed, m2):
    """(where a cut-off criterion holds: below -3 dB or below -180 deg, the branch
    index of :func:`unwrapped_below`)."""
    k = unwrapped_below(closed)
    # below -180 deg: k <= -1 (the principal angle is at most +180 deg)
    return (m2 < _M2_3DB) | (k < 0), k


def cutoff_criterion(closed) -> str:
    """Which criterion of :func:`cutoff` one closed loop meets first along its grid:
    ``"-3 dB"`` (also when both hold at that point), ``"-180 deg"``, or ``"none"``."""
    closed = np.asarray(closed)
    m2 = closed.real * closed.real + closed.imag * closed.imag
    bad, _ = _past_cutoff(closed, m2)
    if not bad.any():
        return "none"
    return "-3 dB" if m2[int(np.argmax(bad))] < _M2_3DB else "-180 deg"


#: A closed-loop magnitude is "smoothly declining" when, from DC up to half the
#: position clock, it never rises more than this above its running minimum [dB].
SMOOTH_RISE_DB = 1.0


def smoothly_declining(closed, omega, f_max):
    """True where |T| never rises > SMOOTH_RISE_DB above its running minimum below f_max."""
    sel = omega <= 2 * np.pi * f_max
    mag = 20 * np.log10(np.abs(closed[..., sel]))
    rise = mag - np.minimum.accumulate(mag, axis=-1)
    return rise.max(axis=-1) <= SMOOTH_RISE_DB


def nyquist_contour(omega_max, extra_omega=(), n=1000):
    """Upper half of the Nyquist contour: a quarter circle of radius 2 pi 1e-3 rad/s
    around s = 0 (indented to the right), then the imaginary axis to ``omega_max``."""
    arc, _, w, _ = _contour_points(float(omega_max), np.asarray(extra_omega, float), n)
    return np.concatenate((arc, 1j * w[1:]))


def _contour_points(omega_max: float, extra, n: int):
    """``(arc, base, w, first)`` of :func:`nyquist_contour`: the indentation, the log
    grid of the imaginary axis, the merged and sorted points on it (``w[0]``, where the
    arc ends, is not on the contour) and, per point of ``w``, its index in ``base``
    followed by ``extra``."""
    arc, base = _contour_parts(_EPS, omega_max, n)
    w, first = np.unique(np.concatenate((base, extra)), return_index=True)
    return arc, base, w, first


#: radius of the contour's indentation around s = 0 [rad/s]
_EPS = 2 * np.pi * 1e-3


@kept.memo(
    name="closed_loop.contour_parts",
    owner=__name__,
    limit=32,
    invalidated_by="nothing: a pure function of its arguments",
)
def _contour_parts(eps: float, omega_max: float, n: int):
    """The indentation (a quarter circle of radius ``eps``) and the log grid of the
    imaginary axis of :func:`nyquist_contour`, computed once per contour (read-only)."""
    arc = eps * np.exp(1j * np.linspace(0.0, np.pi / 2, 64))
    base = np.geomspace(eps, omega_max, n)
    arc.flags.writeable = base.flags.writeable = False
    return arc, base


def winding(loop_values):
    """(stable, net encirclements of -1) from ``L`` on :func:`nyquist_contour`.

    No open-loop poles may lie in the open right half-plane (true for every loop here:
    the plant, filters and delays are stable and the integrators sit at s = 0, which
    the contour excludes). By conjugate symmetry the encirclements are twice the
    phase change of ``1 + L`` along the upper half.
    """
    stable, n_enc = winding_rows(np.asarray(loop_values)[None])
    return bool(stable[0]), (int(n_enc[0]) if np.isfinite(n_enc[0]) else np.nan)


def winding_rows(loops):
    """:func:`winding` of each row of ``loops`` (contours along the last axis; a row
    padded by repeating its last point winds the same): (stable, encirclements, NaN
    where the loop is not finite or has not rolled off)."""
    f = 1.0 + np.asarray(loops)
    finite = np.isfinite(f).all(axis=-1)
    # the loop must have rolled off at the end of the contour: the closing arc matters
    rolled = np.abs(f[..., -1] - 1.0) <= 0.5
    # the phase change along the contour, unwrapped (the short way between points)
    k = unwrapped_below(f).astype(np.int64)
    turn = np.angle(f[..., -1]) - np.angle(f[..., 0]) + 2 * np.pi * (k[..., -1] - k[..., 0])
    with np.errstate(invalid="ignore"):
        n_enc = np.where(finite & rolled, np.rint(2 * turn / (2 * np.pi)), np.nan)
    return finite & rolled & (n_enc == 0), n_enc


def nyquist_stable(loop_fn, *, omega_max, origin_poles, extra_omega=(), n=1000):
    """Nyquist verdict for ``1 + loop_fn(s)``; returns ``(stable, encirclements)``.

    ``origin_poles`` documents the indentation (the contour passes s = 0 on the
    right, so those poles are outside it).
    """
    return winding(loop_fn(nyquist_contour(omega_max, extra_omega, n)))


@dataclass(frozen=True)
class Margins:
    phase_margin_deg: float
    gain_margin_db: float
    crossover_hz: float


@dataclass(frozen=True)
class ClosedLoopResult:
    """Closed loop of one axis at given gains.

    ``cutoff_hz`` is None whenever the loop is not Nyquist-stable: an unstable loop
    has no cut-off.
    """

    gains: Gains
    omega: np.ndarray
    position_frf: np.ndarray
    speed_frf: np.ndarray
    speed_open: np.ndarray
    position_open: np.ndarray
    speed_margins: Margins
    position_margins: Margins
    stable_speed: bool
    stable_position: bool
    cutoff_hz: float | None
    peak_db: float
    smooth: bool

    @property
    def stable(self) -> bool:
        return self.stable_speed and self.stable_position


def default_omega(blocks: LoopBlocks, n: int = 600):
    """Log grid from 0.5 Hz to half the speed clock [rad/s] (read-only, shared)."""
    return _log_grid(0.5, 0.5 / blocks.speed_period, n)


@kept.memo(
    name="closed_loop.log_grids",
    owner=__name__,
    limit=32,
    invalidated_by="nothing: a pure function of its arguments",
)
def _log_grid(f0: float, f1: float, n: int) -> np.ndarray:
    """``2 pi geomspace(f0, f1, n)`` [rad/s], computed once per grid (read-only)."""
    out = 2 * np.pi * np.geomspace(f0, f1, n)
    out.flags.writeable = False
    return out


def verify_stability(blocks: LoopBlocks, kvp, tn, kxp):
    """Nyquist verdicts (speed, position) on one dense contour."""
    sv, sp = verify_stability_many([blocks], [kvp], [tn], [kxp])
    return bool(sv[0]), bool(sp[0])


def contour(blocks: LoopBlocks):
    """The Nyquist contour of ``blocks`` and its precomputed blocks: to 4x the speed
    clock, with 80 extra points around every resonance of the plant (read-only, kept
    per axis identity: the final searches of an axis at several kxp verify on it).

    The same as ``nyquist_contour(...)`` and ``blocks.precompute`` on it, point for
    point (every block is a function of each point alone), evaluated as the contour's
    common part (the indentation and the log grid: the loop settings' blocks are shared
    by every design with these clocks) and the design's own resonance points, then
    merged in the contour's order.
    """
    key = blocks.identity()
    hit = _CONTOURS.get(key)
    if hit is not None:
        return hit
    wmax = float(2 * np.pi * 4.0 / blocks.speed_period)
    res = blocks.plant.resonances()
    extra = (
        np.concatenate([np.geomspace(w * 0.8, w * 1.25, 80) for w in res])
        if len(res)
        else np.empty(0)
    )
    cat = np.concatenate
    arc, base, w, first = _contour_points(wmax, extra, 1000)
    order = first[1:]  # the contour drops the grid's first point (the arc ends there)
    s = cat((arc, 1j * w[1:]))
    common = blocks.precompute(_common_contour(_EPS, wmax, 1000))
    own = blocks.precompute(1j * extra) if extra.size else None
    na = arc.size
    pre = {}
    for k, c in common.items():
        c = np.broadcast_to(c, (na + base.size,))
        line = c[na:] if own is None else cat((c[na:], np.broadcast_to(own[k], extra.shape)))
        pre[k] = cat((c[:na], line[order]))
    _CONTOURS.put(key, (s, pre))
    return s, pre


#: bytes of Nyquist contours kept (about 0.1 MiB an axis)
CONTOUR_BYTES = 16 * 2**20
_CONTOURS = kept.store(
    name="closed_loop.contours",
    owner=__name__,
    limit=CONTOUR_BYTES,
    invalidated_by="nothing: a function of the axis's identity (plant spec, loop settings)",
)


@kept.memo(
    name="closed_loop.common_contours",
    owner=__name__,
    limit=32,
    invalidated_by="nothing: a pure function of its arguments",
)
def _common_contour(eps: float, omega_max: float, n: int) -> np.ndarray:
    """The indentation and the whole log grid of :func:`nyquist_contour` (read-only)."""
    arc, base = _contour_parts(eps, omega_max, n)
    out = np.r_[arc, 1j * base]
    out.flags.writeable = False
    return out


def _stacked(grids, pres):
    """(s, precomputed blocks) of several designs on their own grids, stacked as rows;
    a shorter grid is padded with its last point (every block repeats its last value)."""
    n = max(g.size for g in grids)

    def pad(a, size):
        a = np.broadcast_to(a, (size,)) if np.ndim(a) == 0 else a
        return a if a.size == n else np.concatenate((a, np.repeat(a[-1:], n - a.size)))

    s = np.stack([pad(g, g.size) for g in grids])
    pre = {
        k: np.stack([pad(p[k], g.size) for p, g in zip(pres, grids, strict=True)]) for k in pres[0]
    }
    return s, pre


def verify_stability_many(blocks_list, kvp, tn, kxp):
    """:func:`verify_stability` for several designs at once (their loop settings alike:
    one speed clock and DSC), each on its own contour: (speed, position) verdict arrays."""
    b0 = blocks_list[0]
    s, pre = _stacked(*zip(*(contour(b) for b in blocks_list), strict=True))
    kvp, tn, kxp = (np.asarray(x, float) for x in (kvp, tn, kxp))
    lv, _, v = speed_stage(b0, pre, s, kvp, tn, with_tv=False)
    lp, _ = position_stage(b0, pre, v, kxp)
    sv, _ = winding_rows(lv)
    sp, _ = winding_rows(lp)
    return sv, sv & sp


def closed_loop(blocks: LoopBlocks, gains: Gains, *, omega=None, verified=None) -> ClosedLoopResult:
    """Evaluate the cascade of ``blocks`` at ``gains`` on ``omega`` [rad/s].

    ``verified`` passes Nyquist verdicts already computed for these gains (by the tuner).
    """
    return closed_loops([blocks], [gains], omega=omega, verified=verified and [verified])[0]


def closed_loops(blocks_list, gains_list, *, omega=None, verified=None) -> list[ClosedLoopResult]:
    """:func:`closed_loop` of several designs at once, one row each (their loop settings
    alike: one speed clock, position clock and DSC); ``verified``: a (speed, position)
    verdict per design, or None to compute them (:func:`verify_stability_many`)."""
    b0 = blocks_list[0]
    omega = default_omega(b0) if omega is None else np.asarray(omega, float)
    s = 1j * omega
    pres = [b.precompute(s) for b in blocks_list]
    pre = {k: np.stack([np.broadcast_to(p[k], s.shape) for p in pres]) for k in pres[0]}
    kvp = np.array([g.kvp for g in gains_list], float)
    tn = np.array([g.tn for g in gains_list], float)
    kxp = np.array([g.kxp for g in gains_list], float)
    lv, tv, lp, tp = position_loops(b0, pre, s, kvp, tn, kxp)
    pm_v, gm_v, wc_v = margins(lv, omega)
    pm_p, gm_p, wc_p = margins(lp, omega)
    if verified is None:
        sv, sp = verify_stability_many(blocks_list, kvp, tn, kxp)
    else:
        sv, sp = (np.array(x, bool) for x in zip(*verified, strict=True))
    fc, peak = cutoff(tp, omega)
    # smoothly declining up to half of each design's own position clock
    periods = np.array([b.position_period for b in blocks_list])
    smooth = np.empty(len(blocks_list), bool)
    for tp_clock in np.unique(periods):
        rows = periods == tp_clock
        smooth[rows] = smoothly_declining(tp[rows], omega, 0.5 / tp_clock)
    out = []
    for i, g in enumerate(gains_list):
        stable = bool(sv[i] and sp[i])
        out.append(
            ClosedLoopResult(
                gains=g,
                omega=omega,
                position_frf=tp[i].copy(),
                speed_frf=tv[i].copy(),
                speed_open=lv[i].copy(),
                position_open=lp[i].copy(),
                speed_margins=Margins(float(pm_v[i]), float(gm_v[i]), float(wc_v[i])),
                position_margins=Margins(float(pm_p[i]), float(gm_p[i]), float(wc_p[i])),
                stable_speed=bool(sv[i]),
                stable_position=bool(sp[i]),
                cutoff_hz=float(fc[i]) if stable and np.isfinite(fc[i]) else None,
                peak_db=float(peak[i]),
                smooth=bool(smooth[i]),
            )
        )
    return out


# --- the force input: a force at the slide or the tool against the loop -------------------
def plant_columns(plant, s, *, point: str = "slide") -> dict:
    """The two-input plant at ``s``: motor torque and a force at ``point`` in.

    Parameters
    ----------
    plant : slides.plant.structural.Plant
        The loop's plant (``blocks.plant``).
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
    key = _columns_key(plant, s, point)
    hit = _COLUMNS.get(key)
    if hit is not None:
        return dict(hit)
    phi_t = plant.angle(s)
    x_t = phi_t * plant.slide(s)
    # the tool point differs from the slide's drive line with a tool mode, or on a
    # pitching slide (the tool x + h_t theta; a force there pitches the slide)
    at_tool = point == "tool" and (
        plant.has_tool_dof or getattr(plant.spec, "rocking", None) is not None
    )
    f = plant.response(s, "tool_force" if at_tool else "slide_force")
    y_t = plant.response(s)["tool_position"] if at_tool else x_t
    y_f = f["tool_position"] if at_tool else f["slide_position"]
    out = {
        "phi_T": phi_t,
        "x_T": x_t,
        "y_T": y_t,
        "phi_F": f["motor_angle"],
        "x_F": f["slide_position"],
        "y_F": y_f,
    }
    _COLUMNS.put(key, {k: v.copy() for k, v in out.items()})
    return out


def _columns_key(plant, s, point: str):
    """What :func:`plant_columns` depends on: the plant's type and spec, the load point
    and the grid (of :data:`slides.plant.loop.SHARED_GRID_POINTS` or more) bit for bit."""
    spec = getattr(plant, "spec", None)
    if spec is None or s.size < SHARED_GRID_POINTS:
        return None
    return (type(plant), spec, point, s.shape, s.tobytes())


#: bytes of plant columns kept (6 arrays per axis and grid)
COLUMN_BYTES = 8 * 2**20
_COLUMNS = kept.store(
    name="closed_loop.plant_columns",
    owner=__name__,
    limit=COLUMN_BYTES,
    invalidated_by="nothing: a function of the plant's type and spec, load point and grid",
)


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
    act, sensor, _, _ = blocks.loop_parts(s)
    acv = act * cb.discrete_pi(s, gains.kvp, gains.tn, blocks.speed_period)
    k_phi = acv * sensor
    k_x = blocks.hold_in_loop(acv * blocks.g * gains.kxp * pre["fb"], pre)
    return k_phi, k_x


def sampled_compliance(blocks: LoopBlocks, gains: Gains, s, *, point: str = "slide"):
    """Force at ``point`` -> displacement at ``point`` through the sampled cascade [m/N].

    With the setpoint zero the torque is ``T = -(K_phi phi + K_x x2)``
    (:func:`loop_operators`), so for the response ``y`` at the load point
    ``y / F = y_F - y_T (K_phi phi_F + K_x x_F) / (1 + K_phi phi_T + K_x x_T)``, and
    ``1 + K_phi phi_T + K_x x_T = (1 + L_v)(1 + L_p)`` with the open loops above. For
    continuous blocks this is thesis eq. 2.11 (:mod:`slides.physics.disturbance`). ``s``
    must avoid 0 and the multiples of the clock frequencies (the discrete integrator and
    the holds are singular there).
    """
    p = plant_columns(blocks.plant, s, point=point)
    k_phi, k_x = loop_operators(blocks, gains, s)
    one_l = 1.0 + k_phi * p["phi_T"] + k_x * p["x_T"]
    return p["y_F"] - p["y_T"] * (k_phi * p["phi_F"] + k_x * p["x_F"]) / one_l


def open_loop_compliance(blocks: LoopBlocks, s, *, point: str = "slide"):
    """The plant's own compliance at ``point`` (motor torque zero, free rotor) [m/N]."""
    return plant_columns(blocks.plant, s, point=point)["y_F"]
