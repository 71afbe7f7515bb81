"""sensors.delay.v1 (backward compatible) and the per-axis parameter convention."""

from __future__ import annotations

import numpy as np
import pytest

from slides.effects import sensors as SE
from slides.effects.base import AxisContext
from slides.errors import EffectError
from slides.pipeline import axis_model, evaluate, params_for_axis
from slides.plant.loop import loop_blocks


def apply(name, blocks, params):
    """The loop hook on axis ``name`` as the pipeline runs it (None: not on that axis)."""
    p = params_for_axis(params, name)
    return None if p is None else SE.loop(AxisContext(name), blocks, p)


@pytest.fixture
def blocks(axes, baseline):
    return {n: loop_blocks(baseline.axis(n), axes[n][2]) for n in ("z", "x")}


def test_old_params_still_work(blocks):
    # the v1 parameters as they were: both axes get both delays
    p = SE.EFFECT.validate_params({"position_delay": "0.5 ms", "speed_delay": "125 us"})
    for name, b in blocks.items():
        out = apply(name, b, p)
        assert out.position_feedback_delay == pytest.approx(b.position_feedback_delay + 5e-4)
        assert out.speed_feedback_delay == pytest.approx(b.speed_feedback_delay + 1.25e-4)


def test_zero_delays_are_the_identity(blocks):
    for name, b in blocks.items():
        assert apply(name, b, SE.Params()) == b


def test_per_axis_overrides_and_scope(blocks):
    p = SE.EFFECT.validate_params({"position_delay": "1 ms", "x": {"position_delay": "2 ms"}})
    assert apply("z", blocks["z"], p).position_feedback_delay == pytest.approx(
        blocks["z"].position_feedback_delay + 1e-3
    )
    assert apply("x", blocks["x"], p).position_feedback_delay == pytest.approx(
        blocks["x"].position_feedback_delay + 2e-3
    )
    only_x = SE.EFFECT.validate_params({"position_delay": "1 ms", "axes": ["x"]})
    assert apply("z", blocks["z"], only_x) is None  # the pipeline skips the hook on z


@pytest.mark.parametrize(
    ("raw", "match"),
    [
        ({"z": {"position_delay": "1 m"}}, "z.position_delay"),  # wrong unit in an override
        ({"x": {"speed_dly": 0.0}}, "x.speed_dly"),  # typo in an override
        ({"z": {"axes": ["z"]}}, "cannot set axes"),
        ({"axes": ["y"]}, "axes"),
    ],
)
def test_bad_overrides_name_the_field(raw, match):
    with pytest.raises(EffectError, match=match):
        SE.EFFECT.validate_params(raw)


def test_delay_frf(baseline):
    w = 2 * np.pi * np.array([10.0, 100.0])
    m = axis_model(baseline, "z", effects=[(SE.EFFECT, {"position_delay": "1 ms"})])
    r = np.exp(-1j * w * m.sensor_delay("position"))
    assert r == pytest.approx(np.exp(-1j * w * 1e-3), rel=1e-12)


def test_all_effects_at_once(design_yaml):
    # every slot filled in one design: the hooks compose and the pipeline tunes
    m = design_yaml(
        """
        axes:
          z: {drive: {filters: {notches: [{frequency: 912 Hz, bandwidth: 400 Hz, depth_db: -25}]}}}
          x: {drive: {filters: {notches: [{frequency: 889 Hz, bandwidth: 400 Hz, depth_db: -25}]}}}
        effects:
          axial_stiffness:
            name: axial_stiffness.nut_position.v1
            params:
              z: {nut_position: 351 mm, screw_length: 720 mm, effective_length: 500 mm}
              x: {screw_length: 640 mm, effective_length: 300 mm}
              supports: fixed-supported
          torsion:
            name: torsion.coupled_screw.v1
            params:
              z: {coupling_stiffness: 23.9 kN*m/rad, screw_length: 720 mm}
              x: {coupling_stiffness: 12.7 kN*m/rad, screw_length: 640 mm}
          tool_structure: {name: tool_structure.tool_mode.v1, params: {axes: [z]}}
          sensors: {name: sensors.delay.v1, params: {speed_delay: 62.5 us}}
          friction: {name: friction.viscous.v1, params: {b1: 500 N*s/m}}
          current_loop: {name: current_loop.lag.v1, params: {dead_time: 30 us}}
        """
    )
    r = evaluate(m)
    assert r.stable, r.problems()
    z = r.axes["z"].plant
    assert z.spec.torsion.nut_position == pytest.approx(0.351)  # from the axial effect
    assert z.spec.tool is not None and z.spec.b1 == 500.0
