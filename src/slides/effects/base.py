"""What an effect is: a named, versioned, switchable piece of physics for one slot."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, model_validator
from pydantic import ValidationError as PydanticValidationError

from slides.errors import EffectError


class NoParams(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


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
        Where the equations come from.
    signature : str
        The residual it explains when it is missing (used by diagnosis).
    mechanics, plant, loop : callable or None
        Hooks: ``mechanics(axis_name, mech, params, *, axis) -> mech``;
        ``plant(axis_name, plant, params, mech, *, axis) -> plant``;
        ``loop(axis_name, blocks, params) -> blocks``. ``axis`` (the axis design) and
        ``machine`` are passed only to hooks that declare them (see :func:`call_hook`).
    needs : tuple of str
        Design fields the effect reads.
    """

    name: str
    slot: str
    params: type[BaseModel] = NoParams
    source: str = ""
    signature: str = ""
    mechanics: Callable | None = None
    plant: Callable | None = None
    loop: Callable | None = None
    needs: tuple[str, ...] = field(default_factory=tuple)

    def validate_params(self, raw: dict[str, Any]) -> BaseModel:
        try:
            return self.params.model_validate(raw or {})
        except PydanticValidationError as exc:
            err = exc.errors()[0]
            loc = ".".join(str(p) for p in err["loc"])
            raise EffectError(
                f"{err['msg']}", field=f"effects.{self.slot}.params.{loc}".rstrip(".")
            ) from None


def call_hook(hook, *args, axis, **context):
    """Call an effect hook, passing ``axis=`` and each ``context`` keyword (e.g. the
    ``machine``) only if the hook declares it, so effects written against the shorter
    signature keep working."""
    try:
        params = inspect.signature(hook).parameters
    except (TypeError, ValueError):
        params = {}
    kwargs = {k: v for k, v in {"axis": axis, **context}.items() if k in params}
    return hook(*args, **kwargs)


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

    axes: tuple[AxisName, ...] = ("z", "x")
    z: dict[str, Any] = {}
    x: dict[str, Any] = {}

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
