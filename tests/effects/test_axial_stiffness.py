"""axial_stiffness.nut_position.v1 against the chain of §2.2 and Appendix A."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.optimize import least_squares

from slides.effects import axial_stiffness as A
from slides.effects.base import AxisContext
from slides.errors import EffectError
from slides.physics import drive
from slides.physics import nut_position as nutp
from slides.pipeline import evaluate
from slides.stages.eigen import eigen

# thesis Appendix A, series 5 (z motor -> z slide): the axial mode vs z position
APPENDIX_A_Z = {0.160: 121.0, 0.288: 129.0, 0.480: 145.0}


def structural_resonance(mech):
    return float(drive.structural_resonance_frequency(mech.k, mech.m1, mech.m2))


def test_default_position_is_the_design(axes):
    # identity: with no nut position the span is the design's effective length
    for name in ("z", "x"):
        ax, mech, _ = axes[name]
        m2 = A.mechanics(AxisContext(name, ax), mech, A.Params())
        assert m2.k == pytest.approx(mech.k, rel=1e-12)
        assert m2.k_screw == pytest.approx(mech.k_screw, rel=1e-12)
        assert m2.c == mech.c  # nut damping ~ nut stiffness, unchanged
        assert m2.screw_span == pytest.approx(ax.screw.effective_length, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(a=st.floats(0.05, 0.70), da=st.floats(0.001, 0.3))
@example(a=0.05, da=0.3)
def test_nut_towards_the_fixed_bearing_stiffens(axes, a, da):
    ax, mech, _ = axes["z"]
    far = A.mechanics(AxisContext("z", ax), mech, A.Params(nut_position=min(a + da, 0.72)))
    near = A.mechanics(AxisContext("z", ax), mech, A.Params(nut_position=a))
    assert near.k >= far.k
    assert eigen(ax, near).locked_rotor_frequency >= eigen(ax, far).locked_rotor_frequency
    # the same nut positions measured from a thrust bearing at the far end: the other way
    far_f = A.mechanics(AxisContext("z", ax), mech, A.Params(nut_position=a, fixed_end="far_end"))
    near_f = A.mechanics(
        AxisContext("z", ax), mech, A.Params(nut_position=min(a + da, 0.719), fixed_end="far_end")
    )
    assert near_f.k >= far_f.k


def test_fixed_fixed_spans_in_parallel(axes):
    ax, mech, _ = axes["z"]
    ea = mech.k_screw * ax.screw.effective_length
    p = A.Params(nut_position=0.18, supports="fixed-fixed")
    m2 = A.mechanics(AxisContext("z", ax), mech, p)
    assert m2.k_screw == pytest.approx(ea / 0.18 + ea / 0.54, rel=1e-12)
    # symmetric about mid-screw, softest there (4 EA / L)
    k = [nutp.screw_stiffness_at_nut(ea, a, 0.72, "fixed-fixed") for a in (0.2, 0.36, 0.52)]
    assert k[0] == pytest.approx(k[2], rel=1e-12)
    assert k[1] == pytest.approx(4 * ea / 0.72, rel=1e-12) and k[1] < k[0]


def test_appendix_a_trend_with_one_parameter(axes):
    """Appendix A: the z axial mode 121 / 129 / 145 Hz at z = 160 / 288 / 480 mm.

    One parameter for all three positions, the span s0 at z = 0 (span = s0 - z: the nut
    approaches the thrust bearing as z grows); the rest of the chain is the design's
    (Table 2.3 reproduced). The fit lands at s0 = 0.678 m, inside the 0.72 m screw, and
    the frequencies within 2.5 %; the slope -1 of span vs z is not fitted. The opposite
    arrangement (span = s0 + z) predicts a falling frequency, contradicting the data.

    With the thread root diameter d1 in EA/L (the catalogue rule) the screw is 58 % of the
    chain's compliance at the design span (47 % with d0), the mode moves faster with the
    nut than measured, and the fit fell from 0.3 % (s0 = 0.639 m with d0) to 2.3 %; the
    thesis prints whole Hz on a 3.9 Hz excitation comb (§3.1), so 2.3 % is ~1 comb step.
    """
    ax, mech, _ = axes["z"]
    z = np.array(list(APPENDIX_A_Z))
    f_meas = np.array(list(APPENDIX_A_Z.values()))

    def model(s0, sign=-1.0):
        return np.array(
            [
                structural_resonance(
                    A.mechanics(AxisContext("z", ax), mech, A.Params(nut_position=s0 + sign * zi))
                )
                for zi in z
            ]
        )

    fit = least_squares(lambda p: model(p[0]) / f_meas - 1, [0.6], bounds=([0.49], [0.72]))
    assert fit.x[0] == pytest.approx(0.678, abs=0.002)
    assert model(fit.x[0]) == pytest.approx(f_meas, rel=2.5e-2)
    away = model(0.1, sign=+1.0)
    assert np.all(np.diff(away) < 0)


def test_nut_beyond_the_screw_is_an_effective_span_and_no_span_an_error(axes):
    # a span longer than the design's screw (0.72 m) is an effective value a
    # measured axis may want (a wrong screw length in the design); the diagnosis reports
    # the suspect field. A nut that leaves no screw before the fixed bearing is an error.
    ax, mech, _ = axes["z"]
    long = A.mechanics(AxisContext("z", ax), mech, A.Params(nut_position=0.8))
    assert long.screw_span == pytest.approx(0.8)
    assert long.k_screw == pytest.approx(mech.k_screw * ax.screw.effective_length / 0.8)
    with pytest.raises(EffectError, match="no screw between"):
        A.mechanics(AxisContext("z", ax), mech, A.Params(nut_position=0.8, fixed_end="far_end"))
    with pytest.raises(EffectError, match="screw_length"):
        A.mechanics(AxisContext("z"), mech, A.Params(nut_position=0.3))


def test_yaml_switches_it_on(design_yaml, baseline_result, axes):
    # z at position C of Table 3.2 (z = 480 mm): span 0.678 - 0.480 m (the fit above)
    m = design_yaml(
        """
        effects:
          axial_stiffness:
            name: axial_stiffness.nut_position.v1
            params:
              axes: [z]
              nut_position: 198 mm
              screw_length: 720 mm
              effective_length: 500 mm
              supports: fixed-supported
        """
    )
    r = evaluate(m)
    assert r.stable
    z, z0 = r.axes["z"], baseline_result.axes["z"]
    ax, mech, _ = axes["z"]
    direct = A.mechanics(AxisContext("z", ax), mech, A.Params(nut_position=0.198))
    assert z.eigen.structural_resonance_frequency == pytest.approx(
        structural_resonance(direct), rel=1e-12
    )
    # Appendix A's 145 Hz at C, within the one-parameter fit's 2.5 % (above)
    assert z.eigen.structural_resonance_frequency == pytest.approx(145.0, rel=2.5e-2)
    assert z.eigen.locked_rotor_frequency > z0.eigen.locked_rotor_frequency
    # x untouched (axes: [z])
    assert r.axes["x"].mechanics.k == baseline_result.axes["x"].mechanics.k


def test_one_thrust_end_is_as_before(axes):
    # the design's arrangement (fixed-supported): the chain of §2.2 exactly as it was,
    # side plate, bearings, EA/span and nut in series (bit for bit)
    from slides.physics import screw

    ax, mech, _ = axes["z"]
    for a in (0.2, 0.5, 0.7):
        m2 = A.mechanics(AxisContext("z", ax), mech, A.Params(nut_position=a))
        k_screw = mech.k_screw * ax.screw.effective_length / a
        assert m2.k_screw == k_screw
        assert m2.k == float(
            screw.series_stiffness(mech.k_side_plate, mech.k_bearings, k_screw, mech.k_nut)
        )


def test_fixed_fixed_has_a_bearing_at_each_end(axes):
    # each end's bearing (and side plate) in series with its own span, the two in
    # parallel, then the nut (ball-screw catalogues' axial rigidity); the far end's
    # bearing defaults to the drive end's
    ax, mech, _ = axes["z"]
    ea = mech.k_screw * ax.screw.effective_length
    drive_end = 1 / (1 / mech.k_side_plate + 1 / mech.k_bearings)
    for far in (None, 0.8e9):
        k2 = drive_end if far is None else far
        p = A.Params(nut_position=0.18, supports="fixed-fixed", far_end_stiffness=far)
        m2 = A.mechanics(AxisContext("z", ax), mech, p)
        frame = 1 / (1 / drive_end + 0.18 / ea) + 1 / (1 / k2 + 0.54 / ea)
        assert m2.k == pytest.approx(1 / (1 / frame + 1 / mech.k_nut), rel=1e-12)
        assert m2.k_screw == pytest.approx(ea / 0.18 + ea / 0.54, rel=1e-12)  # the screw alone
    # no thrust at the far end (0): the one-end chain at the same span
    none = A.Params(nut_position=0.5, supports="fixed-fixed", far_end_stiffness=0.0)
    one = A.mechanics(AxisContext("z", ax), mech, A.Params(nut_position=0.5))
    assert A.mechanics(AxisContext("z", ax), mech, none).k == pytest.approx(one.k, rel=1e-12)
    # a far-end bearing on a screw that takes the thrust at one end is an error
    with pytest.raises(EffectError, match="far_end_stiffness"):
        A.mechanics(AxisContext("z", ax), mech, A.Params(far_end_stiffness=1e9))


def test_the_alternative_arrangement_and_its_null(axes):
    ax, mech, _ = axes["z"]
    (alt,) = A.alternatives(ax)
    assert alt.settings == {"supports": "fixed-fixed"}
    assert alt.text.startswith("the screw behaves as held at both ends: supports fixed-fixed")
    nulls = A.EFFECT.null_values(ax)
    assert nulls["far_end_stiffness"] == 0.0
    # at its null the alternative is the design's chain (the span is the design's)
    p = A.Params(**{**nulls, **alt.settings})
    m2 = A.mechanics(AxisContext("z", ax), mech, p)
    assert m2.k == pytest.approx(mech.k, rel=1e-12)
    assert A.alternatives(None) == ()
