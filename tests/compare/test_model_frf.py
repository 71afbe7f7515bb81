"""The model's FRF for a measured quantity pair: conversions are identities of the plant."""

from __future__ import annotations

import numpy as np
import pytest

from slides.compare import model_frf as mf
from slides.effects import registry
from slides.errors import EffectError
from slides.physics import drive
from slides.pipeline import axis_model, evaluate, params_for_axis
from slides.plant.mechanics import axis_mechanics

F = np.geomspace(5.0, 3000.0, 120)
S = 2j * np.pi * F
POS = (0.02, 0.288)  # thesis Table 3.2, position H


@pytest.fixture(scope="module")
def z(machine):
    return axis_model(machine, "z", position=POS)


def test_derivatives_are_powers_of_s(z):
    # thesis §1.7.3: speed and acceleration are s and s^2 times the position transfers
    angle = mf.response(z, "motor_torque", "motor_angle", F)
    assert mf.response(z, "motor_torque", "motor_speed", F) == pytest.approx(S * angle, rel=1e-12)
    x = mf.response(z, "motor_torque", "slide_position", F)
    assert mf.response(z, "motor_torque", "slide_velocity", F) == pytest.approx(S * x, rel=1e-12)
    assert mf.response(z, "motor_torque", "slide_acceleration", F) == pytest.approx(
        S * S * x, rel=1e-12
    )
    # without a tool model the tool moves with the slide
    assert mf.response(z, "motor_torque", "tool_acceleration_z", F) == pytest.approx(
        S * S * x, rel=1e-12
    )


def test_angle_to_slide_is_eq_1_37(z, machine):
    # eq. 1.37 times l / 2 pi: (c s + k) / (m2 s^2 + c s + k) l / (2 pi); 0 dB (normalised)
    # at low frequency, the resonance at the locked-rotor frequency (eq. 1.34)
    mech = axis_mechanics(machine.axis("z"))
    h = mf.response(z, "motor_angle", "slide_position", F)
    ref = (mech.c * S + mech.k) / (mech.m2 * S**2 + mech.c * S + mech.k) * mech.lead / (2 * np.pi)
    assert h == pytest.approx(ref, rel=1e-9)
    f_lr = float(drive.locked_rotor_frequency(mech.k, mech.m2))
    fine = np.linspace(0.9, 1.1, 2001) * f_lr
    peak = fine[np.argmax(np.abs(mf.response(z, "motor_angle", "slide_position", fine)))]
    assert peak == pytest.approx(f_lr, rel=5e-3)  # c shifts the peak by about zeta^2


def test_current_inputs(z, machine):
    kt = machine.axis("z").motor.torque_constant
    t = mf.response(z, "motor_torque", "motor_speed", F)
    assert mf.response(z, "motor_current", "motor_speed", F) == pytest.approx(kt * t, rel=1e-12)
    # eq. 2.4 with the design's 1 kHz current-loop bandwidth
    lag = 1 / (S / (2 * np.pi * 1000.0) + 1)
    assert mf.response(z, "current_setpoint", "motor_current", F) == pytest.approx(lag, rel=1e-12)
    assert mf.response(z, "current_setpoint", "motor_speed", F) == pytest.approx(
        kt * lag * t, rel=1e-12
    )


def test_position_setpoint_is_the_pipelines_closed_loop(machine):
    # identity: the closed position loop of slides.pipeline.evaluate at the same gains
    # (z at 288 mm with no effects is the pipeline's own design)
    r = evaluate(machine, omega=2 * np.pi * F)
    z = axis_model(machine, "z", position=POS)
    h = mf.response(z, "position_setpoint", "slide_position", F)
    assert h == pytest.approx(r.axes["z"].closed_loop.position_frf, rel=1e-9)


def test_sensor_delay_reaches_the_encoder_signals_only(machine):
    delay = (
        registry.get("sensors", "sensors.delay.v1"),
        {"speed_delay": 2e-4, "position_delay": 5e-4},
    )
    z0 = axis_model(machine, "z", position=POS)
    z1 = axis_model(machine, "z", effects=[delay], position=POS)
    for inp, out, tau in [
        ("motor_torque", "motor_speed", 2e-4),
        ("motor_angle", "slide_position", 5e-4 - 2e-4),  # a ratio of two delayed signals
        ("motor_torque", "slide_acceleration", 0.0),  # an accelerometer
    ]:
        h0 = mf.response(z0, inp, out, F)
        assert mf.response(z1, inp, out, F) == pytest.approx(h0 * np.exp(-S * tau), rel=1e-12)


def test_unsupported_pairs_say_why(z):
    assert "along z" in mf.supports("motor_torque", "tool_acceleration_y", "z")
    assert "disturbance" in mf.supports("cutting_force", "slide_position", "z")
    with pytest.raises(mf.Unsupported, match="position_setpoint"):
        mf.response(z, "motor_torque", "position_error", F)


def test_nut_position_moves_with_the_slide():
    eff = registry.get("axial_stiffness", "axial_stiffness.nut_position.v1")
    p = eff.validate_params({"nut_position": 0.639, "x": {"nut_position": 0.3}})
    # nut_direction -1: the slide coordinate grows towards the motor end
    assert params_for_axis(p, "z", 0.48).nut_position == pytest.approx(0.159, abs=1e-12)
    assert params_for_axis(p, "x", 0.1, nut_direction=+1).nut_position == pytest.approx(
        0.4, abs=1e-12
    )
    with pytest.raises(EffectError, match="outside"):
        params_for_axis(p, "z", 0.7)  # 0.639 - 0.7 < 0: no nut there


def test_torsional_plant_without_tool_spec_moves_the_tool_with_the_slide(machine):
    # a structural plant without a tool spec has no tool mode: the tool moves with the
    # slide (the plant's tool_position is its slide_position)
    tor = (registry.get("torsion", "torsion.coupled_screw.v1"), {"coupling_stiffness": 1.5e4})
    z = axis_model(machine, "z", effects=[tor], position=POS)
    assert not z.plant.has_tool
    tool = mf.response(z, "motor_torque", "tool_acceleration_z", F)
    assert tool == pytest.approx(mf.response(z, "motor_torque", "slide_acceleration", F), rel=1e-12)
