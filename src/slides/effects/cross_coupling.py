"""``cross_coupling.other_axis.v1``: the other slide's axial mode in this axis's responses.

Source: thesis §3.5, fig. 3.22. The other axis's axial mode (its two-mass drive of §1.7)
is coupled to this axis's slide inertially through the direction cosine ``kappa`` [-]
(:mod:`slides.physics.cross_axis`), on substructure B of eq. 2.5; with ``kappa = 0``
every transfer is the uncoupled axis's. The other axis's mode comes from the hook's
context (:func:`other_axis_mode`). The model: ``docs/cross-coupling.md``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Annotated, Literal

from pydantic import Field

from slides.effects.base import AxisContext, AxisParams, Effect
from slides.errors import EffectError
from slides.model.units import quantity
from slides.physics import drive
from slides.plant.mechanics import AxisMechanics
from slides.plant.spec import CrossAxisSpec, DriveSpec

_OTHER = {"z": "x", "x": "z"}
_MODE = ("other_frequency", "other_damping_ratio", "other_mass")


class Params(AxisParams):
    # Direction cosine between the other slide's axial motion and this feed. 0: the axes
    # are independent (the thesis's model); 0.5 would be a 30 deg skew, far beyond any
    # assembly error or structural compliance of a cross-slide.
    coupling: Annotated[
        float,
        Field(
            ge=-0.5,
            le=0.5,
            description="direction cosine between the other slide's axial motion and this feed; "
            "0: independent axes (the thesis's model)",
        ),
    ] = 0.05
    # The other axis's axial mode; None: from the other axis's mechanics (the hook's
    # context, other_axis_mode). Its locked-rotor frequency sqrt(k / m2) (eq. 2.1): 20 Hz - 2 kHz covers any
    # ball-screw axial mode.
    other_frequency: Annotated[
        Annotated[quantity("Hz"), Field(ge=20.0, le=2000.0)] | None,
        Field(
            description="the other axis's locked-rotor axial mode sqrt(k / m2) (eq. 2.1); unset: "
            "from its mechanics"
        ),
    ] = None
    # c / (2 sqrt(k m2)): 0.05 with Table 2.3's x values; 0.5 bounds a fit.
    other_damping_ratio: Annotated[
        Annotated[float, Field(ge=0.0, le=0.5)] | None,
        Field(
            description="the other axis's axial damping ratio c / (2 sqrt(k m2)); unset: from its "
            "mechanics"
        ),
    ] = None
    # The other axis's translating mass m2 (eq. 2.7): 1 kg to 10 t.
    other_mass: Annotated[
        Annotated[quantity("kg"), Field(ge=1.0, le=1e4)] | None,
        Field(
            description="the other axis's translating mass m2 (eq. 2.7); unset: from its mechanics"
        ),
    ] = None
    # "locked": the other rotor held by its control (D = m2 s^2 + c s + k; the screw as a
    # spring, as in the FE model of §2.1); "free": a free rotor (the two-mass mode, eq.
    # 1.33), valid above the other axis's speed-loop bandwidth.
    rotor: Annotated[
        Literal["locked", "free"],
        Field(
            description="locked: the other rotor held by its control; free: a free rotor (the "
            "two-mass mode, eq. 1.33), valid above the other axis's speed-loop "
            "bandwidth"
        ),
    ] = "locked"
    # The other axis's m1 (eq. 1.31) for rotor: free; Table 2.3 has 1.2e3-1.5e3 kg.
    other_rotary_mass: Annotated[
        Annotated[quantity("kg"), Field(ge=1.0, le=1e6)] | None,
        Field(
            description="the other axis's equivalent rotary mass m1 (eq. 1.31), for rotor: free; "
            "unset: from its mechanics"
        ),
    ] = None
    # The slide that rides on the other and carries the tool (the Hembrug: x on z, as
    # slides.model.design.Machine has it).
    upper_axis: Annotated[
        Literal["x", "z"],
        Field(
            description="the slide that rides on the other and carries the tool (the Hembrug: x "
            "on z)"
        ),
    ] = "x"


def other_axis_mode(mech: AxisMechanics) -> dict[str, float]:
    """The other axis's axial mode from its mechanics: values for :class:`Params`.

    Returns
    -------
    dict
        ``other_frequency`` [Hz] (locked rotor, sqrt(k / m2) / 2 pi, eq. 2.1),
        ``other_damping_ratio`` [-] (c / (2 sqrt(k m2))), ``other_mass`` [kg] (m2) and
        ``other_rotary_mass`` [kg] (m1, eq. 1.31).
    """
    return {
        "other_frequency": float(drive.locked_rotor_frequency(mech.k, mech.m2)),
        "other_damping_ratio": mech.c / (2 * math.sqrt(mech.k * mech.m2)),
        "other_mass": mech.m2,
        "other_rotary_mass": mech.m1,
    }


def cross_axis_spec(
    p: Params, spec: DriveSpec, axis_name: str, other: AxisMechanics | None = None
) -> CrossAxisSpec:
    """Resolve ``p`` (one axis) into a :class:`~slides.plant.spec.CrossAxisSpec`.

    Mode values missing from ``p`` come from ``other``, the other axis's mechanics
    (:func:`other_axis_mode`); without it they must be in ``p``.
    """
    vals = {k: getattr(p, k) for k in (*_MODE, "other_rotary_mass")}
    want = list(_MODE) + (["other_rotary_mass"] if p.rotor == "free" else [])
    missing = [k for k in want if vals[k] is None]
    if missing and other is not None:
        derived = other_axis_mode(other)
        vals.update({k: derived[k] for k in missing})
        missing = []
    if missing:
        raise EffectError(
            f"needs the {_OTHER[axis_name]} axis's axial mode: give {', '.join(missing)}, or "
            "the other axis's mechanics in the hook's context (the pipeline passes them; "
            f"slides.pipeline.other_axis_params(machine, {axis_name!r}) computes the values)",
            field=f"effects.cross_coupling.params.{missing[0]}",
        )
    m2o = vals["other_mass"]
    w = 2 * math.pi * vals["other_frequency"]
    upper = axis_name == p.upper_axis
    if upper and m2o <= spec.m2:
        raise EffectError(
            f"other_mass {m2o:g} kg: the {_OTHER[axis_name]} slide carries this one "
            f"({spec.m2:g} kg), so its translating mass must be larger",
            field="effects.cross_coupling.params.other_mass",
        )
    if not upper and m2o >= spec.m2b:
        raise EffectError(
            f"other_mass {m2o:g} kg: this slide carries the {_OTHER[axis_name]} slide, so "
            f"its mass {spec.m2b:g} kg (masses.slide) must be larger",
            field="effects.cross_coupling.params.other_mass",
        )
    coupling_mass = spec.m2 if upper else m2o
    return CrossAxisSpec(
        direction=_OTHER[axis_name],
        coupling=p.coupling,
        coupling_mass=coupling_mass,
        mass=m2o,
        stiffness=m2o * w * w,
        damping=2 * vals["other_damping_ratio"] * w * m2o,
        rotary_mass=vals["other_rotary_mass"] if p.rotor == "free" else None,
    )


def structure(ctx: AxisContext, spec: DriveSpec, params: Params) -> DriveSpec:
    """Structure hook: ``spec`` with the other axis's axial mode coupled to the slide.

    The mode comes from ``params`` or the other axis's mechanics in ``ctx``.
    """
    other = ctx.mechanics.get(ctx.other)
    return replace(spec, cross=cross_axis_spec(params, spec, ctx.name, other))


EFFECT = Effect(
    name="cross_coupling.other_axis.v1",
    slot="cross_coupling",
    reads_other_axis=True,
    params=Params,
    source=(
        "the other axis's two-mass axial mode (thesis §1.7, eq. 2.1/1.33, from its own "
        "design) coupled inertially to this axis's slide by a direction-cosine factor, in "
        "substructure B of eq. 2.5; evidence thesis §3.5 fig. 3.22 (x axial mode in the z "
        "load-side response above 200 Hz)"
    ),
    signature=(
        "a resonance at the other axis's axial frequency in this axis's responses: at the "
        "tool along the other axis (exciting z, the tool moves in x near 200 Hz), and a "
        "small anti-resonance/resonance pair there in the motor, encoder and feed-direction "
        "tool FRFs and the load-side disturbance response (fig. 3.22)"
    ),
    structure=structure,
    needs=(
        "masses.slide",
        "masses.nut",
        "<other axis>.masses",
        "<other axis>.stiffness",
        "<other axis>.screw",
        "<other axis>.motor",
    ),
    fit=(("coupling",),),
    nulls=lambda axis: {"coupling": 0.0},
    module=__name__,
)
