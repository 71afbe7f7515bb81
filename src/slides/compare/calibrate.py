"""Calibration: fit chosen parameters to measurements, the calibrated design as data.

Parameter names (``--fit``, comma separated):

* ``<slot>.<field>``: an effect parameter shared by every axis the effect acts on
  (``torsion.coupling_stiffness``); ``<slot>.<axis>.<field>``: one axis's value
  (``torsion.z.coupling_stiffness``). The slot's effect is the design's choice, or the
  slot's only registered effect, which is then switched on (for the axes the data
  cover, or the named axis). An effect name may stand for the slot
  (``torsion.coupled_screw.v1.z.coupling_stiffness``). Any float field of the effect's
  Params with numeric bounds can be fitted, within those bounds; ``nut_position`` is the
  nut position at slide position 0 (:mod:`.model_frf`).
* ``axes.<axis>.<path>``: a positive design value (``axes.x.stiffness.side_plate``),
  between a tenth and ten times the design's value; the field catalogue
  (:mod:`slides.model.paths`) says which fields can be fitted.

Settings (``--set``, comma separated ``name=value``) are held, not fitted: a discrete
choice such as the one a diagnosis names (``axial_stiffness.z.supports=fixed-fixed``, the
screw held at both ends). A setting that stands for a design field the effect reads
(its ``needs``: ``supports`` is ``screw.supports``) is written into the design
(``axes.z.screw.supports``), so that everything reading the design follows it: the
constraints' critical-speed and buckling factors (:mod:`slides.physics.catalogue`), the
nut's position bounds; any other (``axial_stiffness.z.fixed_end=far_end``) is held in
the effect's parameters of that axis. ``axes.<axis>.<path>=value`` sets a design field
directly.

The fit is :func:`slides.compare.optimiser.fit` over the chosen positions (all by
default); the others are held out and their errors reported. :func:`slides.io.writers.design.write_design` writes
a design that ``extends`` the input with the effects switched on and the fitted values
(SI numbers), never over any input (the design, a file of its ``extends`` chain, the
manifest or a file it lists; compared by inode) and never over an existing file unless
told; it is loaded back before it is written, then written to a temporary file beside
the output and renamed into place, so a failure leaves every existing file as it was.
"""

from __future__ import annotations

import difflib
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slides.compare import dataset as ds
from slides.compare import optimiser as opt
from slides.compare import parameters as prm
from slides.compare import residuals as rsd
from slides.compare.dataset import Dataset, Options
from slides.compare.metrics import PositionError, position_errors
from slides.compare.model_spec import ModelSpec
from slides.compare.parameters import FreeParameter
from slides.effects import registry
from slides.effects.base import Effect
from slides.errors import ValidationError
from slides.model import paths
from slides.model.design import Machine
from slides.model.effects import SLOTS
from slides.pipeline import POSITION_FIELDS

#: design fields named as examples where ``--fit`` lists what it accepts (each one the
#: field catalogue marks as fitted: tests/model/test_paths.py)
DESIGN_EXAMPLES = ("stiffness.side_plate", "stiffness.bearings")


def _bounded_fields(effect: Effect) -> dict[str, prm.FieldSpec]:
    """Every float field of ``effect``'s Params with numeric bounds."""
    out = {}
    for name, info in effect.params.model_fields.items():
        if name in ("axes", "z", "x"):
            continue
        base, lo, hi, unit, _ = prm.field_meta(info)
        if base is float and lo is not None and hi is not None and hi > lo:
            default = info.default if isinstance(info.default, int | float) else None
            out[name] = prm.FieldSpec(name, lo, hi, unit, default, name in POSITION_FIELDS)
    return out


def _slot_effect(slot: str, machine: Machine) -> Effect | None:
    chosen = getattr(machine.effects, slot).name
    if chosen != "none":
        return registry.get(slot, chosen)
    names = [n for n in registry.known(slot)[slot] if n != "none"]
    return registry.get(slot, names[0]) if len(names) == 1 else None


def known_parameters(machine: Machine) -> list[str]:
    """Parameter names that ``--fit`` accepts (effect fields; design fields by pattern)."""
    out = []
    for slot in SLOTS:
        eff = _slot_effect(slot, machine)
        if eff is None:
            continue
        for name in _bounded_fields(eff):
            out.append(f"{slot}.{name}")
            out.append(f"{slot}.<z|x>.{name}")
    out.append("axes.<z|x>.<design field, e.g. " + ", ".join(DESIGN_EXAMPLES) + ">")
    return out


def _unknown(name: str, machine: Machine, why: str = "") -> ValidationError:
    known = known_parameters(machine)
    flat = [k.replace("<z|x>.", "") for k in known]
    close = difflib.get_close_matches(
        name.replace(".z.", ".").replace(".x.", "."), flat, n=1, cutoff=0.6
    )
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return ValidationError(
        f"unknown parameter {name!r}{hint}{': ' + why if why else ''}; known: {', '.join(known)}",
        field="--fit",
    )


def _setting_value(raw: str):
    """A setting's value: a number where it reads as one, else the text."""
    try:
        return float(raw)
    except ValueError:
        return raw.strip()


def held_settings(machine: Machine, settings) -> tuple[Machine, dict, tuple]:
    """``(machine, effect settings, design changes)`` for ``--set`` entries (module docstring).

    ``settings``: ``name=value`` strings (or a comma-separated string). The machine has
    the design changes applied; effect settings map ``(slot, axis) -> {field: value}``;
    the design changes are ``((path, value), ...)`` for the calibrated design file.

    Raises
    ------
    ValidationError
        A malformed entry, an unknown design field or effect field, a bad value.
    """
    entries = settings.split(",") if isinstance(settings, str) else list(settings or ())
    changes: list[tuple[str, object]] = []
    held: dict[tuple[str, str], dict] = {}
    effect_names = {n: s for s in SLOTS for n in registry.known(s)[s] if n != "none"}
    for raw in entries:
        if not raw.strip():
            continue
        name, eq, value = raw.partition("=")
        name = name.strip()
        if not eq or not value.strip():
            raise ValidationError(f"{raw.strip()!r}: expected NAME=VALUE", field="--set")
        value = _setting_value(value)
        if name.startswith("axes."):
            paths.get(name, field="--set")
            changes.append((name, value))
            continue
        slot, _, rest = name.partition(".")
        for ename, s in effect_names.items():
            if name.startswith(ename + "."):
                slot, rest = s, name[len(ename) + 1 :]
        eff = _slot_effect(slot, machine) if slot in SLOTS else None
        axis, _, fld = rest.partition(".")
        if eff is None or axis not in ("z", "x") or fld not in eff.params.model_fields:
            raise ValidationError(
                f"unknown setting {name!r}: expected <slot>.<z|x>.<field> of an effect's "
                "parameters or axes.<z|x>.<design field>",
                field="--set",
            )
        design = next((n for n in eff.needs if n.split(".")[-1] == fld), None)
        if design is not None:  # the design's own field: written there
            changes.append((f"axes.{axis}.{design}", value))
        else:
            held.setdefault((eff.slot, axis), {})[fld] = value
    if changes:
        try:
            machine = paths.with_changes(machine, dict(changes))
        except Exception as exc:  # pydantic's error on a bad value, one line
            raise ValidationError(
                f"--set {', '.join(f'{p}={v}' for p, v in changes)}: {str(exc).splitlines()[-1]}",
                field="--set",
            ) from None
    return machine, held, tuple(changes)


def resolve(
    names,
    machine: Machine,
    data: Dataset,
    options: Options = Options(),
    *,
    held: dict | None = None,
) -> tuple[ModelSpec, tuple[FreeParameter, ...]]:
    """The model spec (effects switched on) and free parameters for ``--fit`` names.

    ``held``: effect settings ``(slot, axis) -> {field: value}`` (:func:`held_settings`),
    switched on with the effect for that axis.

    Raises
    ------
    ValidationError
        One line: an unknown name (with the known ones), a parameter for an axis the
        data do not cover, a name given twice.
    """
    spec = ModelSpec.from_machine(machine)
    for (slot, axis), values in (held or {}).items():
        eff = _slot_effect(slot, machine)
        spec = spec.switched_on(eff, axis, data.axes, settings=values)
    free: list[FreeParameter] = []
    effect_names = {n: s for s in SLOTS for n in registry.known(s)[s] if n != "none"}
    seen: set[str] = set()
    for raw in names:
        name = raw.strip()
        if not name:
            continue
        if name in seen:
            raise ValidationError(f"{name} is given twice; name each parameter once", field="--fit")
        seen.add(name)
        if name.startswith("axes."):
            p = prm.design_parameter(machine, name)
            if p.axis not in data.axes:
                raise ValidationError(
                    f"{name} acts on axis {p.axis}, but the measurements cover only "
                    f"{', '.join(data.axes)}",
                    field="--fit",
                )
            free.append(p)
            continue
        eff = None
        rest = ""
        for ename, slot in effect_names.items():
            if name.startswith(ename + "."):
                eff, rest = registry.get(slot, ename), name[len(ename) + 1 :]
        if eff is None:
            slot, _, rest = name.partition(".")
            if slot not in SLOTS:
                raise _unknown(name, machine)
            eff = _slot_effect(slot, machine)
            if eff is None:
                choices = ", ".join(n for n in registry.known(slot)[slot] if n != "none")
                raise _unknown(
                    name, machine, f"slot {slot} has several effects ({choices}): name one"
                )
        parts = rest.split(".")
        axis = None
        if len(parts) == 2 and parts[0] in ("z", "x"):
            axis, fld = parts
        elif len(parts) == 1:
            fld = parts[0]
        else:
            raise _unknown(name, machine)
        fields = _bounded_fields(eff)
        if fld not in fields:
            raise _unknown(name, machine, f"{eff.name} has no bounded field {fld!r}")
        if axis is not None and axis not in data.axes:
            raise ValidationError(
                f"{name} acts on axis {axis}, but the measurements cover only "
                f"{', '.join(data.axes)}",
                field="--fit",
            )
        if eff.slot in spec.effects and spec.effects[eff.slot][0] != eff.name:
            raise ValidationError(
                f"{name}: slot {eff.slot} holds {spec.effects[eff.slot][0]}", field="--fit"
            )
        axes = [axis] if axis else list(data.axes)
        for a in axes:
            if not spec.acts_on(eff.slot, a):
                spec = spec.switched_on(eff, a, data.axes)
        f = fields[fld]
        scale = "linear" if f.lower < 0 else "log"
        lo = f.lower if (f.lower > 0 or scale == "linear") else f.upper * prm.FLOOR
        hi = f.upper
        if f.position:
            bounds = [
                prm.position_bounds(f, machine, a, data.positions(a), options.nut_direction)
                for a in axes
            ]
            lo, hi = max(b[0] for b in bounds), min(b[1] for b in bounds)
        start = f.default if f.default is not None and lo <= f.default <= hi else None
        if start is None:
            start = (
                0.5 * (lo + hi) if (f.position or scale == "linear") else float(np.sqrt(lo * hi))
            )
        key = f"{eff.slot}.{axis}.{fld}" if axis else f"{eff.slot}.{fld}"
        if any(p.key == key for p in free):
            raise ValidationError(f"{name} is given twice", field="--fit")
        free.append(
            FreeParameter(
                key, eff.slot, eff.name, fld, axis, lo, hi, f.unit, start, f.position, scale
            )
        )
    if not free:
        raise ValidationError("no parameter to fit: give --fit NAME[,NAME...]", field="--fit")
    return spec, tuple(free)


@dataclass(frozen=True, eq=False)
class Calibration:
    """Outcome of :func:`calibrate` (frozen).

    Attributes
    ----------
    design, data : str
        Names of the design and the measurement set.
    fit : FitResult
        On the calibration positions.
    spec : ModelSpec
        The calibrated model (fitted values set).
    used, held_out : tuple of str
        Position labels fitted on and held out.
    before, after : ErrorSummary
        Every measurement, design vs calibrated model.
    before_positions, after_positions : tuple of PositionError
        Error against slide position, design vs calibrated.
    design_changes : tuple of (str, value)
        Design fields the settings set (``axes.z.screw.supports``), written into the
        calibrated design.
    """

    design: str
    data: str
    fit: opt.FitResult
    spec: ModelSpec
    used: tuple[str, ...]
    held_out: tuple[str, ...]
    before: rsd.ErrorSummary
    after: rsd.ErrorSummary
    before_positions: tuple[PositionError, ...]
    after_positions: tuple[PositionError, ...]
    options: Options = field(default_factory=Options)
    design_changes: tuple = ()

    def parameters(self) -> list[dict]:
        return self.fit.parameters()

    def to_dict(self) -> dict:
        return {
            "design": self.design,
            "data": self.data,
            "parameters": self.parameters(),
            "positions_used": list(self.used),
            "positions_held_out": list(self.held_out),
            "error_before": self.before.value,
            "error_after": self.after.value,
            "unit": self.before.unit,
            "before": self.before.to_dict(),
            "after": self.after.to_dict(),
            "positions": [
                {
                    "position": b.label,
                    "held_out": b.label in self.held_out,
                    "before": b.to_dict(),
                    "after": a.to_dict(),
                }
                for b, a in zip(self.before_positions, self.after_positions, strict=True)
            ],
            "effects": self.spec.effects_section(),
            "nut_direction": self.options.nut_direction,
            "design_changes": {p: v for p, v in self.design_changes},
        }


def calibrate(
    machine: Machine,
    measurements,
    fit: list[str] | tuple[str, ...] | str,
    *,
    positions: list[str] | tuple[str, ...] | None = None,
    options: Options = Options(),
    data: Dataset | None = None,
    scan: bool = True,
    progress=None,
    settings=(),
) -> Calibration:
    """Fit the named parameters to the measurements.

    Parameters
    ----------
    machine : Machine
        The design.
    measurements : MeasurementSet
    fit : sequence of str or str
        Parameter names (module docstring); a string is split at commas.
    positions : sequence of str, optional
        Position labels to fit on (the rest are held out); default all.
    options : Options
    data : Dataset, optional
        Already prepared data.
    scan : bool
        Coarse scan before the least squares (:func:`~slides.compare.optimiser.fit`).
    progress : callable, optional
        ``progress(line)`` receives lines ``calibrate: ...`` as the fit goes on (the
        CLI prints them on stderr; nothing is printed here).
    settings : sequence of str or str
        ``name=value`` settings held, not fitted (module docstring); the error before
        is the design's as given, the error after the calibrated model's with them.

    Returns
    -------
    Calibration

    Raises
    ------
    ValidationError
        Unknown parameter or position, a parameter for an axis without data, no data.
    """
    data = data or ds.build_dataset(measurements, machine, options)
    if data.empty:
        raise ValidationError("no measurement the model can be compared with")
    names = fit.split(",") if isinstance(fit, str) else list(fit)
    design = machine
    machine, held, changes = held_settings(machine, settings)
    spec, free = resolve(names, machine, data, options, held=held)
    groups = data.groups()
    if positions:
        wanted = [p.strip() for p in positions if p.strip()]
        bad = [p for p in wanted if p not in groups]
        if bad:
            raise ValidationError(
                f"unknown position {bad[0]!r}; known: {', '.join(groups)}", field="--positions"
            )
        keep = {groups[p] for p in wanted}
        cal = data.select(lambda pos: pos in keep)
        used = tuple(wanted)
    else:
        cal, used = data, tuple(groups)
    held = tuple(g for g in groups if g not in used)
    say = None if progress is None else (lambda line: progress(f"calibrate: {line}"))
    if say is not None:
        say(
            f"fitting {len(free)} parameter(s) on "
            f"{len(cal.frfs) + len(cal.peaks) + len(cal.modes)} measurement(s) at "
            f"{', '.join(used) or '-'}"
        )
    r = opt.fit(rsd.Objective(spec, free, cal, options), scan=scan, progress=say)
    if say is not None:
        say("evaluating every position (held out included)")
    fitted = spec.with_values(free, r.values)
    before_ev = rsd.Objective(ModelSpec.from_machine(design), (), data, options).evaluate(())
    after_ev = rsd.Objective(fitted, (), data, options).evaluate(())
    return Calibration(
        design=machine.name,
        data=data.name,
        fit=r,
        spec=fitted,
        used=used,
        held_out=held,
        before=before_ev.summary(),
        after=after_ev.summary(),
        before_positions=position_errors(before_ev),
        after_positions=position_errors(after_ev),
        options=options,
        design_changes=changes,
    )


def design_dict(cal: Calibration, *, source: Path, out: Path) -> dict:
    """The calibrated design file's content: ``extends`` the input, effects and design values."""
    spec = cal.spec
    data: dict = {
        "extends": os.path.relpath(Path(source).resolve(), Path(out).resolve().parent),
        "name": f"{cal.design}-calibrated",
        "description": f"{cal.design} calibrated against {cal.data} (slides calibrate)",
        "effects": spec.effects_section(),
    }
    fitted = [
        (p.key, float(v)) for p, v in zip(cal.fit.free, cal.fit.values, strict=True) if p.is_design
    ]
    changes = [*getattr(cal, "design_changes", ()), *fitted]
    if changes:
        data["axes"] = paths.apply({}, changes)["axes"]
    return data
