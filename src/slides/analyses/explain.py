"""Explain a design: what limits its cut-off, which fields move it, what to change.

* :func:`limited_by` -- per axis the tuning limit that binds at the optimum
  (:func:`slides.stages.tuning.binding_limits`: the limit that fails first as kxp, then
  kvp, rises), the dynamics that dominate the open loop near that limit's frequency
  (axial or torsional mode, the clocks' delay and hold, the encoder delay, the current
  loop), and which axis sets the shared kxp; each as one sentence with numbers.
* :func:`sensitivities` -- for every numeric design field (or those matching a glob),
  the elasticity d ln f_c / d ln p of the machine cut-off by central differences
  (+-``step``, default 5 %) through the whole pipeline with re-tuning
  (:func:`slides.pipeline.evaluate_many`, one vectorised batch), and the change of
  every constraint utilisation per +10 %. Integer, choice, unset and zero-valued fields
  cannot take a relative step and are listed as not movable; a field whose +- designs
  switch the machine's cut-off axis, its kxp axis or the binding limit is flagged as
  not smooth (the cut-off has a kink inside the step).
* :func:`suggestions` -- the levers that raise the machine cut-off most when applied:
  continuous moves along the one-sided sensitivities and the discrete levers (every
  catalogue screw size and lead, DSC, the supported clock pairs, the mounting
  arrangements, the preload classes), then pairs of the best; each re-evaluated through the whole pipeline and
  ranked by its actual gain, offered only when every constraint holds and the gain is
  real. Requirements (the tuner's limits ``tuning.*``, the constraint limits
  ``axes.*.constraints.*``, the duty cycle ``axes.*.duty.*``) and model parameters are
  never suggested: relaxing a requirement is not a design change.
* :func:`explain` -- all three.

Everything is SI; the results are frozen dataclasses.
"""

from __future__ import annotations

import fnmatch
import math
from dataclasses import dataclass

import numpy as np

from slides.effects.registry import machine_from_data
from slides.errors import SlidesError, ValidationError
from slides.model import paths
from slides.model.design import Machine
from slides.physics import control_blocks as cb
from slides.pipeline import AXES, MachineResult, evaluate_many
from slides.stages import tuning
from slides.stages.closed_loop import speed_stage

#: relative step of the central differences
STEP = 0.05
#: how many suggestions; how many continuous fields (those whose better one-sided step
#: gains most) are moved to find them
SUGGESTIONS, CANDIDATES = 3, 12
#: field globs that are requirements, not design choices: never suggested (the field
#: catalogue's ``advised``)
REQUIREMENTS = paths.REQUIREMENTS
#: a mode within this relative distance of the binding frequency dominates a gain
#: margin or a peak
MODE_BAND = 0.25


# --------------------------------------------------------------------------- limited_by
#: how a sentence names each limit of :data:`slides.stages.tuning.LIMIT_NAMES`
LIMIT_TEXT = {
    "speed_phase_margin": "speed-loop phase margin",
    "speed_gain_margin": "speed-loop gain margin",
    "position_phase_margin": "position-loop phase margin",
    "position_gain_margin": "position-loop gain margin",
    "peak": "closed-loop peak",
    "kxp_max": "largest kxp the tuner tries",
}


@dataclass(frozen=True)
class Dynamics:
    """What dominates the open loop near ``frequency_hz``.

    ``kind``: ``"axial mode"``, ``"torsional mode"``, ``"structural mode"``,
    ``"delay/hold"``, ``"encoder delay"``, ``"current loop"``, ``"filters"``,
    ``"speed measurement"``; ``lags_deg``: each block's phase lag there [deg];
    ``mode_hz``: the nearest mode of the plant [Hz] (NaN: none).
    """

    kind: str
    frequency_hz: float
    lags_deg: tuple[tuple[str, float], ...]
    mode_hz: float
    mode_kind: str
    text: str


@dataclass(frozen=True)
class AxisLimit:
    """Why one axis's cut-off is what it is.

    ``binding``: the tuner's limit that fails first as kxp rises
    (:class:`slides.stages.tuning.Binding`), None for given gains or no tuning.
    """

    axis: str
    cutoff_hz: float | None
    kxp: float | None
    binding: tuning.Binding | None
    dynamics: Dynamics | None
    sentence: str

    @property
    def limit_name(self) -> str | None:
        """The name of the limit that binds kxp (``"kxp_max"``: none before the admissible
        box's ``tuning.kxp_max``)."""
        if self.binding is None:
            return None
        return self.binding.kxp.name if self.binding.kxp is not None else "kxp_max"


@dataclass(frozen=True)
class LimitedBy:
    """The machine's answer: the cut-off axis, the kxp axis and each axis's limit."""

    machine_cutoff_hz: float | None
    cutoff_axis: str | None
    kxp_axis: str | None
    shared_kxp: float | None
    axes: dict
    sentence: str

    @property
    def label(self) -> str | None:
        """Short form for a table: ``"z:peak"``, the axis and the limit that bind the
        machine (the kxp axis's with a shared kxp, else the cut-off axis's)."""
        axis = self.kxp_axis or self.cutoff_axis
        if axis is None or axis not in self.axes:
            return None
        a = self.axes[axis]
        return "gains given" if a.binding is None else f"{axis}:{a.limit_name}"

    def as_dict(self) -> dict:
        return {
            "sentence": self.sentence,
            "label": self.label,
            "cutoff_axis": self.cutoff_axis,
            "kxp_axis": self.kxp_axis,
            "shared_kxp_per_s": self.shared_kxp,
            "axes": {n: _axis_dict(a) for n, a in self.axes.items()},
        }


def limit_label(res: MachineResult) -> str | None:
    """:attr:`LimitedBy.label` of ``res`` without the rest of :func:`limited_by` (one
    axis's kxp push): what a sweep records per case."""
    axis = res.limiting_axis if res.shared_kxp is not None else res.cutoff_axis
    if axis is None or res.cutoff_hz is None:
        return None
    a = res.axes[axis]
    if a.tuning is None:
        return "gains given"
    cl = a.closed_loop
    b = tuning.binding_limits(
        a.blocks, cl.gains, res.machine.tuning, omega=cl.omega, push_kvp=False, closed=cl
    )
    return f"{axis}:{b.kxp.name if b.kxp is not None else 'kxp_max'}"


def _limit_dict(v: tuning.LimitValue | None) -> dict | None:
    if v is None:
        return None
    return {
        "name": v.name,
        "loop": v.loop,
        "value": v.value,
        "limit": v.limit,
        "unit": v.unit,
        "frequency_hz": v.frequency_hz,
    }


def _axis_dict(a: AxisLimit) -> dict:
    b = a.binding
    out = {"sentence": a.sentence, "cutoff_hz": a.cutoff_hz, "kxp_per_s": a.kxp}
    if b is not None:
        out.update(
            limit=_limit_dict(b.kxp),
            kxp_headroom=None if math.isinf(b.kxp_headroom) else b.kxp_headroom,
            speed_limit=_limit_dict(b.kvp),
            kvp_headroom=None if math.isinf(b.kvp_headroom) else b.kvp_headroom,
            cutoff_criterion=b.cutoff_criterion,
            limits={v.name: _limit_dict(v) for v in b.values},
        )
    if a.dynamics is not None:
        out["dynamics"] = {
            "kind": a.dynamics.kind,
            "frequency_hz": a.dynamics.frequency_hz,
            "mode_hz": None if math.isnan(a.dynamics.mode_hz) else a.dynamics.mode_hz,
            "lags_deg": dict(a.dynamics.lags_deg),
        }
    return out


def _lag(x) -> float:
    """Phase lag of a complex gain [deg] (positive = lagging)."""
    return float(-np.degrees(np.angle(x)))


def _mode(result_axis, f: float) -> tuple[float, str]:
    """The plant mode nearest ``f`` [Hz] and its kind."""
    plant = result_axis.plant
    modes = plant.modal_frequencies()
    if not len(modes):
        return float("nan"), ""
    fm = float(modes[np.argmin(np.abs(np.log(modes / f)))])
    axial = result_axis.eigen.structural_resonance_frequency
    if abs(fm / axial - 1.0) < 0.05:
        return fm, "axial mode"
    spec = plant.spec
    kind = "torsional mode" if spec.torsion is not None else "structural mode"
    return fm, kind


def dynamics(result_axis, limit: tuning.LimitValue) -> Dynamics:
    """The dominant dynamics of the loop of ``limit`` near its frequency.

    The open loop's phase lag at that frequency, split into its blocks: for the
    position loop the position clock's delay and hold (no DSC), the encoder delay and
    the closed speed loop (itself split into the speed clock's delay and hold, the
    current loop, the current-setpoint filters, the speed measurement and the mechanics'
    deviation from a rigid body); for the speed loop those blocks directly. A gain margin
    or a peak within :data:`MODE_BAND` of a plant mode is that mode's; otherwise the
    block with the largest lag dominates.
    """
    b = result_axis.blocks
    g = result_axis.closed_loop.gains
    f = limit.frequency_hz if np.isfinite(limit.frequency_hz) else 1.0
    s = np.array([2j * np.pi * f])
    pre = b.precompute(s)
    tv = b.speed_period
    clock = cb.delay(s, tv) * cb.zoh(s, tv)
    current = b.current_loop(s)
    filters = b.actuator(s) / (clock * current)
    sensor = b.speed_sensor(s) / s  # the backward difference's lag beyond d/dt
    j = tuning.rigid_inertia(b)
    mech = b.angle(s) * j * s**2 * pre["slide"]  # torque -> slide vs a rigid body
    inner = [
        ("speed-clock delay and hold", _lag(clock[0])),
        ("current loop", _lag(current[0])),
        ("current-setpoint filters", _lag(filters[0])),
        ("speed measurement", _lag(sensor[0])),
        ("mechanics", _lag(mech[0])),
    ]
    kind_of = {
        "speed-clock delay and hold": "delay/hold",
        "position-clock delay and hold": "delay/hold",
        "encoder delay": "encoder delay",
        "current loop": "current loop",
        "current-setpoint filters": "filters",
        "speed measurement": "delay/hold",
        "mechanics": "mechanics",
    }
    if limit.loop == "position":
        v = speed_stage(b, pre, s, g.kvp, g.tn)[2]
        lags = [
            ("position-clock delay and hold", 0.0 if b.dsc else _lag(pre["hold_p"][0])),
            ("encoder delay", _lag(pre["fb"][0])),
            ("closed speed loop", _lag((s * v)[0])),
        ]
    else:
        lags = inner
    fm, mkind = _mode(result_axis, f)
    mech_db = float(20 * np.log10(abs(mech[0])))
    near = np.isfinite(fm) and abs(fm / f - 1.0) < MODE_BAND
    if limit.name in ("speed_gain_margin", "position_gain_margin", "peak") and near:
        kind = mkind
    else:
        top = max(lags, key=lambda x: x[1])[0]
        if top == "closed speed loop":
            top = max(inner, key=lambda x: x[1])[0]
        kind = kind_of[top]
        if kind == "mechanics":
            kind = mkind or "structural mode"
    shown = sorted(lags, key=lambda x: -x[1])[:3]
    parts = ", ".join(f"{n} {x:.0f} deg" for n, x in shown)
    if limit.loop == "position" and max(lags, key=lambda x: x[1])[0] == "closed speed loop":
        top3 = sorted(inner, key=lambda x: -x[1])[:2]
        parts += " (in it " + ", ".join(f"{n} {x:.0f} deg" for n, x in top3) + ")"
    mode_text = (
        f"; nearest mode: {mkind} at {fm:.0f} Hz ({mech_db:+.1f} dB vs rigid there)"
        if np.isfinite(fm)
        else ""
    )
    text = f"at {f:.1f} Hz {kind} dominates (phase lag: {parts}){mode_text}"
    return Dynamics(
        kind, f, tuple(lags + (inner if limit.loop == "position" else [])), fm, mkind, text
    )


def _axis_limit(res: MachineResult, name: str) -> AxisLimit:
    a = res.axes[name]
    cl = a.closed_loop
    if cl is None or a.cutoff_hz is None:
        why = a.tuning.reason if a.tuning is not None else "unstable at the given gains"
        return AxisLimit(name, None, None, None, None, f"{name}: no cut-off ({why})")
    gains = cl.gains
    if a.tuning is None:
        s = (
            f"{name}: cut-off {a.cutoff_hz:.1f} Hz at the given gains (kxp {gains.kxp:.1f} 1/s); "
            "no tuning limit applies"
        )
        return AxisLimit(name, a.cutoff_hz, gains.kxp, None, None, s)
    lim = res.machine.tuning
    b = tuning.binding_limits(a.blocks, gains, lim, omega=cl.omega, closed=cl)
    shared_by = res.limiting_axis if res.shared_kxp is not None else None
    head = f"{name}: cut-off {a.cutoff_hz:.1f} Hz (the {b.cutoff_criterion} crossing) at kxp "
    if shared_by is not None and shared_by != name:
        head += f"{gains.kxp:.1f} 1/s, the shared kxp set by axis {shared_by}; "
    else:
        head += f"{gains.kxp:.1f} 1/s; "
    if b.kxp is None:
        body = (
            f"no limit fails before the admissible kxp_max {lim.kxp_max:g} 1/s "
            f"({b.kxp_headroom:.3g} x kxp)"
        )
        dyn = None
    else:
        pct = (b.kxp_headroom - 1.0) * 100
        now = b.get(b.kxp.name)
        rel = "<=" if b.kxp.name == "peak" else ">="
        body = (
            f"kxp is bound by the {LIMIT_TEXT[now.name]}: "
            f"{now.value:.2f} {now.unit} now, the limit {rel} {now.limit:g} {now.unit} is "
            f"crossed at +{pct:.1f} % kxp ({b.kxp.frequency_hz:.1f} Hz)"
        )
        dyn = dynamics(a, b.kxp)
        body += f"; {dyn.text}"
    if b.kvp is not None:
        body += (
            f"; kvp {gains.kvp:.3g} N m s/rad would cross the {LIMIT_TEXT[b.kvp.name]} "
            f"limit at +{(b.kvp_headroom - 1) * 100:.1f} %"
        )
    return AxisLimit(name, a.cutoff_hz, gains.kxp, b, dyn, head + body)


def limited_by(res: MachineResult) -> LimitedBy:
    """What limits the cut-off of an evaluated design (module docstring)."""
    axes = {n: _axis_limit(res, n) for n in res.axes}
    mc = res.cutoff_hz
    if mc is None:
        sentence = "machine: no cut-off (" + "; ".join(res.problems()) + ")"
        return LimitedBy(None, None, None, res.shared_kxp, axes, sentence)
    ca = res.cutoff_axis
    others = ", ".join(f"{n} {a.cutoff_hz:.1f} Hz" for n, a in res.axes.items() if n != ca)
    sentence = f"machine cut-off {mc:.1f} Hz set by axis {ca}" + (f" ({others})" if others else "")
    kxp_axis = res.limiting_axis if res.shared_kxp is not None else None
    if kxp_axis is not None:
        a = axes[kxp_axis]
        what = LIMIT_TEXT[a.limit_name] if a.limit_name else "its limits"
        alone = res.standalone_cutoff_hz.get(ca)
        sentence += (
            f"; the shared kxp {res.shared_kxp:.1f} 1/s is set by axis {kxp_axis} (its "
            f"cut-off falls first as kxp rises), bound there by the {what}"
        )
        if alone is not None and ca != kxp_axis:
            sentence += f"; with its own kxp axis {ca} would reach {alone:.1f} Hz"
    elif axes[ca].binding is not None:
        sentence += f", bound by its {LIMIT_TEXT[axes[ca].limit_name]}"
    return LimitedBy(mc, ca, kxp_axis, res.shared_kxp, axes, sentence)


# --------------------------------------------------------------------------- fields
@dataclass(frozen=True)
class DesignField:
    """One leaf of the design: ``path`` (dotted), SI ``value``, ``unit`` and whether it
    can take a relative step (``movable``; else ``why`` says why not)."""

    path: str
    value: object
    unit: str
    movable: bool
    why: str = ""


def design_fields(machine: Machine, pattern: str | None = None) -> list[DesignField]:
    """Every leaf field of ``machine`` (matching the glob ``pattern``), in model order
    (:func:`slides.model.paths.leaves`, units from the field catalogue).

    ``name``, ``description`` and the effects' parameter mappings are not design
    quantities and are left out.
    """
    out = []
    for path, _, v in paths.leaves(machine):
        if path in paths.NOT_DESIGN or isinstance(v, dict):
            continue
        if pattern is not None and not fnmatch.fnmatchcase(path, pattern):
            continue
        unit = paths.shown_unit(path)
        if isinstance(v, bool):
            out.append(DesignField(path, v, unit, False, "a choice (yes/no)"))
        elif isinstance(v, int):
            out.append(DesignField(path, v, unit, False, "an integer"))
        elif isinstance(v, float):
            if v == 0.0 or not math.isfinite(v):
                out.append(DesignField(path, v, unit, False, "zero: a relative step is undefined"))
            else:
                out.append(DesignField(path, v, unit, True))
        elif v is None:
            out.append(DesignField(path, v, unit, False, "not set (its default is derived)"))
        else:
            out.append(DesignField(path, v, unit, False, "a choice"))
    return out


def with_field(machine: Machine, path: str, value) -> Machine:
    """``machine`` with the field at ``path`` set to ``value`` (SI), validated."""
    data = paths.apply(machine, {path: value})
    return machine_from_data(data, source=f"{machine.name}: {path}")


def with_fields(machine: Machine, changes: dict) -> Machine:
    """``machine`` with ``changes`` (path -> SI value or choice) set, validated."""
    return machine_from_data(paths.apply(machine, changes), source=machine.name)


# --------------------------------------------------------------------------- sensitivities
@dataclass(frozen=True)
class Sensitivity:
    """The machine cut-off's response to one field.

    ``elasticity`` d ln f_c / d ln p (central difference); ``cutoff_change_hz_per_10pct``
    = f_c (1.1^elasticity - 1), the change a +10 % step gives at that elasticity (the
    log-log slope read as a power law, not as a linear slope); ``constraints``: per ``"axis.check"`` the change of its
    utilisation per +10 % (central difference); ``smooth`` False when the +- designs
    differ in cut-off axis, kxp axis or an axis's binding limit, or when the design's
    own cut-off lies outside the two steps' by more than :data:`OUTSIDE` (a kink or a jump
    inside the interval); ``kink`` says which. ``resolved`` False when the two steps'
    cut-offs differ by less than the tuner's numerical tolerance (:data:`TUNER_NOISE`):
    the field does not move the cut-off measurably. The tuned cut-off is the exact
    optimum, continuous in the design, so the elasticity is the slope of a continuous
    function. ``cutoff_minus_hz``/``cutoff_plus_hz``: the two evaluations; one-sided,
    :attr:`cutoff_change_down_hz` and :attr:`cutoff_change_up_hz` from the design's own
    ``base_cutoff_hz``, :attr:`one_sided_kink` when the two sides disagree, and
    ``switch_down``/``switch_up``: what switches between the design's limits and each
    step's (the cut-off axis, the kxp axis, an axis's binding limit; empty: nothing).
    """

    field: str
    value: float
    unit: str
    step: float
    elasticity: float | None
    cutoff_change_hz_per_10pct: float | None
    constraints: dict
    smooth: bool
    cutoff_minus_hz: float | None
    cutoff_plus_hz: float | None
    kink: str = ""
    note: str = ""
    resolved: bool = True
    switch_down: str = ""
    switch_up: str = ""
    base_cutoff_hz: float | None = None

    @property
    def cutoff_change_down_hz(self) -> float | None:
        """The cut-off change of the step down, re-tuned [Hz] (None without cut-offs)."""
        if self.cutoff_minus_hz is None or self.base_cutoff_hz is None:
            return None
        return self.cutoff_minus_hz - self.base_cutoff_hz

    @property
    def cutoff_change_up_hz(self) -> float | None:
        """The cut-off change of the step up, re-tuned [Hz] (None without cut-offs)."""
        if self.cutoff_plus_hz is None or self.base_cutoff_hz is None:
            return None
        return self.cutoff_plus_hz - self.base_cutoff_hz

    @property
    def one_sided_kink(self) -> bool:
        """The two one-sided slopes disagree: opposite signs (each beyond the tuner's
        noise), or one more than twice the other (a limit switching at the design)."""
        dn, up = self.cutoff_change_down_hz, self.cutoff_change_up_hz
        if dn is None or up is None:  # (both None without the design's own cut-off)
            return False
        noise = TUNER_NOISE * self.base_cutoff_hz
        s_dn, s_up = -dn, up  # slopes per step, both read as "per step up"
        if abs(s_dn) <= noise and abs(s_up) <= noise:
            return False
        if s_dn * s_up < 0 and min(abs(s_dn), abs(s_up)) > noise:
            return True
        big, small = max(abs(s_dn), abs(s_up)), min(abs(s_dn), abs(s_up))
        return big > 2.0 * small + noise

    def as_dict(self) -> dict:
        return {
            "field": self.field,
            "movable": True,
            "value": self.value,
            "unit": self.unit,
            "elasticity": self.elasticity,
            "cutoff_change_hz_per_10pct": self.cutoff_change_hz_per_10pct,
            "constraints": dict(self.constraints),
            "smooth": self.smooth,
            "step": self.step,
            "cutoff_minus_hz": self.cutoff_minus_hz,
            "cutoff_plus_hz": self.cutoff_plus_hz,
            "kink": self.kink,
            "resolved": self.resolved,
            "note": self.note,
            "cutoff_change_down_hz": self.cutoff_change_down_hz,
            "cutoff_change_up_hz": self.cutoff_change_up_hz,
            "one_sided_kink": self.one_sided_kink,
            "switch_down": self.switch_down,
            "switch_up": self.switch_up,
        }


def _utilisations(res: MachineResult) -> dict:
    return {
        f"{n}.{c.name}": c.utilisation for n, a in res.axes.items() for c in a.constraints.checks
    }


#: relative distance of the design's cut-off outside its two steps' that is a kink
OUTSIDE = 1e-3
#: relative difference of two cut-offs below the tuner's numerical tolerance (its
#: polish resolves kvp, Tn and kxp to about 1e-5 in ln, the cut-off to about 1e-6)
TUNER_NOISE = 1e-5


def _signature(lb: LimitedBy) -> tuple:
    return (lb.cutoff_axis, lb.kxp_axis, tuple(a.limit_name for a in lb.axes.values()))


def _evaluate(machines: list, memory_budget: int) -> list:
    size = tuning.batch_size(memory_budget)
    out: list = []
    for a in range(0, len(machines), size):
        out.extend(evaluate_many(machines[a : a + size], memory_budget=memory_budget))
    return out


def sensitivities(
    machine: Machine,
    *,
    base: MachineResult | None = None,
    pattern: str | None = None,
    step: float = STEP,
    memory_budget: int = tuning.MEMORY_BUDGET,
) -> tuple[list[Sensitivity], list[DesignField]]:
    """Elasticities of the machine cut-off to every movable field (module docstring).

    Returns the sensitivities (largest ``|elasticity|`` first, fields whose +- design
    cannot be built or evaluated last with their reason) and the fields that cannot
    move. ``base`` is the evaluated ``machine`` (computed if not given).
    """
    if not 0.0 < step < 0.5:
        raise ValueError(f"step must be in (0, 0.5), got {step}")
    base = base if base is not None else evaluate_many([machine])[0]
    if isinstance(base, Exception):
        raise base
    fields = design_fields(machine, pattern)
    if pattern is not None and not fields:
        raise ValidationError(
            f"no design field matches {pattern!r}; expected a glob over dotted paths such "
            "as axes.*.screw.* or axes.z.masses.slide",
            field="--fields",
        )
    fixed = [f for f in fields if not f.movable]
    todo, designs, notes = [], [], {}
    for f in (f for f in fields if f.movable):
        try:
            pair = [with_field(machine, f.path, f.value * (1.0 + k * step)) for k in (-1, 1)]
        except SlidesError as exc:
            notes[f.path] = f"a +-{step:.0%} step is not a valid design ({exc.message})"
            continue
        todo.append(f)
        designs.extend(pair)
    results = _evaluate(designs, memory_budget)
    fc0 = base.cutoff_hz
    u0 = _utilisations(base)
    sig0 = _signature(limited_by(base))
    out = []
    dlnp = math.log((1 + step) / (1 - step))
    for i, f in enumerate(todo):
        lo, hi = results[2 * i], results[2 * i + 1]
        if isinstance(lo, Exception) or isinstance(hi, Exception):
            bad = lo if isinstance(lo, Exception) else hi
            msg = bad.line() if isinstance(bad, SlidesError) else str(bad)
            notes[f.path] = f"the model cannot evaluate a +-{step:.0%} step ({msg})"
            continue
        flo, fhi = lo.cutoff_hz, hi.cutoff_hz
        sig_lo, sig_hi = _signature(limited_by(lo)), _signature(limited_by(hi))
        smooth = sig_lo == sig_hi
        kink = (
            "" if smooth else f"-{step:.0%}: {_sig_text(sig_lo)}; +{step:.0%}: {_sig_text(sig_hi)}"
        )
        resolved = True
        if fc0 is None or flo is None or fhi is None:
            e = d10 = None
            note = "no cut-off at one of the steps"
        else:
            e = (math.log(fhi) - math.log(flo)) / dlnp
            d10 = fc0 * (1.1**e - 1.0)
            note = ""
            resolved = abs(math.log(fhi / flo)) > TUNER_NOISE or fhi == flo
            a, b = min(flo, fhi), max(flo, fhi)
            if smooth and not (a * (1 - OUTSIDE) <= fc0 <= b * (1 + OUTSIDE)):
                smooth = False
                kink = (
                    f"the design's cut-off {fc0:.2f} Hz lies outside the steps' {flo:.2f} / "
                    f"{fhi:.2f} Hz (a kink or a jump inside the interval)"
                )
        ulo, uhi = _utilisations(lo), _utilisations(hi)
        cons = {k: (uhi[k] - ulo[k]) / (2 * step) * 0.1 for k in u0}
        sens = Sensitivity(
            f.path,
            float(f.value),
            f.unit,
            step,
            e,
            d10,
            cons,
            smooth,
            flo,
            fhi,
            kink,
            note,
            resolved,
            _switch(sig0, sig_lo),
            _switch(sig0, sig_hi),
            fc0,
        )
        out.append(sens)
    out.sort(key=lambda s: -abs(s.elasticity) if s.elasticity is not None else 1.0)
    for path, why in notes.items():
        f = next(x for x in fields if x.path == path)
        fixed.append(DesignField(f.path, f.value, f.unit, False, why))
    return out, fixed


def _switch(base: tuple, step: tuple) -> str:
    """What switches between the design's limits ``base`` and a step's (empty: nothing)."""
    if base == step:
        return ""
    (c0, k0, n0), (c1, k1, n1) = base, step
    parts = []
    if c0 != c1:
        parts.append(f"the cut-off axis {c0} -> {c1}")
    if k0 != k1:
        parts.append(f"the kxp axis {k0} -> {k1}")
    for axis, a, b in zip(AXES, n0, n1, strict=False):
        if a != b:
            parts.append(f"{axis}'s limit {a} -> {b}")
    return ", ".join(parts)


def _sig_text(sig: tuple) -> str:
    cut, kxp, names = sig
    return f"cut-off axis {cut}, kxp axis {kxp}, limits {'/'.join(map(str, names))}"


# --------------------------------------------------------------------------- suggestions
@dataclass(frozen=True)
class Change:
    """One field of a suggestion: ``field`` from ``value`` to ``new_value`` (SI, or the
    choice), in ``unit``."""

    field: str
    unit: str
    value: object
    new_value: object

    def as_dict(self) -> dict:
        return {"field": self.field, "value": self.value, "new_value": self.new_value,
                "unit": self.unit}


@dataclass(frozen=True)
class Suggestion:
    """One lever, applied and re-evaluated through the whole pipeline: its ``changes``,
    what kind of lever it is (``lever``: a continuous step, a catalogue size, DSC, a clock
    pair, a mounting arrangement, a preload class, or a pair of those), the cut-off the
    one-sided sensitivities predict (None where they say nothing: a discrete lever),
    the cut-off the exact re-evaluation gives and its gain, and its constraints' worst
    utilisation ``max_utilisation`` (<= 1: all satisfied)."""

    lever: str
    changes: tuple[Change, ...]
    predicted_cutoff_hz: float | None
    actual_cutoff_hz: float
    gain_hz: float
    max_utilisation: float
    worst_constraint: str
    limited_by: str | None

    @property
    def text(self) -> str:
        return " + ".join(f"{c.field} {_v(c.value, c.unit)} -> {_v(c.new_value, c.unit)}" for c in self.changes)

    def as_dict(self) -> dict:
        return {
            "lever": self.lever,
            "changes": [c.as_dict() for c in self.changes],
            "predicted_cutoff_hz": self.predicted_cutoff_hz,
            "actual_cutoff_hz": self.actual_cutoff_hz,
            "gain_hz": self.gain_hz,
            "max_utilisation": self.max_utilisation,
            "worst_constraint": self.worst_constraint,
            "limited_by": self.limited_by,
        }


def _v(value, unit: str) -> str:
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:g} {unit}" if unit not in ("", "-") else f"{value:g}"
    return str(value)


def _is_requirement(path: str) -> bool:
    return not paths.advised(path)


#: fields a builder does not buy or set: model parameters, never suggested
NOT_A_PART = ("axes.*.stiffness.nut.reference_diameter", "axes.*.screw.efficiency",
              "axes.*.screw.material.*")
#: the best single levers combined in pairs
PAIRS_OF = 8
#: the relative steps a continuous field is moved by, in the direction its one-sided
#: sensitivities favour
MOVES = (0.05, 0.10, 0.20)
#: a gain smaller than this share of the cut-off is the tuner's tolerance, not a gain
REAL_GAIN = 1e-4


def _levers(machine: Machine, sens: list[Sensitivity]) -> list[tuple[str, dict]]:
    """Candidate levers ``(kind, {field: new value})``: continuous moves of :data:`MOVES`
    in the direction their one-sided gains favour, and the discrete levers: every
    catalogue screw size and lead (ISO 3408-2), DSC, the supported clock pairs, the
    mounting arrangements, the preload classes."""
    out: list[tuple[str, dict]] = []
    seen = set()

    def add(kind, changes):
        key = tuple(sorted((k, repr(v)) for k, v in changes.items()))
        if key not in seen and changes:
            seen.add(key)
            out.append((kind, changes))

    movable = []
    for s in sens:
        if s.elasticity is None or _is_requirement(s.field):
            continue
        if any(fnmatch.fnmatchcase(s.field, g) for g in NOT_A_PART):
            continue
        dn, up = s.cutoff_change_down_hz, s.cutoff_change_up_hz
        if dn is None or up is None or max(dn, up) <= 0:
            continue
        movable.append((max(dn, up), s))
    # the continuous fields whose better side gains most (their one-sided changes)
    movable.sort(key=lambda t: -t[0])
    for _, s in movable[:CANDIDATES]:
        dn, up = s.cutoff_change_down_hz, s.cutoff_change_up_hz
        go_up = up >= dn
        entry = paths.find(s.field)
        if entry is None or entry.series is None:
            for k in MOVES:
                add("continuous step", {s.field: s.value * (1 + (k if go_up else -k))})
    for axis in AXES:
        a = machine.axis(axis)
        add("DSC", {f"axes.{axis}.drive.dsc": not a.drive.dsc})
        for arr in ("fixed-free", "fixed-supported", "fixed-fixed", "supported-supported"):
            if arr != a.screw.supports:
                add("mounting", {f"axes.{axis}.screw.supports": arr})
        for f, v in (("screw.diameter", a.screw.diameter), ("screw.lead", a.screw.lead)):
            for size in paths.find(f"axes.{axis}.{f}").series.values:  # every catalogue size
                if abs(size - v) > 1e-9 * v:
                    add("catalogue size", {f"axes.{axis}.{f}": size})
        ca = a.nut.dynamic_load_rating
        for frac in paths.PRELOAD_FRACTIONS:
            if abs(frac * ca - a.nut.preload) > 1e-9 * ca:
                add("preload class", {f"axes.{axis}.nut.preload": frac * ca})
    both = {f"axes.{n}.drive.dsc": not machine.axis(n).drive.dsc for n in AXES}
    if len({v for v in both.values()}) == 1:
        add("DSC", both)
    for pos, spd in paths.CLOCK_PAIRS:
        changes = {}
        for n in AXES:
            d = machine.axis(n).drive
            if (d.position_clock, d.speed_clock) != (pos, spd):
                changes[f"axes.{n}.drive.position_clock"] = pos
                changes[f"axes.{n}.drive.speed_clock"] = spd
        add("clock pair", changes)
    return out


def _predicted(fc0: float, sens: dict, changes: dict) -> float | None:
    """The cut-off the one-sided sensitivities predict for ``changes`` (None: a change no
    sensitivity covers, a discrete lever)."""
    total = 0.0
    for f, v in changes.items():
        s = sens.get(f)
        if s is None or not isinstance(v, float) or s.cutoff_change_up_hz is None:
            return None
        rel = v / s.value - 1.0
        side = s.cutoff_change_up_hz if rel > 0 else s.cutoff_change_down_hz
        total += side * abs(rel) / s.step
    return fc0 + total


def suggestions(
    machine: Machine,
    sens: list[Sensitivity],
    base: MachineResult,
    *,
    count: int = SUGGESTIONS,
    memory_budget: int = tuning.MEMORY_BUDGET,
    pattern: str | None = None,
) -> list[Suggestion]:
    """The ``count`` levers that raise the machine cut-off most when applied, each
    re-evaluated through the whole pipeline and ranked by its actual gain; offered only
    if every constraint holds and the gain is real (above :data:`REAL_GAIN` of the
    cut-off). Candidates: :func:`_levers`, then pairs of the :data:`PAIRS_OF` best.
    Requirement fields (:data:`REQUIREMENTS`) and model parameters (:data:`NOT_A_PART`)
    are never suggested; with ``pattern`` (a glob over the field paths) only levers whose
    every field matches it."""
    fc0 = base.cutoff_hz
    if fc0 is None:
        return []
    by_field = {s.field: s for s in sens}
    levers = _levers(machine, sens)
    if pattern is not None:
        levers = [
            (kind, ch) for kind, ch in levers if all(fnmatch.fnmatchcase(f, pattern) for f in ch)
        ]
    scored = _score(machine, levers, fc0, by_field, memory_budget)
    singles = sorted(scored, key=lambda g: -g.gain_hz)[:PAIRS_OF]
    pairs = []
    for i, g in enumerate(singles):
        for h in singles[i + 1 :]:
            fg = {c.field for c in g.changes}
            if fg & {c.field for c in h.changes}:
                continue
            merged = {c.field: c.new_value for c in (*g.changes, *h.changes)}
            pairs.append((f"{g.lever} + {h.lever}", merged))
    scored += _score(machine, pairs, fc0, by_field, memory_budget)
    scored.sort(key=lambda g: -g.gain_hz)
    return scored[:count]


def _score(machine, levers, fc0, by_field, memory_budget) -> list[Suggestion]:
    """The feasible levers with a real gain, as suggestions (one batch)."""
    built, designs = [], []
    for kind, changes in levers:
        try:
            designs.append(with_fields(machine, changes))
        except SlidesError:
            continue
        built.append((kind, changes))
    results = _evaluate(designs, memory_budget)
    out = []
    for (kind, changes), res in zip(built, results, strict=True):
        if isinstance(res, Exception) or not res.feasible or res.cutoff_hz is None:
            continue
        gain = res.cutoff_hz - fc0
        if gain <= REAL_GAIN * fc0:
            continue
        u = _utilisations(res)
        worst = max(u, key=u.get)
        now = {f: paths.value(machine, f) for f in changes}
        ch = tuple(
            Change(f, paths.shown_unit(f), now[f], v) for f, v in changes.items() if now[f] != v
        )
        out.append(
            Suggestion(kind, ch, _predicted(fc0, by_field, changes), res.cutoff_hz, gain,
                       u[worst], worst, limited_by(res).label)
        )
    return out


def design_with(machine: Machine, g: Suggestion) -> Machine:
    """``machine`` with suggestion ``g`` applied."""
    return with_fields(machine, {c.field: c.new_value for c in g.changes})


# --------------------------------------------------------------------------- explain
@dataclass(frozen=True)
class Explanation:
    """:func:`explain`'s result: the evaluated design, its limits, its sensitivities
    (largest first), the fields that cannot move and the suggestions."""

    machine: Machine
    result: MachineResult
    limited_by: LimitedBy
    sensitivities: tuple[Sensitivity, ...]
    fixed: tuple[DesignField, ...]
    suggestions: tuple[Suggestion, ...]
    step: float

    @property
    def machine_cutoff_hz(self) -> float | None:
        return self.result.cutoff_hz

    def as_dict(self) -> dict:
        return {
            "machine_cutoff_hz": self.machine_cutoff_hz,
            "limited_by": self.limited_by.as_dict(),
            "sensitivities": [s.as_dict() for s in self.sensitivities]
            + [
                {
                    "field": f.path,
                    "movable": False,
                    "value": f.value,
                    "unit": f.unit,
                    "elasticity": None,
                    "cutoff_change_hz_per_10pct": None,
                    "constraints": {},
                    "smooth": None,
                    "note": f.why,
                }
                for f in self.fixed
            ],
            "suggestions": [s.as_dict() for s in self.suggestions],
        }


def explain(
    machine: Machine,
    *,
    fields: str | None = None,
    step: float = STEP,
    memory_budget: int = tuning.MEMORY_BUDGET,
) -> Explanation:
    """Evaluate ``machine`` and explain its cut-off (module docstring).

    ``fields`` is a glob over the dotted field paths (``axes.*.screw.*``); None: all.
    """
    base = evaluate_many([machine], memory_budget=memory_budget)[0]
    if isinstance(base, Exception):
        raise base
    sens, fixed = sensitivities(
        machine, base=base, pattern=fields, step=step, memory_budget=memory_budget
    )
    sugg = suggestions(machine, sens, base, memory_budget=memory_budget, pattern=fields)
    return Explanation(
        machine, base, limited_by(base), tuple(sens), tuple(fixed), tuple(sugg), step
    )


__all__ = [
    "AXES",
    "AxisLimit",
    "DesignField",
    "Dynamics",
    "Explanation",
    "LimitedBy",
    "Sensitivity",
    "Change",
    "Suggestion",
    "design_with",
    "design_fields",
    "dynamics",
    "explain",
    "limit_label",
    "limited_by",
    "sensitivities",
    "suggestions",
    "with_field",
    "with_fields",
]
