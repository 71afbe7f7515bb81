"""Tolerances as design data: how far each part of a built machine may lie from its design.

A design file may carry a ``tolerances:`` section next to its axes. Each entry names a
design field, or a glob over the dotted field paths of the field catalogue
(:mod:`slides.model.paths`), and its band below and above the design value::

    tolerances:
      axes.*.stiffness.nut.stiffness: {minus: 20 %, plus: 10 %, source: "preload loss"}
      axes.z.masses.slide: 3 %                 # +-3 %
      axes.*.drive.position_feedback_delay: {minus: 0 s, plus: 0.2 ms}

A band given in ``%`` is relative to the design value; one with units (or a bare SI
number) is absolute, in the field's unit. ``tolerances: none`` turns them off; without a
section, ``--robust`` uses :data:`DEFAULTS`, each with its source. The section is data
about the parts a builder buys, not about the nominal design: it is not part of the
design's hash, and a nominal evaluation never reads it.

The defaults' one home is the field catalogue (:data:`slides.model.paths.TOLERANCES`,
each band with its source); docs/guide/robust.md tabulates them.
"""

from __future__ import annotations

import fnmatch
import math
import re
from dataclasses import dataclass
from typing import Any

from slides.errors import ValidationError
from slides.model import paths
from slides.model.units import to_si


@dataclass(frozen=True)
class Band:
    """A band around a design value: ``minus`` below, ``plus`` above (both >= 0), relative
    (a share of the value) or absolute (in the field's SI unit)."""

    minus: float
    plus: float
    relative: bool
    source: str = ""

    def limits(self, value: float) -> tuple[float, float]:
        """``(low, high)`` [SI] around ``value``."""
        if self.relative:
            lo, hi = value * (1.0 - self.minus), value * (1.0 + self.plus)
            return (min(lo, hi), max(lo, hi))
        return (value - self.minus, value + self.plus)


@dataclass(frozen=True)
class Rule:
    """One entry of a ``tolerances:`` section: a field path or glob and its band."""

    pattern: str
    band: Band


@dataclass(frozen=True)
class Toleranced:
    """One design field with its band resolved: ``low <= value <= high`` [SI]."""

    field: str
    value: float
    low: float
    high: float
    unit: str
    source: str

    def as_dict(self) -> dict:
        return {
            "field": self.field,
            "value": self.value,
            "low": self.low,
            "high": self.high,
            "unit": self.unit,
            "source": self.source,
        }


def _defaults() -> tuple[Rule, ...]:
    """The field catalogue's default bands (:data:`slides.model.paths.TOLERANCES`, each
    with its source) as rules on both axes."""
    out = []
    for rel, t in paths.TOLERANCES.items():
        out.append(Rule(f"axes.*.{rel}", Band(abs(t.low), t.high, t.relative, t.source)))
    return tuple(out)


#: The tolerances ``--robust`` uses when a design has no ``tolerances:`` section: the
#: field catalogue's bands (:data:`slides.model.paths.TOLERANCES`).
DEFAULTS: tuple[Rule, ...] = _defaults()

_PERCENT = re.compile(r"^\s*(?:\+-|±)?\s*([0-9.eE+-]+)\s*%\s*$")


def _amount(raw: Any, unit: str, where: str, source: str) -> tuple[float, bool]:
    """``(amount >= 0, relative)`` of one side of a band."""
    if isinstance(raw, str):
        m = _PERCENT.match(raw)
        if m:
            try:
                v = float(m.group(1)) / 100.0
            except ValueError:
                v = math.nan
            if not (math.isfinite(v) and 0.0 <= v < 1.0):
                raise ValidationError(
                    f"expected a share from 0 % to below 100 %, got {raw!r}",
                    source=source,
                    field=where,
                )
            return v, True
        text = raw.strip().removeprefix("+-").removeprefix("±").strip()
    else:
        text = raw
    try:
        v = to_si(text, unit)
    except ValueError as exc:
        raise ValidationError(
            f"expected a share in % or an amount in {unit}: {exc}", source=source, field=where
        ) from None
    if v < 0:
        raise ValidationError(
            f"expected an amount >= 0 (minus and plus are sizes), got {raw!r}",
            source=source,
            field=where,
        )
    return v, False


def parse(section: Any, *, source: str = "") -> tuple[Rule, ...] | None:
    """The rules of a design's ``tolerances:`` section (None for ``none``).

    Each value is ``"3 %"`` (+-), an amount with units (+-), or a mapping with ``minus``,
    ``plus`` (each a share in % or an amount) and an optional ``source``. Both sides of a
    band are relative or both absolute.
    """
    if isinstance(section, str) and section.strip().lower() == "none":
        return None
    if not isinstance(section, dict):
        raise ValidationError(
            "expected a mapping of field paths (or globs) to bands, or 'none'",
            source=source,
            field="tolerances",
        )
    rules = []
    for pattern, raw in section.items():
        where = f"tolerances.{pattern}"
        if not isinstance(pattern, str) or not pattern.startswith("axes."):
            raise ValidationError(
                "expected a design field path or glob under axes (e.g. axes.*.masses.slide)",
                source=source,
                field=where,
            )
        unit = _unit_of(pattern, source, where)
        note = ""
        if isinstance(raw, dict):
            unknown = set(raw) - {"minus", "plus", "source"}
            if unknown or not {"minus", "plus"} <= set(raw):
                raise ValidationError(
                    "expected {minus: ..., plus: ...} with an optional source, got keys "
                    + ", ".join(sorted(map(str, raw))),
                    source=source,
                    field=where,
                )
            lo, rel_lo = _amount(raw["minus"], unit, where + ".minus", source)
            hi, rel_hi = _amount(raw["plus"], unit, where + ".plus", source)
            if rel_lo != rel_hi:
                raise ValidationError(
                    "expected minus and plus both in % or both as amounts",
                    source=source,
                    field=where,
                )
            note = str(raw.get("source", ""))
            band = Band(lo, hi, rel_lo, note)
        else:
            v, rel = _amount(raw, unit, where, source)
            band = Band(v, v, rel, note)
        rules.append(Rule(pattern, band))
    return tuple(rules)


def _unit_of(pattern: str, source: str, where: str) -> str:
    """The SI unit of the fields ``pattern`` names (the catalogue's; one unit for all)."""
    known = [p for p in paths.catalogue() if fnmatch.fnmatchcase(p, paths.pattern(pattern))]
    if not known:
        known = [p for p in paths.catalogue() if fnmatch.fnmatchcase(p, pattern)]
    if not known:
        near = paths.close_matches(pattern)
        hint = f" (did you mean {', '.join(near)}?)" if near else ""
        raise ValidationError(
            f"names no design field{hint}; expected a dotted field path or glob such as "
            "axes.*.stiffness.nut.stiffness",
            source=source,
            field=where,
        )
    units = {paths.find(p).unit or "" for p in known if paths.find(p) is not None}
    return units.pop() if len(units) == 1 else ""


def resolve(machine, rules: tuple[Rule, ...] | None, *, source: str = "") -> tuple[Toleranced, ...]:
    """Every numeric design field of ``machine`` a rule names, with its band [SI].

    A later rule overrides an earlier one on the same field. A rule that names no field
    of this design with a non-zero numeric value is an error (a typo would otherwise
    tolerance nothing).
    """
    if not rules:
        return ()
    values = {
        p: v
        for p, _, v in paths.leaves(machine)
        if isinstance(v, float) and math.isfinite(v)
    }
    out: dict[str, Toleranced] = {}
    for rule in rules:
        hits = [p for p in values if fnmatch.fnmatchcase(p, rule.pattern)]
        if not hits:
            raise ValidationError(
                "names no numeric field of this design; expected a path such as "
                "axes.z.masses.slide",
                source=source,
                field=f"tolerances.{rule.pattern}",
            )
        for p in hits:
            v = values[p]
            lo, hi = rule.band.limits(v)
            if lo == hi:
                out.pop(p, None)  # a zero band: the field is exact
                continue
            out[p] = Toleranced(p, v, lo, hi, paths.shown_unit(p), rule.band.source)
    return tuple(out.values())


__all__ = ["DEFAULTS", "Band", "Rule", "Toleranced", "parse", "resolve"]
