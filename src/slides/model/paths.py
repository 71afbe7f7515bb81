"""The field catalogue: every user-facing design field of a :class:`~slides.model.design.Machine`.

One entry per dotted path (``axes.z.screw.diameter``), built by walking the pydantic
models, so the catalogue cannot drift from the schema. Each :class:`FieldPath` says

* its SI ``unit`` (the field's :class:`~slides.model.units.UnitTag`; ``""`` when it has
  none) and its physical ``lower``/``upper`` bounds (the pydantic constraints);
* its ``kind``: ``continuous``, ``series`` (continuous, but real parts come in the steps
  of a catalogue :class:`Series`), ``integer``, ``choice`` (``choices`` lists the
  values: a ``Literal``, yes/no) or ``text`` (a name);
* whether it can be ``fitted`` (``slides calibrate``/``diagnose``; else ``not_fitted``
  says why), ``advised`` (``slides explain`` may suggest changing it: a design choice,
  not a requirement) and ``toleranced`` (a physical value a built machine can miss),
  with a default :class:`Tolerance` where a standard or catalogue gives one.

Paths inside a list of sub-models carry ``*`` for the index
(``axes.z.duty.steps.*.force``); :func:`get` accepts ``axes.z.duty.steps.0.force``.

Applying a set of changes to a design goes through :func:`apply` (a new design
mapping, copy on write) or :func:`with_changes` (a new validated Machine). Effect
parameters (``effects.<slot>.params.<field>``) are the effect registry's: they are
not in the catalogue, but :func:`apply` writes them like any other path.
"""

from __future__ import annotations

import copy
import difflib
import fnmatch
import types
import typing
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from slides.errors import SlidesError, ValidationError
from slides.model.design import Machine
from slides.model.units import UnitTag
from slides.model.validation import deep_merge
from slides.physics import catalogue as cat

Kind = Literal["continuous", "series", "integer", "choice", "text"]
AXES = ("x", "z")


@dataclass(frozen=True)
class Series:
    """The steps real parts come in: ``values`` (SI, sorted) and where they come from.

    ``relative_to``: the values are fractions of that field of the same axis (a nut's
    preload as a fraction of its Ca), not SI values of the field itself.
    """

    name: str
    values: tuple[float, ...]
    source: str
    relative_to: str | None = None


@dataclass(frozen=True)
class Tolerance:
    """A default band ``low`` .. ``high`` around the nominal value, relative (``-3e-5``:
    -0.003 %) unless ``relative`` is False, and its ``source``."""

    low: float
    high: float
    source: str
    relative: bool = True


@dataclass(frozen=True)
class FieldPath:
    """One design field of the catalogue (see the module notes)."""

    path: str
    unit: str
    kind: Kind
    description: str = ""
    lower: float | None = None
    upper: float | None = None
    lower_open: bool = False
    upper_open: bool = False
    rotation: bool = False
    optional: bool = False
    default: Any = None
    choices: tuple = ()
    series: Series | None = None
    fitted: bool = False
    not_fitted: str = ""
    advised: bool = True
    toleranced: bool = False
    tolerance: Tolerance | None = None
    tag: UnitTag | None = field(default=None, compare=False, repr=False)
    info: FieldInfo | None = field(default=None, compare=False, repr=False)

    @property
    def bounds(self) -> dict[str, float]:
        """The bounds as pydantic spells them (``gt``/``ge``/``lt``/``le``)."""
        out = {}
        if self.lower is not None:
            out["gt" if self.lower_open else "ge"] = self.lower
        if self.upper is not None:
            out["lt" if self.upper_open else "le"] = self.upper
        return out

    def contains(self, value: float) -> bool:
        """Whether ``value`` [SI] is inside the physical bounds."""
        lo, hi = self.lower, self.upper
        if lo is not None and not (value > lo if self.lower_open else value >= lo):
            return False
        return hi is None or (value < hi if self.upper_open else value <= hi)


# --------------------------------------------------------------------------- the data
#: The drive's supported (position clock, speed clock) pairs [Hz]: the four settings of
#: the Sinumerik 840D sl drive that the thesis compares (Table 4.1: 500/1000 Hz x
#: 8/16 kHz).
CLOCK_PAIRS: tuple[tuple[float, float], ...] = (
    (500.0, 8000.0),
    (1000.0, 8000.0),
    (500.0, 16000.0),
    (1000.0, 16000.0),
)
CLOCK_SOURCE = "thesis Table 4.1 (Sinumerik 840D sl settings compared there)"

#: Nut preloads as fractions of the nut's Ca: none, and the catalogue maximum.
PRELOAD_FRACTIONS = (0.0, cat.MAX_PRELOAD_FRACTION)

#: The screw-lead tolerance class assumed by default (ISO 3408-3 class 5, the common
#: class of machine-tool feed screws) and its band: half the permissible travel
#: variation v300p over 300 mm, either side.
LEAD_CLASS = 5
_LEAD_BAND = 0.5 * cat.TRAVEL_VARIATION_300[LEAD_CLASS] / cat.TRAVEL_VARIATION_LENGTH

#: Per axis-relative path: the catalogue series.
SERIES: dict[str, Series] = {
    "screw.diameter": Series(
        "ISO 3408-2 nominal diameters", cat.NOMINAL_DIAMETERS, cat.SCREW_SERIES_SOURCE
    ),
    "screw.lead": Series("ISO 3408-2 nominal leads", cat.NOMINAL_LEADS, cat.SCREW_SERIES_SOURCE),
    "nut.preload": Series(
        "preload as a fraction of Ca",
        PRELOAD_FRACTIONS,
        "none, or THK General Catalog's maximum preload 0.1 Ca",
        relative_to="nut.dynamic_load_rating",
    ),
    "drive.position_clock": Series(
        "position clocks of the supported clock pairs",
        tuple(sorted({p for p, _ in CLOCK_PAIRS})),
        CLOCK_SOURCE,
    ),
    "drive.speed_clock": Series(
        "speed clocks of the supported clock pairs",
        tuple(sorted({s for _, s in CLOCK_PAIRS})),
        CLOCK_SOURCE,
    ),
}

#: Per axis-relative path: the default tolerance band of a built machine's part, only
#: where a catalogue, standard or the thesis gives one, with its source (what
#: ``--robust`` uses without a design's own ``tolerances:`` section,
#: :mod:`slides.model.tolerances`; masses and delays have none: a design states them).
TOLERANCES: dict[str, Tolerance] = {
    "screw.lead": Tolerance(
        -_LEAD_BAND,
        _LEAD_BAND,
        f"ISO 3408-3 class {LEAD_CLASS}: v300p "
        f"{cat.TRAVEL_VARIATION_300[LEAD_CLASS] * 1e6:g} um per 300 mm, half either side",
    ),
    "stiffness.nut.stiffness": Tolerance(
        -0.20,
        0.10,
        "ball-nut axial rigidity ~ preload^(1/3) (the THK and NSK catalogues' rigidity "
        "formula): preload halved by running-in and wear -21 %, set 30 % high +9 %",
    ),
    "stiffness.bearings": Tolerance(
        -0.10,
        0.10,
        "preloaded angular-contact thrust set, rigidity ~ preload^(1/3), the catalogues' "
        "+-30 % preload scatter",
    ),
    "stiffness.damping_per_nut_stiffness": Tolerance(
        -0.30,
        0.30,
        "thesis Tables 3.4/3.5: the same mode's fitted damping differs by that much between "
        "the x and z axes of one machine",
    ),
}

#: Axis-relative paths (a trailing ``.``: a prefix) of the continuous physical parameters
#: of the model's FRFs, which a fit may move: geometry, material, stiffnesses, damping,
#: masses, inertias, the motor constant, the current loop, delays and filters.
FITTED = (
    "screw.diameter",
    "screw.lead",
    "screw.length",
    "screw.effective_length",
    "screw.root_diameter",
    "screw.ball_diameter",
    "screw.material.",
    "stiffness.",
    "masses.",
    "motor.rotor_inertia",
    "motor.coupling_inertia",
    "motor.torque_constant",
    "drive.current_loop.bandwidth",
    "drive.current_loop.damping",
    "drive.position_feedback_delay",
    "drive.speed_feedback_delay",
    "drive.filters.",
)

#: Why the other axis fields are not fitted (first matching prefix).
NOT_FITTED = (
    ("drive.", "a drive setting (clock, DSC) the design states, not a physical parameter"),
    ("controller.", "a controller gain the design states, not a physical parameter"),
    ("tuning.", "a tuning limit, not a physical parameter"),
    ("", "does not enter the model's FRFs (a rating, limit or duty value)"),
)

#: Field globs that are requirements, not design choices: ``slides explain`` never
#: suggests them (relaxing a requirement is not a design change).
REQUIREMENTS = ("tuning.*", "axes.*.constraints.*", "axes.*.duty.*")

#: Top-level fields that are not design quantities.
NOT_DESIGN = ("name", "description")


# --------------------------------------------------------------------------- the walk
def _model_of(annotation):
    """The BaseModel class inside an annotation (Optional, Union, Annotated), if any."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _model_of(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        for a in typing.get_args(annotation):
            m = _model_of(a)
            if m is not None:
                return m
        return None
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def _list_model(annotation):
    """The BaseModel of ``list[Model]`` (inside Annotated), if any."""
    if typing.get_origin(annotation) is Annotated:
        return _list_model(typing.get_args(annotation)[0])
    if typing.get_origin(annotation) is list:
        (arg,) = typing.get_args(annotation) or (None,)
        return _model_of(arg)
    return None


def field_infos(model=Machine, prefix: str = "") -> dict[str, FieldInfo]:
    """Every dotted path of ``model`` -> its FieldInfo: the leaves and the sub-models
    (a study may set a whole sub-tree, ``axes.z.drive``, with a mapping); lists of
    sub-models are one entry, without their items."""
    out = {}
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        out[path] = info
        sub = _model_of(info.annotation)
        if sub is not None:
            out.update(field_infos(sub, path + "."))
    return out


def _metadata(info: FieldInfo) -> list:
    """The field's metadata, with that of Annotated types inside its (optional) union."""
    meta = list(info.metadata)

    def collect(a):
        if typing.get_origin(a) is Annotated:
            for m in typing.get_args(a)[1:]:
                meta.extend(m.metadata if isinstance(m, FieldInfo) else [m])
        elif typing.get_origin(a) in (typing.Union, types.UnionType):
            for b in typing.get_args(a):
                collect(b)

    collect(info.annotation)
    return meta


def unit_tag(info: FieldInfo) -> UnitTag | None:
    """The field's :class:`UnitTag` (its SI unit and whether Hz <-> rad/s convert), if any."""
    return next((m for m in _metadata(info) if isinstance(m, UnitTag)), None)


def _bounds(meta: list) -> dict[str, float]:
    """gt/ge/lt/le of a field's metadata (its UnitTag's first)."""
    tag = next((m for m in meta if isinstance(m, UnitTag)), None)
    out = dict(tag.bounds) if tag is not None else {}
    for m in meta:
        for k in ("gt", "ge", "lt", "le"):
            v = getattr(m, k, None)
            if v is not None and not isinstance(m, UnitTag):
                out.setdefault(k, float(v))
    return {k: float(v) for k, v in out.items()}


def _base(annotation):
    """(base type, Literal values or (), optional) of a leaf annotation."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _base(typing.get_args(annotation)[0])
    if origin is Literal:
        return str, typing.get_args(annotation), False
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        optional = len(args) < len(typing.get_args(annotation))
        base, lits, _ = _base(args[0])
        return base, lits, optional
    return annotation, (), False


def _axis_rest(path: str) -> str | None:
    """``screw.lead`` of ``axes.z.screw.lead``; None for a path outside the axes."""
    parts = path.split(".")
    if len(parts) > 2 and parts[0] == "axes" and parts[1] in AXES:
        return ".".join(parts[2:])
    return None


def _matches(rest: str, prefixes) -> bool:
    return any(rest == p or (p.endswith(".") and rest.startswith(p)) for p in prefixes)


def _why_not_fitted(path: str) -> str:
    rest = _axis_rest(path)
    if rest is None:
        if path.startswith("tuning."):
            return "a tuning limit, not a physical parameter"
        return "not a design quantity"
    if _matches(rest, FITTED):
        return ""
    return next(why for prefix, why in NOT_FITTED if rest.startswith(prefix))


def _entry(path: str, info: FieldInfo) -> FieldPath:
    meta = _metadata(info)
    tag = next((m for m in meta if isinstance(m, UnitTag)), None)
    base, literals, optional = _base(info.annotation)
    b = _bounds(meta)
    rest = _axis_rest(path) or ""
    series = SERIES.get(rest)
    if literals:
        kind, choices = "choice", literals
    elif base is bool:
        kind, choices = "choice", (False, True)
    elif base is int:
        kind, choices = "integer", ()
    elif base is float:
        kind, choices = ("series" if series is not None else "continuous"), ()
    else:
        kind, choices = "text", ()
    why = (
        _why_not_fitted(path) if kind in ("continuous", "series") else ("not a continuous quantity")
    )
    advised = path not in NOT_DESIGN and not any(fnmatch.fnmatchcase(path, g) for g in REQUIREMENTS)
    default = None if info.is_required() else info.get_default(call_default_factory=True)
    lo = b.get("gt", b.get("ge"))
    hi = b.get("lt", b.get("le"))
    desc = info.description or ""
    return FieldPath(
        path=path,
        unit=tag.unit if tag is not None else "",
        kind=kind,
        description=desc,
        lower=lo,
        upper=hi,
        lower_open="gt" in b,
        upper_open="lt" in b,
        rotation=bool(tag.rotation) if tag is not None else False,
        optional=optional,
        default=default if not isinstance(default, BaseModel | list) else None,
        choices=tuple(choices),
        series=series,
        fitted=not why,
        not_fitted=why,
        advised=advised,
        toleranced=not why,
        tolerance=TOLERANCES.get(rest),
        tag=tag,
        info=info,
    )


def _controller_entry(path: str, info: FieldInfo) -> FieldPath:
    return FieldPath(
        path=path,
        unit="",
        kind="choice",
        description="auto (the tuner's gains) or given gains (kxp, kvp, tn)",
        default=info.default,
        choices=("auto", "gains"),
        not_fitted="not a continuous quantity",
        info=info,
    )


def _build(model, prefix: str) -> Iterator[FieldPath]:
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        sub = _model_of(info.annotation)
        items = _list_model(info.annotation)
        if items is not None:
            yield from _build(items, path + ".*.")
        elif sub is not None:
            arms = typing.get_args(info.annotation)
            if any(typing.get_origin(a) is Literal for a in arms):
                yield _controller_entry(path, info)  # a sub-model or a named choice
            if sub.__name__ == "EffectsSpec":
                continue  # the effect registry's (module notes)
            yield from _build(sub, path + ".")
        else:
            yield _entry(path, info)


#: The catalogue, built from the models when this module is imported (a constant of the
#: code, as the models are: nothing a run does changes it).
CATALOGUE: Mapping[str, FieldPath] = types.MappingProxyType(
    {e.path: e for e in _build(Machine, "")}
)


def catalogue() -> Mapping[str, FieldPath]:
    """Every design field, path -> :class:`FieldPath`, in the models' order."""
    return CATALOGUE


def pattern(path: str) -> str:
    """``path`` with list indices as ``*`` (``axes.z.duty.steps.0.force`` ->
    ``axes.z.duty.steps.*.force``), the catalogue's key."""
    return ".".join("*" if p.isdigit() else p for p in path.split("."))


def find(path: str) -> FieldPath | None:
    """The entry of ``path`` (list indices allowed), or None."""
    return catalogue().get(pattern(path))


def shown_unit(path: str) -> str:
    """The SI unit of the field at ``path`` as reports show it (``"-"``: none)."""
    entry = find(path)
    return entry.unit if entry is not None and entry.unit else "-"


def close_matches(path: str, known=None, n: int = 3) -> list[str]:
    """Up to ``n`` known paths close to ``path``."""
    known = list(catalogue()) if known is None else list(known)
    return difflib.get_close_matches(path, known, n=n, cutoff=0.6)


def unknown(path: str, known=None, *, error: type[SlidesError] = ValidationError, **kw):
    """The one-line error of an unknown design field, naming close matches."""
    close = close_matches(path, known)
    hint = f"; close matches: {', '.join(close)}" if close else ""
    return error(f"unknown design field {path!r}{hint}", **kw)


def get(path: str, *, error: type[SlidesError] = ValidationError, **kw) -> FieldPath:
    """The entry of ``path``; an unknown path raises ``error`` (one line naming close
    matches; ``kw``: its ``source``/``field``).

    >>> get("axes.z.screw.lead").unit
    'm'
    >>> get("axes.z.screw.leed")
    Traceback (most recent call last):
    ...
    slides.errors.ValidationError: unknown design field 'axes.z.screw.leed'; close matches: \
axes.z.screw.lead, axes.x.screw.lead, axes.z.screw.length
    """
    entry = find(path)
    if entry is None:
        raise unknown(path, error=error, **kw)
    return entry


def select(glob: str | None = None, **flags) -> list[FieldPath]:
    """The entries whose path matches ``glob`` and whose attributes equal ``flags``
    (``select("axes.z.*", fitted=True)``)."""
    return [
        e
        for e in catalogue().values()
        if (glob is None or fnmatch.fnmatchcase(e.path, glob))
        and all(getattr(e, k) == v for k, v in flags.items())
    ]


def advised(path: str) -> bool:
    """Whether ``slides explain`` may suggest changing ``path`` (not a requirement)."""
    entry = find(path)
    if entry is not None:
        return entry.advised
    return not any(fnmatch.fnmatchcase(path, g) for g in REQUIREMENTS)


# --------------------------------------------------------------------------- values
def leaves(machine: BaseModel, prefix: str = "") -> Iterator[tuple[str, FieldInfo, Any]]:
    """The leaves of a validated design as it is: (path with list indices, FieldInfo,
    value). A sub-model is walked, a list of sub-models item by item; an unset optional
    sub-model, an empty list, ``controller: auto`` and the effects' parameter mappings
    are leaves of their own."""
    for name, info in type(machine).model_fields.items():
        v = getattr(machine, name)
        path = f"{prefix}{name}"
        if isinstance(v, BaseModel):
            yield from leaves(v, path + ".")
        elif isinstance(v, list | tuple) and v and all(isinstance(x, BaseModel) for x in v):
            for i, x in enumerate(v):
                yield from leaves(x, f"{path}.{i}.")
        else:
            yield path, info, v


_MISSING = object()


def value(design: BaseModel | Mapping, path: str, default: Any = None) -> Any:
    """The value at ``path`` of a Machine or of design data; ``default`` where the path
    is absent (an unset optional, ``controller: auto``, a key not written)."""
    node: Any = design
    for p in path.split("."):
        if isinstance(node, Mapping):
            node = node.get(p, _MISSING)
        elif isinstance(node, list | tuple):
            node = node[int(p)] if p.isdigit() and int(p) < len(node) else _MISSING
        elif isinstance(node, BaseModel):
            node = getattr(node, p, _MISSING)
        else:
            node = _MISSING
        if node is _MISSING:
            return default
    return node


def _own_path(data: dict, path: str) -> None:
    """Give ``data`` its own copy of every mapping (and list) on ``path``; the ones
    beside the path stay shared with the original (nothing here writes into them)."""
    node: Any = data
    for p in path.split(".")[:-1]:
        if isinstance(node, list):
            if not (p.isdigit() and int(p) < len(node)):
                return
            child = node[int(p)]
            key: Any = int(p)
        else:
            child = node.get(p)
            key = p
        if isinstance(child, dict):
            child = dict(child)
        elif isinstance(child, list):
            child = list(child)
        else:
            return  # _set puts a new mapping here
        node[key] = child
        node = child


def _set(data: dict, path: str, new: Any) -> None:
    """Set ``path`` in ``data`` (owned along the path): a mapping merges into a mapping
    (the rule of ``extends:``), anything else replaces, as a copy."""
    parts = path.split(".")
    node: Any = data
    for p in parts[:-1]:
        if isinstance(node, list):
            node = node[int(p)]
            continue
        nxt = node.get(p)
        if not isinstance(nxt, dict | list):  # absent, or a scalar such as controller: auto
            nxt = {}
            node[p] = nxt
        node = nxt
    last = parts[-1]
    if isinstance(node, list):
        node[int(last)] = copy.deepcopy(new)
        return
    old = node.get(last)
    if isinstance(new, dict) and isinstance(old, dict):
        node[last] = deep_merge(old, new)
    else:
        node[last] = copy.deepcopy(new)


def apply(
    design: BaseModel | Mapping, changes: Mapping[str, Any] | Iterable[tuple[str, Any]]
) -> dict:
    """New design data: ``design`` (a Machine, or its data) with ``changes`` (path ->
    value, or (path, value) pairs; set in order) set.

    A Machine is dumped first (SI numbers). Data is copied on write: only the mappings
    on the changed paths are copied, so a change costs what it changes, not a deep copy
    of the design, and ``design`` itself is never modified. A mapping value merges into
    the mapping at its path (``axes.z.drive: {dsc: true}`` keeps the clocks); a path
    through a scalar (``controller: auto``) replaces it with a new mapping. Paths are
    not checked here (:func:`get` checks them; the model validates the result).

    >>> base = {"axes": {"z": {"drive": {"dsc": False, "speed_clock": 8000.0}}}}
    >>> apply(base, {"axes.z.drive": {"dsc": True}})["axes"]["z"]["drive"]
    {'dsc': True, 'speed_clock': 8000.0}
    >>> base["axes"]["z"]["drive"]["dsc"]
    False
    """
    data = design.model_dump() if isinstance(design, BaseModel) else dict(design)
    fresh = isinstance(design, BaseModel)
    pairs = changes.items() if isinstance(changes, Mapping) else changes
    for path, new in pairs:
        if not fresh:
            _own_path(data, path)
        _set(data, path, new)
    return data


def with_changes(machine: Machine, changes: Mapping[str, Any]) -> Machine:
    """``machine`` with ``changes`` (path -> SI value) set, validated by the model
    (pydantic's error on a bad value; the effects' names are not checked here)."""
    return Machine.model_validate(apply(machine, changes))


# --------------------------------------------------------------------------- rendering
def _num(x: float | None) -> str:
    return "" if x is None else f"{x:g}"


def markdown_table(glob: str | None = "axes.z.*") -> str:
    """The catalogue as a markdown table (the docs include it, generated), one row per
    field matching ``glob`` (default: the z axis; the x axis has the same fields)."""
    rows = [
        "| field | unit | kind | bounds | series / choices | fitted | advised | tolerance |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for e in select(glob):
        lo, hi = _num(e.lower), _num(e.upper)
        bounds = (
            f"{'(' if e.lower_open else '['}{lo}, {hi}{')' if e.upper_open else ']'}"
            if (lo or hi)
            else ""
        )
        if e.series is not None:
            vals = ", ".join(f"{v:g}" for v in e.series.values)
            of = f" x {e.series.relative_to}" if e.series.relative_to else ""
            steps = f"{vals}{of} ({e.series.source})"
        elif e.choices:
            steps = ", ".join(str(c).lower() if isinstance(c, bool) else str(c) for c in e.choices)
        else:
            steps = ""
        tol = "none"
        if e.tolerance is not None:
            t = e.tolerance
            tol = f"{t.low:+.3g} / {t.high:+.3g}{' (relative)' if t.relative else ''} ({t.source})"
        rows.append(
            f"| `{e.path}` | {e.unit or '-'} | {e.kind} | {bounds} | {steps} | "
            f"{'yes' if e.fitted else 'no'} | {'yes' if e.advised else 'no'} | {tol} |"
        )
    return "\n".join(rows) + "\n"


def json_schema_extra(model, schema: dict) -> dict:
    """``schema`` (pydantic's JSON schema of ``model``) with each catalogue field's
    ``x-kind``, ``x-unit`` and ``x-series`` (values and source), and the catalogue's
    choices as ``x-choices``; validation keywords are not touched."""
    defs = schema.get("$defs", {})
    seen: set[tuple[str, str]] = set()

    def node_of(ref_schema: dict) -> dict | None:
        for s in [ref_schema, *ref_schema.get("anyOf", ()), *ref_schema.get("allOf", ())]:
            ref = s.get("$ref", "") if isinstance(s, dict) else ""
            if ref.startswith("#/$defs/"):
                return defs.get(ref.rsplit("/", 1)[1])
        return None

    def visit(model_cls, node: dict, prefix: str) -> None:
        props = node.get("properties", {})
        for name, info in model_cls.model_fields.items():
            path = f"{prefix}{name}"
            prop = props.get(name)
            if prop is None:
                continue
            items = _list_model(info.annotation)
            sub = items or _model_of(info.annotation)
            if sub is not None:
                target = node_of(prop.get("items", prop) if items else prop)
                if target is not None and sub.__name__ != "EffectsSpec":
                    visit(sub, target, path + (".*." if items else "."))
            entry = find(path)
            if entry is None or (node.get("title", ""), name) in seen:
                continue
            seen.add((node.get("title", ""), name))
            prop["x-kind"] = entry.kind
            if entry.unit:
                prop["x-unit"] = entry.unit
            if entry.series is not None:
                prop["x-series"] = {
                    "values": list(entry.series.values),
                    "source": entry.series.source,
                    **(
                        {"relative_to": entry.series.relative_to}
                        if entry.series.relative_to
                        else {}
                    ),
                }
            if entry.tolerance is not None:
                prop["x-tolerance"] = {
                    "low": entry.tolerance.low,
                    "high": entry.tolerance.high,
                    "relative": entry.tolerance.relative,
                    "source": entry.tolerance.source,
                }

    visit(model, schema, "")
    return schema


__all__ = [
    "CLOCK_PAIRS",
    "FITTED",
    "REQUIREMENTS",
    "FieldPath",
    "Series",
    "Tolerance",
    "advised",
    "apply",
    "catalogue",
    "field_infos",
    "find",
    "get",
    "json_schema_extra",
    "leaves",
    "markdown_table",
    "pattern",
    "select",
    "unit_tag",
    "value",
    "with_changes",
]
