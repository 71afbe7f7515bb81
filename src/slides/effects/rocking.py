"""``rocking.pitch.v1``: the slide pitching on its guideways, driven off its centre of mass.

The nut pushes the slide on the drive line, which on most machine tools lies below the
slide's centre of mass (the screw runs under the slide); the force's moment ``h_d F``
rocks the slide on the guideways' pitch stiffness. The slide is one rigid body of
translation ``x`` (its centre of mass) and pitch ``theta``, the equations Lagrange's
(thesis eq. 1.9-1.11, §1.3): ``m_s x'' = F``, ``J theta'' + c_theta theta' + k_theta
theta = h_d F``. The coupling is two-way: the nut's contact point moves ``x + h_d
theta``, so the pitch mode loads the drive back (the motor sees it, as an extra
compliance ``h_d^2 / (J s^2 + c_theta s + k_theta)`` at the nut), and every channel reads
the point it sits at: the linear scale ``x + h_s theta``, the tool ``x + h_t theta``
(Abbe's offset, Bryan 1979), the motor encoder only through the drive line. With the
drive line through the centre of mass and no sensor offsets the pitch is neither driven
nor seen, and the effect changes nothing; the thesis reports the x slide's centre of
gravity off the z drive line acting "as a pendulum" at the tool (§3.3.1).

It differs from ``hydrostatics.rigid_body.v1`` (slot ``hydrostatics``), which puts all
six rigid-body modes of the slide on its hydrostatic pads but one-way, seen at the tool
only: the drive is not loaded back and the motor and scale FRFs do not change. This
effect is the pitch alone, two-way, on any guideway (the moment stiffness of pads, roller
carriages or sliding ways), and it changes the drive's FRFs. Both may be on; the
hydrostatic set then still contains its own one-way pitch at the tool. The guides' feed
forces (friction, a pre-sliding spring) act through the centre of mass; yaw (a drive
line off the centre of mass sideways) is not modelled. Heights are along the guide
plane's normal, positive above the centre of mass. The model's transfers depend on the
offsets only through their ratios to the radius of gyration, so a fit holds the radius
and fits the offsets.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Annotated

import numpy as np
from pydantic import Field

from slides.effects.base import AxisContext, AxisParams, Effect
from slides.model.units import quantity
from slides.physics import rocking as rk
from slides.plant.spec import DriveSpec, RockingSpec

Length = quantity("m")


class Params(AxisParams):
    # The pitch of a slide on its guides, with its translation held: the thesis's
    # Appendix A shows slide modes at 304-375 Hz and 879 Hz (candidates for rigid-body
    # modes on the oil films); the default is chosen in that band. Below 20 Hz a slide
    # would not be held; above 5 kHz (beyond half the 8 kHz speed clock) no drive sees it.
    frequency: Annotated[
        quantity("Hz"),
        Field(
            ge=20.0,
            le=5000.0,
            description="pitch frequency of the slide with its translation held, sqrt(k_theta / J)",
        ),
    ] = 500.0
    # Oil films damp well (thesis eq. 1.7), bolted structures and roller carriages
    # little: 0.001-0.3 brackets both.
    damping_ratio: Annotated[
        float,
        Field(
            ge=1e-3,
            le=0.3,
            description="damping ratio of the held pitch mode, c_theta = 2 zeta J w",
        ),
    ] = 0.05
    # J = m2b rho^2: a uniform box of 0.5 x 0.3 m has rho = 0.17 m about its lateral axis
    # (Table 2.3's slides: a few hundred kg); 2 cm to 2 m spans bench slides to gantries.
    gyration_radius: Annotated[
        Length,
        Field(
            ge=0.02,
            le=2.0,
            description="radius of gyration rho about the pitch axis, J = m2b rho^2",
        ),
    ] = 0.2
    # Heights above the centre of mass along the guide plane's normal (the screw under the
    # slide: h_d < 0). A machine-tool slide and its tool fit within metres of its centre of
    # mass; the defaults are the hydrostatic effect's chosen nut (-0.1 m) and tool (0.25 m).
    drive_offset: Annotated[
        Length,
        Field(
            ge=-1.0,
            le=1.0,
            description="height h_d of the drive line (where the nut pushes) above the centre "
            "of mass; 0: driven through it",
        ),
    ] = -0.1
    scale_offset: Annotated[
        Length,
        Field(
            ge=-1.0,
            le=1.0,
            description="height h_s of the linear scale's reading head above the centre of mass",
        ),
    ] = -0.1
    tool_offset: Annotated[
        Length,
        Field(
            ge=-2.0,
            le=2.0,
            description="height h_t of the tool point above the centre of mass",
        ),
    ] = 0.25


def rocking_spec(spec: DriveSpec, params: Params) -> RockingSpec:
    """The drive spec's :class:`~slides.plant.spec.RockingSpec` from ``params`` (SI)."""
    inertia = float(rk.pitch_inertia(spec.m2b, params.gyration_radius))
    w = 2 * np.pi * params.frequency
    return RockingSpec(
        inertia=inertia,
        stiffness=float(rk.pitch_stiffness(inertia, w)),
        damping=float(rk.pitch_damping(inertia, w, params.damping_ratio)),
        drive_offset=params.drive_offset,
        scale_offset=params.scale_offset,
        tool_offset=params.tool_offset,
    )


def structure(ctx: AxisContext, spec: DriveSpec, params: Params) -> DriveSpec:
    """Structure hook: ``spec`` with the slide's pitch; unchanged with every offset 0 (the
    pitch then neither driven nor seen)."""
    if params.drive_offset == 0.0 and params.scale_offset == 0.0 and params.tool_offset == 0.0:
        return spec
    return replace(spec, rocking=rocking_spec(spec, params))


#: A rigid slide's pitch shows at every sensor off the pitch axis: with the linear scale
#: and the tool both measured, one of them within this share of the other's height of
#: the centre of mass sees it alone -- a local mode at that sensor (a reading head on a
#: bracket, a cover plate under the accelerometer: a base-excited resonator, which a pitch
#: with a tiny drive-line offset and one large sensor offset imitates exactly). The
#: campaign's rocking slides have the two heights within a factor 7 (5-20 and 10-35 cm).
ONE_SENSOR_SHARE = 0.05


#: A drive line farther than this many radii of gyration from the centre of mass: the
#: nut would do as much work on the pitch as on the translation (the slide's mass seen at
#: the nut above the pitch mode falls by 1 / (1 + (h_d / rho)^2), to half at one radius)
#: -- feed drives are laid out to push near the centre of mass (the drive-at-the-centre
#: rule of precision design: Slocum, Precision Machine Design, 1992, §7), and a fit that
#: needs it is absorbing another mode (a torsional one seen at the motor). The campaign's
#: rocking slides have |h_d| / rho <= 0.67 (nut 3-10 cm, rho 0.15-0.3 m).
MAX_DRIVE_OFFSET = 1.0


def not_this(params: Params, outputs) -> str:
    """Why fitted values are a local mode at one sensor, or need a drive line no feed
    drive has, not the slide's pitch (:attr:`Effect.not_this`); "" when they are a pitch."""
    ratio = abs(params.drive_offset) / params.gyration_radius
    if ratio > MAX_DRIVE_OFFSET:
        return (
            f"a drive line {abs(params.drive_offset) * 1e3:.0f} mm from the centre of mass, "
            f"{ratio:.2f} radii of gyration: the nut would pitch the slide as much as it "
            "pushes it; feed drives push near the centre of mass, so the fit absorbs "
            "another mode, not the slide rocking"
        )
    scale = any(o.startswith("slide_") for o in outputs)
    tool = any(o.startswith("tool_") for o in outputs)
    if not (scale and tool):
        return ""
    h_s, h_t = abs(params.scale_offset), abs(params.tool_offset)
    if min(h_s, h_t) <= ONE_SENSOR_SHARE * max(h_s, h_t):
        seen, other = ("the scale", "the tool") if h_s > h_t else ("the tool", "the scale")
        return (
            f"a pitch seen at {seen} alone ({other} {min(h_s, h_t) * 1e3:.1f} mm and {seen} "
            f"{max(h_s, h_t) * 1e3:.0f} mm off the centre of mass): a rigid slide's pitch "
            "shows at every sensor off its axis, so this is a local mode at "
            f"{seen} (a bracket or a cover plate), not the slide rocking"
        )
    return ""


EFFECT = Effect(
    name="rocking.pitch.v1",
    slot="rocking",
    params=Params,
    source=(
        "the slide as a rigid body on its guideways, Lagrange's equations (thesis eq. "
        "1.9-1.11, §1.3) for its translation and pitch, driven by the nut force (eq. 2.5 "
        "interface force) at the drive line's offset from the centre of mass, two-way; "
        "the x slide's centre of gravity off the drive line acting as a pendulum "
        "(§3.3.1); feed-drive structural dynamics: Altintas, Verl, Brecher, Uriarte & "
        "Pritschow, 'Machine tool feed drives', CIRP Annals 60(2), 2011; sensors off the "
        "line of motion: Bryan, 'The Abbe principle revisited: an updated "
        "interpretation', Precision Engineering 1(3), 1979"
    ),
    signature=(
        "a resonance and anti-resonance pair in the motor-side FRF (torque -> motor speed) "
        "above the axial mode that does not move with the slide position, seen also at the "
        "linear scale and the tool with amplitudes in the ratio of their heights (a scale "
        "or tool reading above the axial mode that a rigid slide does not give)"
    ),
    structure=structure,
    not_this=not_this,
    needs=("masses.slide",),
    # the pitch shows where the sensors are off the centre of mass: the scale and the tool
    # offsets both belong to the core (a tool accelerometer sees the pitch most)
    fit=(("frequency", "damping_ratio", "drive_offset", "scale_offset", "tool_offset"),),
    # from its null (no offsets) the pitch is unseen: the scan tries each residual mode's
    # frequency with a weakly (3 cm) and a strongly (10 cm) coupled drive line, sensors
    # a few and many cm off (the campaign's and the hydrostatic effect's ranges), every
    # sign of the scale and tool heights against the drive line's (flipping all three
    # reads the same)
    scan_seeds=tuple(
        {"drive_offset": -d, "scale_offset": s * h, "tool_offset": t * 3 * h}
        for d, h in ((0.03, 0.05), (0.1, 0.1))
        for s in (-1.0, 1.0)
        for t in (-1.0, 1.0)
    ),
    nulls=lambda axis: {"drive_offset": 0.0, "scale_offset": 0.0, "tool_offset": 0.0},
    essential=("drive_offset",),
    module=__name__,
)
