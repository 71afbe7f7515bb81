"""Read design files: ``extends:`` resolved, then validated (one line per problem)."""

from __future__ import annotations

from pathlib import Path

from slides.effects.registry import machine_from_data
from slides.errors import ValidationError
from slides.files import resolved
from slides.io.readers.yaml_files import check_kind, read_yaml
from slides.model.design import Machine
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


def load_machine(path: str | Path) -> Machine:
    """Read, resolve ``extends`` and validate one design file
    (:func:`slides.effects.registry.machine_from_data`)."""
    raw = read_yaml(path)
    check_kind(raw, "design", source=str(path))
    data = resolve_extends(path, raw)
    data.pop("kind", None) if data.get("kind") == "design" else None
    return machine_from_data(data, source=str(path))
