"""Read design files: ``extends:`` resolved, then validated (one line per problem)."""

from __future__ import annotations

from pathlib import Path

from slides.effects.registry import machine_from_data
from slides.errors import ValidationError
from slides.files import resolved
from slides.io.readers.yaml_files import check_kind, read_yaml
from slides.model.design import Machine
from slides.model.tolerances import DEFAULTS, Rule, parse, resolve
from slides.model.validation import deep_merge


def resolve_extends(path: str | Path, data: dict, _seen=()) -> dict:
    """Apply ``extends: other.yaml`` (relative to the file), recursively."""
    if "extends" not in data:
        return data
    parent = data["extends"]
    p = Path(path)
    if not isinstance(parent, str):
        raise ValidationError("expected a file path", source=str(path), field="extends")
    ppath = resolved(p.parent / parent, what="extends")
    if ppath in _seen:
        raise ValidationError("extends forms a cycle", source=str(path), field="extends")
    pdata = resolve_extends(ppath, read_yaml(ppath), (*_seen, ppath))
    child = {k: v for k, v in data.items() if k != "extends"}
    return deep_merge(pdata, child)


def without_tolerances(data: dict) -> dict:
    """Design data without its ``tolerances:`` section (data about the parts a builder
    buys, read by :func:`load_tolerances`; the nominal design never reads it)."""
    return {k: v for k, v in data.items() if k != "tolerances"}


def _design_data(path: str | Path) -> dict:
    """One design file read, its kind checked and its ``extends`` resolved."""
    raw = read_yaml(path)
    check_kind(raw, "design", source=str(path))
    return resolve_extends(path, raw)


def _machine(path: str | Path, data: dict) -> Machine:
    data = without_tolerances(data)
    data.pop("kind", None) if data.get("kind") == "design" else None
    return machine_from_data(data, source=str(path))


def _rules(path: str | Path, data: dict) -> tuple[Rule, ...] | None:
    if "tolerances" not in data:
        return DEFAULTS
    return parse(data["tolerances"], source=str(path))


def load_machine(path: str | Path) -> Machine:
    """Read, resolve ``extends`` and validate one design file
    (:func:`slides.effects.registry.machine_from_data`)."""
    return _machine(path, _design_data(path))


def load_tolerances(path: str | Path) -> tuple[Rule, ...] | None:
    """The design file's ``tolerances:`` section (``extends`` resolved) as rules
    (:func:`slides.model.tolerances.parse`): None for ``tolerances: none``, the
    documented :data:`~slides.model.tolerances.DEFAULTS` without a section."""
    return _rules(path, _design_data(path))


def load_box(path: str | Path, machine: Machine) -> tuple:
    """The tolerance box of the design file ``path`` (its :func:`load_tolerances`
    resolved on ``machine``, :func:`slides.model.tolerances.resolve`); empty for
    ``tolerances: none``."""
    return resolve(machine, load_tolerances(path), source=str(path))


def load_with_box(path: str | Path) -> tuple[Machine, tuple]:
    """:func:`load_machine` and its :func:`load_box`, the file read once."""
    data = _design_data(path)
    machine = _machine(path, data)
    return machine, resolve(machine, _rules(path, data), source=str(path))
