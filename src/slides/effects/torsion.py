"""``torsion.coupled_screw.v1``: torsional modes of motor, coupling and screw, with the axial drive.

Source: the screw as a uniform torsional shaft (G Ip(d1) / l elements on the thread root
diameter, rho Ip(d0) l inertias;
textbook shaft theory, what thesis §2.1.3 eq. 2.2/2.3 attempts), the motor rotor and a
bellows coupling (fig. 1.17), and the two-mass axial model of §1.7 (fig. 1.18, eq.
1.31-1.38) attached at the nut through the lead: the chain k, c and the slide act on the
screw at the nut as the rotational impedance ``(l / 2 pi)^2 (k + c s) m2 s^2 / (m2 s^2 +
c s + k)``. The slide side is joined by dynamic substructuring (eq. 2.5).

The motor-side plant T -> phi then holds the axial resonance/anti-resonance of eq. 1.32
and the torsional modes; phi -> slide follows from the same model. With a rigid
coupling and a rigid screw it is the two-mass plant (tests/effects/test_torsion.py).
The hook sets the drive spec's :class:`~slides.plant.spec.TorsionSpec`; the plant is
:class:`slides.plant.structural.Plant`.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Annotated

import numpy as np
from pydantic import Field

from slides.effects.base import AxisContext, AxisParams, Effect
from slides.errors import EffectError
from slides.model.design import Material
from slides.model.units import quantity
from slides.physics import drive
from slides.physics import torsion as tor
from slides.plant.mechanics import AxisMechanics
from slides.plant.spec import DriveSpec, TorsionSpec
from slides.plant.structural import Plant


class Params(AxisParams):
    # Bellows couplings for 30-40 mm screws are rated ~10-100 kN m/rad; below 1 kN m/rad
    # the motor-on-coupling mode (sqrt(k / J), J ~ 1e-3 kg m^2) would fall below ~200 Hz,
    # into the axial band; 1e10 (1e6 x the screw's own G Ip / L ~ 1e4) is rigid, the null.
    coupling_stiffness: Annotated[
        quantity("N*m/rad"),
        Field(
            ge=1e3,
            le=1e10,
            description="torsional stiffness of the motor-screw coupling (bellows couplings for "
            "30-40 mm screws: about 10-100 kN m/rad)",
        ),
    ] = 2.0e4
    # Measured torsional damping 0.015-0.034 (thesis Tables 3.4/3.5); 0.2 leaves room
    # for a fit without turning the modes into overdamped ones.
    damping_ratio: Annotated[
        float,
        Field(
            ge=0.0,
            le=0.2,
            description="damping ratio of the torsional modes (measured 0.015-0.034, thesis "
            "Tables 3.4/3.5)",
        ),
    ] = 0.02
    # At least 2 so the nut can sit on an inner node; 16 puts the first two modes within
    # 4e-4 of the continuous solution (h^2 at the inertia-loaded end, h^4 along the
    # shaft); 200 bounds the cost (a few ms per 400-point grid at 16).
    elements: Annotated[
        int,
        Field(
            ge=2,
            le=200,
            description="finite elements along the screw (16: the first two modes within 4e-4 of "
            "the continuous shaft)",
        ),
    ] = 16
    # Inertia at the screw's driven end (screw-side hub, bearing inner rings, locknut),
    # taken from the motor side so m1 is unchanged; None: half the coupling inertia.
    # 0.1 kg m^2 is ~50 x a 32 mm screw's rotor-side inertia.
    screw_side_inertia: Annotated[
        Annotated[quantity("kg*m^2"), Field(ge=0.0, le=0.1)] | None,
        Field(
            description="inertia at the screw's driven end (hub, bearing inner rings, locknut), "
            "taken from the motor side; unset: half the coupling inertia"
        ),
    ] = None
    # Torsional restraint of the screw by the nut beyond the axial chain (the pre-rolling
    # stiffness of its ball contacts), a spring in parallel with k (l / 2 pi)^2 (146 N m/rad
    # on the Hembrug axes; physics.torsion.coupled_drive_matrices): it stiffens the chain
    # by k_r (2 pi / l)^2, so the measured axial mode bounds it to ~15 N m/rad (+5 %,
    # physics.torsion.nut_restraint_bound; the fits of compare.torsion_fit use that bound).
    # 1e5 (~10 x the screw's G Ip / L) pins the screw at the nut; 0, the default, is the
    # chain alone (the plant unchanged).
    nut_restraint: Annotated[
        quantity("N*m/rad"),
        Field(
            ge=0.0,
            le=1.0e5,
            description="torsional restraint of the screw by the nut beyond the axial chain "
            "(in parallel with k (l / 2 pi)^2; the axial mode bounds it to ~15 N m/rad); 0: "
            "none",
        ),
    ] = 0.0
    # Effective torsional rigidity of the screw as a multiple of its geometry's G Ip: a
    # real screw with a hardened case, a ball track and a journal of other diameters is
    # stiffer or softer in torsion than a plain shaft of its root diameter (Table 3.3's
    # second modes are 20-29 % above eq. 2.2's plain-shaft estimate). 1e5 makes the screw
    # rigid (its modes 300x higher, beyond any measured band), the effect's "off" state
    # with a rigid coupling (:attr:`EFFECT.nulls`). 0.3 (a thin-walled hollow screw)
    # bounds real screws from below; softer, a fit to peak tables turns the screw into a
    # comb of modes that pairs with every measured peak.
    torsional_stiffness_factor: Annotated[
        float,
        Field(
            ge=0.3,
            le=1.0e5,
            description="effective torsional rigidity of the screw as a multiple of its "
            "geometry's G Ip (1e5: a rigid screw, off)",
        ),
    ] = 1.0
    # Effective rotating inertia of the screw as a multiple of rho Ip L (hollow screws,
    # journals, nut and bearing inner rings on it); the motor side gives up the
    # difference, so the total rotary inertia (m1, eq. 1.31) is the design's.
    screw_inertia_factor: Annotated[
        float,
        Field(
            ge=0.1,
            le=10.0,
            description="effective rotating inertia of the screw as a multiple of rho Ip L; the "
            "motor side gives up the difference (m1, eq. 1.31, unchanged)",
        ),
    ] = 1.0
    # Nut distance from the screw's driven end; None: the mechanics' (set by an
    # axial-stiffness effect that depends on it), else mid-screw. Checked against the
    # screw length when applied.
    nut_position: Annotated[
        Annotated[quantity("m"), Field(ge=0.0, le=20.0)] | None,
        Field(
            description="distance of the nut from the screw's driven end; unset: the "
            "axial-stiffness effect's, else mid-screw"
        ),
    ] = None
    # How far the nut moves per unit of slide travel (d nut_position / d slide position,
    # as the axial-stiffness effect's); None: the comparison's nut_direction (-1).
    nut_rate: Annotated[
        Annotated[float, Field(ge=-2.0, le=2.0)] | None,
        Field(
            description="nut travel per slide travel (as the axial-stiffness effect's); unset: "
            "the comparison's nut_direction (-1)"
        ),
    ] = None
    # Design values, read from the axis design; given here they override it (and stand
    # in for it when a hook runs without a design). A screw_length shorter than the
    # design's models only that part as twisting (the rest of the screw's inertia stays
    # on the motor side, m1 is unchanged). 20 m bounds any machine-tool screw; G and rho bound metals (steel
    # 80 GPa / 7850 kg/m^3).
    screw_length: Annotated[
        Annotated[quantity("m"), Field(gt=0.0, le=20.0)] | None,
        Field(description="length of the screw modelled as twisting; unset: the axis design's"),
    ] = None
    shear_modulus: Annotated[
        Annotated[quantity("Pa"), Field(ge=1e9, le=5e11)] | None,
        Field(description="shear modulus G of the screw; unset: the axis design's material"),
    ] = None
    density: Annotated[
        Annotated[quantity("kg/m^3"), Field(ge=500.0, le=2.5e4)] | None,
        Field(description="density rho of the screw; unset: the axis design's material"),
    ] = None


def torsion_spec(p: Params, spec: DriveSpec, mech: AxisMechanics, axis=None) -> TorsionSpec:
    """Resolve ``p`` (one axis) against the drive spec, the mechanics and the axis design.

    The shaft twists with the polar moment of the thread root diameter d1 and carries
    the inertia of the nominal d0 (as :func:`slides.plant.mechanics.axis_mechanics`).
    Without ``axis`` the screw length must be in ``p`` and the screw's polar moment
    (both) follows from the mechanics' screw inertia ``rho Ip L``.
    """
    screw = None if axis is None else axis.screw
    length = p.screw_length or (screw.length if screw is not None else None)
    if length is None:
        raise EffectError(
            "needs the screw length: give params.screw_length or the axis design",
            field="effects.torsion.params.screw_length",
        )
    mat = screw.material if screw is not None else Material()
    g_mod = p.shear_modulus or mat.shear_modulus
    rho = p.density or mat.density
    if screw is not None:
        # twisting: the root section (catalogues' shaft rigidity, d1); inertia: the
        # nominal d0, as the mechanics' screw inertia (so j_shaft is that inertia)
        ip_stiff = float(tor.polar_moment(screw.root))
        ip = float(tor.polar_moment(screw.diameter))
    else:  # the design's screw inertia rho Ip L fixes Ip
        ip = ip_stiff = mech.inertia_screw / (rho * length)
    j_total = spec.rotary_inertia
    j_shaft = p.screw_inertia_factor * rho * ip * length
    j_b = mech.inertia_coupling / 2 if p.screw_side_inertia is None else p.screw_side_inertia
    j_m = j_total - j_shaft - j_b
    if j_m <= 0:
        raise EffectError(
            f"screw-side inertia {j_b:.3g} kg m^2 plus the screw {j_shaft:.3g} kg m^2 exceed "
            f"the rotary inertia {j_total:.3g} kg m^2; expected less",
            field="effects.torsion.params.screw_side_inertia",
        )
    a_mech = mech.nut_position
    a = p.nut_position
    if a is not None and a_mech is not None and abs(a - a_mech) > 1e-6:
        raise EffectError(
            f"nut_position {a:g} m differs from the mechanics' {a_mech:g} m (the axial "
            "stiffness effect's)",
            field="effects.torsion.params.nut_position",
        )
    if a is None and a_mech is not None:
        a = a_mech
    a = a if a is not None else length / 2
    # an effective nut position beyond the screw (a span longer than the design's screw,
    # or a fit moving the nut with the slide) couples at the screw's end
    a = min(max(a, 0.0), length)
    return TorsionSpec(
        motor_inertia=j_m,
        screw_side_inertia=j_b,
        coupling_stiffness=p.coupling_stiffness,
        torsional_rigidity=p.torsional_stiffness_factor * g_mod * ip_stiff,
        inertia_per_length=p.screw_inertia_factor * rho * ip,
        length=length,
        nut_position=a,
        elements=p.elements,
        damping_ratio=p.damping_ratio,
        nut_restraint=p.nut_restraint,
    )


def structure(ctx: AxisContext, spec: DriveSpec, params: Params) -> DriveSpec:
    """Structure hook: ``spec`` with the torsional screw (screw data from ``ctx.axis``)."""
    mech = ctx.mechanics[ctx.name]
    return replace(spec, torsion=torsion_spec(params, spec, mech, ctx.axis))


def torsional_frequencies(plant: Plant, *, above: float | None = None) -> np.ndarray:
    """Elastic modal frequencies of ``plant`` above the axial mode [Hz], ascending.

    ``above`` [Hz] defaults to 1.5 x the two-mass structural resonance (eq. 1.33).
    """
    spec = plant.spec
    if above is None:
        above = 1.5 * float(drive.structural_resonance_frequency(spec.k, spec.m1, spec.m2))
    f = plant.modal_frequencies()
    return f[f > above]


def mode_shapes(t: TorsionSpec, *, elements: int | None = None):
    """Modes of the drive ``t`` without the nut: frequencies [Hz], node positions [m], shapes.

    The shaft is re-meshed with ``elements`` (default the spec's); the shapes have the
    motor in row 0 and the shaft nodes from the driven end after it
    (:func:`slides.physics.torsion.drive_modes`).
    """
    h, _ = tor.shaft_elements(t.length, t.nut_position, elements or t.elements)
    f, v = tor.drive_modes(
        motor_inertia=t.motor_inertia,
        screw_side_inertia=t.screw_side_inertia,
        coupling_stiffness=t.coupling_stiffness,
        torsional_rigidity=t.torsional_rigidity,
        inertia_per_length=t.inertia_per_length,
        element_lengths=h,
    )
    return f, np.r_[0.0, np.cumsum(h)], v


def suspects(axis, values: dict, positions) -> list[tuple[str, str]]:
    """Design fields fitted effective torsion values call into question."""
    if axis is None:
        return []
    out = []
    f = values.get("torsional_stiffness_factor")
    if f is not None and not 0.77 <= f <= 1.3:
        out.append(
            (
                "screw.diameter",
                f"the data want the screw {f:.2f} x as stiff in torsion as a plain "
                f"{axis.screw.diameter * 1e3:.0f} mm shaft of G = "
                f"{axis.screw.material.shear_modulus / 1e9:.0f} GPa: check screw.diameter "
                "and screw.material.shear_modulus (journals, ball track and a hardened case "
                "make a real screw differ from its nominal diameter)",
            )
        )
    g = values.get("screw_inertia_factor")
    if g is not None and not 0.7 <= g <= 1.4:
        out.append(
            (
                "motor.rotor_inertia",
                f"the data want {g:.2f} x the screw's rotating inertia rho Ip L, taken from "
                "the motor side: check motor.rotor_inertia, motor.coupling_inertia and "
                "screw.material.density",
            )
        )
    j = values.get("screw_side_inertia")
    if j is not None and j > 2.0 * max(axis.motor.coupling_inertia, 1e-6):
        out.append(
            (
                "motor.coupling_inertia",
                f"the data want {j:.3g} kg m^2 at the screw's driven end, "
                f"{j / max(axis.motor.coupling_inertia, 1e-12):.1f} x the design's whole "
                "coupling inertia: check motor.coupling_inertia (hub, bearing rings, locknut)",
            )
        )
    return out


def mode_seeds(axis, frequency: float) -> list[dict]:
    """Scan seeds (:attr:`Effect.mode_seeds`): the coupling stiffness that puts the first
    torsional mode at ``frequency`` [Hz], two inertias on the coupling spring,
    ``k = w^2 J1 J2 / (J1 + J2)`` with ``J1`` the rotor and half the coupling, ``J2`` the
    screw (rho pi d^4 L / 32, root diameter) and the other half (the slide, above the axial
    mode, held off by the nut's spring). From its null (a rigid coupling) the scan's
    lines in a decade-wide log range meet a 1-2 kHz mode's basin only by chance."""
    if axis is None:
        return []
    from slides.physics import screw as sc

    s = axis.screw
    j1 = axis.motor.rotor_inertia + 0.5 * axis.motor.coupling_inertia
    j2 = float(sc.screw_inertia(s.root, s.length, s.material.density))
    j2 += 0.5 * axis.motor.coupling_inertia
    w = 2 * np.pi * float(frequency)
    return [{"coupling_stiffness": w * w * j1 * j2 / (j1 + j2)}]


EFFECT = Effect(
    name="torsion.coupled_screw.v1",
    slot="torsion",
    params=Params,
    source=(
        "motor + bellows coupling + screw as a uniform torsional shaft (G Ip/l elements, "
        "rho Ip l inertias), the nut loading the screw through the lead with the axial "
        "chain and slide of thesis §1.7 (eq. 1.31-1.37), slide side joined by eq. 2.5; "
        "replaces the dimensionally inconsistent eq. 2.2"
    ),
    signature=(
        "resonance/anti-resonance pairs near 0.9-2.3 kHz in the motor-side FRF "
        "(torque -> motor speed), absent from the two-mass model; eq. 2.2 misses them "
        "by 10-29 % (Table 3.3)"
    ),
    structure=structure,
    needs=(
        "screw.length",
        "screw.diameter",
        "screw.root_diameter",
        "screw.lead",
        "screw.material.shear_modulus",
        "screw.material.density",
        "motor.rotor_inertia",
        "motor.coupling_inertia",
        "masses.nut",
        "masses.slide",
        "stiffness",
    ),
    # core: the coupling and its damping set the first mode; the inertia at the screw's
    # driven end and the screw's effective torsional rigidity place the second (thesis
    # Table 3.3; a grid over the pair: a screw softer than its geometry and a heavier hub
    # trade off); then where the nut sits on the screw and how it moves with the slide
    # (the mode shapes there reach the slide and the tool; the second mode moves with it,
    # and the earlier stages are refitted with it); last the screw's effective inertia. A
    # stage the data do not support is skipped, the next tried.
    fit=(
        ("coupling_stiffness", "damping_ratio"),
        ("screw_side_inertia", "torsional_stiffness_factor"),
        ("nut_position", "nut_rate"),
        ("screw_inertia_factor",),
    ),
    # "off": a rigid coupling and a rigid screw (the torsional modes beyond 20 kHz); the
    # other parameters at their defaults, where they then change nothing
    nulls=lambda axis: {
        "coupling_stiffness": 1.0e10,
        "torsional_stiffness_factor": 1.0e5,
        "damping_ratio": 0.02,
        "screw_side_inertia": 0.5 * axis.motor.coupling_inertia if axis else 5e-5,
        "screw_inertia_factor": 1.0,
        "nut_position": 0.5 * axis.screw.length if axis else 0.36,
        "nut_rate": 0.0,  # the nut stays where it is: valid at every slide position
        "nut_restraint": 0.0,
    },
    # 8 elements put the first two torsional modes within 0.1 % of the converged shaft
    # (937.1 / 1905.1 Hz vs 937.0 / 1906.7 Hz on the baseline z axis), far below the
    # 1-5 % noise of measured FRFs, at a third of the cost of the default 16
    fit_settings={"elements": 8},
    mode_seeds=mode_seeds,
    suspects=suspects,
    module=__name__,
)
