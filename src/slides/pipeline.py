"""Layer 3: the fixed chain of stages with its effect slots.

``mechanics -> [axial_stiffness effect] -> eigen -> plant -> [torsion, tool_structure,
friction, hydrostatics, cross_coupling effects] -> loop blocks -> [sensors, current_loop
effects] -> tuning (if ``controller: auto``) -> closed loop -> constraints``. Hooks get
the axis design and the machine when they declare them.

A run records which effects were on, with their sources.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import partial

import numpy as np
from pydantic import ValidationError as PydanticValidationError

from slides.effects import registry
from slides.effects.base import call_hook
from slides.errors import ModelError
from slides.model.design import Machine
from slides.model.effects import SLOTS
from slides.stages import tuning as tn
from slides.stages.closed_loop import ClosedLoopResult, LoopBlocks, closed_loop, loop_blocks
from slides.stages.constraints import ConstraintsResult, constraints
from slides.stages.eigen import EigenResult, eigen
from slides.stages.mechanics import AxisMechanics, axis_mechanics
from slides.stages.plant import PlantResult, plant


@dataclass(frozen=True)
class AxisResult:
    name: str
    mechanics: AxisMechanics
    eigen: EigenResult
    plant: PlantResult
    blocks: LoopBlocks
    closed_loop: ClosedLoopResult | None
    tuning: tn.AxisTuning | None
    constraints: ConstraintsResult

    @property
    def cutoff_hz(self) -> float | None:
        return None if self.closed_loop is None else self.closed_loop.cutoff_hz

    @property
    def stable(self) -> bool:
        return self.closed_loop is not None and self.closed_loop.stable


@dataclass(frozen=True)
class MachineResult:
    machine: Machine
    axes: dict[str, AxisResult]
    effects: tuple[tuple[str, str, str], ...]  # (slot, name, source)
    shared_kxp: float | None
    limiting_axis: str | None
    tuning_note: str
    #: each auto-tuned axis's best cut-off with its own kxp (no sharing) [Hz]
    standalone_cutoff_hz: dict = field(default_factory=dict)

    @property
    def cutoff_hz(self) -> float | None:
        """Machine cut-off: the lower of the two axes (None if either has none)."""
        vals = [a.cutoff_hz for a in self.axes.values()]
        return None if any(v is None for v in vals) else min(vals)

    @property
    def cutoff_axis(self) -> str | None:
        if self.cutoff_hz is None:
            return None
        return min(self.axes, key=lambda n: self.axes[n].cutoff_hz)

    @property
    def stable(self) -> bool:
        return all(a.stable for a in self.axes.values())

    @property
    def feasible(self) -> bool:
        return self.stable and all(a.constraints.feasible for a in self.axes.values())

    def problems(self) -> list[str]:
        out = []
        for n, a in self.axes.items():
            if a.closed_loop is None:
                out.append(f"{n}: {a.tuning.reason if a.tuning else 'not evaluated'}")
            elif not a.stable:
                out.append(f"{n}: closed loop unstable at the given gains (Nyquist)")
            for c in a.constraints.violated:
                out.append(f"{n}: {c.name} violated: {c.reason}")
        return out


def _effects(machine: Machine):
    chosen = []
    for slot in SLOTS:
        choice = getattr(machine.effects, slot)
        eff = registry.get(slot, choice.name)
        chosen.append((eff, eff.validate_params(choice.params)))
    return chosen


def axis_plant(name: str, axis, chosen, *, machine: Machine | None = None):
    """Mechanics and plant of one axis with ``chosen`` (effect, params) pairs applied:
    mechanics hooks, then the plant, then plant hooks (the chain every caller shares)."""
    mech = axis_mechanics(axis)
    for eff, params in chosen:
        if eff.mechanics:
            mech = call_hook(eff.mechanics, name, mech, params, axis=axis, machine=machine)
    pl = plant(mech)
    for eff, params in chosen:
        if eff.plant:
            pl = call_hook(eff.plant, name, pl, params, mech, axis=axis, machine=machine)
    return mech, pl


def _check_finite(axis: str, stage: str, result) -> None:
    """Raise :class:`ModelError` if a float field of the frozen ``result`` is not finite."""
    for f in fields(result):
        v = getattr(result, f.name)
        if isinstance(v, float) and not math.isfinite(v):
            raise ModelError(
                f"{stage} gives {f.name} = {v}; the design's values are beyond "
                "what the model can evaluate (check extreme values)",
                field=f"axes.{axis}",
            )


def evaluate(machine: Machine, *, omega=None) -> MachineResult:
    """Run the whole chain for ``machine``; returns a frozen :class:`MachineResult`.

    Raises
    ------
    ModelError
        A non-finite intermediate (mechanics, eigenfrequencies) or an arithmetic
        failure in a stage: one line naming the axis, never a bare Python exception.
    """
    try:
        return _evaluate(machine, omega=omega)
    except (ArithmeticError, np.linalg.LinAlgError) as exc:
        raise ModelError(
            f"the model cannot be evaluated for this design ({type(exc).__name__}: {exc}); "
            "check extreme values"
        ) from exc
    except PydanticValidationError as exc:  # e.g. the tuner's gains beyond their range
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"])
        msg = str(err["msg"]).removeprefix("Value error, ")
        raise ModelError(
            f"the model produced invalid {exc.title} ({where}: {msg}); check extreme values"
        ) from exc


def _evaluate(machine: Machine, *, omega=None) -> MachineResult:
    chosen = _effects(machine)
    pre = {}
    for name, axis in machine.axes.items():
        mech, pl = axis_plant(name, axis, chosen, machine=machine)
        _check_finite(name, "mechanics", mech)
        eig = eigen(axis, mech)
        _check_finite(name, "eigen", eig)
        hooks = [partial(eff.loop, name, params=params) for eff, params in chosen if eff.loop]
        blocks = loop_blocks(axis, pl, effects_loop=[lambda b, h=h: h(b) for h in hooks])
        pre[name] = (axis, mech, eig, pl, blocks)

    # a list in machine order (z, x), never a set: ties must break the same way in
    # every process (set order follows the per-process string hash seed)
    auto = [n for n, (axis, *_) in pre.items() if axis.controller == "auto"]
    tunings: dict[str, tn.AxisTuning] = {}
    shared, limiting, note, alone = None, None, "gains given", {}
    if auto:
        mt = tn.tune_machine({n: pre[n][4] for n in auto}, machine.tuning)
        tunings = mt.axes
        shared, limiting, note = mt.shared_kxp, mt.limiting_axis, mt.reason
        alone = {n: t.cutoff_hz for n, t in mt.own.items()}
        if len(auto) == 1:
            shared, limiting = None, None

    axes = {}
    for name, (axis, mech, eig, pl, blocks) in pre.items():
        if name in auto:
            t = tunings[name]
            cl = tn.evaluate_tuned(blocks, t, omega=omega)
        else:
            t = None
            cl = closed_loop(blocks, axis.controller, omega=omega)
        axes[name] = AxisResult(
            name=name,
            mechanics=mech,
            eigen=eig,
            plant=pl,
            blocks=blocks,
            closed_loop=cl,
            tuning=t,
            constraints=constraints(axis, mech, eig.mass_ratio),
        )
    effects = tuple((e.slot, e.name, e.source) for e, _ in chosen)
    return MachineResult(machine, axes, effects, shared, limiting, note, alone)
