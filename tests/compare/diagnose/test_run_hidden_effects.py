"""Proof of the diagnosis: hidden effects in synthetic data are found, fitted and ranked.

The data come from tests/compare/synthetic.py, a lumped model written separately (numpy
only; test_synthetic.py checks it imports nothing from slides): 60 lumped-inertia screw
elements with the nut interpolated between nodes, own modal damping, a separate tool
DOF, pure delays on the encoder signals, 1 % complex noise with the coherence an H1
estimator would report. Three z positions of thesis Table 3.2 (160, 288, 480 mm); per
position torque -> motor speed, motor angle -> slide position and torque -> tool
acceleration (9 FRFs), or without the tool FRF where stated. The diagnosis is not told
what is hidden: every registered effect is a candidate.

Tolerances of the recovered values: ``4 sigma + b |truth|``. ``sigma`` is the fit's own
one-sigma uncertainty from the Jacobian (1 % noise on ~5000 residuals; two noise seeds
scatter within 2.2 sigma). ``b`` is the model-form bias, measured by fitting noise-free
data: the torsional models differ in discretisation (the library's 8 mixed-inertia
elements in a fit, with a node at the nut, against 60 lumped elements with an
interpolated nut), which biases the torsion parameters by at most 1.5e-3: ``b = 5e-3``;
the other effects are the same physics and come back exactly (< 1e-8): ``b = 1e-6``.
The effects fit effective parameters whose truth here is nominal: the screw's
torsional rigidity and inertia factors 1, the nut moving towards the motor end (rate -1).
A parameter the data do not determine is held (not counted, not listed); every listed
one must come back, and the core parameters must be listed.
"""

from __future__ import annotations

import pytest

#: hidden case -> (registered effect, {parameter: truth}, model-form bias b)
CASES = {
    "torsion": (
        "torsion.coupled_screw.v1",
        {
            "coupling_stiffness": 1.5e4,
            "damping_ratio": 0.025,
            "torsional_stiffness_factor": 1.0,
            "nut_position": 0.639,
            "nut_rate": -1.0,
            "screw_side_inertia": 2.3e-4,
            "screw_inertia_factor": 1.0,
        },
        5e-3,
    ),
    "nut_position": (
        "axial_stiffness.nut_position.v1",
        {"nut_position": 0.639, "nut_rate": -1.0},
        1e-6,
    ),
    "tool_mode": (
        "tool_structure.tool_mode.v1",
        {"frequency": 305.0, "mass_fraction": 0.08, "damping_ratio": 0.03},
        1e-6,
    ),
    "delay": ("sensors.delay.v1", {"speed_delay": 250e-6, "position_delay": 400e-6}, 1e-6),
}
KINDS = {"delay": ("speed", "slide")}  # no tool FRF: also checks the tool-mode skip


#: the parameters that must be fitted (not held) for each case: the effect's core
CORE = {
    "torsion": {"coupling_stiffness", "damping_ratio"},
    "nut_position": {"nut_position", "nut_rate"},
    "tool_mode": {"frequency", "mass_fraction"},
    "delay": {"speed_delay", "position_delay"},
}


def _recovered(case, cand, truth, bias):
    got = {q["field"]: q for q in cand.parameters}
    assert CORE[case] <= set(got) <= set(truth), got.keys()
    for name, q in got.items():
        value = truth[name]
        tol = 4 * q["sigma"] + bias * abs(value)
        assert q["value"] == pytest.approx(value, abs=tol), (name, q["value"], q["sigma"])


@pytest.mark.parametrize("case", list(CASES))
def test_hidden_effect_is_found_first_and_recovered(case, diagnosed):
    effect, truth, bias = CASES[case]
    _, d = diagnosed(case, kinds=KINDS.get(case, ("speed", "slide", "tool")))
    first = d.rounds[0][0]
    assert first.effect == effect and first.axis == "z" and first.accepted
    # the error is at least halved (in fact it falls to the noise level)
    assert first.error_after <= 0.5 * first.error_before
    assert d.after.rms_sigma < 1.5
    # nothing else is switched on: the next round finds no support
    assert [c.effect for c in d.accepted] == [effect]
    assert not d.unexplained
    _recovered(case, first, truth, bias)


def test_tool_mode_is_skipped_without_a_tool_frf(diagnosed):
    _, d = diagnosed("delay", kinds=KINDS["delay"])
    why = {s.effect: s.reason for s in d.skipped}
    assert "no tool FRF" in why["tool_structure.tool_mode.v1"]
    assert "setpoint" in why["current_loop.lag.v1"]


@pytest.mark.slow
def test_two_hidden_effects_are_found_in_two_rounds(diagnosed):
    _, d = diagnosed("torsion_and_nut")
    assert len(d.accepted) == 2 and [c.round for c in d.accepted] == [1, 2]
    assert {c.effect for c in d.accepted} == {
        "torsion.coupled_screw.v1",
        "axial_stiffness.nut_position.v1",
    }
    # then it stops: nothing beyond noise is left (no third round), or a third round
    # accepts nothing
    assert len(d.rounds) == 2 or not any(c.accepted for c in d.rounds[2])
    assert d.after.value <= 0.05 * d.before.value and d.after.rms_sigma < 1.5
    # the joint refit of the last round: one nut position (carried by the axial effect)
    final = {p.key: v for p, v in zip(d.free, d.values, strict=True)}
    sig = {q["name"]: q["sigma"] for c in d.accepted for q in c.parameters}
    for key, truth in {
        "torsion.z.coupling_stiffness": 1.5e4,
        "torsion.z.damping_ratio": 0.025,
        "torsion.z.screw_side_inertia": 2.3e-4,
        "axial_stiffness.z.nut_position": 0.639,
    }.items():
        assert final[key] == pytest.approx(truth, abs=4 * sig[key] + 1e-3 * truth), key
    assert "torsion.z.nut_position" not in final


def test_outside_library_resonance_is_unexplained(diagnosed):
    # a 620 Hz slide-body mode seen only by the linear encoder: no library effect has
    # that signature, so nothing is switched on and the residual is reported
    _, d = diagnosed("outside")
    assert not d.accepted
    assert d.before.frf_db > 1.0  # the misfit is there (1.4 dB, 2.5 dB in the slide FRFs)
    near = [u for u in d.unexplained if 560 < u.frequency < 680]
    assert len(near) == 1
    u = near[0]
    assert u.kind == "resonance" and "near 6" in u.text
    # where it lives: the linear encoder alone, at every position, not moving
    assert u.where.startswith("slide") and "motor" not in u.where
    assert "3 of 3 positions" in u.text and "same frequency at every position" in u.text
    assert u.reduced_by is None and "no library effect reduces it" in u.text
    # no candidate explains it -- but a slide pitching with the scale far off its centre
    # of mass and the tool on it imitates a mode at the scale alone exactly; its own test
    # (Effect.not_this) says that is not a pitch, so it explains nothing as the effect
    assert not any(c.explains and not c.not_this for c in d.rounds[0])
    pitch = [c for c in d.rounds[0] if c.effect == "rocking.pitch.v1" and c.explains]
    assert all("alone" in c.not_this and not c.accepted for c in pitch)
