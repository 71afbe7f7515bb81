"""Never worse: a unit whose fit raises a reported error measure is not accepted.

The likelihood behind a verdict (BIC of the coherence-weighted residuals) and the error a
user is shown (the FRF error in dB, the peak error in %) are different measures; a unit
may improve the first while the second rises (a mode fitted where the weights are small,
at the cost of the band the user reads). The rule in ``slides.compare.diagnose.run``:
such a unit carries a contradiction and never passes.
"""

from __future__ import annotations

import pytest

from slides.compare.diagnose.held_out import WORSE_TOLERANCE, worse_errors
from slides.compare.residuals import ErrorSummary


def _summary(frf_db=None, peak_pct=None) -> ErrorSummary:
    return ErrorSummary(frf_db, None, None, peak_pct, 0, 1.0, 1)


def test_a_rising_frf_or_peak_error_is_named():
    # the rocking-slide case the rule is for: 3.06 dB before, 5.09 dB after
    assert worse_errors(_summary(frf_db=3.06), _summary(frf_db=5.09)) == "3.06 -> 5.09 dB"
    assert "%" in worse_errors(_summary(peak_pct=5.4), _summary(peak_pct=6.0))
    both = worse_errors(_summary(3.0, 5.0), _summary(3.5, 6.0))
    assert "dB" in both and "%" in both


def test_a_falling_or_unchanged_error_is_not_worse():
    assert worse_errors(_summary(frf_db=5.09), _summary(frf_db=3.06)) == ""
    assert worse_errors(_summary(peak_pct=15.7), _summary(peak_pct=2.28)) == ""
    # below the tolerance: the fits' convergence noise (1e-8 to 3e-6 of the error)
    e = 15.699231466899619
    assert worse_errors(_summary(peak_pct=e), _summary(peak_pct=e * (1 + 3e-6))) == ""
    assert worse_errors(_summary(peak_pct=e), _summary(peak_pct=e * (1 + 2 * WORSE_TOLERANCE)))
    # a measure only one side has is not compared
    assert worse_errors(_summary(frf_db=3.0), _summary(peak_pct=9.0)) == ""


@pytest.mark.parametrize("case", ["torsion", "nut_position", "tool_mode"])
def test_no_accepted_unit_raises_a_reported_error(case, diagnosed):
    _, d = diagnosed(case, kinds=("speed", "slide", "tool"))
    for rnd in d.rounds:
        for c in rnd:
            if c.accepted:
                assert c.error_after <= c.error_before * (1 + WORSE_TOLERANCE), c.effect
                assert not any("shown error rises" in x for x in c.contradicts)
            if any("shown error rises" in x for x in c.contradicts):
                assert not c.accepted
    assert d.after.value <= d.before.value
