"""Multirate time-domain simulation of the sampled P-PI cascade (a check of the loop).

The frequency-domain stage :mod:`slides.stages.closed_loop` treats the sampled loop
quasi-continuously (aliases neglected). This module checks that by simulating the
same controllers, each discrete at its own clock, driving the continuous plant, and
identifying the closed-loop position FRF (slide position / position setpoint) with
stepped sines.

Structure (thesis §2.3.1, fig. 2.16; the conventions of ``closed_loop``):

* continuous part, built here from the physical parameters (thesis §1.7, fig. 1.18):
  force ``F = T 2 pi / l`` on the equivalent rotary mass ``m1``, spring ``k`` and
  damper ``c`` to the slide mass ``m2``, the closed current loop (eq. 2.4 first-order
  lag, or a PT2) from torque setpoint to torque; outputs motor angle
  ``phi = x1 2 pi / l`` and slide position ``x2``. The torque setpoint is piecewise
  constant over the speed period ``Tv``, so the exact (matrix-exponential) ZOH
  discretisation at ``Tv`` is the continuous solution at the sample instants;
* speed controller at ``Tv``: speed = backward difference of the sampled motor angle
  ``(phi[k] - phi[k-1]) / Tv``; PI ``kvp (e[k] + I[k])`` with the backward-Euler
  integrator ``I[k] = I[k-1] + Tv / Tn e[k]``; its output is applied one cycle later
  (computation delay) and held for ``Tv``;
* position controller, P gain ``kxp`` [1/s] on the error [m], times ``2 pi / l`` for
  a motor-speed setpoint [rad/s]. Without DSC it runs at ``Tp``: the output computed
  at ``t_n`` is applied from ``t_n + Tp`` (the speed controller's cycle at that
  instant takes it over) and held for ``Tp``. With DSC it runs at ``Tv`` in the
  drive; the NC samples the setpoint at ``t_n`` and the drive uses it from
  ``t_n + Tp``, held for ``Tp``;
* the linear encoder's value reaches the position controller after
  ``position_feedback_delay``; the speed measurement after ``speed_feedback_delay``.

Every period and delay must be an integer number of speed periods (true for all
clock pairs 500/1000 Hz x 8/16 kHz and the default 1.5 ms feedback delay).

What the check found (tests/verify/test_timesim.py): the Tp-held value read by the
speed controller at Tv is an N-sample hold ``e^{-sTp} ZOH_Tp / ZOH_Tv``, where the
quasi-continuous model has ``e^{-sTp} ZOH_Tp``: half a speed period of phase
(171/N deg at 0.95 x the position Nyquist frequency). Besides that, only the
aliasing of the Tp-sampled position loop (no DSC) remains, as the first alias term
predicts.

Nothing here uses the frequency-domain transfers (``Rational``, ``control_blocks``,
``closed_loop``): they are what is being checked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import cont2discrete

from slides.model.design import Gains
from slides.physics import drive
from slides.plant.loop import LoopBlocks
from slides.plant.mechanics import AxisMechanics


@dataclass(frozen=True)
class TimeSimResult:
    """Closed-loop position FRF identified in the time domain.

    Attributes
    ----------
    freqs : ndarray
        Excitation frequencies [Hz].
    H : ndarray
        Slide position / position setpoint [-], complex, one per frequency.
    settle_time : float
        Time simulated before every measurement window [s].
    measure_time : ndarray
        Length of each frequency's measurement window [s].
    spectral_radius : float
        Largest |eigenvalue| of the closed loop's state transition over one position
        period [-]; < 1 for a stable loop. Transients decay as ``rho ** (t / Tp)``.
    speed_period, position_period : float
        The clocks ``Tv`` and ``Tp`` [s].
    """

    freqs: np.ndarray
    H: np.ndarray
    settle_time: float
    measure_time: np.ndarray
    spectral_radius: float
    speed_period: float
    position_period: float

    @property
    def omega(self) -> np.ndarray:
        """Excitation frequencies [rad/s]."""
        return 2 * np.pi * self.freqs


def two_mass_state_space(
    m1,
    m2,
    k,
    c,
    lead,
    *,
    current_bandwidth,
    current_model="first_order",
    current_damping=0.7,
):
    """Continuous state space of current loop + two-mass drive (thesis fig. 1.18, eq. 2.4).

    Parameters
    ----------
    m1 : float
        Equivalent rotary mass [kg] (eq. 1.31).
    m2 : float
        Translating mass [kg].
    k : float
        Axial stiffness between the masses [N/m].
    c : float
        Damping between the masses [N s/m].
    lead : float
        Screw lead [m].
    current_bandwidth : float
        Bandwidth of the closed current loop [Hz].
    current_model : {"first_order", "pt2"}
        ``1 / (s / w + 1)`` (eq. 2.4) or ``w^2 / (s^2 + 2 zeta w s + w^2)``,
        ``w = 2 pi current_bandwidth``.
    current_damping : float
        ``zeta`` of the PT2 [-].

    Returns
    -------
    A, B, C : ndarray
        ``dx/dt = A x + B u``, ``y = C x`` with states ``[x1 [m], v1 [m/s], x2 [m],
        v2 [m/s], T [N m]]`` (+ ``dT/dt`` [N m/s] for the PT2), input the torque
        setpoint ``u`` [N m], outputs ``[phi [rad], x2 [m]]``.

    Notes
    -----
    ``m1 x1'' = F - k (x1 - x2) - c (x1' - x2')``, ``m2 x2'' = k (x1 - x2) +
    c (x1' - x2')`` with ``F = T 2 pi / l`` and ``phi = x1 2 pi / l`` (thesis §1.7.1).

    Examples
    --------
    The mechanical poles sit at the structural resonance, eq. 1.33 (119.5 Hz for
    the z axis of Table 2.3):

    >>> A, B, C = two_mass_state_space(1500, 350, 1.6e8, 1.5e4, 0.006, current_bandwidth=1e3)
    >>> round(float(np.abs(np.linalg.eigvals(A[:4, :4])).max() / (2 * np.pi)), 1)
    119.5
    """
    g = drive.rotation_per_translation(lead)
    w = 2 * np.pi * current_bandwidth
    if current_model not in ("first_order", "pt2"):
        raise ValueError(f"current_model {current_model!r}; expected 'first_order' or 'pt2'")
    nc = 5 if current_model == "first_order" else 6
    A = np.zeros((nc, nc))
    B = np.zeros((nc, 1))
    A[0, 1] = 1.0
    A[1, :4] = [-k / m1, -c / m1, k / m1, c / m1]
    A[1, 4] = g / m1
    A[2, 3] = 1.0
    A[3, :4] = [k / m2, c / m2, -k / m2, -c / m2]
    if current_model == "first_order":
        A[4, 4] = -w
        B[4, 0] = w
    else:
        A[4, 5] = 1.0
        A[5, 4:6] = [-w * w, -2 * current_damping * w]
        B[5, 0] = w * w
    C = np.zeros((2, nc))
    C[0, 0] = g
    C[1, 2] = 1.0
    return A, B, C


def _cycles(t, tv, what):
    """``t / tv`` as an integer, or ValueError."""
    n = int(round(t / tv))
    if n < 0 or abs(n * tv - t) > 1e-9 * max(t, tv):
        raise ValueError(
            f"{what} {t * 1e3:g} ms is not an integer number of speed periods "
            f"({tv * 1e6:g} us); the multirate simulation needs integer ratios"
        )
    return n


class _Cascade:
    """One step of the sampled cascade at the speed clock, batched over rows.

    State columns: continuous part (nc), previous motor angle, PI integrator, torque
    setpoint waiting for the next cycle, the Tp-held value in use and the one waiting
    for the next position cycle (speed setpoint without DSC, position setpoint with
    DSC), the slide-position delay line (d), the measured-speed delay line (ds).
    """

    def __init__(self, mech: AxisMechanics, blocks: LoopBlocks, gains: Gains):
        if blocks.lowpass is not None or blocks.notches:
            raise ValueError("the time-domain simulation models no current-setpoint filters")
        # an effect that changes the structure (torsion, tool, friction) or adds a
        # current-loop dead time: refuse it rather than simulate the wrong plant
        if not blocks.plant.is_two_mass or blocks.current_dead_time:
            raise ValueError("the time-domain simulation models the two-mass plant only")
        tv, tp = blocks.speed_period, blocks.position_period
        self.tv, self.tp = tv, tp
        n = _cycles(tp, tv, "position period")
        if n < 1:
            raise ValueError("position period shorter than the speed period")
        self.n = n
        self.d = _cycles(blocks.position_feedback_delay, tv, "position_feedback_delay")
        self.ds = _cycles(blocks.speed_feedback_delay, tv, "speed_feedback_delay")
        A, B, C = two_mass_state_space(
            mech.m1,
            mech.m2,
            mech.k,
            mech.c,
            mech.lead,
            current_bandwidth=blocks.current_bandwidth,
            current_model=blocks.current_model,
            current_damping=blocks.current_damping,
        )
        ad, bd, *_ = cont2discrete((A, B, C, np.zeros((2, 1))), tv, method="zoh")
        self.adt = ad.T.copy()  # rows are states: x_next = x @ Ad^T + u Bd^T
        self.bd = bd[:, 0].copy()
        self.c_phi, self.c_x2 = C[0].copy(), C[1].copy()
        self.nc = nc = A.shape[0]
        self.g = mech.g
        self.dsc = blocks.dsc
        self.kxp, self.kvp, self.tn = gains.kxp, gains.kvp, gains.tn
        self.PHI, self.INT, self.U, self.APPLY, self.NEXT = nc, nc + 1, nc + 2, nc + 3, nc + 4
        self.XL = nc + 5
        self.SL = self.XL + self.d
        self.nz = self.SL + self.ds

    def step(self, z, j, r):
        """State at ``t_{k+1}`` from the state at ``t_k``, ``j = k mod N``.

        ``r`` is the position setpoint at ``t_k`` [m]; only read at position instants.
        Returns ``(z_next, x2(t_k))``.
        """
        nc, d, ds = self.nc, self.d, self.ds
        xc = z[:, :nc]
        phi = xc @ self.c_phi
        x2 = xc @ self.c_x2
        out = np.empty_like(z)
        # speed sensor: backward difference of the sampled angle, optional delay line
        speed = (phi - z[:, self.PHI]) / self.tv
        if ds:
            sl = z[:, self.SL : self.SL + ds]
            out[:, self.SL] = speed
            out[:, self.SL + 1 : self.SL + ds] = sl[:, :-1]
            speed = sl[:, -1]
        # linear encoder: delay line of d speed periods
        if d:
            xl = z[:, self.XL : self.XL + d]
            x2m = xl[:, -1]
            out[:, self.XL] = x2
            out[:, self.XL + 1 : self.XL + d] = xl[:, :-1]
        else:
            x2m = x2
        # position loop
        if j == 0:  # position instant t_n: hand over the held value, sample a new one
            apply = z[:, self.NEXT]
            nxt = r if self.dsc else self.kxp * self.g * (r - x2m)
        else:
            apply, nxt = z[:, self.APPLY], z[:, self.NEXT]
        w_set = self.kxp * self.g * (apply - x2m) if self.dsc else apply
        # speed PI, backward-Euler integrator
        e = w_set - speed
        integ = z[:, self.INT] + (self.tv / self.tn) * e
        torque = self.kvp * (e + integ)
        # computation delay: the torque setpoint of the previous cycle is held over
        # [t_k, t_k+1); this cycle's waits in U
        out[:, :nc] = xc @ self.adt + z[:, self.U, None] * self.bd
        out[:, self.PHI] = phi
        out[:, self.INT] = integ
        out[:, self.U] = torque
        out[:, self.APPLY] = apply
        out[:, self.NEXT] = nxt
        return out, x2

    def monodromy(self):
        """State transition over one position period (row convention), zero setpoint."""
        z = np.eye(self.nz)
        zero = np.zeros(self.nz)
        for j in range(self.n):
            z, _ = self.step(z, j, zero)
        return z


def identify_position_frf(
    mechanics: AxisMechanics,
    blocks: LoopBlocks,
    *,
    gains: Gains,
    freqs,
    periods: int = 10,
    min_settle: float = 0.3,
    settle_tolerance: float = 1e-6,
) -> TimeSimResult:
    """Closed-loop position FRF of the sampled cascade by stepped sines.

    Parameters
    ----------
    mechanics : AxisMechanics
        Lumped two-mass parameters (``m1``, ``m2``, ``k``, ``c``, ``lead``) [SI].
    blocks : LoopBlocks
        Clocks, DSC switch, current-loop model and measurement delays. Its plant
        transfers are not used: the plant is rebuilt from ``mechanics``, so a plant
        effect is not seen (extra modes are rejected with ValueError).
    gains : Gains
        ``kxp`` [1/s], ``kvp`` [N m s/rad], ``tn`` [s].
    freqs : array_like
        Excitation frequencies [Hz], below half the speed clock.
    periods : int
        Minimum number of excitation periods in each measurement window [-].
    min_settle : float
        Minimum time simulated before the measurement windows [s].
    settle_tolerance : float
        Transients must have decayed to this fraction, judged by the spectral radius
        of the position-period state transition [-].

    Returns
    -------
    TimeSimResult

    Raises
    ------
    ValueError
        A clock or delay ratio is not an integer, the blocks hold features the
        simulation does not model (filters, extra plant modes), or the sampled
        closed loop is unstable.

    Notes
    -----
    All frequencies run at once, as a batch of independent state vectors; the loop
    is over time steps only. Each run starts at rest with the setpoint
    ``r(t) = exp(j w t)`` [m]: the loop is real and linear, so this is a cosine and a
    sine run side by side, and there is no negative-frequency image to leak into
    the correlation. After the settling time the slide position at the speed-clock
    instants is correlated with ``exp(-j w t_k)``, and ``H = Y / R`` with ``R`` the
    same correlation of the setpoint. Each window covers at least ``periods``
    excitation periods and a whole number of position periods, which makes the
    components the Tp-sampling creates at ``w + m 2 pi / Tp`` sum to zero exactly;
    what remains in ``H`` besides the fundamental is the residue of the transient
    (below ``settle_tolerance``) and the images at multiples of the speed clock,
    which the plant attenuates by orders of magnitude.
    """
    sim = _Cascade(mechanics, blocks, gains)
    freqs = np.atleast_1d(np.asarray(freqs, float))
    if np.any(freqs <= 0) or np.any(freqs >= 0.5 / sim.tv):
        raise ValueError("freqs must lie in (0, speed clock / 2)")
    rho = float(np.abs(np.linalg.eigvals(sim.monodromy())).max())
    if not rho < 1.0:
        raise ValueError(f"sampled closed loop is unstable (spectral radius {rho:.6f} >= 1)")
    n = sim.n
    cycles_settle = int(np.ceil(np.log(settle_tolerance) / np.log(rho))) if rho > 0 else 1
    cycles_settle = max(cycles_settle, int(np.ceil(min_settle / sim.tp)))
    # measurement windows: >= `periods` periods, whole position periods
    cycles_meas = np.ceil(periods / (freqs * sim.tp) - 1e-9).astype(int)
    k_settle = cycles_settle * n
    k_total = k_settle + int(cycles_meas.max()) * n
    omega = 2 * np.pi * freqs
    z = np.zeros((freqs.size, sim.nz), dtype=complex)
    x2 = np.empty((k_total, freqs.size), dtype=complex)
    # setpoint samples at the position instants t_n = n Tp (the only ones read)
    tpos = np.arange(0, k_total, n)[:, None] * sim.tv
    r_pos = np.exp(1j * omega[None, :] * tpos)
    zero = np.zeros(freqs.size, dtype=complex)
    for k in range(k_total):
        j = k % n
        z, x2[k] = sim.step(z, j, r_pos[k // n] if j == 0 else zero)
    h = np.empty(freqs.size, dtype=complex)
    for i, m in enumerate(cycles_meas):
        k0 = k_total - m * n
        t = np.arange(k0, k_total) * sim.tv
        e = np.exp(-1j * omega[i] * t)
        r = np.exp(1j * omega[i] * t)  # the continuous setpoint at the same instants
        h[i] = np.sum(x2[k0:, i] * e) / np.sum(r * e)
    return TimeSimResult(
        freqs=freqs,
        H=h,
        settle_time=k_settle * sim.tv,
        measure_time=cycles_meas * sim.tp,
        spectral_radius=rho,
        speed_period=sim.tv,
        position_period=sim.tp,
    )
