"""Regenerative chatter in turning (thesis §1.4.3, eq. 1.39-1.43): Tlusty's stability lobes.

The tool vibrates ``xi(t)`` in the chip-thickness direction; the chip it cuts is
``h0 + xi(t - tau) - xi(t)`` (eq. 1.41, ``tau`` one spindle revolution: the surface left
by the previous pass). The force varies with the chip as ``dF = K w dh`` (``w`` the
depth of cut, ``K`` the slope of fig. 1.16's force-versus-chip-area line) and acts back
on the structure, ``X = G F`` with ``G(j omega)`` the compliance at the tool [m/N]
(eq. 1.43 is the single-mode case ``G = 1 / (m (omega_n^2 - omega^2 + 2 j eta omega_n omega))``).
Cutting is at its stability limit where the characteristic equation

    ``1 + K w (1 - e^{-j omega tau}) G(j omega) = 0``

has a root on the imaginary axis. Its imaginary part needs ``Re G < 0``; then

    ``w_lim(omega) = -1 / (2 K Re G(j omega))``,
    ``omega tau = eps + 2 pi k``, ``eps = 2 arg G + 3 pi`` (mod ``2 pi``, in ``[0, 2 pi)``),

for lobe ``k = 0, 1, ...``: every chatter frequency ``omega`` with ``Re G < 0`` gives one
depth and, for each ``k``, one spindle speed ``Omega = 2 pi / tau`` [rad/s]. The lowest depth
over all frequencies, ``min w_lim = -1 / (2 K min Re G)``, is stable at every speed.

Erratum (eq. 1.42): the thesis writes ``dF = k1 h0 w dh``. With ``k1`` the slope of
fig. 1.16 (force over chip area ``h w``, N/m^2) that is a moment [N m], not a force;
the linearisation of ``F = k1 h w`` is ``dF = k1 w dh``. The thesis's remark that the
stable region shrinks at small feed (fig. 1.23) cannot follow from a straight fig. 1.16
at all: it needs a force law whose slope grows at thin chips, such as Kienzle's
``F = k_c1.1 w h^(1 - m_c)`` (h in mm), whose linearisation is
``K(h0) = (1 - m_c) k_c1.1 (h0 / 1 mm)^(-m_c)`` (:func:`kienzle_stiffness`): lower
feed, stiffer process, lower ``w_lim`` (proportional to ``h0^m_c``).

SI throughout: ``K`` [N/m^2], depths [m], compliance [m/N], chatter frequencies ``omega``
and spindle speeds ``Omega`` [rad/s]; Hz and rpm only where a name says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slides.physics.cutting import OperatingPointError, check_positive


def kienzle_stiffness(feed, *, kc11, mc):
    """Linearised cutting stiffness ``K(h0) = (1 - m_c) k_c1.1 (h0 / 1 mm)^(-m_c)`` [N/m^2].

    Parameters
    ----------
    feed : float or array_like
        Nominal chip thickness (feed per revolution) ``h0`` [m], positive.
    kc11 : float
        Kienzle's specific cutting force at a 1 mm x 1 mm chip [N/m^2] (steel C45:
        about 1.5e9-2.2e9).
    mc : float
        Kienzle exponent, ``0 <= m_c < 1`` (steel: about 0.25).

    Examples
    --------
    >>> round(float(kienzle_stiffness(1e-3, kc11=2e9, mc=0.25)) / 1e9, 3)  # (1 - mc) kc11
    1.5
    >>> round(float(kienzle_stiffness(1e-4, kc11=2e9, mc=0.25) / kienzle_stiffness(1e-3, kc11=2e9, mc=0.25)), 4)
    1.7783
    """
    h = check_positive(feed, "feed", "m")
    check_positive(kc11, "kc11", "N/m^2")
    if not (np.isfinite(mc) and 0.0 <= mc < 1.0):
        raise OperatingPointError(f"must lie in [0, 1), got {mc:g}", field="mc")
    return (1.0 - mc) * kc11 * (h / 1e-3) ** (-mc)


def lobe_phase(compliance):
    """``eps = 2 arg G + 3 pi`` wrapped to ``[0, 2 pi)``: the phase between inner and outer
    modulation at the stability limit [rad]."""
    return np.mod(2.0 * np.angle(compliance) + 3.0 * np.pi, 2.0 * np.pi)


def limit_depth(compliance, stiffness):
    """``w_lim = -1 / (2 K Re G)`` where ``Re G < 0``, else ``inf`` [m]."""
    re = np.real(compliance)
    with np.errstate(divide="ignore"):
        return np.where(re < 0, -1.0 / (2.0 * stiffness * re), np.inf)


def lobe_speed(omega, compliance, lobe):
    """Spindle speed of lobe ``k`` at the chatter frequency ``omega``: ``2 pi omega / (eps + 2 pi k)`` [rad/s]."""
    eps = lobe_phase(compliance)
    return 2.0 * np.pi * np.asarray(omega) / (eps + 2.0 * np.pi * np.asarray(lobe))


def characteristic(compliance, omega, *, stiffness, depth, speed):
    """``1 + K w (1 - e^{-j omega tau}) G`` with ``tau = 2 pi / Omega``: zero on the limit [-]."""
    tau = 2.0 * np.pi / np.asarray(speed)
    return 1.0 + stiffness * depth * (1.0 - np.exp(-1j * omega * tau)) * compliance


@dataclass(frozen=True)
class Lobes:
    """Stability lobes of one oriented tool-point FRF and one cutting stiffness.

    Attributes
    ----------
    omega : ndarray
        Chatter-frequency grid [rad/s] (the FRF's).
    compliance : ndarray
        Oriented compliance ``G`` [m/N].
    stiffness : float
        ``K`` [N/m^2].
    depth : ndarray
        ``w_lim(omega)`` [m] (``inf`` where ``Re G >= 0``).
    lobes : ndarray
        Lobe numbers ``k`` (rows of ``speed``).
    speed : ndarray
        ``(len(lobes), len(omega))`` spindle speed of each lobe at each frequency [rad/s].
    grid : ndarray
        Spindle speeds of the envelope [rad/s].
    envelope : ndarray
        Largest stable depth at each ``grid`` speed [m]: the lowest lobe there.
    envelope_hz : ndarray
        The chatter frequency at the envelope [Hz].
    """

    omega: np.ndarray
    compliance: np.ndarray
    stiffness: float
    depth: np.ndarray
    lobes: np.ndarray
    speed: np.ndarray
    grid: np.ndarray
    envelope: np.ndarray
    envelope_hz: np.ndarray

    @property
    def min_depth(self) -> float:
        """Depth stable at every spindle speed, ``-1 / (2 K min Re G)`` [m]."""
        return float(np.min(self.depth))

    @property
    def min_depth_hz(self) -> float:
        """Chatter frequency of :attr:`min_depth` [Hz]."""
        return float(self.omega[int(np.argmin(self.depth))] / (2 * np.pi))

    def pockets(self, n: int = 5) -> list[tuple[float, float]]:
        """The ``n`` deepest local maxima of the envelope, ``[(speed rad/s, depth m)]``, deepest first."""
        e = self.envelope
        fin = np.isfinite(e)
        inner = np.flatnonzero(fin[1:-1] & (e[1:-1] >= e[:-2]) & (e[1:-1] > e[2:])) + 1
        order = inner[np.argsort(-e[inner], kind="stable")][:n]
        return [(float(self.grid[i]), float(e[i])) for i in order]


def stability_lobes(omega, compliance, *, stiffness, speeds, max_lobes=200) -> Lobes:
    """Tlusty's lobes and their envelope over spindle ``speeds`` for an oriented FRF.

    Parameters
    ----------
    omega : array_like
        Increasing chatter-frequency grid [rad/s], positive. The FRF must resolve its
        modes: the depth is read off the grid and interpolated linearly between points.
    compliance : array_like
        Oriented tool-point compliance ``G(j omega)`` [m/N].
    stiffness : float
        Linearised cutting stiffness ``K`` [N/m^2] (:func:`kienzle_stiffness`).
    speeds : array_like
        Increasing spindle speeds for the envelope [rad/s], positive.
    max_lobes : int
        Upper bound on the lobe number ``k`` (as many as reach the lowest speed).

    Raises
    ------
    OperatingPointError
        A stiffness, speed or frequency not positive, or the FRF never has ``Re G < 0``.
    """
    w = check_positive(omega, "omega", "rad/s")
    g = np.asarray(compliance, complex)
    k_ = float(check_positive(stiffness, "cutting_stiffness", "N/m^2"))
    grid = check_positive(speeds, "speeds", "rad/s")
    if w.shape != g.shape or w.ndim != 1 or np.any(np.diff(w) <= 0):
        raise OperatingPointError(
            "expected an increasing frequency grid as long as the FRF", field="omega"
        )
    if np.any(np.diff(grid) <= 0):
        raise OperatingPointError("expected increasing spindle speeds", field="speeds")
    depth = limit_depth(g, k_)
    unstable = np.isfinite(depth)
    if not unstable.any():
        raise OperatingPointError(
            "the FRF has no frequency with a negative real part: no chatter limit",
            field="compliance",
        )
    eps = lobe_phase(g)
    # lobes needed: the lowest speed on the grid, from the highest chatter frequency
    k_top = int(np.ceil(w[unstable].max() / grid[0]))
    lobes = np.arange(min(k_top, max_lobes) + 1)
    speed = lobe_speed(w[None, :], g[None, :], lobes[:, None])
    # each lobe: the segments between neighbouring unstable frequencies; where a segment
    # spans grid speeds, interpolate its depth there; the envelope keeps the smallest
    seg = unstable[:-1] & unstable[1:] & (np.abs(np.diff(eps)) < np.pi)
    i = np.flatnonzero(seg)
    d0, d1, w0, w1 = depth[i], depth[i + 1], w[i], w[i + 1]
    a, b = speed[:, i], speed[:, i + 1]  # (lobes, segments)
    j0 = np.searchsorted(grid, np.minimum(a, b).ravel(), side="left")
    j1 = np.searchsorted(grid, np.maximum(a, b).ravel(), side="right")
    cnt = j1 - j0
    pair = np.repeat(np.arange(cnt.size), cnt)  # flat (lobe, segment) of every hit
    js = j0[pair] + np.arange(pair.size) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    sg = pair % i.size
    a, b = a.ravel()[pair], b.ravel()[pair]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(b != a, (grid[js] - a) / (b - a), 0.0)
    d = d0[sg] + t * (d1[sg] - d0[sg])
    env = np.full(grid.shape, np.inf)
    env_w = np.full(grid.shape, np.nan)
    if js.size:
        order = np.lexsort((d, js))
        first = order[np.r_[True, np.diff(js[order]) != 0]]
        env[js[first]] = d[first]
        env_w[js[first]] = (w0[sg] + t * (w1[sg] - w0[sg]))[first]
    return Lobes(
        omega=w,
        compliance=g,
        stiffness=k_,
        depth=depth,
        lobes=lobes,
        speed=speed,
        grid=grid,
        envelope=env,
        envelope_hz=env_w / (2 * np.pi),
    )
