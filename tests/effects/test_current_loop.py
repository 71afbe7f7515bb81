"""current_loop.lag.v1: the closed current loop model (eq. 2.4 or PT2) and a dead time."""

from __future__ import annotations

import numpy as np
import pytest

from slides.effects import current_loop as CL
from slides.effects import registry
from slides.effects import torsion as T
from slides.effects.base import AxisContext
from slides.errors import EffectError
from slides.physics import control_blocks as cb
from slides.pipeline import axis_model, evaluate
from slides.plant.loop import loop_blocks

from .conftest import hooked

Z = AxisContext("z")

S = 2j * np.pi * np.geomspace(1.0, 4000.0, 100)


@pytest.fixture
def blocks(axes, baseline):
    _, _, p0 = axes["z"]
    return loop_blocks(baseline.axis("z"), p0)


def test_design_values_are_the_identity(blocks):
    # identity: the design's own model (first order, 1 kHz, no dead time) changes nothing
    b = CL.loop(Z, blocks, CL.Params(bandwidth=blocks.current_bandwidth))
    assert b == blocks
    assert CL.loop(Z, blocks, CL.Params()) == blocks  # no bandwidth: the design's


def test_time_constant_is_eq_2_4(blocks):
    # eq. 2.4: 1/(tau s + 1); tau = 0.25 ms is a 637 Hz bandwidth
    b = CL.loop(Z, blocks, CL.Params(time_constant=2.5e-4))
    assert b.current_bandwidth == pytest.approx(1 / (2 * np.pi * 2.5e-4), rel=1e-12)
    ratio = b.actuator(S) / blocks.actuator(S)
    lag = (S / (2 * np.pi * blocks.current_bandwidth) + 1) / (2.5e-4 * S + 1)
    assert ratio == pytest.approx(lag, rel=1e-12)


def test_pt2_replaces_the_lag(blocks):
    b = CL.loop(Z, blocks, CL.Params(model="pt2", bandwidth=1500.0, damping=0.6))
    expected = cb.pt2(S, 1500.0, 0.6) / cb.first_order_lag(S, blocks.current_bandwidth)
    assert b.actuator(S) / blocks.actuator(S) == pytest.approx(expected, rel=1e-12)


def test_dead_time_is_a_pure_delay_on_the_torque(blocks, axes):
    ax, mech, p0 = axes["z"]
    b = CL.loop(Z, blocks, CL.Params(dead_time=62.5e-6))
    # everything the loop multiplies: actuator * angle gains e^{-sT}, the slide path not
    assert b.actuator(S) * b.angle(S) == pytest.approx(
        blocks.actuator(S) * blocks.angle(S) * np.exp(-S * 62.5e-6), rel=1e-12
    )
    assert b.slide(S) == pytest.approx(blocks.slide(S), rel=1e-12)
    assert np.array_equal(b.plant.resonances(), blocks.plant.resonances())
    # the dead time is a loop block: a structural plant stays what it is
    pt = hooked(axes, "z", (T, T.Params()))
    bt = CL.loop(Z, loop_blocks(ax, pt), CL.Params(dead_time=1e-4))
    assert bt.plant.spec is pt.spec
    assert bt.plant is pt  # the stage's plant itself is not changed


def test_bandwidth_or_time_constant():
    with pytest.raises(EffectError, match="not both"):
        registry.get("current_loop", "current_loop.lag.v1").validate_params(
            {"bandwidth": "1 kHz", "time_constant": "0.1 ms"}
        )


def test_yaml_switches_it_on(design_yaml, baseline_result):
    m = design_yaml(
        """
        effects:
          current_loop:
            name: current_loop.lag.v1
            params: {model: pt2, bandwidth: 1.5 kHz, damping: 0.7, dead_time: 62.5 us}
        """
    )
    r = evaluate(m)
    assert r.stable
    assert r.axes["z"].blocks.current_model == "pt2"
    # more actuator phase lag can only cost speed-loop bandwidth: cut-off not above the
    # baseline's by more than the tuner's resolution (~3 %, stages/tuning.py)
    for name in ("z", "x"):
        assert r.axes[name].cutoff_hz <= 1.03 * baseline_result.axes[name].cutoff_hz
    frf = axis_model(m, "z").blocks.current_loop(S)
    assert abs(frf[0]) == pytest.approx(1.0, abs=1e-5)
