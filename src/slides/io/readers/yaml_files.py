"""Read YAML files: UTF-8 text, a duplicate key refused, every problem one line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from slides.errors import InputFileError
from slides.files import read_text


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
