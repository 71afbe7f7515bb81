"""The diagnosis's named result objects: frozen, and each says what it holds in ``to_dict``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from slides.compare import optimiser as opt
from slides.compare import residuals as rsd
from slides.compare.diagnose.results import (
    Candidate,
    EffectUnit,
    FittedModel,
    Round,
    Scored,
    Step,
    Suspect,
    Trial,
    UnitSetup,
    Verdict,
)
from slides.compare.diagnose.signatures import Feature
from slides.compare.model_spec import ModelSpec
from slides.compare.parameters import FreeParameter
from slides.effects import registry

DELAY = FreeParameter(
    "sensors.z.speed_delay",
    "sensors",
    "sensors.delay.v1",
    "speed_delay",
    "z",
    1e-6,
    1e-2,
    "s",
    1e-4,
)


@pytest.fixture(scope="module")
def effect():
    return registry.get("sensors", "sensors.delay.v1")


@pytest.fixture(scope="module")
def trial(effect):
    fit = opt.FitResult((DELAY,), np.array([2.5e-4]), np.array([1e-6]), None, 3, "scan")
    return Trial(
        effect, "z", None, (), np.zeros(0), fit, 12.0, scanned_only=True, scan_points=(fit.values,)
    )


@pytest.fixture(scope="module")
def verdict():
    return Verdict(
        delta_bic=15.0,
        explains=((Feature("delay", 3000.0), ""),),
        misses=((Feature("mode", 305.0, damping=0.03, band=(280.0, 330.0)), "leaves 80 % of it"),),
        contradictions=(),
        explained=0.7,
        removed=0.6,
        passes=True,
    )


def _candidate(rank: int, accepted: bool) -> Candidate:
    return Candidate(
        effect="sensors.delay.v1",
        slot="sensors",
        axis="z",
        round=1,
        rank=rank,
        error_before=10.0,
        error_after=1.0,
        unit="dB",
        parameters=[],
        fields=("speed_delay",),
        bic_before=100.0,
        bic_after=80.0,
        delta_bic=20.0,
        explained=0.7,
        explains=(),
        contradicts=(),
        band=None,
        where="",
        accepted=accepted,
        signature="a phase slope",
        note="",
    )


@pytest.fixture(scope="module")
def model(machine):
    ev = rsd.Evaluation(None, (), (), (), np.array([1.0, 2.0]))
    return FittedModel(ModelSpec.from_machine(machine), (), np.zeros(0), ev)


def test_every_object_is_frozen(effect, trial, verdict, model):
    objects = [
        EffectUnit(effect, "z"),
        UnitSetup(model.model_spec, (), np.zeros(0), (DELAY,)),
        trial,
        verdict,
        Scored(trial, verdict),
        Round(1, 100.0, (_candidate(1, True),)),
        model,
        Step("sensors.delay.v1 (z)", model),
    ]
    for obj in objects:
        name = dataclasses.fields(obj)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, None)


def test_unit_and_setup_say_what_is_tried(effect, model):
    unit = EffectUnit(effect, "z")
    assert unit.label == "sensors.delay.v1 (z)"
    assert unit.to_dict() == {
        "effect": "sensors.delay.v1",
        "slot": "sensors",
        "axis": "z",
        "settings": {},
    }
    setup = UnitSetup(model.model_spec, (), np.zeros(0), (DELAY,))
    assert setup.to_dict() == {
        "earlier": [],
        "earlier_values": [],
        "parameters": ["sensors.z.speed_delay"],
        "starts": [1e-4],
    }


def test_trial_verdict_and_their_rank(trial, verdict):
    assert trial.to_dict() == {
        "effect": "sensors.delay.v1",
        "axis": "z",
        "fields": ["speed_delay"],
        "values": [2.5e-4],
        "bic": 12.0,
        "scanned_only": True,
        "dropped": [],
        "settings": {},
    }
    d = verdict.to_dict()
    assert d["passes"] and d["delta_bic"] == 15.0 and d["removed"] == 0.6
    assert len(d["explains"]) == 1 and d["misses"][0]["why"] == "leaves 80 % of it"
    scored = Scored(trial, verdict)
    assert scored.rank_key == (False, 12.0)
    failed = Scored(trial, dataclasses.replace(verdict, passes=False))
    assert sorted([failed, scored], key=lambda s: s.rank_key)[0] is scored
    assert set(scored.to_dict()) == {"trial", "verdict"}


def test_round_reads_as_its_candidates_best_first():
    best, other = _candidate(1, True), _candidate(2, False)
    rnd = Round(1, 100.0, (best, other))
    assert len(rnd) == 2 and rnd[0] is best and list(rnd) == [best, other]
    assert rnd.accepted is best
    assert Round(2, 80.0, (other,)).accepted is None
    d = rnd.to_dict()
    assert d["round"] == 1 and d["accepted"] == best.label
    assert d["candidates"] == [best.to_dict(), other.to_dict()]


def test_model_and_step_to_dict(model):
    d = Step("x", model).to_dict()
    assert d["label"] == "x"
    assert d["model"]["chi2"] == 5.0 and d["model"]["n"] == 2 and d["model"]["free"] == []
    assert Suspect("axes.z.masses.slide", "m").to_dict()["field"] == "axes.z.masses.slide"
