"""Evaluate one design: the fixed chain of stages with its effect slots, the only code
that runs it.

``mechanics -> [mechanics hooks] -> eigen -> drive spec -> [structure hooks] -> plant ->
loop blocks -> [loop hooks] -> tuning (if ``controller: auto``) -> closed loop ->
constraints``. The effects are resolved once per machine (registry lookup and parameter
validation, :mod:`slides.pipeline.slots`); every hook gets an
:class:`~slides.effects.base.AxisContext` with the axis design, the machine and both
axes' mechanics after the mechanics hooks, and that axis's parameters (per-axis
overrides merged).

The chain runs in two halves, so that a batch can tune all its designs at once between
them (:mod:`slides.pipeline.batch`): :func:`prepare` takes a design up to its loop blocks
and eigenfrequencies, :func:`finish` tunes nothing itself and closes the loops with the
given (or tuned) gains and checks the constraints. :func:`evaluate` is the two with the
design's own tuning in between.

A run records which effects were on, with their sources.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields

import numpy as np
from pydantic import ValidationError as PydanticValidationError

from slides.effects import registry
from slides.effects.base import AxisContext
from slides.errors import ModelError
from slides.model.design import Machine
from slides.pipeline.results import AxisResult, MachineResult
from slides.pipeline.slots import AXES, NUT_DIRECTION, EffectSet, effects_for_axis, switched_on
from slides.plant.loop import LoopBlocks, loop_blocks
from slides.plant.mechanics import AxisMechanics, axis_mechanics
from slides.plant.spec import DriveSpec
from slides.plant.structural import Plant
from slides.stages import tuning
from slides.stages.closed_loop import closed_loop
from slides.stages.constraints import constraints
from slides.stages.eigen import eigen


# --------------------------------------------------------------------------- the chain
@dataclass(frozen=True)
class ChainAxis:
    """One axis after the chain's first half: mechanics, spec, plant and loop blocks.

    ``base_blocks`` are the loop blocks before the effects' loop hooks (the reference
    for measurement delays), ``blocks`` after them.
    """

    mechanics: AxisMechanics
    spec: DriveSpec
    plant: Plant
    base_blocks: LoopBlocks
    blocks: LoopBlocks


def hooked_mechanics(machine: Machine, axis_name: str, effects) -> AxisMechanics:
    """One axis's mechanics after the mechanics hooks of ``effects``.

    ``effects`` are that axis's, parameters already merged and moved
    (:func:`slides.pipeline.slots.effects_for_axis`).
    """
    axis = machine.axis(axis_name)
    ctx = AxisContext(axis_name, axis, machine)
    m = axis_mechanics(axis)
    for eff, p in effects:
        if eff.mechanics:
            m = eff.mechanics(ctx, m, p)
    return m


def run_chain(
    machine: Machine,
    effects: EffectSet,
    names: Iterable[str],
    *,
    slide: dict[str, float] | None = None,
    nut_direction: int = NUT_DIRECTION,
) -> dict[str, ChainAxis]:
    """Mechanics of the axes (each when first needed: those of ``names``, and the other
    where an effect reads it), then spec, plant and loop blocks of each of ``names``.

    ``slide`` maps an axis name to its slide position [m] (default 0), which moves that
    axis's position fields (:func:`slides.pipeline.slots.params_for_axis`).
    """
    mech = _Mechanics(machine, effects, slide or {}, nut_direction)
    out = {}
    for n in names:
        here = mech.effects_of(n)
        axis = machine.axis(n)
        ctx = AxisContext(n, axis, machine, mech)
        spec = DriveSpec.from_mechanics(mech[n], n)
        for eff, p in here:
            if eff.structure:
                spec = eff.structure(ctx, spec, p)
        plant = Plant(spec)
        base = blocks = loop_blocks(axis, plant)
        for eff, p in here:
            if eff.loop:
                blocks = eff.loop(ctx, blocks, p)
        out[n] = ChainAxis(mech[n], spec, plant, base, blocks)
    return out


class _Mechanics(Mapping):
    """``{axis name: AxisMechanics}`` after the mechanics hooks, each axis computed when
    first read: an axis evaluated alone does not build the other's unless an effect
    reads it (``cross_coupling``); the same values as building both up front."""

    def __init__(self, machine: Machine, effects: EffectSet, slide: dict, nut_direction: int):
        self._machine, self._effects = machine, effects
        self._slide, self._direction = slide, nut_direction
        self._here: dict[str, list] = {}
        self._mech: dict[str, AxisMechanics] = {}

    def effects_of(self, name: str) -> list:
        """The effects acting on axis ``name``, with their parameters at its slide position
        (:func:`~slides.pipeline.slots.effects_for_axis`)."""
        if name not in self._here:
            self._here[name] = effects_for_axis(
                self._effects, name, self._slide.get(name, 0.0), self._direction
            )
        return self._here[name]

    def __getitem__(self, name: str) -> AxisMechanics:
        if name not in AXES:
            raise KeyError(name)
        if name not in self._mech:
            self._mech[name] = hooked_mechanics(self._machine, name, self.effects_of(name))
        return self._mech[name]

    def __iter__(self):
        return iter(AXES)

    def __len__(self) -> int:
        return len(AXES)


# --------------------------------------------------------------------------- errors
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


def model_error(exc: BaseException) -> BaseException:
    """What :func:`evaluate` raises for an exception of a stage: arithmetic failures and
    invalid intermediates become one-line :class:`ModelError`s, the rest stays as is."""
    if isinstance(exc, (ArithmeticError, np.linalg.LinAlgError)):
        out = ModelError(
            f"the model cannot be evaluated for this design ({type(exc).__name__}: {exc}); "
            "check extreme values"
        )
    elif isinstance(exc, PydanticValidationError):  # e.g. the tuner's gains beyond their range
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"])
        msg = str(err["msg"]).removeprefix("Value error, ")
        out = ModelError(
            f"the model produced invalid {exc.title} ({where}: {msg}); check extreme values"
        )
    else:
        return exc
    out.__cause__ = exc
    return out


#: The exceptions of a stage that :func:`model_error` turns into a :class:`ModelError`.
STAGE_ERRORS = (ArithmeticError, np.linalg.LinAlgError, PydanticValidationError)


# --------------------------------------------------------------------------- two halves
@dataclass(frozen=True)
class Prepared:
    """A design up to its loop blocks: what the tuner needs, and what comes after.

    Attributes
    ----------
    machine : Machine
        The design.
    resolved : tuple
        Every slot's effect and parameters, ``none`` choices included (the record).
    names : list of str
        The axes, in the design's order.
    built : dict
        Axis name -> :class:`ChainAxis`.
    eig : dict
        Axis name -> :class:`~slides.stages.eigen.EigenResult`.
    auto : list of str
        The auto-tuned axes (``controller: auto``), in the design's order.
    """

    machine: Machine
    resolved: tuple
    names: list
    built: dict
    eig: dict
    auto: list

    @property
    def tuning(self) -> tuple[dict, object]:
        """The tuner's problem: (loop blocks of the auto-tuned axes, limits)."""
        return {n: self.built[n].blocks for n in self.auto}, self.machine.tuning


def prepare(machine: Machine) -> Prepared:
    """The chain's first half: effects, mechanics, eigen, spec, plant and loop blocks.

    Raises :class:`ModelError` for a non-finite mechanics or eigen result; the other
    exceptions of a stage come as they are (the callers pass them to :func:`model_error`).
    """
    resolved = registry.check(machine.effects)
    names = [n for n, _ in machine.axes.items()]
    built = run_chain(machine, switched_on(resolved), names)
    eig = {}
    for name in names:
        _check_finite(name, "mechanics", built[name].mechanics)
        eig[name] = eigen(machine.axis(name), built[name].mechanics)
        _check_finite(name, "eigen", eig[name])
    # a list in machine order (z, x), never a set: ties must break the same way in
    # every process (set order follows the per-process string hash seed)
    auto = [n for n in names if machine.axis(n).controller == "auto"]
    return Prepared(machine, resolved, names, built, eig, auto)


def finish(p: Prepared, mt: tuning.MachineTuning | None, *, omega=None) -> MachineResult:
    """The chain's second half: closed loops (with the tuning ``mt`` of the auto-tuned
    axes, or the design's gains) and constraints, as a :class:`MachineResult`."""
    machine, names, built, eig, auto = p.machine, p.names, p.built, p.eig, p.auto
    tunings: dict[str, tuning.AxisTuning] = {}
    shared, limiting, note, alone = None, None, "gains given", {}
    if auto:
        tunings = mt.axes
        shared, limiting, note = mt.shared_kxp, mt.limiting_axis, mt.reason
        alone = {n: t.cutoff_hz for n, t in mt.own.items()}
        if len(auto) == 1:
            shared, limiting = None, None

    axes = {}
    for name in names:
        axis, a = machine.axis(name), built[name]
        if name in auto:
            t = tunings[name]
            cl = tuning.evaluate_tuned(a.blocks, t, omega=omega)
        else:
            t = None
            cl = closed_loop(a.blocks, axis.controller, omega=omega)
        axes[name] = AxisResult(
            name=name,
            mechanics=a.mechanics,
            eigen=eig[name],
            plant=a.plant,
            blocks=a.blocks,
            closed_loop=cl,
            tuning=t,
            constraints=constraints(axis, a.mechanics, eig[name].mass_ratio),
        )
    effects = tuple((e.slot, e.name, e.source) for e, _ in p.resolved)
    return MachineResult(machine, axes, effects, shared, limiting, note, alone)


# --------------------------------------------------------------------------- one design
def evaluate(machine: Machine, *, omega=None) -> MachineResult:
    """Run the whole chain for ``machine``; returns a frozen :class:`MachineResult`.

    Raises
    ------
    ModelError
        A non-finite intermediate (mechanics, eigenfrequencies) or an arithmetic
        failure in a stage: one line naming the axis, never a bare Python exception.
    """
    try:
        prepared = prepare(machine)
        mt = tuning.tune_machine(*prepared.tuning) if prepared.auto else None
        return finish(prepared, mt, omega=omega)
    except STAGE_ERRORS as exc:
        raise model_error(exc) from exc


def tuning_problem(machine: Machine) -> tuple[dict, object]:
    """The tuner's problem of ``machine``: (the loop blocks of its auto-tuned axes, its
    limits), what :func:`slides.stages.tuning.tune_machine` takes (for checks such as
    :mod:`slides.verify.brute`)."""
    try:
        return prepare(machine).tuning
    except STAGE_ERRORS as exc:
        raise model_error(exc) from exc
