"""What an effect is: a named, versioned, switchable piece of physics for one slot."""

from __future__ import annotations

import importlib
import inspect
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator
from pydantic import ValidationError as PydanticValidationError

from slides.errors import EffectError

#: What an effect may need in measured data to be diagnosable (:attr:`Effect.data_needs`);
#: :mod:`slides.compare.diagnose.rules` says how each one is checked.
DATA_NEEDS: dict[str, str] = {
    "tool": "a tool FRF or tool peak (a tool-side mode shows mainly at the tool)",
    "setpoint": "an FRF from a current, speed or position setpoint (the current loop)",
    "drive_sensor": "a signal of the drive's encoders (measurement delays)",
}


class NoParams(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


@dataclass(frozen=True)
class AxisContext:
    """What a hook knows besides the thing it edits: which axis, its design, the machine.

    Attributes
    ----------
    name : {"z", "x"}
        The axis the hook acts on.
    axis : slides.model.design.Axis or None
        Its design (None when a hook is run on bare mechanics, e.g. in a test).
    machine : slides.model.design.Machine or None
        The whole design.
    mechanics : dict
        ``{axis name: AxisMechanics}`` of the axes after the mechanics hooks (empty while
        the mechanics hooks themselves run); the other axis's is how an effect reads it.
    """

    name: str
    axis: Any = None
    machine: Any = None
    mechanics: dict = field(default_factory=dict)

    @property
    def other(self) -> str:
        """The other axis's name."""
        return "x" if self.name == "z" else "z"


@dataclass(frozen=True)
class Alternative:
    """A discrete alternative to the design that a diagnosis tries as a unit of its own
    (:attr:`Effect.alternatives`): the screw held at both ends where the design says one.

    Attributes
    ----------
    items : tuple of (str, value)
        The settings, parameter values held (never fitted) while the unit is on, e.g.
        ``(("supports", "fixed-fixed"),)``; :attr:`settings` as a mapping.
    text : str
        One sentence in the design's words, said where it is accepted ("the screw
        behaves as held at both ends: supports fixed-fixed").
    fit : tuple of tuple of str
        Its fit stages (empty: the effect's :attr:`Effect.fit`).
    nulls : tuple of (str, float)
        Null values where they differ from the effect's (:attr:`Effect.nulls`): where the
        alternative reproduces the design's model.
    starts : tuple of (str, float)
        Where a fit of it starts instead of its null (its null stays a scan point).
    """

    items: tuple[tuple[str, Any], ...]
    text: str = ""
    fit: tuple[tuple[str, ...], ...] = ()
    nulls: tuple[tuple[str, float], ...] = ()
    starts: tuple[tuple[str, float], ...] = ()

    @classmethod
    def of(cls, settings: Mapping[str, Any], text: str = "", **kw) -> Alternative:
        """An alternative from a settings mapping (``nulls``, ``starts``: mappings too)."""
        kw = {k: tuple(v.items()) if isinstance(v, Mapping) else v for k, v in kw.items()}
        return cls(tuple(settings.items()), text, **kw)

    @property
    def settings(self) -> dict[str, Any]:
        """The settings as a new dict (the alternative itself stays as it is)."""
        return dict(self.items)


@dataclass(frozen=True)
class Effect:
    """A registered effect.

    Attributes
    ----------
    name : str
        Versioned name, ``slot.model.vN`` (``none`` for a slot's null choice).
    slot : str
        The pipeline slot it fills.
    params : type[BaseModel]
        Frozen pydantic model of its parameters (SI, units accepted).
    source : str
        Where the equations come from: the thesis's equation or section, or the
        literature (author, year, journal).
    signature : str
        The residual it explains when it is missing (used by diagnosis).
    mechanics, structure, loop : callable or None
        Hooks, all ``hook(ctx, thing, params) -> thing`` with ``ctx`` an
        :class:`AxisContext` and ``params`` this axis's parameters (per-axis overrides
        merged; the pipeline calls a hook only for the axes the effect acts on):
        ``mechanics`` edits the :class:`~slides.plant.mechanics.AxisMechanics`,
        ``structure`` the :class:`~slides.plant.spec.DriveSpec`, ``loop`` the
        :class:`~slides.plant.loop.LoopBlocks`.
    needs : tuple of str
        Design fields the effect reads.
    fit : tuple of tuple of str
        What a diagnosis fits, in stages: the first tuple is the effect's core
        parameters, each later one adds parameters that real machines need where the
        nominal geometry is wrong (kept only when the data support them). Empty: the
        generic rule of :func:`slides.compare.parameters.fit_fields`.
    nulls : callable or None
        ``nulls(axis_design) -> {field: value}``: parameter values at which the effect
        changes nothing (its "off" state, inside the parameters' ranges). A fit starts
        from there and a parameter that returns there is dropped.
    fit_settings : dict
        Parameter values a diagnosis or calibration sets when it switches the effect on
        (e.g. a coarser discretisation that is accurate to well below measurement
        noise and several times cheaper to evaluate in a fit).
    essential : tuple of str
        Parameters without which a fitted unit is not this effect (the nut-position
        effect without its span rate is a constant change of the chain stiffness: a
        design value, not the effect).
    suspects : callable or None
        ``suspects(axis_design, values, positions) -> [(field, message), ...]``: design
        fields (dotted below the axis) that fitted effective ``values`` (``{field:
        value}``, SI) call into question, each with one sentence saying by how much;
        ``positions`` are the measured slide positions [m].
    data_needs : tuple of str
        What measured data must contain for a diagnosis to tell the effect at all, as
        names that :mod:`slides.compare.diagnose.rules` interprets (:data:`DATA_NEEDS`);
        empty: any data.
    not_this : callable or None
        ``not_this(params, outputs) -> str``: why fitted values are not this effect's
        physics ("" when they are), with ``params`` the axis's merged parameters (SI) and
        ``outputs`` the measured output quantities; a diagnosis does not accept a unit it
        contradicts (a slide's pitch seen at one sensor only is a local mode there).
    mode_seeds : callable or None
        ``mode_seeds(axis_design, frequency) -> [{field: value}, ...]``: parameter values
        that put the effect's mode at a residual mode's ``frequency`` [Hz] (where no
        parameter is a frequency, e.g. a torsional coupling's stiffness), scanned with
        the other scan points.
    reads_other_axis : bool
        Its hooks read the other axis (``AxisContext.mechanics`` of the other axis): a
        change there changes this effect's unit too (a diagnosis scans it again).
    scan_seeds : tuple of dict
        Parameter values a diagnosis's scan combines with each residual mode's frequency
        (``{field: value}``; the effect's frequency parameter is set to the mode's): where
        the effect's null hides its frequency (a pitch mode seen only through non-zero
        sensor offsets), the scan would not see the mode from the null. Empty: none.
    opt_in : str
        Non-empty: why a diagnosis tries the effect only when it is named (``--only``
        with its slot or name), not among every round's candidates.
    alternatives : callable or None
        ``alternatives(axis_design) -> (Alternative, ...)``: discrete alternatives to the
        design (another support arrangement of the screw) that a diagnosis tries as units
        of their own, each with its settings held and its continuous parameters fitted.
    module : str
        The module that defines it (``module=__name__``); its docstring is the effect's
        docs paragraph (:attr:`docs`) unless ``doc`` is given.
    doc : str
        The docs paragraph, when it is not the module docstring.
    """

    name: str
    slot: str
    params: type[BaseModel] = NoParams
    source: str = ""
    signature: str = ""
    mechanics: Callable | None = None
    structure: Callable | None = None
    loop: Callable | None = None
    needs: tuple[str, ...] = field(default_factory=tuple)
    fit: tuple[tuple[str, ...], ...] = ()
    nulls: Callable | None = None
    fit_settings: dict = field(default_factory=dict)
    essential: tuple[str, ...] = ()
    suspects: Callable | None = None
    data_needs: tuple[str, ...] = ()
    not_this: Callable | None = None
    mode_seeds: Callable | None = None
    reads_other_axis: bool = False
    scan_seeds: tuple[dict, ...] = ()
    opt_in: str = ""
    alternatives: Callable | None = None
    module: str = ""
    doc: str = ""

    def __post_init__(self):
        unknown = sorted(set(self.data_needs) - set(DATA_NEEDS))
        if unknown:
            raise EffectError(
                f"{self.name}: unknown data need {unknown[0]!r}; known: {', '.join(DATA_NEEDS)}"
            )

    @property
    def docs(self) -> str:
        """Its docs paragraph: :attr:`doc`, else its module's docstring ("" without one)."""
        if self.doc or not self.module:
            return inspect.cleandoc(self.doc)
        module = sys.modules.get(self.module) or importlib.import_module(self.module)
        return inspect.cleandoc(module.__doc__ or "")

    def null_values(self, axis=None) -> dict[str, float]:
        """:attr:`nulls` of ``axis`` (the axis design), ``{}`` when the effect has none."""
        return {} if self.nulls is None else dict(self.nulls(axis))

    def validate_params(self, raw: dict[str, Any]) -> BaseModel:
        try:
            return self.params.model_validate(raw or {})
        except PydanticValidationError as exc:
            err = exc.errors()[0]
            loc = ".".join(str(p) for p in err["loc"])
            raise EffectError(
                f"{err['msg']}", field=f"effects.{self.slot}.params.{loc}".rstrip(".")
            ) from None


AxisName = Literal["z", "x"]
_SCOPE = ("axes", "z", "x")


class AxisParams(BaseModel):
    """Parameters of an effect, the same for both axes unless overridden per axis.

    ``axes`` lists the axes the effect acts on; ``z`` and ``x`` hold per-axis overrides of
    any other field (with units), e.g. ``{coupling_stiffness: 20 kN*m/rad,
    x: {coupling_stiffness: 12 kN*m/rad}}``. :meth:`for_axis` returns the merged,
    validated parameters of one axis.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    axes: Annotated[tuple[AxisName, ...], Field(description="the axes the effect acts on")] = (
        "z",
        "x",
    )
    z: Annotated[
        dict[str, Any],
        Field(description="overrides of the other parameters on the z axis (with units)"),
    ] = {}
    x: Annotated[
        dict[str, Any],
        Field(description="overrides of the other parameters on the x axis (with units)"),
    ] = {}

    @model_validator(mode="after")
    def _overrides(self):
        for name in ("z", "x"):
            over = getattr(self, name)
            bad = sorted(set(over) & set(_SCOPE))
            if bad:
                raise ValueError(f"{name}: a per-axis override cannot set {', '.join(bad)}")
            if over:
                try:
                    self._merged(name)
                except PydanticValidationError as exc:
                    err = exc.errors()[0]
                    loc = ".".join([name, *(str(p) for p in err["loc"])])
                    msg = err["msg"].removeprefix("Value error, ")
                    raise ValueError(f"{loc}: {msg}") from None
        return self

    def _merged(self, name: str):
        data = self.model_dump(exclude=set(_SCOPE))
        data.update(getattr(self, name))
        return type(self).model_validate(data)

    def for_axis(self, name: str):
        """The parameters of axis ``name`` (overrides applied)."""
        return self._merged(name) if getattr(self, name) else self

    def applies(self, name: str) -> bool:
        """True when the effect acts on axis ``name``."""
        return name in self.axes
