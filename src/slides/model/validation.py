"""From parsed data (a YAML file's mappings) to models, without files.

* :func:`pydantic_line`: a pydantic validation error as (field path, one-line message);
* :func:`deep_merge`: one mapping on top of another, the rule of ``extends:`` and of a
  study value that is a mapping.
"""

from __future__ import annotations

import difflib

from pydantic import ValidationError as PydanticValidationError


def deep_merge(base: dict, over: dict) -> dict:
    """``over`` on top of ``base``; mappings merge, everything else replaces.

    Examples
    --------
    >>> deep_merge({"a": {"b": 1, "c": 2}, "d": 3}, {"a": {"b": 9}, "d": [4]})
    {'a': {'b': 9, 'c': 2}, 'd': [4]}
    """
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out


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
