"""Units at the YAML edge: parse ``"32 mm"`` or ``8e3`` into an SI float, once.

Inside the package every quantity is a plain SI float with no suffix. A field is
declared with :func:`quantity`, which names the SI unit it expects; a string is
parsed with pint and converted, a bare number is taken as already SI, and a
wrong dimension raises with the expected unit. YAML 1.1 reads ``8e8`` as a
string, so plain numeric strings are accepted too.
"""

from __future__ import annotations

import functools
import math
from typing import Annotated, Any

from pydantic import BeforeValidator, PlainSerializer, WithJsonSchema


@functools.cache
def registry():
    """The shared pint registry (built once, lazily: it costs ~0.2 s)."""
    import pint

    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    return ureg


def to_si(value: Any, unit: str) -> float:
    """Convert ``value`` (number, numeric string or string with units) to SI ``unit``.

    Parameters
    ----------
    value : float | int | str
        ``0.032``, ``"0.032"``, ``"32 mm"``.
    unit : str
        The SI unit the field expects, in pint syntax (``"m"``, ``"N/m"``, ``"1/s"``).

    Returns
    -------
    float
        The value in ``unit``.

    Examples
    --------
    >>> to_si("32 mm", "m")
    0.032
    >>> round(to_si("1 (m/min)/mm", "1/s"), 4)
    16.6667
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a quantity in {unit}, got a boolean")
    if isinstance(value, int | float):
        out = float(value)
    elif isinstance(value, str):
        out = _parse_text(value.strip(), unit)
    else:
        raise ValueError(f"expected a number or a string with units ({unit}), got {value!r}")
    if not math.isfinite(out):
        raise ValueError(f"expected a finite quantity in {unit}, got {value!r}")
    return out


class UnitTag:
    """Marks an annotated field with the SI unit it expects (read by the study checker)."""

    def __init__(self, unit: str):
        self.unit = unit

    def __repr__(self) -> str:
        return f"UnitTag({self.unit!r})"


@functools.lru_cache(maxsize=4096)
def _parse_text(text: str, unit: str) -> float:
    """String -> SI float, memoised: a study repeats the same few strings thousands of times."""
    try:
        return float(text)
    except ValueError:
        pass
    ureg = registry()
    try:
        q = ureg.Quantity(text)
    except Exception as exc:  # pint raises many types
        raise ValueError(f"cannot read {text!r} as a quantity in {unit}") from exc
    target = ureg.Quantity(1.0, unit)
    if q.dimensionality != target.dimensionality:
        raise ValueError(
            f"{text!r} has the wrong dimension: expected a quantity in {unit}"
        ) from None
    return float(q.to(unit).magnitude)


def quantity(unit: str, description: str = ""):
    """An annotated float field that accepts SI numbers or strings with units."""

    def _parse(v: Any) -> float:
        return to_si(v, unit)

    schema = {
        "anyOf": [
            {"type": "number"},
            {"type": "string", "description": f"a quantity with units, convertible to {unit}"},
        ],
        "description": (description + f" [{unit}]").strip(),
    }
    return Annotated[
        float,
        BeforeValidator(_parse),
        PlainSerializer(lambda x: float(x), return_type=float),
        WithJsonSchema(schema),
        UnitTag(unit),
    ]
