"""Model-free sparse modal fit of a model's misfit: where a resonance is missing.

A model ``M`` that misses some dynamics of a measured FRF ``H`` leaves the ratio
``R = H / M`` away from 1. A resonance the model does not have is a pole of ``R``; a
mode the model has at the wrong frequency is a pole of ``R`` at the measured frequency
(and a zero at the model's). The fit finds those poles without any physical model:

``R(s) - 1 ~ c0 + sum_k (a_k w_k^2 + b_k 2 zeta w_k s) / (s^2 + 2 zeta w_k s + w_k^2)``

on a fixed, log-spaced grid of poles ``w_k`` (one damping ``zeta``), with an L1 penalty
on the real coefficients ``(a_k, b_k)`` (the lasso, Tibshirani 1996), weighted by the
measurement's own ``1 / sigma``. The problem is a convex quadratic program (solved with
cvxpy and OSQP), so its optimum is global and needs no start; with the penalty at the
noise level (the "universal" threshold ``sqrt(2 ln p)`` of Donoho & Johnstone 1994 on
unit-norm columns) pure noise gives no pole at all, and a missing mode gives a few
adjacent grid poles, merged into one mode (:func:`modes`). Each mode is then refined by
non-linear least squares on its band (frequency, damping, strength).

Collocated FRFs (motor torque -> motor speed or angle) must stay passive: the mobility
of a passive structure at its driving point has a non-negative real part at every
frequency. The fitted ``M (1 + Delta)`` is constrained so (a linear constraint on the
coefficients), which keeps the fit from explaining noise by non-physical shapes.

Everything here is numpy, scipy and cvxpy on arrays: no part of the library's model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Grid poles per decade of frequency (a pole every ~5.9 %: within the half-power band
#: of a mode with 3 % damping, the grid's own).
POLES_PER_DECADE = 40

#: Damping ratio of the grid poles [-]: between the torsional (0.015-0.03, thesis
#: Tables 3.4/3.5) and the axial modes (0.05-0.13) of a ball-screw drive.
GRID_DAMPING = 0.03


@dataclass(frozen=True)
class SparseFit:
    """The group-lasso fit of ``R - 1`` on a pole grid.

    Attributes
    ----------
    grid : ndarray
        Grid pole frequencies [Hz].
    weight : ndarray
        Group norm of each grid pole's coefficients, in units of the weighted data
        (a pole's peak contribution in sigmas) [-].
    a, b : ndarray
        Coefficients of each grid pole [-].
    constant : float
        ``c0`` [-].
    chi2_before, chi2_after : float
        Weighted squared misfit of ``R - 1`` with no correction and with the fit [-].
    lam : float
        The penalty used.
    """

    grid: np.ndarray
    weight: np.ndarray
    a: np.ndarray
    b: np.ndarray
    constant: float
    chi2_before: float
    chi2_after: float
    lam: float


@dataclass(frozen=True)
class ResidualMode:
    """A pole of ``R`` that the model misses (one FRF).

    Attributes
    ----------
    frequency : float
        Refined undamped frequency [Hz].
    damping : float
        Refined damping ratio [-].
    strength : float
        Peak of the mode's contribution to ``|R - 1|`` over the measurement's sigma,
        i.e. how many sigmas the misfit there is [-].
    band : tuple of float
        ``(lo, hi)`` [Hz]: the mode's half-power band widened to at least +/-5 %.
    """

    frequency: float
    damping: float
    strength: float
    band: tuple[float, float]


def pole_grid(fmin: float, fmax: float, per_decade: int = POLES_PER_DECADE) -> np.ndarray:
    """Log-spaced grid pole frequencies [Hz] covering ``fmin..fmax``.

    >>> g = pole_grid(100.0, 1000.0, 10)
    >>> g.size, float(g[0]), float(g[-1])
    (11, 100.0, 1000.0)
    """
    n = max(2, int(round(per_decade * math.log10(fmax / fmin))) + 1)
    return np.geomspace(fmin, fmax, n)


def basis(frequency, grid, damping):
    """Columns ``w^2 / D`` and ``2 zeta w s / D`` with ``D = s^2 + 2 zeta w s + w^2`` of each
    grid pole on ``frequency`` [Hz] (the fit's basis)."""
    s = 2j * np.pi * np.asarray(frequency, float)[:, None]
    w = 2 * np.pi * np.asarray(grid, float)[None, :]
    den = s * s + 2 * damping * w * s + w * w
    return w * w / den, 2 * damping * w * s / den


def sparse_fit(
    frequency,
    ratio,
    sigma,
    *,
    grid=None,
    damping: float = GRID_DAMPING,
    mobility=None,
    penalty: float = 1.0,
) -> SparseFit:
    """Group-lasso fit of ``ratio - 1`` on a pole grid (module docstring).

    Parameters
    ----------
    frequency : array_like
        Measured frequencies [Hz].
    ratio : array_like of complex
        ``H / M``, measurement over model [-].
    sigma : array_like
        Standard deviation of ``ln H`` per point (relative error of ``H``) [-].
    grid : array_like, optional
        Pole frequencies [Hz]; default :func:`pole_grid` over the data's range.
    damping : float
        Damping ratio of the grid poles [-].
    mobility : array_like of complex, optional
        For a collocated FRF, the model's driving-point mobility on ``frequency`` (speed
        per torque); the fitted ``mobility (1 + Delta)`` is kept passive (non-negative
        real part).
    penalty : float
        Multiplies the universal threshold ``sqrt(2 ln p)`` [-].

    Returns
    -------
    SparseFit

    Examples
    --------
    A mode at 300 Hz that the model lacks is found; noise alone gives nothing:

    >>> f = np.geomspace(50, 1000, 200)
    >>> s = 2j * np.pi * f
    >>> w = 2 * np.pi * 300
    >>> r = (s**2 + 2 * 0.02 * w * 1.1 * s + (1.1 * w) ** 2) / (s**2 + 2 * 0.02 * w * s + w**2) / 1.21
    >>> fit = sparse_fit(f, r, np.full(f.size, 0.01))
    >>> [round(m.frequency) for m in modes(fit, f, r, np.full(f.size, 0.01))]
    [300]
    >>> rng = np.random.default_rng(0)
    >>> noise = 1 + 0.01 * (rng.standard_normal(200) + 1j * rng.standard_normal(200)) / np.sqrt(2)
    >>> modes(sparse_fit(f, noise, np.full(f.size, 0.01)), f, noise, np.full(f.size, 0.01))
    ()
    """
    f = np.asarray(frequency, float)
    r = np.asarray(ratio, complex)
    wgt = 1.0 / np.asarray(sigma, float)
    grid = pole_grid(max(f.min(), 1.0), f.max()) if grid is None else np.asarray(grid, float)
    a_cols, b_cols = basis(f, grid, damping)
    k = grid.size
    phi = np.concatenate([np.ones((f.size, 1)), a_cols, b_cols], axis=1) * wgt[:, None]
    y = (r - 1.0) * wgt
    pr = np.concatenate([phi.real, phi.imag])
    yr = np.concatenate([y.real, y.imag])
    norms = np.linalg.norm(pr, axis=0)
    norms[norms == 0] = 1.0
    pr = pr / norms
    lam = penalty * math.sqrt(2.0 * math.log(2 * k))
    bound = None
    if mobility is not None:
        m = np.asarray(mobility, complex)
        # Re(m (1 + Phi theta)) >= 0 at every point, Phi unweighted and unnormalised
        raw = np.concatenate([np.ones((f.size, 1)), a_cols, b_cols], axis=1) / norms
        lhs = (m[:, None] * raw).real
        scale = np.maximum(np.abs(m), 1e-300)
        bound = (lhs / scale[:, None], -m.real / scale)
    th = _lasso(pr, yr, lam, bound)
    if th is None:
        zero = np.zeros(k)
        chi0 = float(yr @ yr)
        return SparseFit(grid, zero, zero, zero, 0.0, chi0, chi0, lam)
    fitted = pr @ th
    v = th / norms
    a, b = v[1 : 1 + k], v[1 + k :]
    # a group's size in sigmas: its columns' norm times its coefficients
    weight = np.hypot(th[1 : 1 + k], th[1 + k :])
    weight[weight < 1e-6 * max(weight.max(initial=0.0), 1e-300)] = 0.0
    return SparseFit(
        grid=grid,
        weight=weight,
        a=a,
        b=b,
        constant=float(v[0]),
        chi2_before=float(yr @ yr),
        chi2_after=float(np.sum((fitted - yr) ** 2)),
        lam=lam,
    )


def _lasso(a, y, lam: float, bound=None) -> np.ndarray | None:
    """``argmin 0.5 |a theta - y|^2 + lam |theta[1:]|_1`` subject to ``g theta >= h`` for
    ``bound = (g, h)``: the lasso as the quadratic program OSQP solves (Stellato et al.,
    Math. Prog. Comp. 12, 2020), with ``|theta_i| <= t_i``. OSQP directly rather than
    through cvxpy: the same solver and tolerances, without cvxpy's canonicalisation of
    each new problem (~60 ms of a ~100 ms fit, on every FRF of every round). CLARABEL
    (through cvxpy) when OSQP does not solve it. None: no solution."""
    import osqp
    import scipy.sparse as sp

    m, p = a.shape
    q1 = p - 1
    # x = (theta, r, t): min 0.5 r'r + lam sum t, a theta - r = y, |theta[1:]| <= t (the
    # residual as its own variable keeps the problem as well conditioned as cvxpy's form)
    hess = sp.block_diag(
        [sp.csc_matrix((p, p)), sp.eye(m, format="csc"), sp.csc_matrix((q1, q1))], format="csc"
    )
    lin = np.concatenate([np.zeros(p + m), np.full(q1, lam)])
    eye = sp.eye(q1, format="csc")
    pick = sp.hstack([sp.csc_matrix((q1, 1)), eye], format="csc")  # theta[1:]
    none_r = sp.csc_matrix((q1, m))
    rows = [
        sp.hstack([sp.csc_matrix(a), -sp.eye(m, format="csc"), sp.csc_matrix((m, q1))]),
        sp.hstack([pick, none_r, -eye]),
        sp.hstack([-pick, none_r, -eye]),
    ]
    lower = [np.asarray(y, float), np.full(2 * q1, -np.inf)]
    upper = [np.asarray(y, float), np.zeros(2 * q1)]
    if bound is not None:
        g, h = bound
        rows.append(sp.hstack([sp.csc_matrix(g), sp.csc_matrix((g.shape[0], m + q1))]))
        lower.append(np.asarray(h, float))
        upper.append(np.full(g.shape[0], np.inf))
    solver = osqp.OSQP()
    solver.setup(
        P=sp.triu(hess, format="csc"),
        q=lin,
        A=sp.vstack(rows, format="csc"),
        l=np.concatenate(lower),
        u=np.concatenate(upper),
        eps_abs=1e-5,
        eps_rel=1e-5,
        max_iter=20000,
        polishing=True,
        verbose=False,
    )
    res = solver.solve(raise_error=False)
    status = str(res.info.status).lower()
    if res.x is not None and "solved" in status and "inaccurate" not in status:
        return np.asarray(res.x[:p], float)
    return _lasso_clarabel(a, y, lam, bound)


def _lasso_clarabel(a, y, lam: float, bound=None) -> np.ndarray | None:
    import cvxpy as cp

    theta = cp.Variable(a.shape[1])
    cost = 0.5 * cp.sum_squares(a @ theta - y) + lam * cp.norm1(theta[1:])
    constraints = [] if bound is None else [bound[0] @ theta >= bound[1]]
    problem = cp.Problem(cp.Minimize(cost), constraints)
    try:
        problem.solve(solver="CLARABEL")
    except cp.error.SolverError:
        return None
    return None if theta.value is None else np.asarray(theta.value, float)


def _one_mode(s, fn, zeta, a, b, c):
    w = 2 * np.pi * fn
    return c + (a * w * w + b * 2 * zeta * w * s) / (s * s + 2 * zeta * w * s + w * w)


def _refine(f, r, sigma, f0, zeta0):
    """Frequency, damping and strength of one mode of ``r - 1`` near ``f0``."""
    from scipy.optimize import least_squares

    band = (f > f0 / 1.35) & (f < f0 * 1.35)
    if band.sum() < 6:
        return f0, zeta0, 0.0
    fb, rb, wb = f[band], r[band], 1.0 / sigma[band]
    s = 2j * np.pi * fb

    def res(p):
        fn, zeta = math.exp(p[0]), math.exp(p[1])
        d = (_one_mode(s, fn, zeta, p[2], p[3], p[4] + 1j * p[5]) - (rb - 1.0)) * wb
        return np.concatenate([d.real, d.imag])

    def jac(p):
        # d/d(ln f, ln zeta, a, b, Re c, Im c) of the mode, N / D with N = a w^2 + 2 b zeta w s,
        # D = s^2 + 2 zeta w s + w^2 (analytic: the finite differences cost 7 evaluations)
        w, zeta, a, b = 2 * np.pi * math.exp(p[0]), math.exp(p[1]), p[2], p[3]
        den = s * s + 2 * zeta * w * s + w * w
        num = a * w * w + 2 * b * zeta * w * s
        d_w = ((2 * a * w + 2 * b * zeta * s) * den - num * (2 * zeta * s + 2 * w)) / den**2
        d_z = (2 * b * w * s * den - num * 2 * w * s) / den**2
        cols = (
            np.stack(
                [
                    w * d_w,
                    zeta * d_z,
                    w * w / den,
                    2 * zeta * w * s / den,
                    np.ones_like(s),
                    1j * np.ones_like(s),
                ],
                axis=1,
            )
            * wb[:, None]
        )
        return np.concatenate([cols.real, cols.imag])

    x0 = [math.log(f0), math.log(zeta0), 0.0, 0.0, 0.0, 0.0]
    lo = [math.log(f0 / 1.3), math.log(1e-3), -np.inf, -np.inf, -np.inf, -np.inf]
    hi = [math.log(f0 * 1.3), math.log(0.5), np.inf, np.inf, np.inf, np.inf]
    try:
        sol = least_squares(res, x0, jac=jac, bounds=(lo, hi), x_scale="jac", max_nfev=30)
    except ValueError:
        return f0, zeta0, 0.0
    fn, zeta = math.exp(sol.x[0]), math.exp(sol.x[1])
    mode = _one_mode(s, fn, zeta, sol.x[2], sol.x[3], 0.0)
    return fn, zeta, float(np.max(np.abs(mode) * wb))


def modes(
    fit: SparseFit, frequency, ratio, sigma, *, min_strength: float = 3.0, most: int = 3
) -> tuple[ResidualMode, ...]:
    """The distinct modes of a :class:`SparseFit`, refined, strongest first.

    Adjacent non-zero grid poles form one mode; its start frequency is their
    weight-averaged log frequency. The ``most`` heaviest are refined; after refinement a
    mode weaker than ``min_strength`` sigmas is dropped.
    """
    w = fit.weight
    on = np.flatnonzero(w > 0)
    if on.size == 0:
        return ()
    groups, cur = [], [on[0]]
    for i in on[1:]:
        if i - cur[-1] <= 2:  # one empty grid pole between two still belongs together
            cur.append(i)
        else:
            groups.append(cur)
            cur = [i]
    groups.append(cur)
    groups = sorted(groups, key=lambda g: -float(np.sum(w[g])))[:most]
    f = np.asarray(frequency, float)
    r = np.asarray(ratio, complex)
    sg = np.asarray(sigma, float)
    out = []
    for g in groups:
        wg = w[g]
        f0 = float(np.exp(np.sum(wg * np.log(fit.grid[g])) / np.sum(wg)))
        fn, zeta, strength = _refine(f, r, sg, f0, GRID_DAMPING)
        if strength < min_strength:
            continue
        half = max(zeta, 0.05)
        out.append(ResidualMode(fn, zeta, strength, (fn * (1 - half), fn * (1 + half))))
    return tuple(sorted(out, key=lambda m: -m.strength))
