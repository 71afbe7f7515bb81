"""Residuals of a model against measurements, free parameters, and the fit.

Residual model (used by :mod:`.diagnose` and :mod:`.calibrate`)
----------------------------------------------------------------
**FRF points.** For a measured FRF ``H`` and the model ``M`` at the same frequency the
error is the complex logarithm ``e = ln(M / H) = ln|M/H| + j arg(M/H)`` (nepers and
radians: a magnitude error of 1 Np weighs like a phase error of 1 rad; the phase is
wrapped to (-pi, pi]). Each point gives two residuals, ``Re e / sigma`` and
``Im e / sigma``. ``sigma`` is the standard deviation of ``ln H``:

* its level per FRF is estimated from the data alone, without any model: the scatter of
  the second difference of ``ln H`` along frequency (``1.4826 MAD / sqrt(6)``, robust to
  the few points at sharp resonances; for white noise of deviation ``sigma`` the
  second difference has deviation ``sqrt(6) sigma``);
* its shape along frequency follows the coherence: the random error of an H1 estimate is
  proportional to ``sqrt(1 - gamma^2) / |gamma|`` (Bendat & Piersol, *Random Data*,
  ch. 9); points with ``gamma^2 < min_coherence`` are dropped.

**Peaks.** A measured peak frequency ``f`` and its model partner ``f_m``
(:mod:`.modes`) give ``ln(f_m / f) / sigma_f`` with ``sigma_f = (df / sqrt 12) / f``: the
peak lies somewhere on the excitation's line grid of spacing ``df`` (thesis eq. 3.1:
3.9 Hz), a uniform error of deviation ``df / sqrt(12)``. A peak with no partner within
±20 % counts as a 20 % miss (``ln 1.2``), whatever the parameters: the fit cannot lower
it except by putting a mode there. Mode-table rows (Table 3.3) are matched with every
mode of their axis.

**n and chi^2.** ``n`` is the number of real residuals (2 per FRF point, 1 per peak or
mode row); ``chi^2`` their sum of squares.

Free parameters
---------------
An effect parameter is fitted in log space between its Params bounds (a lower bound of 0
is raised to :data:`FLOOR` times the upper bound); a parameter whose bounds straddle 0 (a signed
coupling) is fitted on a linear scale. By default an effect's fitted parameters are its
float fields with numeric bounds (:func:`fit_fields`), except those that repeat a
design value the effect reads (its ``needs``, e.g. ``screw_length``) and the entries of
:data:`NOT_FITTED`; :data:`FIT_DEFAULTS` (or an effect's own ``fit`` attribute) names
them explicitly where that rule would fit geometry the data cannot separate. A position field (``nut_position``) is the nut position at slide
position 0 (:mod:`.model_frf`); its bounds also keep the nut on the screw at every
measured position. A design field (``axes.x.stiffness.side_plate``) is fitted between a
tenth and ten times its design value.
"""

from __future__ import annotations

import copy
import math
import types
import typing
from dataclasses import dataclass, field, replace
from typing import Annotated, Any, Union

import numpy as np
from pydantic.fields import FieldInfo

from slides import pipeline as pl
from slides.compare import model_frf as mf
from slides.compare import modes as md
from slides.effects import registry
from slides.effects.base import Effect
from slides.errors import SlidesError, ValidationError
from slides.model.design import Machine
from slides.model.effects import SLOTS
from slides.model.units import UnitTag

NEPER_DB = 20.0 / math.log(10.0)  # 1 Np = 8.686 dB

#: Parameters that the diagnosis never fits, with the reason (slot, field) -> why.
NOT_FITTED: dict[tuple[str, str], str] = {}

#: The parameters a diagnosis fits for effects whose bounded fields mostly repeat design
#: values or geometry that the data cannot separate (an effect may instead declare a
#: ``fit`` attribute with the same meaning; the generic rule covers every other effect).
FIT_DEFAULTS: dict[str, tuple[str, ...]] = {
    # the other axis's mode (frequency, damping, masses) comes from the design
    # (the pipeline passes its mechanics; slides.pipeline.other_axis_params): only the coupling
    "cross_coupling.other_axis.v1": ("coupling",),
    # pad layout, slide inertia and lever arms are geometry; the pads' stiffness sets the
    # rigid-body frequencies and the modal damping their peaks
    "hydrostatics.rigid_body.v1": ("pad_stiffness", "damping_ratio"),
}

#: A lower bound of 0 becomes this fraction of the upper bound (log-space fit): e.g. a
#: 5 us floor for a delay bounded by 50 ms (2 deg of phase at 1 kHz), 2e-5 for a
#: damping ratio bounded by 0.2.
FLOOR = 1e-4

#: Design fields may move between these factors of their design value.
DESIGN_RANGE = (0.1, 10.0)


@dataclass(frozen=True)
class Options:
    """Settings shared by compare, diagnose and calibrate.

    Attributes
    ----------
    nut_direction : {-1, +1}
        How the nut moves with the slide (:mod:`.model_frf`).
    min_coherence : float
        FRF points with a lower coherence are not compared [-].
    peak_resolution : float
        Line spacing of the excitation that the peaks were read on [Hz] (thesis eq. 3.1).
    fast_points : int
        FRF points per FRF in the coarse scan and the first least-squares pass.
    magnitude_limit_db, phase_limit_deg : float
        A band fails when its RMS magnitude error [dB] or RMS phase error [deg] exceeds
        these.
    bands : tuple of (float, float) or None
        Frequency bands [Hz] of the per-band errors; None: octave bands.
    """

    nut_direction: int = pl.NUT_DIRECTION
    min_coherence: float = 0.2
    peak_resolution: float = 3.9
    fast_points: int = 100
    magnitude_limit_db: float = 2.0
    phase_limit_deg: float = 20.0
    bands: tuple[tuple[float, float], ...] | None = None


# --------------------------------------------------------------------------- data


def _setting(axis: str, x: float, z: float) -> tuple[str, float, float]:
    return (axis, round(float(x), 9), round(float(z), 9))


def noise_level(h) -> float:
    """Model-free standard deviation of ``ln h`` per component [Np or rad] (see module doc).

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> f = np.geomspace(10, 1000, 2000)
    >>> h = 1 / (2j * np.pi * f) ** 2 * (1 + 0.01 * (rng.standard_normal(2000)
    ...     + 1j * rng.standard_normal(2000)) / np.sqrt(2))
    >>> round(float(noise_level(h) / (0.01 / np.sqrt(2))), 1)
    1.0
    """
    h = np.asarray(h, complex)
    if h.size < 5:
        return 1e-2
    lg = np.log(np.abs(h)) + 1j * np.unwrap(np.angle(h))
    d2 = lg[:-2] - 2 * lg[1:-1] + lg[2:]
    parts = []
    for x in (d2.real, d2.imag):
        parts.append(1.4826 * np.median(np.abs(x - np.median(x))) / math.sqrt(6.0))
    return float(max(math.sqrt(0.5 * (parts[0] ** 2 + parts[1] ** 2)), 1e-4))


@dataclass(frozen=True, eq=False)
class FrfItem:
    """A measured FRF prepared for comparison: the points used and their ``sigma``."""

    frf: Any
    index: np.ndarray
    sigma: np.ndarray
    weight: np.ndarray
    log_h: np.ndarray
    setting: tuple

    @property
    def frequency(self) -> np.ndarray:
        return self.frf.frequency[self.index]

    def thinned(self, n: int) -> FrfItem:
        """The same FRF on at most ``n`` points, the nearest to a log-spaced grid (so that
        FRFs measured on one grid keep the same frequencies)."""
        if self.index.size <= n:
            return self
        f = self.frequency
        target = np.geomspace(f[0], f[-1], n)
        pick = np.unique(np.clip(np.searchsorted(f, target), 0, f.size - 1))
        return replace(
            self,
            index=self.index[pick],
            sigma=self.sigma[pick],
            weight=self.weight[pick],
            log_h=self.log_h[pick],
        )


@dataclass(frozen=True)
class PeakItem:
    """A measured peak (peak table row or picked from an FRF)."""

    source: str
    axis: str
    point: str
    point_kind: str
    direction: str
    position_label: str | None
    frequency: float
    amplitude: float | None
    sigma: float
    setting: tuple


@dataclass(frozen=True)
class ModeItem:
    """A mode-table row (Table 3.3 style), matched with every mode of its axis."""

    source: str
    axis: str
    mode: str
    frequency: float
    sigma: float
    setting: tuple


@dataclass(frozen=True, eq=False)
class Dataset:
    """What a model can be compared with: FRFs, peaks and mode rows, grouped by setting.

    ``skipped`` lists ``(id, reason)`` of the measurements the model cannot produce.
    """

    name: str
    frfs: tuple[FrfItem, ...] = ()
    peaks: tuple[PeakItem, ...] = ()
    modes: tuple[ModeItem, ...] = ()
    skipped: tuple[tuple[str, str], ...] = ()

    @property
    def settings(self) -> tuple[tuple, ...]:
        seen: dict = {}
        for item in (*self.frfs, *self.peaks, *self.modes):
            seen.setdefault(item.setting, None)
        return tuple(seen)

    @property
    def axes(self) -> tuple[str, ...]:
        return tuple(sorted({s[0] for s in self.settings}, key="zx".index))

    @property
    def n(self) -> int:
        return 2 * sum(i.index.size for i in self.frfs) + len(self.peaks) + len(self.modes)

    @property
    def empty(self) -> bool:
        return not (self.frfs or self.peaks or self.modes)

    def positions(self, axis: str | None = None) -> np.ndarray:
        """Slide positions of ``axis`` (of the excited axis when None) in the data [m]."""
        out = []
        for a, x, z in self.settings:
            if axis is None or a == axis:
                out.append(x if (axis or a) == "x" else z)
        return np.asarray(out, float)

    def groups(self) -> dict[str, tuple]:
        """Position groups ``{label: (x, z)}`` (label from the data, else the positions)."""
        out: dict[str, tuple] = {}
        for item in (*self.frfs, *self.peaks):
            _, x, z = item.setting
            label = (
                item.frf.position_label if isinstance(item, FrfItem) else item.position_label
            ) or f"x{x * 1e3:g}/z{z * 1e3:g}"
            out.setdefault(label, (x, z))
        return out

    def select(self, keep) -> Dataset:
        """Items whose ``(x, z)`` position satisfies ``keep((x, z))`` (mode rows always)."""
        return replace(
            self,
            frfs=tuple(i for i in self.frfs if keep(i.setting[1:])),
            peaks=tuple(i for i in self.peaks if keep(i.setting[1:])),
        )

    def thinned(self, n: int) -> Dataset:
        return replace(self, frfs=tuple(i.thinned(n) for i in self.frfs))

    def below(self, fraction: float) -> Dataset:
        """FRF points below ``fraction`` of each FRF's top frequency (peaks unchanged)."""
        out = []
        for i in self.frfs:
            keep = i.frequency <= fraction * i.frequency[-1]
            if keep.sum() >= 5:
                out.append(
                    replace(
                        i,
                        index=i.index[keep],
                        sigma=i.sigma[keep],
                        weight=i.weight[keep],
                        log_h=i.log_h[keep],
                    )
                )
        return replace(self, frfs=tuple(out))

    def has_tool(self) -> bool:
        return any(i.frf.output.startswith("tool_") for i in self.frfs) or any(
            p.point_kind == "tool" for p in self.peaks
        )

    def inputs(self) -> set[str]:
        return {i.frf.input for i in self.frfs}

    def outputs(self) -> set[str]:
        return {i.frf.output for i in self.frfs}


def _check_positions(machine: Machine, axis: str, x: float, z: float, what: str) -> None:
    p = x if axis == "x" else z
    length = machine.axis(axis).screw.length
    if not 0.0 <= p <= length:
        raise ValidationError(
            f"{what}: {axis} position {p * 1e3:g} mm is outside the design's {axis} screw "
            f"(0..{length * 1e3:g} mm); design and measurements do not describe the same axis"
        )


def build_dataset(measurements, machine: Machine, options: Options = Options()) -> Dataset:
    """Prepare a :class:`~slides.model.measurements.MeasurementSet` for comparison.

    Parameters
    ----------
    measurements : MeasurementSet
        Read with :func:`slides.io.measurements.load_measurements`.
    machine : Machine
        The design (positions are checked against its screws).
    options : Options

    Returns
    -------
    Dataset

    Raises
    ------
    ValidationError
        A measured position outside the design's screw (a design/measurement axis
        mismatch).
    """
    frfs, peaks, modes, skipped = [], [], [], []
    for frf in measurements.frfs:
        why = mf.supports(frf.input, frf.output, frf.axis)
        if why:
            skipped.append((frf.id, why))
            continue
        _check_positions(machine, frf.axis, frf.x_position, frf.z_position, f"FRF {frf.id}")
        h = np.asarray(frf.h, complex)
        ok = np.isfinite(h) & (np.abs(h) > 0) & (frf.frequency > 0)
        coh = None if frf.coherence is None else np.asarray(frf.coherence, float)
        if coh is not None:
            ok &= coh >= options.min_coherence
        index = np.flatnonzero(ok)
        if index.size < 5:
            skipped.append((frf.id, "fewer than 5 points with enough coherence"))
            continue
        level = noise_level(h[index])
        if coh is None:
            shape = np.ones(index.size)
        else:
            g2 = np.clip(coh[index], 1e-6, 1 - 1e-9)
            shape = np.sqrt((1 - g2) / g2)
            med = np.median(shape)
            shape = np.clip(shape / med, 0.1, None) if med > 0 else np.ones(index.size)
        weight = np.ones(index.size) if coh is None else coh[index]
        frfs.append(
            FrfItem(
                frf=frf,
                index=index,
                sigma=level * shape,
                weight=weight,
                log_h=np.log(h[index]),
                setting=_setting(frf.axis, frf.x_position, frf.z_position),
            )
        )
    sig = options.peak_resolution / math.sqrt(12.0)
    for table in measurements.peak_tables:
        for p in table.peaks:
            _check_positions(
                machine, p.axis, p.x_position, p.z_position, f"{table.id} line {p.line}"
            )
            peaks.append(
                PeakItem(
                    source=f"{table.id}:{p.measurement}",
                    axis=p.axis,
                    point=p.point,
                    point_kind=p.point_kind,
                    direction=p.direction,
                    position_label=p.position_label,
                    frequency=p.frequency,
                    amplitude=p.amplitude,
                    sigma=sig / p.frequency,
                    setting=_setting(p.axis, p.x_position, p.z_position),
                )
            )
    data = Dataset(measurements.name, tuple(frfs), tuple(peaks))
    for table in measurements.mode_tables:
        for m in table.modes:
            # a modal frequency of the axis: evaluated where most of the data sit
            pos = [s for s in data.settings if s[0] == m.axis]
            if pos:
                x = float(np.median([s[1] for s in pos]))
                z = float(np.median([s[2] for s in pos]))
            else:
                x = z = 0.0
            modes.append(
                ModeItem(
                    source=f"{table.id}:{m.mode}/{m.axis}",
                    axis=m.axis,
                    mode=m.mode,
                    frequency=m.frequency,
                    sigma=sig / m.frequency,
                    setting=_setting(m.axis, x, z),
                )
            )
    return replace(data, modes=tuple(modes), skipped=tuple(skipped))


# --------------------------------------------------------------------------- parameters


def field_meta(info: FieldInfo):
    """(base type, lower, upper, unit, optional) of a pydantic field."""
    meta = list(info.metadata)
    ann = info.annotation
    optional = False
    if typing.get_origin(ann) in (Union, types.UnionType):
        args = typing.get_args(ann)
        rest = [a for a in args if a is not type(None)]
        optional = len(rest) < len(args)
        ann = rest[0] if len(rest) == 1 else ann
    if typing.get_origin(ann) is Annotated:
        base, *extra = typing.get_args(ann)
        for m in extra:
            meta.extend(m.metadata if isinstance(m, FieldInfo) else [m])
        ann = base
    lo = hi = None
    unit = ""
    for m in meta:
        for name in ("ge", "gt"):
            if getattr(m, name, None) is not None:
                lo = float(getattr(m, name))
        for name in ("le", "lt"):
            if getattr(m, name, None) is not None:
                hi = float(getattr(m, name))
        if isinstance(m, UnitTag):
            unit = m.unit
    return ann, lo, hi, unit, optional


def _stand_in(effect: Effect, name: str) -> bool:
    """Whether field ``name`` repeats a design value the effect reads (``needs``)."""
    for need in effect.needs:
        if name in (need.replace(".", "_"), need.split(".")[-1]):
            return True
    return False


@dataclass(frozen=True)
class FieldSpec:
    """A fittable field of an effect's Params."""

    name: str
    lower: float
    upper: float
    unit: str
    default: float | None
    position: bool


def fit_fields(effect: Effect) -> tuple[FieldSpec, ...]:
    """The parameters of ``effect`` that a diagnosis fits (see the module docstring).

    Examples
    --------
    >>> from slides.effects import registry
    >>> [f.name for f in fit_fields(registry.get("sensors", "sensors.delay.v1"))]
    ['position_delay', 'speed_delay']
    """
    out = []
    chosen = getattr(effect, "fit", None) or FIT_DEFAULTS.get(effect.name)
    for name, info in effect.params.model_fields.items():
        if name in ("axes", "z", "x") or (effect.slot, name) in NOT_FITTED:
            continue
        if chosen is not None and name not in chosen:
            continue
        base, lo, hi, unit, _ = field_meta(info)
        if base is not float or lo is None or hi is None or not hi > lo:
            continue
        if chosen is None and _stand_in(effect, name):
            continue
        default = info.default if isinstance(info.default, int | float) else None
        out.append(FieldSpec(name, lo, hi, unit, default, name in pl.POSITION_FIELDS))
    # fields that exclude each other (e.g. bandwidth / time_constant): keep the first
    keep: list[FieldSpec] = []
    for f in out:
        trial = {g.name: _mid(g) for g in (*keep, f)}
        try:
            effect.params.model_validate(trial)
        except Exception:
            continue
        keep.append(f)
    return tuple(keep)


def _mid(f: FieldSpec) -> float:
    if f.lower < 0:
        return 0.5 * (f.lower + f.upper)
    lo = f.lower if f.lower > 0 else f.upper * FLOOR
    return math.sqrt(lo * f.upper)


@dataclass(frozen=True)
class FreeParameter:
    """One fitted parameter.

    Attributes
    ----------
    key : str
        ``slot.field`` (shared by the axes), ``slot.axis.field`` or ``axes.axis.path``.
    slot, effect : str or None
        The effect's slot and name (None for a design field).
    field : str
        Field name (dotted path below the axis for a design field).
    axis : str or None
        The axis (None: shared by every axis the effect acts on).
    lower, upper : float
        Bounds in SI (positive; fitted in log space).
    unit : str
        SI unit ("" for dimensionless).
    start : float
        Start value.
    position : bool
        A position field (the nut position at slide position 0).
    """

    key: str
    slot: str | None
    effect: str | None
    field: str
    axis: str | None
    lower: float
    upper: float
    unit: str
    start: float
    position: bool = False
    scale: str = "log"

    @property
    def is_design(self) -> bool:
        return self.slot is None

    def to_u(self, value):
        """Fit coordinate of ``value`` (ln x, or x on a linear scale)."""
        return np.log(value) if self.scale == "log" else np.asarray(value, float)

    def from_u(self, u):
        return np.exp(u) if self.scale == "log" else np.asarray(u, float)


def position_bounds(
    spec: FieldSpec, machine: Machine, axis: str, positions, nut_direction: int
) -> tuple[float, float]:
    """Bounds of a nut position at slide 0 that keep the nut inside the screw everywhere."""
    length = machine.axis(axis).screw.length
    eps = 0.01 * length
    p = np.r_[0.0, np.asarray(positions, float)]
    lo = max(spec.lower, float(np.max(eps - nut_direction * p)))
    hi = min(spec.upper, float(np.min(length - eps - nut_direction * p)))
    if not hi > lo:
        raise ValidationError(
            f"no nut position keeps the nut on the {axis} screw ({length:g} m) at every "
            f"measured position ({', '.join(f'{x * 1e3:g}' for x in positions)} mm)"
        )
    return lo, hi


def effect_parameters(
    effect: Effect,
    axis: str | None,
    *,
    machine: Machine,
    data: Dataset,
    options: Options,
    fields: typing.Iterable[str] | None = None,
) -> tuple[FreeParameter, ...]:
    """Free parameters of ``effect`` on ``axis`` (None: shared), default :func:`fit_fields`."""
    specs = {f.name: f for f in fit_fields(effect)}
    names = list(specs) if fields is None else list(fields)
    out = []
    for name in names:
        f = specs[name]
        scale = "linear" if f.lower < 0 else "log"
        lo, hi = (f.lower if f.lower > 0 or scale == "linear" else f.upper * FLOOR), f.upper
        if f.position:
            axes = [axis] if axis else list(data.axes)
            bounds = [
                position_bounds(f, machine, a, data.positions(a), options.nut_direction)
                for a in axes
            ]
            lo, hi = max(b[0] for b in bounds), min(b[1] for b in bounds)
        start = f.default if f.default is not None and lo <= f.default <= hi else None
        if start is None:
            start = 0.5 * (lo + hi) if f.position or scale == "linear" else math.sqrt(lo * hi)
        key = f"{effect.slot}.{axis}.{name}" if axis else f"{effect.slot}.{name}"
        out.append(
            FreeParameter(
                key, effect.slot, effect.name, name, axis, lo, hi, f.unit, start, f.position, scale
            )
        )
    return tuple(out)


def _get_path(obj, path: str):
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def design_parameter(machine: Machine, key: str) -> FreeParameter:
    """A design field ``axes.<axis>.<path>`` as a free parameter (``DESIGN_RANGE`` bounds)."""
    parts = key.split(".")
    if len(parts) < 3 or parts[0] != "axes" or parts[1] not in ("z", "x"):
        raise ValidationError(f"design parameter {key!r}: expected axes.<z|x>.<field path>")
    axis, path = parts[1], ".".join(parts[2:])
    try:
        value = _get_path(machine.axis(axis), path)
    except AttributeError:
        raise ValidationError(f"design parameter {key!r}: the axis has no field {path!r}") from None
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ValidationError(f"design parameter {key!r} is not a positive number ({value!r})")
    lo, hi = value * DESIGN_RANGE[0], value * DESIGN_RANGE[1]
    return FreeParameter(key, None, None, path, axis, lo, hi, "", float(value))


# --------------------------------------------------------------------------- the model spec


@dataclass(frozen=True)
class ModelSpec:
    """A design with effect choices as raw parameter dicts (per-axis overrides allowed).

    ``effects`` maps slot -> (effect name, params dict); it replaces the design's own
    ``effects`` section.
    """

    machine: Machine
    effects: dict = field(default_factory=dict)

    @classmethod
    def from_machine(cls, machine: Machine) -> ModelSpec:
        eff = {}
        for slot, choice in machine.effects.active().items():
            eff[slot] = (choice.name, copy.deepcopy(dict(choice.params)))
        return cls(machine, eff)

    def acts_on(self, slot: str, axis: str) -> bool:
        """Whether the slot's effect is on for ``axis``."""
        if slot not in self.effects:
            return False
        name, params = self.effects[slot]
        eff = registry.get(slot, name)
        return pl.params_for_axis(eff.validate_params(params), axis) is not None

    def switched_on(self, effect: Effect, axis: str | None, axes) -> ModelSpec:
        """This spec with ``effect`` on for ``axis`` (None: for ``axes``)."""
        eff = dict(self.effects)
        want = [axis] if axis else list(axes)
        if effect.slot in eff:
            name, params = eff[effect.slot]
            if name != effect.name:
                raise ValidationError(
                    f"slot {effect.slot} holds {name}; cannot switch on {effect.name} as well"
                )
            params = copy.deepcopy(params)
            have = list(params.get("axes", ("z", "x")))
            params["axes"] = [a for a in ("z", "x") if a in have or a in want]
        else:
            params = {"axes": [a for a in ("z", "x") if a in want]}
        eff[effect.slot] = (effect.name, params)
        return replace(self, effects=eff)

    def with_values(self, free: tuple[FreeParameter, ...], values) -> ModelSpec:
        """This spec with ``values`` [SI] set for ``free``."""
        eff = {k: (n, copy.deepcopy(p)) for k, (n, p) in self.effects.items()}
        design: dict[str, float] = {}
        for prm, v in zip(free, values, strict=True):
            v = float(v)
            if prm.is_design:
                design[prm.key] = v
                continue
            name, params = eff[prm.slot]
            if prm.axis is None:
                params[prm.field] = v
            else:
                params.setdefault(prm.axis, {})
                params[prm.axis] = {**params[prm.axis], prm.field: v}
        machine = self.machine
        if design:
            data = machine.model_dump()
            for key, v in design.items():
                node = data
                parts = key.split(".")
                for part in parts[:-1]:
                    node = node[part]
                node[parts[-1]] = v
            machine = Machine.model_validate(data)
        return ModelSpec(machine, eff)

    def effect_set(self) -> pl.EffectSet:
        out = []
        for slot in SLOTS:
            if slot in self.effects:
                name, params = self.effects[slot]
                eff = registry.get(slot, name)
                out.append((eff, eff.validate_params(params)))
        return tuple(out)

    def effects_section(self) -> dict:
        """The ``effects:`` mapping of a design file for this spec (SI numbers)."""
        return {
            slot: {"name": name, "params": _plain(params)}
            for slot, (name, params) in self.effects.items()
        }


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


# --------------------------------------------------------------------------- evaluation


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Model against data at one set of parameter values.

    ``frf_model`` holds the model FRF on each item's points; ``frf_error`` the complex
    log errors ``ln(M / H)``; ``matches`` the :class:`~slides.compare.modes.ModeMatch` of
    every peak item then every mode item; ``residuals`` the full residual vector
    (module docstring); ``failed`` the reason when the model could not be evaluated.
    """

    data: Dataset
    frf_model: tuple[np.ndarray, ...]
    frf_error: tuple[np.ndarray, ...]
    matches: tuple[md.ModeMatch, ...]
    residuals: np.ndarray
    failed: str | None = None

    @property
    def chi2(self) -> float:
        return float(self.residuals @ self.residuals)

    @property
    def n(self) -> int:
        return int(self.residuals.size)

    def frf_residuals(self, i: int) -> np.ndarray:
        """Normalised residual magnitude per point of FRF item ``i``: ``|e| / sigma``."""
        return np.abs(self.frf_error[i]) / self.data.frfs[i].sigma

    def peak_residuals(self) -> np.ndarray:
        """Residual of every peak then mode item (signed, in sigmas)."""
        n_f = 2 * sum(i.index.size for i in self.data.frfs)
        return self.residuals[n_f:]

    def summary(self) -> ErrorSummary:
        return ErrorSummary.of(self)


@dataclass(frozen=True)
class ErrorSummary:
    """The error of a model against a data set in a few numbers.

    Attributes
    ----------
    frf_db : float or None
        Coherence-weighted RMS of ``|ln(M/H)|`` over every FRF point, in dB (1 Np =
        8.686 dB; a phase error of 1 rad counts as 1 Np) [dB].
    frf_magnitude_db, frf_phase_deg : float or None
        RMS magnitude error [dB] and RMS phase error [deg] over every FRF point.
    peak_pct : float or None
        RMS of ``100 |ln(f_model / f)|`` over peaks and mode rows, a peak without a
        partner counted at the 20 % cap [%].
    unpaired : int
        Peaks and mode rows without a model partner.
    chi2 : float
        Sum of squared residuals [-].
    n : int
        Number of residuals.
    """

    frf_db: float | None
    frf_magnitude_db: float | None
    frf_phase_deg: float | None
    peak_pct: float | None
    unpaired: int
    chi2: float
    n: int

    @classmethod
    def of(cls, ev: Evaluation) -> ErrorSummary:
        frf_db = mag = ph = None
        if ev.data.frfs and not ev.failed:
            e = np.concatenate(ev.frf_error)
            w = np.concatenate([i.weight for i in ev.data.frfs])
            frf_db = NEPER_DB * float(np.sqrt(np.sum(w * np.abs(e) ** 2) / np.sum(w)))
            mag = NEPER_DB * float(np.sqrt(np.mean(e.real**2)))
            ph = math.degrees(float(np.sqrt(np.mean(e.imag**2))))
        peak = None
        unpaired = 0
        if ev.matches and not ev.failed:
            cap = math.log(md.PARTNER_RANGE)
            r = [
                min(abs(math.log(m.model_frequency / m.frequency)), cap) if m.partner else cap
                for m in ev.matches
            ]
            peak = 100.0 * float(np.sqrt(np.mean(np.square(r))))
            unpaired = sum(not m.partner for m in ev.matches)
        return cls(frf_db, mag, ph, peak, unpaired, ev.chi2, ev.n)

    @property
    def value(self) -> float:
        """The headline error: ``frf_db`` when there are FRFs, else ``peak_pct``."""
        v = self.frf_db if self.frf_db is not None else self.peak_pct
        return float("nan") if v is None else v

    @property
    def unit(self) -> str:
        return "dB" if self.frf_db is not None else "%"

    @property
    def rms_sigma(self) -> float:
        """sqrt(chi^2 / n): 1 when the model is right and sigma is [-]."""
        return math.sqrt(self.chi2 / max(self.n, 1))

    def to_dict(self) -> dict:
        return {
            "error": self.value,
            "unit": self.unit,
            "frf_db": self.frf_db,
            "frf_magnitude_db": self.frf_magnitude_db,
            "frf_phase_deg": self.frf_phase_deg,
            "peak_pct": self.peak_pct,
            "unpaired": self.unpaired,
            "chi2": self.chi2,
            "n": self.n,
            "rms_sigma": self.rms_sigma,
        }


#: Residual of every point when the model cannot be evaluated, in units of that
#: residual's own scale: 50 Np (434 dB) or 50 rad over sigma, beyond any real misfit.
PENALTY = 50.0


class Objective:
    """Residuals of ``spec`` with ``free`` parameters against ``data``.

    Parameters
    ----------
    spec : ModelSpec
        The design and the effects (with the effects to fit switched on).
    free : tuple of FreeParameter
        Parameters to vary.
    data : Dataset
    options : Options
    """

    def __init__(
        self,
        spec: ModelSpec,
        free,
        data: Dataset,
        options: Options = Options(),
        *,
        amplitudes: bool = False,
    ):
        self.spec = spec
        self.free = tuple(free)
        self.data = data
        self.options = options
        self.amplitudes = amplitudes
        self.calls = 0
        # the axes the free parameters act on; the others' models are built once
        axes = set()
        for p in self.free:
            axes |= set(data.axes) if p.axis is None else {p.axis}
        self._touched = axes
        self._penalty = None
        self._fixed_models: dict = {}
        self._fixed_peaks: dict = {}
        # modes far above the data cannot be partners (PARTNER_RANGE): not searched
        fs = [i.frequency for i in (*data.peaks, *data.modes)]
        self._fmax = md.PARTNER_RANGE * 1.05 * max(fs) if fs else 2.0e4
        # one frequency grid per setting: every FRF there is read off one plant solve
        grids: dict[tuple, list] = {}
        for item in data.frfs:
            grids.setdefault(self.model_key(item.setting), []).append(item.frequency)
        self._grid = {k: np.unique(np.concatenate(v)) for k, v in grids.items()}
        self._at = [
            np.searchsorted(self._grid[self.model_key(i.setting)], i.frequency) for i in data.frfs
        ]

    @staticmethod
    def model_key(setting) -> tuple:
        """An axis model depends on its own slide's position only."""
        axis, x, z = setting
        return (axis, x if axis == "x" else z)

    def models(self, values) -> dict[tuple, pl.AxisModel]:
        """The evaluated axis model at every setting of the data (keyed by setting)."""
        spec = self.spec.with_values(self.free, values) if self.free else self.spec
        effects = None
        built: dict[tuple, pl.AxisModel] = {}
        out = {}
        for s in self.data.settings:
            key = self.model_key(s)
            if key not in built:
                if s[0] not in self._touched and key in self._fixed_models:
                    built[key] = self._fixed_models[key]
                else:
                    if effects is None:
                        effects = spec.effect_set()
                    built[key] = pl.axis_model(
                        spec.machine,
                        s[0],
                        effects=effects,
                        position=(s[1], s[2]),
                        nut_direction=self.options.nut_direction,
                    )
                    if s[0] not in self._touched:
                        self._fixed_models[key] = built[key]
            out[s] = built[key]
        return out

    def evaluate(self, values=()) -> Evaluation:
        """Model against data at ``values`` [SI]."""
        self.calls += 1
        data = self.data
        try:
            models = self.models(values)
            frf_model, frf_error, parts = [], [], []
            for item, at in zip(data.frfs, self._at, strict=True):
                grid = self._grid[self.model_key(item.setting)]
                m = mf.response(models[item.setting], item.frf.input, item.frf.output, grid)[at]
                with np.errstate(divide="ignore", invalid="ignore"):
                    e = np.log(m) - item.log_h
                e = e.real + 1j * np.angle(np.exp(1j * e.imag))
                if not np.all(np.isfinite(e)):
                    raise FloatingPointError("the model FRF is not finite")
                frf_model.append(m)
                frf_error.append(e)
                parts += [e.real / item.sigma, e.imag / item.sigma]
            matches, pr = [], []
            cap = math.log(md.PARTNER_RANGE)
            for i, p in enumerate(data.peaks):
                hit = self._fixed_peaks.get(i)
                if hit is not None:
                    matches.append(hit[0])
                    pr.append(hit[1])
                    continue
                mm = md.match(
                    models[p.setting],
                    frequency=p.frequency,
                    point_kind=p.point_kind,
                    source=p.source,
                    point=p.point,
                    direction=p.direction,
                    position_label=p.position_label,
                    amplitude=p.amplitude if self.amplitudes else None,
                    resolution=self.options.peak_resolution,
                    fmax=self._fmax,
                )
                matches.append(mm)
                r = math.log(mm.model_frequency / p.frequency) if mm.partner else cap
                pr.append(r / p.sigma)
                if p.axis not in self._touched:
                    self._fixed_peaks[i] = (mm, pr[-1])
            for q in data.modes:
                mm = md.match(
                    models[q.setting],
                    frequency=q.frequency,
                    point_kind="motor",
                    source=q.source,
                    point=q.mode,
                    direction=q.axis,
                    any_mode=True,
                    fmax=self._fmax,
                )
                matches.append(mm)
                r = math.log(mm.model_frequency / q.frequency) if mm.partner else cap
                pr.append(r / q.sigma)
            res = np.concatenate([*parts, np.asarray(pr, float)]) if (parts or pr) else np.zeros(0)
            return Evaluation(data, tuple(frf_model), tuple(frf_error), tuple(matches), res)
        except (SlidesError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            return Evaluation(data, (), (), (), self.penalty(), failed=str(exc))

    def penalty(self) -> np.ndarray:
        """Residuals of a model that cannot be evaluated (:data:`PENALTY` per residual scale)."""
        if self._penalty is None:
            parts = [PENALTY / i.sigma for i in self.data.frfs for _ in (0, 1)]
            parts.append(
                np.array([PENALTY / q.sigma for q in (*self.data.peaks, *self.data.modes)])
            )
            self._penalty = np.concatenate(parts) if parts else np.zeros(0)
        return self._penalty

    def values(self, u) -> np.ndarray:
        """Parameter values [SI] at fit coordinates ``u``."""
        return np.array([p.from_u(x) for p, x in zip(self.free, u, strict=True)], float)

    def coordinates(self, values) -> np.ndarray:
        return np.array([p.to_u(x) for p, x in zip(self.free, values, strict=True)], float)

    def residuals(self, u) -> np.ndarray:
        """Residual vector at fit coordinates ``u`` (for least squares)."""
        return self.evaluate(self.values(u)).residuals

    def with_data(self, data: Dataset) -> Objective:
        return Objective(self.spec, self.free, data, self.options, amplitudes=self.amplitudes)


# --------------------------------------------------------------------------- the fit


def bic(chi2: float, n: int, k: int) -> float:
    """Bayesian information criterion of the Gaussian residual model, ``chi2 + k ln n``.

    The residuals are normalised by a ``sigma`` estimated from the data without the model
    (the FRF's point-to-point scatter, the peaks' line spacing; module docstring), so the
    log-likelihood is ``-chi2 / 2`` up to a constant and ``BIC = chi2 + k ln n``
    (Schwarz 1978; Kass & Raftery, JASA 90, 1995). Lower is better. (Estimating the scale
    from the residuals instead, ``n ln(chi2 / n)``, lets a large misfit elsewhere, e.g. an
    unexplained peak, mask a real improvement.)

    Examples
    --------
    >>> bic(100.0, 100, 0), round(bic(100.0, 100, 1) - bic(100.0, 100, 0), 3)
    (100.0, 4.605)
    """
    n = max(int(n), 1)
    return float(chi2) + k * math.log(n)


@dataclass(frozen=True, eq=False)
class FitResult:
    """Outcome of :func:`fit`.

    Attributes
    ----------
    free : tuple of FreeParameter
    values : ndarray
        Fitted values [SI].
    sigma : ndarray
        One-standard-deviation uncertainty of each value [SI], from the Jacobian at the
        solution (``cov(u) = s^2 (J^T J)^-1`` in the fit coordinates ``u = ln x`` (or
        ``x``) with ``s^2 = chi^2 / (n - k)`` over the residuals the parameters move,
        propagated to ``x``); inf when the data do not determine it.
    evaluation : Evaluation
        At the fitted values, on the full data.
    nfev : int
        Model evaluations used.
    message : str
    """

    free: tuple[FreeParameter, ...]
    values: np.ndarray
    sigma: np.ndarray
    evaluation: Evaluation
    nfev: int
    message: str = ""

    @property
    def chi2(self) -> float:
        return self.evaluation.chi2

    @property
    def n(self) -> int:
        return self.evaluation.n

    @property
    def k(self) -> int:
        return len(self.free)

    def value(self, key: str) -> float:
        for p, v in zip(self.free, self.values, strict=True):
            if p.key == key:
                return float(v)
        raise KeyError(key)

    def parameters(self) -> list[dict]:
        return [
            {
                "name": p.key,
                "effect": p.effect,
                "field": p.field,
                "axis": p.axis,
                "value": float(v),
                "sigma": float(s),
                "unit": p.unit,
                "lower": p.lower,
                "upper": p.upper,
                "at_bound": at_bound(p, v),
            }
            for p, v, s in zip(self.free, self.values, self.sigma, strict=True)
        ]


def at_bound(p: FreeParameter, value: float, margin: float = 0.01) -> bool:
    """Whether ``value`` lies within ``margin`` of its range (in fit coordinates) of a bound."""
    lo, hi = p.to_u(p.lower), p.to_u(p.upper)
    t = (p.to_u(value) - lo) / (hi - lo)
    return bool(t < margin or t > 1 - margin)


def _lines(free, centre, lo, hi, per_line: int) -> list[np.ndarray]:
    """Points on lines through ``centre`` along each fit coordinate (``per_line`` each, at
    least 6 per decade of a log range: a delay's basin is about +-40 %, the phase wraps
    beyond 1 / (2 f_max))."""
    pts = []
    for j, p in enumerate(free):
        m = per_line
        if p.scale == "log":
            m = max(per_line, math.ceil(6 * (hi[j] - lo[j]) / math.log(10)))
        for t in np.linspace(lo[j], hi[j], m):
            u = np.array(centre, float)
            u[j] = t
            pts.append(u)
    return pts


def _halton(k: int, lo, hi, n: int) -> list[np.ndarray]:
    """A scrambled Halton sample of ``n`` points in the box (fixed seed)."""
    from scipy.stats import qmc

    h = qmc.Halton(d=k, scramble=True, seed=0).random(n)
    return list(lo + h * (hi - lo))


def fit(
    objective: Objective,
    *,
    start=None,
    scan: bool | str = True,
    starts: int = 3,
    max_nfev: int | None = None,
    also: dict | None = None,
    reference: float | None = None,
    progress=None,
) -> FitResult:
    """Least squares over log-parameters within bounds, started from a coarse scan.

    Parameters
    ----------
    objective : Objective
        Residuals and free parameters.
    start : array_like, optional
        Start values [SI] (default each parameter's ``start``).
    scan : bool or "light"
        Scan first (lines along each coordinate through the start and through the best
        point of the first lines, and a Halton sample of the box, 20 points per line) on
        a thinned copy of the data (``options.fast_points`` per FRF), then run
        ``scipy.optimize.least_squares`` (trust-region reflective) from the ``starts``
        best scan points on the thinned data and polish the best on the full data.
        ``"light"``: only lines through the start, 8 points each (a warm start).
    also : dict, optional
        ``{field: value}`` of an earlier fit of the same parameters: scanned along lines
        through it too (8 points each) and kept among the starts.
    reference : float, optional
        chi^2 of the model without these parameters on the thinned data: when no scan
        point beats it, only one short least-squares run is made (the unit cannot
        improve the fit).
    starts : int
        Least-squares runs from the best scan points.
    max_nfev : int, optional
        Evaluations per least-squares run (default 25 (k + 1)).
    progress : callable, optional
        ``progress(line)`` after the scan and before each least-squares run (the CLI
        prints the lines on stderr; nothing is printed here).

    Returns
    -------
    FitResult
    """
    from scipy.optimize import least_squares

    free = objective.free
    k = len(free)
    if k == 0:
        ev = objective.evaluate(())
        return FitResult((), np.zeros(0), np.zeros(0), ev, 1, "nothing to fit")
    lo = objective.coordinates([p.lower for p in free])
    hi = objective.coordinates([p.upper for p in free])
    x0 = np.array([p.start for p in free], float) if start is None else np.asarray(start, float)
    u0 = np.clip(objective.coordinates(x0), lo, hi)
    budget = max_nfev or 15 * (k + 1)
    nfev = 0
    fast_n = objective.options.fast_points
    fast = objective.with_data(objective.data.thinned(fast_n))
    candidates = [u0]
    if scan == "light":
        pts = [u0, *_lines(free, u0, lo, hi, 8)]
        costs = [_cost(fast, u) for u in pts]
        nfev += len(pts)
        candidates = [pts[int(np.argmin(costs))]]
    elif scan:
        pts = [u0, *_lines(free, u0, lo, hi, 20), *_halton(k, lo, hi, 4 * k)]
        costs = [_cost(fast, u) for u in pts]
        nfev += len(pts)
        first = list(pts)
        best = pts[int(np.argmin(costs))]
        # the first sweep found nothing better than the model without these parameters:
        # no second sweep, no low-frequency pass (one short run below)
        early = reference is not None and min(costs) >= reference * (1 - 1e-3)
        more = [] if early else _lines(free, best, lo, hi, 12)
        costs += [_cost(fast, u) for u in more]
        nfev += len(more)
        pts += more
        if objective.data.frfs and not early:
            # coarse to fine in frequency: below a quarter of the top frequency a phase-
            # sensitive parameter (a delay, a mode far off) has a 4x wider basin
            low = objective.with_data(objective.data.below(0.25).thinned(fast_n // 2))
            if low.data.frfs:
                lc = [_cost(low, u) for u in first]
                lb = first[int(np.argmin(lc))]
                sweep = _lines(free, lb, lo, hi, 12)
                lc2 = [_cost(low, u) for u in sweep]
                nfev += len(first) + len(sweep)
                if min(lc2) < min(lc):
                    lb = sweep[int(np.argmin(lc2))]
                costs.append(_cost(fast, lb))
                pts.append(lb)
        if also:
            ua = objective.coordinates(
                [min(max(also.get(p.field, p.start), p.lower), p.upper) for p in free]
            )
            warm = [ua, *_lines(free, ua, lo, hi, 8)]
            costs += [_cost(fast, u) for u in warm]
            nfev += len(warm)
            pts += warm
        order = np.argsort(costs)
        ref = costs[0] if reference is None else reference
        hopeless = costs[order[0]] >= ref * (1 - 1e-3)
        candidates = []
        for i in order:
            u = pts[i]
            if all(np.max(np.abs(u - c) / (hi - lo + 1e-12)) > 0.05 for c in candidates):
                candidates.append(u)
            if len(candidates) >= (1 if hopeless else starts):
                break
        if hopeless:
            budget = 5 * (k + 1)
        if progress is not None:
            progress(f"scan: {len(pts)} points, best chi2 {costs[order[0]]:.4g}")
    eps = 1e-9 * (hi - lo)

    def run(obj, u_start, n_max):
        u_start = np.clip(u_start, lo + eps, hi - eps)
        return least_squares(
            obj.residuals,
            u_start,
            bounds=(lo, hi),
            method="trf",
            x_scale="jac",
            diff_step=1e-6,
            max_nfev=n_max,
        )

    best = None
    for j, u in enumerate(candidates, 1):
        if progress is not None:
            progress(f"least squares {j}/{len(candidates)} on thinned data")
        r = run(fast, u, budget)
        nfev += r.nfev * (k + 1)
        if best is None or r.cost < best.cost:
            best = r
    if progress is not None:
        progress("least squares on the full data")
    final = run(objective, best.x, max(10 * (k + 1), budget // 2))
    nfev += final.nfev * (k + 1)
    values = objective.values(final.x)
    ev = objective.evaluate(values)
    logs = np.array([p.scale == "log" for p in free])
    sigma = _sigma(final.jac, ev.residuals, np.where(logs, values, 1.0))
    return FitResult(free, values, sigma, ev, nfev, final.message)


def _cost(objective: Objective, u) -> float:
    """chi^2 at fit coordinates ``u``; inf where the model cannot be evaluated."""
    ev = objective.evaluate(objective.values(u))
    return math.inf if ev.failed else ev.chi2


def _sigma(jac, residuals, values) -> np.ndarray:
    """One-sigma uncertainties from the Jacobian; the residual scale ``s^2`` is estimated
    from the residuals the parameters move (rows of J that are not zero), so a misfit the
    parameters cannot touch (an unpaired peak) does not inflate it."""
    k = values.size
    j = np.asarray(jac, float)
    if not np.all(np.isfinite(j)):
        return np.full(k, np.inf)
    rows = np.max(np.abs(j), axis=1) > 1e-12 * max(float(np.max(np.abs(j))), 1e-300)
    r = np.asarray(residuals, float)[rows] if residuals.size == rows.size else residuals
    s2 = float(r @ r) / max(r.size - k, 1)
    jtj = j.T @ j
    out = np.full(k, np.inf)
    det = np.sqrt(np.diag(jtj))
    ok = det > 1e-12 * max(det.max(initial=0.0), 1e-300)
    if ok.any():
        sub = jtj[np.ix_(ok, ok)]
        try:
            cov = np.linalg.inv(sub) * s2
            out[ok] = values[ok] * np.sqrt(np.clip(np.diag(cov), 0.0, None))
        except np.linalg.LinAlgError:
            pass
    return out
