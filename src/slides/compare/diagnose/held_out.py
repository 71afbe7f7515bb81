"""Never worse on data it was not fitted on: a unit refitted on part of the data, judged on the rest.

A unit that passes every other test is refitted (from its fitted values) on one part of
the data and evaluated on the other part, against the model without it:

* the data hold three or more slide positions of the unit's axis: every other position
  (in travel order, the first and the last kept) is held out, so the unit must
  interpolate what it was not shown -- a nut span or a rocking offset that is fitted to
  noise does not;
* fewer positions: every other frequency point of every FRF (every other peak of a peak
  table) is held out.

It passes when the held-out chi^2 falls by more than the noise's own scatter, two
standard deviations of a chi^2 of ``n`` noise-normalised residuals (``2 sqrt(2 n)``: the
residuals are scaled by the data's noise, :mod:`slides.compare.residuals`), and the
held-out error the user is shown (:attr:`~slides.compare.residuals.ErrorSummary.value`)
does not rise. Both the likelihood and the shown error are reported, and both must fall.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from slides.compare import optimiser as opt
from slides.compare import residuals as rsd
from slides.compare.dataset import Dataset, Options
from slides.compare.diagnose.results import FittedModel, HeldOutCheck, Trial

#: a reported error "rises" when it grows by more than this share of itself: below the
#: three digits the error is shown with, and far above the fits' convergence noise (a
#: unit scanned at its null moves the error by 1e-8 to 3e-6 of itself)
WORSE_TOLERANCE = 1e-4


def worse_errors(before, after) -> str:
    """The reported error measures (the FRF error in dB, the peak error in %) that are
    worse in the :class:`~slides.compare.residuals.ErrorSummary` ``after`` than in
    ``before``, as text (empty: none rises by more than :data:`WORSE_TOLERANCE`)."""
    out = []
    for name, unit in (("frf_db", "dB"), ("peak_pct", "%")):
        b, a = getattr(before, name), getattr(after, name)
        if b is not None and a is not None and a > b * (1.0 + WORSE_TOLERANCE):
            out.append(f"{b:.3g} -> {a:.3g} {unit}")
    return "; ".join(out)


#: Least slide positions of an axis for holding out positions (fewer: frequency points)
MIN_POSITIONS = 3


def split(data: Dataset, axis: str) -> tuple[Dataset, Dataset, str]:
    """``(fitted part, held-out part, what was held out)`` of ``data`` for a unit on ``axis``."""
    z_axis = axis == "z"
    here = sorted({(s[2] if z_axis else s[1]) for s in data.settings if s[0] == axis})
    if len(here) >= MIN_POSITIONS:
        out = set(here[1:-1:2])
        labels = sorted(
            {label for label, (x, z) in data.groups().items() if (z if z_axis else x) in out}
        )

        def held(setting) -> bool:
            return setting[0] == axis and (setting[2] if z_axis else setting[1]) in out

        fitted = replace(
            data,
            frfs=tuple(i for i in data.frfs if not held(i.setting)),
            peaks=tuple(i for i in data.peaks if not held(i.setting)),
        )
        kept = replace(
            data,
            frfs=tuple(i for i in data.frfs if held(i.setting)),
            peaks=tuple(i for i in data.peaks if held(i.setting)),
            modes=(),
        )
        return fitted, kept, "positions " + ", ".join(labels)
    fitted = replace(
        data,
        frfs=tuple(i.picked(slice(0, None, 2)) for i in data.frfs),
        peaks=data.peaks[0::2],
    )
    kept = replace(
        data,
        frfs=tuple(i for i in (i.picked(slice(1, None, 2)) for i in data.frfs) if i.index.size),
        peaks=data.peaks[1::2],
        modes=(),
    )
    return fitted, kept, "every other frequency point"


def check(trial: Trial, model: FittedModel, data: Dataset, options: Options) -> HeldOutCheck | None:
    """The held-out test of ``trial`` (a unit fitted on ``model``); None when the data
    cannot be split (nothing left on one side)."""
    fitted, kept, by = split(data, trial.axis)
    if fitted.empty or kept.empty or not trial.fit.free:
        return None
    spec = trial.spec.with_values(trial.earlier, trial.earlier_values)
    refit = opt.local(
        rsd.Objective(spec, trial.fit.free, fitted, options),
        [np.asarray(trial.fit.values, float)],
        thin_iterations=4,
        full_iterations=3,
    )
    after = rsd.Objective(spec, trial.fit.free, kept, options).evaluate(refit.values)
    before = rsd.Objective(model.model_spec, model.free, kept, options).evaluate(model.values)
    if before.failed:
        return None
    n = int(before.n)
    margin = 2.0 * math.sqrt(2.0 * max(n, 1))
    b = before.summary()
    if after.failed:
        return HeldOutCheck(by, b.value, math.inf, before.chi2, math.inf, n, margin, b.unit, False)
    a = after.summary()
    passes = before.chi2 - after.chi2 > margin and not worse_errors(b, a)
    return HeldOutCheck(by, b.value, a.value, before.chi2, after.chi2, n, margin, b.unit, passes)
