"""The screw's axial stiffness at the nut with one or two thrust ends (slides.physics.nut_position).

References: the ball-screw catalogues' axial rigidity of the feed-screw system (THK, NSK:
shaft, support bearings and nut in series; fixed-fixed mounting with the two spans in
parallel) and Altintas et al., CIRP Annals 60(2), 2011, §2. The checks are identities
and limits of those formulas, so the tolerances are floating-point ones.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from slides.physics import nut_position as nutp

EA = 210e9 * np.pi * 0.029**2 / 4  # a 32 mm screw's root section [N]
L = 0.72  # the Hembrug z screw [m]
K_DRIVE = 1.0 / (1.0 / 6.61e9 + 1.0 / 2.0e9)  # side plate and bearings of configs/hembrug100.yaml


def both(a, k1=K_DRIVE, k2=None):
    return nutp.thrust_ends_stiffness(
        EA, a, L, "fixed-fixed", support_stiffness=k1, far_support_stiffness=k2
    )


def test_rigid_bearings_give_the_spans_in_parallel():
    # both ends rigid: EA/a + EA/(L - a), today's screw_stiffness_at_nut
    a = np.linspace(0.05, 0.67, 7)
    want = nutp.screw_stiffness_at_nut(EA, a, L, "fixed-fixed")
    assert both(a, np.inf, np.inf) == pytest.approx(want, rel=1e-12)


def test_one_thrust_end_is_its_bearing_in_series_with_its_span():
    for end, span in (("motor_end", 0.2), ("far_end", L - 0.2)):
        k = nutp.thrust_ends_stiffness(
            EA, 0.2, L, "fixed-supported", end, support_stiffness=K_DRIVE
        )
        assert k == pytest.approx(1.0 / (1.0 / K_DRIVE + span / EA), rel=1e-12)


def test_no_far_bearing_is_the_one_end_chain():
    # a far end that takes no thrust (0) leaves the drive end's chain, whatever its span
    for a in (0.1, 0.36, 0.6):
        one = nutp.thrust_ends_stiffness(EA, a, L, "fixed-supported", support_stiffness=K_DRIVE)
        assert both(a, K_DRIVE, 0.0) == pytest.approx(one, rel=1e-12)


def test_equal_bearings_are_symmetric_about_mid_screw_and_softest_there():
    a = np.array([0.1, 0.2, 0.3])
    assert both(a) == pytest.approx(both(L - a), rel=1e-12)
    grid = np.linspace(0.02, L - 0.02, 141)
    assert grid[int(np.argmin(both(grid)))] == pytest.approx(L / 2, abs=L / 140)


def test_unequal_bearings_move_the_softest_point_towards_the_softer_end():
    grid = np.linspace(0.02, L - 0.02, 281)
    soft_far = grid[int(np.argmin(both(grid, K_DRIVE, 0.3 * K_DRIVE)))]
    assert soft_far > L / 2  # the nut far from the soft far bearing is held by the drive end


@settings(max_examples=60, deadline=None)
@given(
    a=st.floats(0.01, 0.71),
    k2=st.floats(1e6, 2e10),
    more=st.floats(1.01, 10.0),
)
@example(a=0.01, k2=1e6, more=10.0)
def test_a_stiffer_far_bearing_never_softens_and_both_ends_beat_one(a, k2, more):
    assert both(a, K_DRIVE, more * k2) >= both(a, K_DRIVE, k2)
    one = nutp.thrust_ends_stiffness(EA, a, L, "fixed-supported", support_stiffness=K_DRIVE)
    assert both(a, K_DRIVE, k2) > one
    # and never beyond both ends rigid
    assert both(a, K_DRIVE, k2) <= both(a, np.inf, np.inf)
