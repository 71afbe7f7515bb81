"""Read YAML files: UTF-8 text, a duplicate key refused, every problem one line.

Bounded: a file is at most :data:`slides.files.MAX_TEXT_BYTES`, and its aliases may
expand to at most :data:`MAX_NODES` nodes (a 4 KB file of nested anchors, "billion
laughs", would otherwise expand to gigabytes once validated or copied). An integer
too long for Python's int conversion (over 4300 digits) is kept as its text, so the
field it was given for reports it as a bad value.
"""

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


#: Most nodes a YAML document may have once its aliases are expanded.
MAX_NODES = 200_000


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

    def construct_yaml_int(self, node):
        try:
            return super().construct_yaml_int(node)
        except ValueError:  # more digits than int() converts: the field says what is wrong
            return self.construct_scalar(node)


UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", UniqueKeyLoader.construct_yaml_int)


def expanded_size(node, limit: int = MAX_NODES) -> int:
    """Nodes of ``node`` with every alias expanded (each shared node counted at each use),
    computed once per distinct node; stops counting above ``limit``."""
    memo: dict[int, int] = {}
    order, stack = [], [node]
    while stack:  # children before parents, without recursion
        n = stack.pop()
        if id(n) in memo:
            continue
        memo[id(n)] = -1
        order.append(n)
        if isinstance(n, yaml.SequenceNode):
            stack.extend(n.value)
        elif isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                stack.extend((k, v))
    for n in reversed(order):
        if isinstance(n, yaml.SequenceNode):
            kids = n.value
        elif isinstance(n, yaml.MappingNode):
            kids = [x for kv in n.value for x in kv]
        else:
            kids = ()
        memo[id(n)] = min(limit + 1, 1 + sum(max(memo[id(k)], 1) for k in kids))
    return memo[id(node)]


def _load(text: str):
    loader = UniqueKeyLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        if expanded_size(node) > MAX_NODES:
            raise _TooLarge
        return loader.construct_document(node)
    finally:
        loader.dispose()


class _TooLarge(Exception):
    pass


def parse_yaml(text: str, *, source: str) -> Any:
    """YAML text -> Python data; bad YAML or a duplicate key is one InputFileError line."""
    try:
        return _load(text)  # UniqueKeyLoader: a SafeLoader subclass
    except _TooLarge:
        raise InputFileError(
            f"YAML aliases expand to more than {MAX_NODES:,} values; expected a design-sized file",
            source=source,
        ) from None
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


#: What each kind of file is for, said when a file of one kind is given for another.
_USE = {
    "design": "a design goes to `slides run` (or to `slides sweep` as one case)",
    "study": "a study goes to `slides sweep` or `slides search`",
    "measurements": "a manifest goes after the design: `slides compare|diagnose|calibrate "
    "DESIGN MANIFEST`",
}


def file_kind(data: dict) -> str | None:
    """The kind of a YAML mapping: its ``kind`` field, else guessed from its keys
    (``axes``: a design; ``variables`` and ``base``: a study; ``frfs``, ``peak_tables``
    or ``machine``: a measurement manifest); None when nothing says."""
    kind = data.get("kind")
    if isinstance(kind, str):
        return kind
    if "variables" in data and "base" in data:
        return "study"
    if any(k in data for k in ("frfs", "peak_tables", "mode_tables", "machine")):
        return "measurements"
    if "axes" in data or "extends" in data:
        return "design"
    return None


def check_kind(data: dict, expected: str, *, source: str) -> None:
    """Refuse a file of another kind with one line that says what it is and where it goes
    ("is a study file (kind: study), expected a design; a study goes to `slides sweep`")."""
    found = file_kind(data)
    if found is None or found == expected or found not in _USE:
        return
    name = {"measurements": "measurement manifest"}
    raise InputFileError(
        f"is a {name.get(found, found)} (kind: {found}), expected a "
        f"{name.get(expected, expected)}; {_USE[found]}",
        source=source,
    )
