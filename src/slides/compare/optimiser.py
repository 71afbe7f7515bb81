"""The fit: least squares over log-parameters within bounds, from a coarse scan; BIC."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slides import kept
from slides.compare.parameters import FreeParameter
from slides.compare.residuals import Evaluation, Objective


def bic(chi2: float, n: int, k: int) -> float:
    """Bayesian information criterion of the Gaussian residual model, ``chi2 + k ln n``.

    The residuals are normalised by a ``sigma`` estimated from the data without the model
    (the FRF's point-to-point scatter, the peaks' line spacing; module docstring), so the
    log-likelihood is ``-chi2 / 2`` up to a constant and ``BIC = chi2 + k ln n``
    (Schwarz 1978; Kass & Raftery, JASA 90, 1995). Lower is better. (Estimating the scale
    from the residuals instead, ``n ln(chi2 / n)``, lets a large misfit elsewhere, e.g. an
    unexplained peak, mask a real improvement.)

    Examples
    --------
    >>> bic(100.0, 100, 0), round(bic(100.0, 100, 1) - bic(100.0, 100, 0), 3)
    (100.0, 4.605)
    """
    n = max(int(n), 1)
    return float(chi2) + k * math.log(n)


@dataclass(frozen=True, eq=False)
class FitResult:
    """Outcome of :func:`fit`.

    Attributes
    ----------
    free : tuple of FreeParameter
    values : ndarray
        Fitted values [SI].
    sigma : ndarray
        One-standard-deviation uncertainty of each value [SI], from the Jacobian at the
        solution (``cov(u) = s^2 (J^T J)^-1`` in the fit coordinates ``u = ln x`` (or
        ``x``) with ``s^2 = chi^2 / (n - k)`` over the residuals the parameters move,
        propagated to ``x``); inf when the data do not determine it.
    evaluation : Evaluation
        At the fitted values, on the full data.
    nfev : int
        Model evaluations used.
    message : str
    """

    free: tuple[FreeParameter, ...]
    values: np.ndarray
    sigma: np.ndarray
    evaluation: Evaluation
    nfev: int
    message: str = ""

    @property
    def chi2(self) -> float:
        return self.evaluation.chi2

    @property
    def n(self) -> int:
        return self.evaluation.n

    @property
    def k(self) -> int:
        return len(self.free)

    def value(self, key: str) -> float:
        for p, v in zip(self.free, self.values, strict=True):
            if p.key == key:
                return float(v)
        raise KeyError(key)

    def parameters(self) -> list[dict]:
        return [
            {
                "name": p.key,
                "effect": p.effect,
                "field": p.field,
                "axis": p.axis,
                "value": float(v),
                "sigma": float(s),
                "unit": p.unit,
                "lower": p.lower,
                "upper": p.upper,
                "at_bound": at_bound(p, v),
            }
            for p, v, s in zip(self.free, self.values, self.sigma, strict=True)
        ]


def at_bound(p: FreeParameter, value: float, margin: float = 0.01) -> bool:
    """Whether ``value`` lies within ``margin`` of its range (in fit coordinates) of a bound."""
    lo, hi = p.to_u(p.lower), p.to_u(p.upper)
    t = (p.to_u(value) - lo) / (hi - lo)
    return bool(t < margin or t > 1 - margin)


def _lines(free, centre, lo, hi, per_line: int, per_decade: int = 6) -> list[np.ndarray]:
    """Points on lines through ``centre`` along each fit coordinate (``per_line`` each, at
    least ``per_decade`` per decade of a log range: a delay's basin is about +-40 %, the
    phase wraps beyond 1 / (2 f_max))."""
    pts = []
    for j, p in enumerate(free):
        m = per_line
        if p.scale == "log":
            m = max(per_line, math.ceil(per_decade * (hi[j] - lo[j]) / math.log(10)))
        for t in np.linspace(lo[j], hi[j], m):
            u = np.array(centre, float)
            u[j] = t
            pts.append(u)
    return pts


@kept.memo(
    name="optimiser.unit_halton",
    owner=__name__,
    limit=64,
    invalidated_by="nothing: a function of (k, n) with a fixed seed (and the installed scipy)",
)
def _unit_halton(k: int, n: int) -> np.ndarray:
    """``scipy.stats.qmc.Halton(d=k, scramble=True, seed=0).random(n)``: read from the
    stored copy where it holds them (:func:`slides.data.halton_table`; importing
    scipy.stats costs ~1 s, a third of a quick diagnosis), else from scipy."""
    stored = _stored_halton().get(k, ())
    if n <= len(stored):
        h = np.array(stored[:n], float)
    else:
        from scipy.stats import qmc

        h = qmc.Halton(d=k, scramble=True, seed=0).random(n)
    h.setflags(write=False)
    return h


@kept.memo(
    name="optimiser.stored_halton",
    owner=__name__,
    limit=1,
    invalidated_by="nothing: a file shipped with the package",
)
def _stored_halton() -> dict:
    from slides.data import halton_table

    return halton_table()


def _halton(k: int, lo, hi, n: int) -> list[np.ndarray]:
    """A scrambled Halton sample of ``n`` points in the box (fixed seed; the unit-cube
    sample is built once per ``(k, n)``)."""
    h = _unit_halton(k, n)
    return list(lo + h * (hi - lo))


def _nothing_to_fit(objective: Objective) -> FitResult:
    return FitResult((), np.zeros(0), np.zeros(0), objective.evaluate(()), 1, "nothing to fit")


def _box(objective: Objective) -> tuple[np.ndarray, np.ndarray]:
    """The parameters' bounds in fit coordinates."""
    free = objective.free
    return (
        objective.coordinates([p.lower for p in free]),
        objective.coordinates([p.upper for p in free]),
    )


def coarse(objective: Objective, *, extra: list | None = None, per_line: int = 8, keep: int = 3):
    """The global look at a unit: a scan on thinned data, its best distinct points.

    Lines through the start along each coordinate (``per_line`` points, at least 3 per
    decade of a log range), a scrambled Halton sample of ``3 k`` points, ``extra`` value
    vectors [SI] (e.g. the effect's null, a frequency parameter at the residual's mode
    frequencies), then lines through the best point so far (``per_line`` again), each
    evaluated on the data thinned to ``options.fast_points`` per FRF.

    Returns
    -------
    best : list of ndarray
        Up to ``keep`` best points [SI], best first, at least 5 % of a range apart.
    chi2 : float
        The best point's chi^2 on the thinned data (inf when none could be evaluated).
    nfev : int
    """
    free = objective.free
    k = len(free)
    fast = objective.with_data(objective.data.thinned(objective.options.fast_points))
    if k == 0:
        return [np.zeros(0)], _cost(fast, np.zeros(0)), 1
    lo, hi = _box(objective)
    u0 = np.clip(objective.coordinates([p.start for p in free]), lo, hi)
    pts = [u0, *_lines(free, u0, lo, hi, per_line, per_decade=3), *_halton(k, lo, hi, 3 * k)]
    for v in extra or ():
        pts.append(np.clip(objective.coordinates(v), lo, hi))
    costs = [_cost(fast, u) for u in pts]
    best = pts[int(np.argmin(costs))]
    more = _lines(free, best, lo, hi, per_line, per_decade=3)
    costs += [_cost(fast, u) for u in more]
    pts += more
    order = np.argsort(costs)
    out: list[np.ndarray] = []
    for i in order:
        u = pts[i]
        if not math.isfinite(costs[i]):
            break
        if all(np.max(np.abs(u - c) / (hi - lo + 1e-12)) > 0.05 for c in out):
            out.append(u)
        if len(out) >= keep:
            break
    if not out:
        out = [u0]
    return [objective.values(u) for u in out], float(costs[order[0]]), len(pts)


def local(objective: Objective, starts, *, thin_iterations: int = 10, full_iterations: int = 5):
    """Least squares from each of ``starts`` [SI] on thinned data, the best polished on the
    full data (``*_iterations`` limit the trust-region steps; each step costs ``k + 1``
    evaluations for the finite-difference Jacobian).

    Returns
    -------
    FitResult
    """

    free = objective.free
    k = len(free)
    if k == 0:
        return _nothing_to_fit(objective)
    lo, hi = _box(objective)
    fast = objective.with_data(objective.data.thinned(objective.options.fast_points))

    def run(obj, u_start, n_max):
        return _trf(obj, u_start, lo, hi, n_max)

    nfev, best = 0, None
    for v in starts:
        r = run(fast, objective.coordinates(v), thin_iterations)
        nfev += r.nfev * (k + 1)
        if best is None or r.cost < best.cost:
            best = r
    final = run(objective, best.x, full_iterations) if full_iterations > 0 else best
    nfev += final.nfev * (k + 1) if full_iterations > 0 else 0
    return _result(objective, final, nfev)


def fit(
    objective: Objective,
    *,
    start=None,
    scan: bool | str = True,
    starts: int = 3,
    max_nfev: int | None = None,
    also: dict | None = None,
    reference: float | None = None,
    progress=None,
    extra: list | None = None,
) -> FitResult:
    """Least squares over log-parameters within bounds, started from a coarse scan.

    Parameters
    ----------
    objective : Objective
        Residuals and free parameters.
    start : array_like, optional
        Start values [SI] (default each parameter's ``start``).
    scan : bool or "light"
        Scan first (lines along each coordinate through the start and through the best
        point of the first lines, and a Halton sample of the box, 20 points per line) on
        a thinned copy of the data (``options.fast_points`` per FRF), then run
        ``scipy.optimize.least_squares`` (trust-region reflective) from the ``starts``
        best scan points on the thinned data and polish the best on the full data.
        ``"light"``: only lines through the start, 8 points each (a warm start).
    also : dict, optional
        ``{field: value}`` of an earlier fit of the same parameters: scanned along lines
        through it too (8 points each) and kept among the starts.
    reference : float, optional
        chi^2 of the model without these parameters on the thinned data: when no scan
        point beats it, only one short least-squares run is made (the unit cannot
        improve the fit).
    starts : int
        Least-squares runs from the best scan points.
    max_nfev : int, optional
        Evaluations per least-squares run (default 25 (k + 1)).
    progress : callable, optional
        ``progress(line)`` after the scan and before each least-squares run (the CLI
        prints the lines on stderr; nothing is printed here).
    extra : list of array_like, optional
        More scan points [SI] (e.g. the effect's null, or a frequency parameter at the
        residual's mode frequencies).

    Returns
    -------
    FitResult
    """

    free = objective.free
    k = len(free)
    if k == 0:
        return _nothing_to_fit(objective)
    lo, hi = _box(objective)
    x0 = np.array([p.start for p in free], float) if start is None else np.asarray(start, float)
    u0 = np.clip(objective.coordinates(x0), lo, hi)
    budget = max_nfev or 15 * (k + 1)
    nfev = 0
    fast_n = objective.options.fast_points
    fast = objective.with_data(objective.data.thinned(fast_n))
    candidates = [u0]
    if scan == "light":
        pts = [u0, *_lines(free, u0, lo, hi, 8)]
        costs = [_cost(fast, u) for u in pts]
        nfev += len(pts)
        candidates = [pts[int(np.argmin(costs))]]
    elif scan:
        pts = [u0, *_lines(free, u0, lo, hi, 20), *_halton(k, lo, hi, 4 * k)]
        costs = [_cost(fast, u) for u in pts]
        nfev += len(pts)
        first = list(pts)
        best = pts[int(np.argmin(costs))]
        # the first sweep found nothing better than the model without these parameters:
        # no second sweep, no low-frequency pass (one short run below)
        early = reference is not None and min(costs) >= reference * (1 - 1e-3)
        more = [] if early else _lines(free, best, lo, hi, 12)
        costs += [_cost(fast, u) for u in more]
        nfev += len(more)
        pts += more
        if objective.data.frfs and not early:
            # coarse to fine in frequency: below a quarter of the top frequency a phase-
            # sensitive parameter (a delay, a mode far off) has a 4x wider basin
            low = objective.with_data(objective.data.below(0.25).thinned(fast_n // 2))
            if low.data.frfs:
                lc = [_cost(low, u) for u in first]
                lb = first[int(np.argmin(lc))]
                sweep = _lines(free, lb, lo, hi, 12)
                lc2 = [_cost(low, u) for u in sweep]
                nfev += len(first) + len(sweep)
                if min(lc2) < min(lc):
                    lb = sweep[int(np.argmin(lc2))]
                costs.append(_cost(fast, lb))
                pts.append(lb)
        if extra:
            more = [np.clip(objective.coordinates(v), lo, hi) for v in extra]
            costs += [_cost(fast, u) for u in more]
            nfev += len(more)
            pts += more
        if also:
            ua = objective.coordinates(
                [min(max(also.get(p.field, p.start), p.lower), p.upper) for p in free]
            )
            warm = [ua, *_lines(free, ua, lo, hi, 8)]
            costs += [_cost(fast, u) for u in warm]
            nfev += len(warm)
            pts += warm
        order = np.argsort(costs)
        ref = costs[0] if reference is None else reference
        hopeless = costs[order[0]] >= ref * (1 - 1e-3)
        candidates = []
        for i in order:
            u = pts[i]
            if all(np.max(np.abs(u - c) / (hi - lo + 1e-12)) > 0.05 for c in candidates):
                candidates.append(u)
            if len(candidates) >= (1 if hopeless else starts):
                break
        if hopeless:
            budget = 5 * (k + 1)
        if progress is not None:
            progress(f"scan: {len(pts)} points, best chi2 {costs[order[0]]:.4g}")

    def run(obj, u_start, n_max):
        return _trf(obj, u_start, lo, hi, n_max)

    best = None
    for j, u in enumerate(candidates, 1):
        if progress is not None:
            progress(f"least squares {j}/{len(candidates)} on thinned data")
        r = run(fast, u, budget)
        nfev += r.nfev * (k + 1)
        if best is None or r.cost < best.cost:
            best = r
    if progress is not None:
        progress("least squares on the full data")
    final = run(objective, best.x, max(10 * (k + 1), budget // 2))
    nfev += final.nfev * (k + 1)
    return _result(objective, final, nfev)


def _trf(obj: Objective, u_start, lo, hi, n_max: int):
    """``scipy.optimize.least_squares`` (trust-region reflective) in the box, from just
    inside it."""
    from scipy.optimize import least_squares

    eps = 1e-9 * (hi - lo)
    return least_squares(
        obj.residuals,
        np.clip(u_start, lo + eps, hi - eps),
        bounds=(lo, hi),
        method="trf",
        x_scale="jac",
        diff_step=1e-6,
        max_nfev=n_max,
    )


def _result(objective: Objective, final, nfev: int) -> FitResult:
    """The fit at ``final`` (a least-squares result): values, evaluation, sigma."""
    free = objective.free
    values = objective.values(final.x)
    ev = objective.evaluate(values)
    logs = np.array([p.scale == "log" for p in free])
    sigma = _sigma(final.jac, ev.residuals, np.where(logs, values, 1.0))
    return FitResult(free, values, sigma, ev, nfev, final.message)


def thinned_cost(objective: Objective, values) -> float:
    """chi^2 at ``values`` [SI] on the data thinned as :func:`coarse` scans them."""
    fast = objective.with_data(objective.data.thinned(objective.options.fast_points))
    return _cost(fast, objective.coordinates(values))


def _cost(objective: Objective, u) -> float:
    """chi^2 at fit coordinates ``u``; inf where the model cannot be evaluated."""
    ev = objective.evaluate(objective.values(u))
    return math.inf if ev.failed else ev.chi2


def _sigma(jac, residuals, values) -> np.ndarray:
    """One-sigma uncertainties from the Jacobian; the residual scale ``s^2`` is estimated
    from the residuals the parameters move (rows of J that are not zero), so a misfit the
    parameters cannot touch (an unpaired peak) does not inflate it."""
    k = values.size
    j = np.asarray(jac, float)
    if not np.all(np.isfinite(j)):
        return np.full(k, np.inf)
    rows = np.max(np.abs(j), axis=1) > 1e-12 * max(float(np.max(np.abs(j))), 1e-300)
    r = np.asarray(residuals, float)[rows] if residuals.size == rows.size else residuals
    s2 = float(r @ r) / max(r.size - k, 1)
    jtj = j.T @ j
    out = np.full(k, np.inf)
    det = np.sqrt(np.diag(jtj))
    ok = det > 1e-12 * max(det.max(initial=0.0), 1e-300)
    if ok.any():
        sub = jtj[np.ix_(ok, ok)]
        try:
            cov = np.linalg.inv(sub) * s2
            out[ok] = values[ok] * np.sqrt(np.clip(np.diag(cov), 0.0, None))
        except np.linalg.LinAlgError:
            pass
    return out
