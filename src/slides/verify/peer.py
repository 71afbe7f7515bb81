"""The P-PI cascade assembled from python-control objects: a peer of the closed loop.

A peer of :mod:`slides.stages.closed_loop` for the filter-free loop: the same signal
chain (thesis §2.3.1, fig. 2.16), but every block is a ``control`` system and every
dead time ``e^{-sT}`` is a Padé approximant ``P(s) = N(s) / D(s)``
(``control.pade``). The sampled-data blocks become exact rational functions of
that ``P``, as ``z^-1 = e^{-sT}`` is replaced by ``N / D``:

* zero-order hold ``(1 - e^{-sT}) / (sT) = (D - N) / (s T D)``; ``D - N`` vanishes at
  ``s = 0`` (``N(0) = D(0)``), so the factor ``s`` is divided out of it exactly;
* backward difference ``(1 - e^{-sT}) / T = (D - N) / (T D)``;
* discrete PI ``kvp (1 + T / (Tn (1 - e^{-sT}))) = kvp (1 + T D / (Tn (D - N)))``.

The plant is rebuilt from the two-mass parameters (thesis eq. 1.32, 1.37), not
taken from :mod:`slides.plant.structural`. The elementary blocks are written as
``control.tf`` and turned into state space before they are connected with
``series`` and ``feedback``: multiplying transfer-function polynomials of order
~30 whose coefficients span ``Tv**k`` loses every digit, state-space
interconnection does not.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.linalg import matrix_balance

from slides.model.design import Gains
from slides.plant.loop import LoopBlocks
from slides.plant.mechanics import AxisMechanics
from slides.stages.closed_loop import cutoff, default_omega

#: Padé order of every dead time (odd: see ``_Sampled``); tests/verify/test_peer.py
#: justifies the choice.
DEFAULT_PADE_ORDER = 5


@dataclass(frozen=True)
class PeerResult:
    """Closed position loop of the python-control peer.

    Attributes
    ----------
    omega : ndarray
        Frequencies [rad/s].
    position_frf : ndarray
        Slide position / position setpoint on ``omega`` [-].
    cutoff_hz : float
        First crossing of -3 dB or -180 deg (thesis §4.1) [Hz]; NaN if none.
    peak_db : float
        Largest |T| on ``omega`` [dB].
    sys : control.StateSpace
        The closed loop, position setpoint [m] -> slide position [m].
    pade_order : int
        Order of every Padé approximant.
    """

    omega: np.ndarray
    position_frf: np.ndarray
    cutoff_hz: float
    peak_db: float
    sys: control.StateSpace
    pade_order: int


class _Sampled:
    """Padé-based blocks of one clock period ``T`` [s]."""

    def __init__(self, t: float, order: int):
        if order < 1 or order % 2 == 0:
            # even orders: N and D share the leading coefficient, so 1 - N/D -> 0 as
            # s -> oo and the Padé PI T D / (Tn (D - N)) is improper
            raise ValueError(f"pade_order must be odd and >= 1, got {order}")
        self.t = t
        num, den = control.pade(t, order)
        self.n, self.d = np.asarray(num, float), np.asarray(den, float)
        self.dn = np.polysub(self.d, self.n)  # D - N, a root at s = 0

    def delay(self):
        """e^{-sT} ~ N / D."""
        return control.tf(self.n, self.d)

    def _dn_over_s(self):
        q, r = np.polydiv(self.dn, [1.0, 0.0])
        if abs(r[-1]) > 1e-9 * np.abs(self.d).max():
            raise ArithmeticError("D - N of the Padé approximant has no root at s = 0")
        return q

    def zoh(self):
        """(1 - e^{-sT}) / (sT) ~ (D - N) / (s T D), the s divided out."""
        return control.tf(self._dn_over_s(), self.t * self.d)

    def backward_difference(self):
        """(1 - e^{-sT}) / T ~ (D - N) / (T D) [1/s]."""
        return control.tf(self.dn, self.t * self.d)

    def discrete_pi(self, kp: float, tn: float):
        """kp (1 + T / (Tn (1 - e^{-sT}))) ~ kp (1 + T D / (Tn (D - N)))."""
        return kp * (1 + control.tf(self.t * self.d, tn * self.dn))


def _ss(tf):
    """``tf`` as a state space, diagonally balanced (the companion form of a Padé
    denominator has entries from 1 to ``T**-n``; balancing keeps ``sI - A`` well
    conditioned for the frequency response)."""
    sys = control.ss(tf)
    if sys.nstates == 0:
        return sys
    _, (scale, _) = matrix_balance(sys.A, permute=False, separate=True)
    # A' = S^-1 A S, B' = S^-1 B, C' = C S with S = diag(scale)
    return control.ss(
        sys.A * scale[None, :] / scale[:, None],
        sys.B / scale[:, None],
        sys.C * scale[None, :],
        sys.D,
    )


def peer_closed_loop(
    mechanics: AxisMechanics,
    blocks: LoopBlocks,
    *,
    gains: Gains,
    omega=None,
    pade_order: int = DEFAULT_PADE_ORDER,
) -> PeerResult:
    """Closed-loop position FRF and cut-off of the python-control peer.

    Parameters
    ----------
    mechanics : AxisMechanics
        Two-mass parameters ``m1``, ``m2``, ``k``, ``c``, ``lead`` [SI].
    blocks : LoopBlocks
        Clocks, DSC switch, current-loop model and delays; no filters (ValueError).
    gains : Gains
        ``kxp`` [1/s], ``kvp`` [N m s/rad], ``tn`` [s].
    omega : array_like, optional
        Frequencies [rad/s]; default :func:`slides.stages.closed_loop.default_omega`.
    pade_order : int
        Order of the Padé approximant of every dead time [-].

    Returns
    -------
    PeerResult
    """
    if blocks.lowpass is not None or blocks.notches:
        raise ValueError("the python-control peer is for the filter-free loop")
    if not blocks.plant.is_two_mass or blocks.current_dead_time:
        raise ValueError("the python-control peer models the two-mass plant only")
    omega = default_omega(blocks) if omega is None else np.asarray(omega, float)
    m1, m2, k, c = mechanics.m1, mechanics.m2, mechanics.k, mechanics.c
    g = mechanics.g
    v = _Sampled(blocks.speed_period, pade_order)
    p = _Sampled(blocks.position_period, pade_order)

    def dead_time(t):
        return control.tf([1.0], [1.0]) if t == 0 else _Sampled(t, pade_order).delay()

    wc = 2 * np.pi * blocks.current_bandwidth
    if blocks.current_model == "pt2":
        zeta = blocks.current_damping
        current = control.tf([wc * wc], [1.0, 2 * zeta * wc, wc * wc])
    else:
        current = control.tf([1.0], [1.0 / wc, 1.0])  # eq. 2.4
    # eq. 1.32 (force -> shaft) scaled to torque -> motor angle; eq. 1.37 / g
    torque_to_angle = g * g * control.tf([m2, c, k], [m1 * m2, c * (m1 + m2), k * (m1 + m2), 0, 0])
    angle_to_slide = control.tf([c, k], [m2, c, k]) / g

    pi = _ss(v.discrete_pi(gains.kvp, gains.tn))
    actuator = control.series(_ss(v.delay()), _ss(v.zoh()), _ss(current))
    plant = _ss(torque_to_angle)
    sensor = control.series(
        _ss(v.backward_difference()), _ss(dead_time(blocks.speed_feedback_delay))
    )
    # speed setpoint [rad/s] -> motor angle [rad]
    speed_closed = control.feedback(control.series(pi, actuator, plant), sensor)
    # linear speed setpoint [m/s] -> slide position [m]
    v_stage = g * control.series(speed_closed, _ss(angle_to_slide))
    # the Tp hold re-sampled every Tv: e^{-sTp} (1/N) sum_{i<N} e^{-s i Tv}, the same
    # block as closed_loop's sampled_hold, each delay a Padé approximant
    n_hold = int(round(blocks.position_period / blocks.speed_period))
    terms = [control.tf([1.0], [1.0])] + [
        _Sampled(i * blocks.speed_period, pade_order).delay() for i in range(1, n_hold)
    ]
    held = _ss(terms[0])
    for term in terms[1:]:
        held = control.parallel(held, _ss(term))
    hold_p = control.series(_ss(p.delay()), held * (1.0 / n_hold))
    fwd = gains.kxp * v_stage
    if not blocks.dsc:
        fwd = control.series(hold_p, fwd)
    closed = control.feedback(fwd, _ss(dead_time(blocks.position_feedback_delay)))
    if blocks.dsc:
        closed = control.series(hold_p, closed)
    frf = np.asarray(control.frequency_response(closed, omega).complex).reshape(-1)
    fc, peak = cutoff(frf, omega)
    return PeerResult(
        omega=omega,
        position_frf=frf,
        cutoff_hz=float(fc),
        peak_db=float(peak),
        sys=closed,
        pade_order=pade_order,
    )
