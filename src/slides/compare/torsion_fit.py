"""The coupling stiffness that puts the first torsional mode where it was measured."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from slides.effects import torsion
from slides.model.design import Machine
from slides.pipeline import axis_model, effect_set


def fit_coupling_stiffness(
    machine: Machine, axis_name: str, first_mode_hz: float, params=None
) -> float:
    """The coupling stiffness [N m/rad] that puts the first torsional mode at ``first_mode_hz``.

    One parameter, one target: the second torsional mode is then a prediction. The axis
    is the pipeline's (:func:`slides.pipeline.axis_model`) with the design's other
    effects on (e.g. the nut position of an axial-stiffness effect) and
    ``torsion.coupled_screw.v1`` with ``params`` (a dict or :class:`~slides.effects.torsion.Params`;
    default: the design's torsion parameters, else the effect's defaults).
    """
    if params is None:
        choice = machine.effects.torsion
        params = choice.params if choice.name == torsion.EFFECT.name else {}
    base = params if isinstance(params, torsion.Params) else torsion.EFFECT.validate_params(params)
    one = base.for_axis(axis_name).model_dump(exclude={"z", "x"})
    others = [(e, p) for e, p in effect_set(machine) if e.slot != "torsion"]

    def first(log_k):
        p = torsion.Params.model_validate({**one, "coupling_stiffness": float(np.exp(log_k))})
        model = axis_model(machine, axis_name, effects=[*others, (torsion.EFFECT, p)])
        return torsion.torsional_frequencies(model.plant)[0] - first_mode_hz

    lo, hi = np.log(1e3) + 1e-12, np.log(1e8) - 1e-12  # inside the bounds of Params
    return float(np.exp(brentq(first, lo, hi, xtol=1e-10)))
