"""Registrations of the effects library: names, docs, defaults, import order."""

from __future__ import annotations

import subprocess
import sys

import pytest

from slides.effects import registry
from slides.errors import ValidationError


def test_every_effect_is_registered_with_its_docs():
    names = {
        "torsion": "torsion.coupled_screw.v1",
        "axial_stiffness": "axial_stiffness.nut_position.v1",
        "tool_structure": "tool_structure.tool_mode.v1",
        "sensors": "sensors.delay.v1",
        "friction": "friction.viscous.v1",
        "current_loop": "current_loop.lag.v1",
        "hydrostatics": "hydrostatics.rigid_body.v1",
        "cross_coupling": "cross_coupling.other_axis.v1",
    }
    for slot, name in names.items():
        eff = registry.get(slot, name)
        assert eff.source and eff.signature and eff.needs
        assert eff.mechanics or eff.structure or eff.loop
        eff.validate_params({})  # every parameter has a default


def test_unknown_effect_lists_the_known_ones(design_yaml):
    with pytest.raises(ValidationError, match="torsion.coupled_screw.v1"):
        design_yaml("effects: {torsion: torsion.coupled_screw.v2}\n")


@pytest.mark.parametrize(
    "module",
    [
        "slides.plant.structural",
        "slides.plant.mechanics",
        "slides.effects.torsion",
        "slides.effects.axial_stiffness",
    ],
)
def test_any_import_order_loads_the_registry(module):
    # whichever module is imported first, the registry is complete (no import cycle
    # leaves it half loaded)
    code = (
        f"import {module}\n"
        "from slides.effects import registry\n"
        "assert 'torsion.coupled_screw.v1' in registry.known()['torsion']\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)


def test_choices_are_data_checked_at_load(baseline):
    # issue 11: the design model holds effect choices as data (no registry lookup in a
    # validator); the registry checks them where a design is loaded or evaluated, with
    # the one-line field of the slot
    from slides.errors import EffectError
    from slides.model.effects import EffectsSpec
    from slides.pipeline import evaluate

    spec = EffectsSpec(torsion="torsion.magic.v9")
    assert spec.torsion.name == "torsion.magic.v9"
    with pytest.raises(EffectError) as info:
        registry.check(spec)
    assert info.value.field == "effects.torsion.name"
    bad = EffectsSpec(sensors={"name": "sensors.delay.v1", "params": {"position_delay": "1 m"}})
    with pytest.raises(EffectError) as info:
        registry.check(bad)
    assert info.value.field == "effects.sensors.params.position_delay"
    # an evaluated design is checked as well (a sweep case becomes a recorded failure)
    machine = baseline.model_copy(update={"effects": spec})
    with pytest.raises(EffectError, match="known for this slot"):
        evaluate(machine)


def test_a_sweep_case_with_a_bad_effect_is_a_recorded_failure(baseline):
    from slides.sweep.evaluate import evaluate_payload

    data = baseline.model_dump(mode="json")
    data["effects"]["friction"] = {"name": "friction.viscous.v1", "params": {"b3": 1.0}}
    _, rec = evaluate_payload(("k", "bad-friction", data))
    assert rec["status"] == "failed"
    assert "effects.friction.params.b3" in rec["reason"]
