"""``axial_stiffness.nut_position.v1``: the screw's axial stiffness from the nut position.

Source: a thrust load at the nut stretches only the screw between the nut and the
axially fixed bearing, so EA / span replaces thesis Table 2.3's EA / effective_length
(fixed-free, fixed-supported, supported-supported: span = thrust bearing -> nut); see
:func:`slides.physics.nut_position.screw_stiffness_at_nut`. The chain k (side plate,
bearings, screw, nut in series, §2.2) is recomputed; the nut damping c stays
proportional to the unchanged nut stiffness (ch. 4 assumption 4). A fixed-fixed screw
(a thrust bearing at each end) has each end's bearing and housing in series with its
own span, the two in parallel, then the nut
(:func:`slides.physics.nut_position.thrust_ends_stiffness`, the ball-screw catalogues'
axial-rigidity formulas): the drive end's is the design's side plate and bearings, the
far end's ``far_end_stiffness`` (unset: the same as the drive end's).

A diagnosis tries the other support arrangement as a unit of its own
(:func:`alternatives`): thrust at both ends where the design takes it at one, at one
end where the design says fixed-fixed. The measured FRFs tell these apart (the
compliance of the span is linear in the nut position with one thrust end, a parabola
with two); they cannot tell fixed-free, fixed-supported and supported-supported apart
(the same axial chain: those differ in critical speed and buckling, not in the FRF),
nor which end takes the thrust once the nut's travel per slide travel is fitted (a
span growing towards the motor is a thrust bearing at the far end, or a nut moving the
other way). A far-end bearing holds the screw axially, not in torsion: a rolling thrust
bearing's friction torque is no torsional restraint, so the torsional model keeps the
screw's far end free whatever the supports.

Evidence: thesis Appendix A, the z axial mode at 121 / 129 / 145 Hz for the z slide at
160 / 288 / 480 mm (tests/effects/test_axial_stiffness.py reproduces the trend with
one parameter, the span at z = 0).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from slides.effects.base import Alternative, AxisContext, AxisParams, Effect
from slides.errors import EffectError
from slides.model.units import quantity
from slides.physics import nut_position as nutp
from slides.physics import screw
from slides.plant.mechanics import AxisMechanics

Supports = Literal["fixed-free", "fixed-supported", "fixed-fixed", "supported-supported"]


class Params(AxisParams):
    # Distance of the nut from the screw's driven (motor) end; None: where the span equals
    # the design's effective_length (the design's k unchanged; mid-screw for fixed-fixed).
    # Checked against the screw length when applied (the span must stay > 0).
    nut_position: Annotated[
        Annotated[quantity("m"), Field(ge=0.0, le=20.0)] | None,
        Field(
            description="distance of the nut from the screw's driven (motor) end; unset: where "
            "the span equals the design's effective_length"
        ),
    ] = None
    # How far the nut moves per unit of slide travel, d(nut_position)/d(slide position):
    # -1 when the slide coordinate grows towards the motor end (the Hembrug z axis,
    # Appendix A), +1 the other way; None: the comparison's nut_direction (-1 by default).
    # An effective value between lets a fit infer the direction from the data; 0 keeps
    # the span fixed (the effect's "off" state at the default nut position).
    nut_rate: Annotated[
        Annotated[float, Field(ge=-2.0, le=2.0)] | None,
        Field(
            description="nut travel per slide travel, d(nut_position) / d(slide position): -1 "
            "when the slide coordinate grows towards the motor end (Hembrug z, Appendix A), +1 "
            "the other way; unset: the comparison's nut_direction"
        ),
    ] = None
    # The end whose bearing takes the thrust: the nut moving away from it softens the axis.
    fixed_end: Annotated[
        Literal["motor_end", "far_end"],
        Field(
            description="the end whose bearing takes the thrust (the nut moving away from it "
            "softens the axis)"
        ),
    ] = "motor_end"
    # Design values, read from the axis design; given here they override it (and stand
    # in for it when a hook runs without a design). 20 m bounds any machine-tool screw.
    supports: Annotated[
        Supports | None, Field(description="screw supports; unset: the axis design's")
    ] = None
    screw_length: Annotated[
        Annotated[quantity("m"), Field(gt=0.0, le=20.0)] | None,
        Field(description="screw length; unset: the axis design's"),
    ] = None
    effective_length: Annotated[
        Annotated[quantity("m"), Field(gt=0.0, le=20.0)] | None,
        Field(description="span of the design's EA/L; unset: the axis design's"),
    ] = None
    # The far end's thrust bearing with its housing in series, of a fixed-fixed screw
    # only. 0 is no thrust taken there (the one-end chain, the diagnosis's null of the
    # fixed-fixed alternative); 2e10 N/m is ten times a stiff preloaded support-bearing
    # set for a 32-50 mm screw (catalogue axial rigidity 0.5-2 kN/um, NSK BSBD / THK
    # support units), beyond which the bearing is rigid next to any screw span.
    far_end_stiffness: Annotated[
        Annotated[quantity("N/m"), Field(ge=0.0, le=2e10)] | None,
        Field(
            description="axial stiffness of the far end's thrust bearing and its housing in "
            "series (supports fixed-fixed only); unset: equal to the drive end's (side plate "
            "and bearings in series)"
        ),
    ] = None


def _design(p: Params, axis):
    s = None if axis is None else axis.screw
    out = {
        "screw_length": p.screw_length or (s.length if s else None),
        "effective_length": p.effective_length or (s.effective_length if s else None),
        "supports": p.supports or (s.supports if s else None),
    }
    missing = [k for k, v in out.items() if v is None]
    if missing:
        raise EffectError(
            f"needs {', '.join(missing)}: give them in params or the axis design",
            field=f"effects.axial_stiffness.params.{missing[0]}",
        )
    return out["screw_length"], out["effective_length"], out["supports"]


def default_nut_position(screw_length, effective_length, supports, fixed_end) -> float:
    """The nut position [m] whose span reproduces the design's EA / effective_length."""
    if supports == "fixed-fixed":
        return screw_length / 2
    return effective_length if fixed_end == "motor_end" else screw_length - effective_length


def mechanics(ctx: AxisContext, mech: AxisMechanics, params: Params) -> AxisMechanics:
    """Mechanics hook: ``mech`` with k_screw and k from the nut position (and that position).

    The screw's length, effective length and supports come from ``ctx.axis`` unless
    ``params`` gives them.
    """
    p = params
    length, l_eff, supports = _design(p, ctx.axis)
    a = p.nut_position
    if a is None:
        a = default_nut_position(length, l_eff, supports, p.fixed_end)
    span = float(nutp.screw_span(a, length, p.fixed_end))
    # A span beyond the design's screw length is accepted as an effective value (a
    # measured axis may want it when the design's screw length is wrong; a diagnosis
    # reports the suspect field); the fixed-fixed screw needs the nut between its ends.
    inside = 0.0 < a < length if supports == "fixed-fixed" else span > 0.0
    if not inside:
        raise EffectError(
            f"nut position {a:g} m leaves no screw between the nut and the fixed bearing "
            f"(screw {length:g} m, fixed bearing at the {p.fixed_end.replace('_', ' ')})",
            field="effects.axial_stiffness.params.nut_position",
        )
    ea = mech.k_screw * l_eff  # E A of the design's screw
    k_screw = float(nutp.screw_stiffness_at_nut(ea, a, length, supports, p.fixed_end))
    if supports == "fixed-fixed":  # each end's bearing in series with its own span
        drive_end = screw.series_stiffness(mech.k_side_plate, mech.k_bearings)
        frame = nutp.thrust_ends_stiffness(
            ea,
            a,
            length,
            supports,
            support_stiffness=drive_end,
            far_support_stiffness=p.far_end_stiffness,
        )
        k = float(screw.series_stiffness(frame, mech.k_nut))
    else:
        if p.far_end_stiffness is not None:
            raise EffectError(
                f"far_end_stiffness is the far thrust bearing of a fixed-fixed screw; "
                f"supports {supports} take the thrust at one end",
                field="effects.axial_stiffness.params.far_end_stiffness",
            )
        k = float(screw.series_stiffness(mech.k_side_plate, mech.k_bearings, k_screw, mech.k_nut))
    return replace(mech, k_screw=k_screw, k=k, nut_position=float(a), screw_span=span)


#: One thrust end: the arrangement an alternative names (fixed-free and
#: supported-supported have the same axial chain; the FRF cannot tell them apart).
ONE_END = "fixed-supported"


def alternatives(axis) -> tuple[Alternative, ...]:
    """The support arrangement a diagnosis tries besides the design's (:attr:`Effect.alternatives`).

    A design with one thrust end: the screw held at both ends (``supports: fixed-fixed``),
    fitted with the far end's bearing stiffness from the drive end's; its null (no thrust
    at the far end, the nut where the span is the design's: :attr:`Effect.nulls`) is the
    design's model. A fixed-fixed design:
    one thrust end at the driven end. Which end takes the thrust is no alternative: with
    the nut's travel per slide travel fitted, a thrust bearing at the far end is the same
    family of spans as one at the motor (module docstring).
    """
    if axis is None:
        return ()
    s = axis.screw
    if s.supports == "fixed-fixed":
        return (
            Alternative.of(
                {"supports": ONE_END},
                "the screw behaves as held axially at one end only: supports "
                f"{ONE_END} (or fixed-free / supported-supported: the same axial chain, "
                "a different critical speed and buckling load)",
                fit=(("nut_position", "nut_rate"),),
                nulls={"nut_position": s.effective_length},
            ),
        )
    drive_end = float(screw.series_stiffness(axis.stiffness.side_plate, axis.stiffness.bearings))
    return (
        Alternative.of(
            {"supports": "fixed-fixed"},
            "the screw behaves as held at both ends: supports fixed-fixed (a thrust bearing "
            "at each end, the two spans in parallel)",
            fit=(("nut_position", "nut_rate", "far_end_stiffness"),),
            starts={"far_end_stiffness": drive_end},
        ),
    )


def suspects(axis, values: dict, positions) -> list[tuple[str, str]]:
    """Design fields a fitted span calls into question (:attr:`Effect.suspects`)."""
    a0 = values.get("nut_position")
    if axis is None or a0 is None:
        return []
    rate = values.get("nut_rate", -1.0)
    length = axis.screw.length
    p = np.asarray(positions, float)
    spans = a0 + rate * (p if p.size else np.zeros(1))
    out = []
    if spans.max() > 1.02 * length:
        j = int(np.argmax(spans))
        out.append(
            (
                "screw.length",
                f"the data want a bearing-to-nut span of {spans[j]:.3g} m at slide position "
                f"{p[j] * 1e3 if p.size else 0:.0f} mm but the design says the screw is "
                f"{length:.3g} m long: check screw.length (and screw.effective_length "
                f"{axis.screw.effective_length:.3g} m)",
            )
        )
    if "nut_rate" in values and abs(abs(rate) - 1.0) > 0.3:
        out.append(
            (
                "screw.supports",
                f"the span changes by {rate:+.2f} m per m of slide travel where a nut moving "
                "with the slide gives +-1: part of the axial compliance does not move with "
                "the nut; check the chain stiffness (stiffness.side_plate, stiffness.bearings) "
                "and the measured slide positions",
            )
        )
    return out


EFFECT = Effect(
    name="axial_stiffness.nut_position.v1",
    slot="axial_stiffness",
    params=Params,
    source=(
        "screw axial stiffness EA / span with the span from the thrust bearing to the nut, "
        "in series with side plate, bearings and nut (thesis §2.2; fixed-fixed: each end's "
        "bearing in series with its own span, the two in parallel, ball-screw catalogues' "
        "axial rigidity, Altintas et al. CIRP Annals 2011); replaces Table 2.3's fixed "
        "effective length"
    ),
    signature=(
        "axial resonance/anti-resonance (eq. 1.33/1.34) moving with slide position, e.g. "
        "the z mode at 121/129/145 Hz for z = 160/288/480 mm (Appendix A), where the "
        "two-mass model has one fixed frequency"
    ),
    mechanics=mechanics,
    needs=(
        "screw.length",
        "screw.effective_length",
        "screw.supports",
        "screw.diameter",
        "screw.root_diameter",
        "screw.material.youngs_modulus",
        "stiffness",
    ),
    fit=(("nut_position", "nut_rate"),),
    essential=("nut_rate", "far_end_stiffness"),
    suspects=suspects,
    nulls=lambda axis: (
        {}
        if axis is None
        else {
            "nut_position": default_nut_position(
                axis.screw.length, axis.screw.effective_length, axis.screw.supports, "motor_end"
            ),
            "nut_rate": 0.0,
            # no thrust at the far end: the one-end chain of the design (the null of the
            # fixed-fixed alternative, :func:`alternatives`)
            **({} if axis.screw.supports == "fixed-fixed" else {"far_end_stiffness": 0.0}),
        }
    ),
    alternatives=alternatives,
    module=__name__,
)
