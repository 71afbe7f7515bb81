"""Read designs from YAML (with ``extends:``), turn pydantic errors into one line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError as PydanticValidationError

from slides.effects import registry
from slides.errors import InputFileError, SlidesError, ValidationError
from slides.files import read_text
from slides.model.design import Machine


class DuplicateKeyError(yaml.constructor.ConstructorError):
    """A mapping names the same key twice (YAML would silently keep the last)."""

    def __init__(self, key, first, again):
        super().__init__(problem=f"duplicate key {key!r}", problem_mark=again)
        self.key, self.first, self.again = key, first, again


class UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses a key given twice in one mapping.

    Merge keys (``<<: *base``) may still be overridden by explicit keys, as YAML allows.
    """

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.get(key)
                except TypeError:  # unhashable: the base class reports it
                    continue
                if first is not None:
                    raise DuplicateKeyError(key, first, key_node.start_mark)
                seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)


def parse_yaml(text: str, *, source: str) -> Any:
    """YAML text -> Python data; bad YAML or a duplicate key is one InputFileError line."""
    try:
        return yaml.load(text, Loader=UniqueKeyLoader)  # a SafeLoader subclass
    except DuplicateKeyError as exc:
        raise InputFileError(
            f"line {exc.again.line + 1}: duplicate key {exc.key!r} (first at line "
            f"{exc.first.line + 1}); expected each key once",
            source=source,
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise InputFileError(f"not valid YAML{where}", source=source) from None
    except RecursionError:
        raise InputFileError("not valid YAML (nested too deeply)", source=source) from None


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping from a UTF-8 file (:func:`slides.files.read_text`).

    A missing, unreadable, binary or non-UTF-8 file, bad YAML, a duplicate key or a
    top level that is not a mapping is one :class:`InputFileError` line naming the file.
    """
    text = read_text(path)
    data = parse_yaml(text, source=str(path))
    if not isinstance(data, dict):
        raise InputFileError("expected a YAML mapping at the top level", source=str(path))
    return data


def deep_merge(base: dict, over: dict) -> dict:
    """``over`` on top of ``base``; mappings merge, everything else replaces."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out


def resolve_extends(path: str | Path, data: dict, _seen=()) -> dict:
    """Apply ``extends: other.yaml`` (relative to the file), recursively."""
    if "extends" not in data:
        return data
    parent = data["extends"]
    p = Path(path)
    if not isinstance(parent, str):
        raise ValidationError("expected a file path", source=str(path), field="extends")
    ppath = (p.parent / parent).resolve()
    if ppath in _seen:
        raise ValidationError("extends forms a cycle", source=str(path), field="extends")
    pdata = resolve_extends(ppath, read_yaml(ppath), (*_seen, ppath))
    child = {k: v for k, v in data.items() if k != "extends"}
    return deep_merge(pdata, child)


def _printable(part) -> str:
    """A field-path part as text; a key with a newline or other control is quoted."""
    text = str(part)
    return text if text.isprintable() else repr(text)


def _loc(err) -> list[str]:
    loc = [_printable(p) for p in err["loc"] if not str(p).startswith("function-")]
    # drop union-branch tags pydantic inserts ("Gains", "literal['auto']")
    return [p for p in loc if not (p[:1].isupper() or p.startswith("literal["))]


def pydantic_line(exc: PydanticValidationError) -> tuple[str, str]:
    """(field path, message) of the most useful error, phrased for a user.

    An unknown field is reported before a missing one (a typo causes both), with the
    closest missing or known field name as a suggestion.
    """
    import difflib

    errors = exc.errors()
    extra = [e for e in errors if e["type"] == "extra_forbidden"]
    err = extra[0] if extra else errors[0]
    loc = _loc(err)
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    if err["type"] == "missing":
        msg = "required field is missing"
    elif err["type"] == "extra_forbidden":
        parent = loc[:-1]
        missing = [_loc(e)[-1] for e in errors if e["type"] == "missing" and _loc(e)[:-1] == parent]
        close = difflib.get_close_matches(loc[-1], missing, n=1, cutoff=0.5) if loc else []
        msg = "unknown field" + (f" (did you mean {close[0]!r}?)" if close else "")
    return ".".join(loc) or "(top level)", msg.replace("\r", "\\r").replace("\n", "\\n")


def machine_from_data(data: dict, *, source: str = "<design>") -> Machine:
    """Validate a design: the schema, then its effect names and parameters."""
    try:
        machine = Machine.model_validate(data)
        registry.check(machine.effects)
        return machine
    except PydanticValidationError as exc:
        field, msg = pydantic_line(exc)
        raise ValidationError(msg, source=source, field=field) from None
    except SlidesError as exc:
        exc.source = exc.source or source
        raise type(exc)(exc.message, source=exc.source, field=exc.field) from None


def load_machine(path: str | Path) -> Machine:
    """Read, resolve ``extends`` and validate one design file."""
    data = resolve_extends(path, read_yaml(path))
    data.pop("kind", None) if data.get("kind") == "design" else None
    return machine_from_data(data, source=str(path))


def dump_machine(machine: Machine) -> str:
    """The validated design as YAML (SI numbers); reading it back gives the same model."""
    return yaml.safe_dump(machine.model_dump(mode="json"), sort_keys=False)
