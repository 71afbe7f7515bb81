"""Tied units: the simpler one first, both reported; scan seeds reach a mode hidden by a null.

The rows are stand-ins carrying what the rules read (a trial's BIC, its parameter count
and evaluation, a verdict); the figures are those of the campaign's delay+tool-000 set
(tests/campaign, seed 0), where a tool mode (3 parameters) and a slide pitching with the
tool 0.45 m above its centre of mass (5 parameters) fit a 350 Hz tool resonance to
within 0.2 % of a chi^2 of 3.4e6 while the encoder delay is not yet on.
"""

from __future__ import annotations

from types import SimpleNamespace

from slides.compare.diagnose import fit as fit_mod
from slides.compare.diagnose import run
from slides.compare.diagnose.results import DiagnoseOptions, HeldOutCheck, Scored, Verdict
from slides.compare.parameters import FreeParameter


def _row(label: str, k: int, bic: float, chi2: float, n: int = 4056, passes: bool = True):
    held = HeldOutCheck("positions P1", 14.3, 7.05, 1.0, 0.5, n, 1.0, "dB", True)
    trial = SimpleNamespace(
        fit=SimpleNamespace(free=tuple(range(k))),
        bic=bic,
        evaluation=SimpleNamespace(chi2=chi2, n=n),
        unit=SimpleNamespace(label=label),
    )
    verdict = Verdict(bic, (), (), (), 0.9, 0.76, passes, held_out=held)
    return Scored(trial, verdict)


def _inputs():
    return SimpleNamespace(options=DiagnoseOptions(), say=lambda line: None)


def test_a_tie_goes_to_the_unit_with_fewer_parameters():
    rocking = _row("rocking.pitch.v1 (z)", 5, 3.430e6, 3.430e6)
    tool = _row("tool_structure.tool_mode.v1 (z)", 3, 3.436e6, 3.436e6)
    other = _row("hydrostatics.rigid_body.v1 (z)", 2, 5.4e6, 5.4e6)
    out = run._simpler_if_tied(_inputs(), 1, [rocking, tool, other], None)
    assert [r.trial.unit.label for r in out][:2] == [
        tool.trial.unit.label,
        rocking.trial.unit.label,
    ]
    # and each is reported as ambiguous with the other
    assert run._ambiguous(out[0], out, 10.0) == (rocking.trial.unit.label,)


def test_no_tie_beyond_the_share_of_the_misfit_left():
    # 6000 apart is a tie on a 3.4e6 misfit, not on a fit at the noise (chi2 ~ n)
    better = _row("rocking.pitch.v1 (z)", 5, 4100.0, 4100.0)
    simpler = _row("tool_structure.tool_mode.v1 (z)", 3, 10100.0, 10100.0)
    out = run._simpler_if_tied(_inputs(), 1, [better, simpler], None)
    assert out[0] is better
    assert run._tie(better, 10.0) == 10.0  # the BIC threshold when nothing is left
    assert run._ambiguous(better, out, 10.0) == ()


def test_a_unit_that_does_not_pass_is_never_moved_up():
    best = _row("rocking.pitch.v1 (z)", 5, 3.430e6, 3.430e6)
    failing = _row("tool_structure.tool_mode.v1 (z)", 3, 3.431e6, 3.431e6, passes=False)
    assert run._simpler_if_tied(_inputs(), 1, [best, failing], None)[0] is best


def test_scan_seeds_put_the_hidden_parameters_at_each_mode_frequency():
    eff = "rocking.pitch.v1"
    new = (
        FreeParameter(
            "rocking.z.frequency", "rocking", eff, "frequency", "z", 20.0, 5e3, "Hz", 500.0
        ),
        FreeParameter(
            "rocking.z.drive_offset",
            "rocking",
            eff,
            "drive_offset",
            "z",
            -1.0,
            1.0,
            "m",
            0.0,
            scale="linear",
        ),
    )
    features = [SimpleNamespace(kind="mode", frequency=740.0)]
    seeds = ({"drive_offset": -0.03}, {"drive_offset": -5.0})  # the second clipped
    pts = fit_mod._extra_points(new, features, seeds=seeds)
    assert [tuple(p) for p in pts] == [(740.0, 0.0), (740.0, -0.03), (740.0, -1.0)]
    # without seeds only the mode's frequency with the null offsets (which hides the pitch)
    assert [tuple(p) for p in fit_mod._extra_points(new, features)] == [(740.0, 0.0)]
