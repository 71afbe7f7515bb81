"""``torsion.coupled_screw.v1``: torsional modes of motor, coupling and screw, with the axial drive.

Source: the screw as a uniform torsional shaft (G Ip / l elements, rho Ip l inertias;
textbook shaft theory, what thesis §2.1.3 eq. 2.2/2.3 attempts), the motor rotor and a
bellows coupling (fig. 1.17), and the two-mass axial model of §1.7 (fig. 1.18, eq.
1.31-1.38) attached at the nut through the lead: the chain k, c and the slide act on the
screw at the nut as the rotational impedance ``(l / 2 pi)^2 (k + c s) m2 s^2 / (m2 s^2 +
c s + k)``. The slide side is joined by dynamic substructuring (eq. 2.5).

The motor-side plant T -> phi then holds the axial resonance/anti-resonance of eq. 1.32
and the torsional modes; phi -> slide follows from the same model. With a rigid
coupling and a rigid screw it is the two-mass plant (tests/effects/test_torsion.py).

This module also holds :class:`DrivePlant`, the structural plant shared by the torsion,
tool-structure and friction effects (it belongs in :mod:`slides.stages.plant`), and the
FRF API used for comparison with measurements without the closed loop
(:func:`plant_frfs`, :func:`model_frfs`, :func:`frf`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Annotated

import numpy as np
from pydantic import Field

from slides.effects.base import AxisParams, Effect, call_hook
from slides.errors import EffectError
from slides.model.units import quantity
from slides.physics import friction as fr
from slides.physics import structure as st
from slides.physics import substructure as sub
from slides.physics import torsion as tor
from slides.physics.lti import Rational
from slides.stages.mechanics import AxisMechanics
from slides.stages.plant import PlantResult

# --- the structural plant shared by the torsion, tool and friction effects ---------------


@dataclass(frozen=True)
class TorsionSpec:
    """Motor, coupling and screw shaft (SI): see :func:`slides.physics.torsion.coupled_drive_matrices`."""

    motor_inertia: float
    screw_side_inertia: float
    coupling_stiffness: float
    torsional_rigidity: float
    inertia_per_length: float
    length: float
    nut_position: float
    elements: int
    damping_ratio: float


@dataclass(frozen=True)
class ToolSpec:
    """Tool-side mode of substructure B: modal mass share, frequency [rad/s], damping [-]."""

    mass_fraction: float
    frequency: float
    damping_ratio: float


@dataclass(frozen=True)
class DriveSpec:
    """Everything the structural plant is built from (SI).

    ``inertia`` is the total rotary inertia m1 (l / 2 pi)^2; ``m2a`` the nut, ``m2b`` the
    slide with its attachments (eq. 2.7); ``k, c`` the axial chain; ``b1, b2`` viscous
    friction on the motor side and on the slide (fig. 1.18, translational equivalents).
    """

    lead: float
    inertia: float
    m2a: float
    m2b: float
    k: float
    c: float
    b1: float = 0.0
    b2: float = 0.0
    torsion: TorsionSpec | None = None
    tool: ToolSpec | None = None

    @classmethod
    def from_mechanics(cls, mech: AxisMechanics) -> DriveSpec:
        g = 2 * math.pi / mech.lead
        return cls(mech.lead, mech.m1 / g**2, mech.m2a, mech.m2b, mech.k, mech.c)

    @property
    def g(self) -> float:
        return 2 * math.pi / self.lead

    def substructure_a(self) -> dict:
        """Matrices of substructure A (motor ... nut), angle-equivalent coordinates."""
        if self.torsion is None:
            return tor.rigid_drive_matrices(
                inertia=self.inertia,
                nut_mass=self.m2a,
                axial_stiffness=self.k,
                axial_damping=self.c,
                lead=self.lead,
                motor_viscous=self.b1,
            )
        t = self.torsion
        h, node = tor.shaft_elements(t.length, t.nut_position, t.elements)
        return tor.coupled_drive_matrices(
            motor_inertia=t.motor_inertia,
            screw_side_inertia=t.screw_side_inertia,
            coupling_stiffness=t.coupling_stiffness,
            torsional_rigidity=t.torsional_rigidity,
            inertia_per_length=t.inertia_per_length,
            element_lengths=h,
            nut_node=node,
            nut_mass=self.m2a,
            axial_stiffness=self.k,
            axial_damping=self.c,
            lead=self.lead,
            damping_ratio=t.damping_ratio,
            motor_viscous=self.b1,
        )

    def slide_and_tool_masses(self) -> tuple[float, float]:
        mu = 0.0 if self.tool is None else self.tool.mass_fraction
        return (1.0 - mu) * self.m2b, mu * self.m2b


def two_mass_rationals(spec: DriveSpec) -> dict[str, Rational]:
    """The low-frequency two-mass transfers of ``spec`` (eq. 1.32/1.37 with b1, b2)."""
    g = spec.g
    m1, m2 = spec.inertia * g * g, spec.m2a + spec.m2b
    n1, n2, den = fr.two_mass_viscous(m1, m2, spec.k, spec.c, spec.b1, spec.b2)
    f2x1 = Rational(n1, den)
    x1x2 = Rational(n2, n1)
    return {
        "force_to_shaft": f2x1,
        "shaft_to_slide": x1x2,
        "torque_to_angle": f2x1 * (g * g),
        "angle_to_slide": x1x2 * (1.0 / g),
        "torque_to_slide": Rational(n2 * g, den),
    }


@dataclass(frozen=True)
class DrivePlant(PlantResult):
    """Plant of a ball-screw axis from its structural model (:class:`DriveSpec`).

    Substructure A (motor, coupling and screw shaft or a rigid rotor, nut) is solved from
    its matrices with the rigid-body mode separated
    (:func:`slides.physics.structure.floating_receptances`); substructure B (slide, optional
    tool mode, slide friction) is analytic; they are joined by eq. 2.5
    (:func:`slides.physics.substructure.join`). ``angle``, ``slide`` and ``resonances`` are
    what the closed loop uses; ``tool`` is motor torque -> tool position [m/(N m)]. The
    inherited Rationals (``torque_to_angle`` ...) stay the low-frequency two-mass model of
    the same spec (with b1, b2), for code that reads them.
    """

    spec: DriveSpec | None = None
    _a: dict = field(default=None, init=False, repr=False, compare=False)  # type: ignore[assignment]
    _res: list = field(default_factory=list, init=False, repr=False, compare=False)
    _last: list = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.spec is None:
            raise ValueError("DrivePlant needs a DriveSpec")
        object.__setattr__(self, "_a", self.spec.substructure_a())

    # --- receptances ---------------------------------------------------------------
    def receptances(self, s) -> dict[str, np.ndarray]:
        """Motor torque -> motor angle [rad/(N m)], slide and tool position [m/(N m)] at ``s``."""
        s = np.asarray(s, complex)
        key = (s.shape, s.tobytes())
        if self._last and self._last[0] == key:  # the loop asks for angle and slide at one s
            return self._last[1]
        out = self._receptances(s)
        self._last[:] = [key, out]
        return out

    def substructure_receptances(self, s) -> tuple[np.ndarray, ...]:
        """``Y11A, Y12A, Y21A, Y22A, Y22B, Y32B`` at ``s`` (flattened).

        Substructure A: motor, coupling, screw and nut (unit torque on the motor, unit
        force on the nut); B: the slide with its tool mode and friction b2. Without a
        tool mode the tool moves with the slide, ``Y32B = Y22B``.
        """
        s = np.asarray(s, complex).ravel()
        a, spec = self._a, self.spec
        n = a["mass"].shape[0]
        loads = np.zeros((n, 2))
        loads[a["motor"], 0] = 1.0  # unit torque on the motor
        loads[a["nut"], 1] = 1.0 / spec.g  # unit force on the nut, angle-equivalent
        x = st.floating_receptances(
            s,
            a["mass"],
            a["stiffness"],
            a["damping_relative"],
            a["damping_absolute"],
            loads,
            outputs=(a["motor"], a["nut"]),
        )
        ms, mt = spec.slide_and_tool_masses()
        t = spec.tool
        if t is None:
            y22b = sub.tool_mode_receptances(s, ms, 0.0, 1.0, 0.0, spec.b2)[0]
            y32b = y22b
        else:
            y22b, y32b = sub.tool_mode_receptances(s, ms, mt, t.frequency, t.damping_ratio, spec.b2)
        return x[:, 0, 0], x[:, 0, 1], x[:, 1, 0] / spec.g, x[:, 1, 1] / spec.g, y22b, y32b

    def _receptances(self, s):
        shape = s.shape
        s = s.ravel()
        y11a, y12a, y21a, y22a, y22b, y32b = self.substructure_receptances(s)
        y11, y21, y31 = sub.join(y11a, y12a, y21a, y22a, y22b, y32b)
        return {
            "motor_angle": y11.reshape(shape),
            "slide_position": y21.reshape(shape),
            "tool_position": y31.reshape(shape),
        }

    def angle(self, s):
        s = np.asarray(s, complex)
        out = self.receptances(s)["motor_angle"].copy()
        for alpha, xi, w in self.extra_modes:
            out = out + alpha / (s**2 + 2 * xi * w * s + w**2)
        return out

    def slide(self, s):
        r = self.receptances(s)
        return r["slide_position"] / r["motor_angle"]

    def tool(self, s):
        """Motor torque -> tool position [m/(N m)] (the slide's, without a tool mode)."""
        return self.receptances(s)["tool_position"].copy()

    # --- poles and zeros -------------------------------------------------------------
    def assembled(self) -> dict:
        """Matrices of the whole axis (A, slide mass, tool DOF), for poles and zeros."""
        a, spec = self._a, self.spec
        r2 = 1.0 / spec.g**2
        ms, mt = spec.slide_and_tool_masses()
        n = a["mass"].shape[0] + (1 if mt > 0 else 0)
        m, k, c = (np.zeros((n, n)) for _ in range(3))
        na = a["mass"].shape[0]
        m[:na, :na] = a["mass"]
        k[:na, :na] = a["stiffness"]
        c[:na, :na] = a["damping_relative"] + a["damping_absolute"]
        b = a["nut"]
        m[b, b] += ms * r2
        c[b, b] += spec.b2 * r2
        if mt > 0:
            t = spec.tool
            pair = np.array([[1.0, -1.0], [-1.0, 1.0]])
            idx = np.ix_([b, n - 1], [b, n - 1])
            m[n - 1, n - 1] = mt * r2
            k[idx] += mt * t.frequency**2 * r2 * pair
            c[idx] += 2 * t.damping_ratio * t.frequency * mt * r2 * pair
        return {"mass": m, "stiffness": k, "damping": c, "motor": a["motor"]}

    def poles(self) -> np.ndarray:
        """Poles of the axis [rad/s] (complex; the rigid-body pole pair at 0 included)."""
        a = self.assembled()
        return st.state_space_poles(a["mass"], a["damping"], a["stiffness"])

    def resonances(self) -> np.ndarray:
        if not self._res:
            a = self.assembled()
            keep = np.arange(a["mass"].shape[0]) != a["motor"]
            sub_ = np.ix_(keep, keep)
            roots = np.r_[
                self.poles(),
                # zeros of T -> phi: the axis with the motor held
                st.state_space_poles(a["mass"][sub_], a["damping"][sub_], a["stiffness"][sub_]),
            ]
            w = np.abs(roots)
            w = w[np.isfinite(w) & (w > 1e-6 * max(w.max(), 1.0))]
            extra = np.array([w_ for _, _, w_ in self.extra_modes], float)
            self._res.append(np.unique(np.r_[w, extra]))
        return self._res[0]

    def modal_frequencies(self) -> np.ndarray:
        """Undamped-equivalent |pole| / 2 pi of the elastic modes [Hz], ascending."""
        p = self.poles()
        w = np.abs(p[p.imag > 0])
        return np.sort(w[w > 1e-6 * max(w.max(initial=0.0), 1.0)]) / (2 * np.pi)

    def frfs(self, omega) -> dict[str, np.ndarray]:
        """See :func:`plant_frfs`."""
        return plant_frfs(self, omega)


def drive_spec(plant: PlantResult, mech: AxisMechanics) -> DriveSpec:
    """The structural spec of ``plant`` (two-mass from ``mech`` for a plain plant)."""
    spec = getattr(plant, "spec", None)
    return spec if isinstance(spec, DriveSpec) else DriveSpec.from_mechanics(mech)


def as_drive_plant(plant: PlantResult, spec: DriveSpec) -> DrivePlant:
    """A :class:`DrivePlant` for ``spec`` keeping ``plant``'s modal extension terms."""
    return DrivePlant(**two_mass_rationals(spec), extra_modes=tuple(plant.extra_modes), spec=spec)


# --- FRFs for comparison with measurements (no closed loop) ---------------------------------

#: Default grid of :func:`plant_frfs` callers: 1 Hz to 4 kHz, 400 points [rad/s].
OMEGA = 2 * np.pi * np.geomspace(1.0, 4000.0, 400)


def plant_frfs(plant: PlantResult, omega) -> dict[str, np.ndarray]:
    """Model FRFs per motor torque on ``omega`` [rad/s], from any plant.

    Returns a dict keyed with the measurement vocabulary of
    :mod:`slides.model.measurements`: ``motor_angle`` [rad/(N m)], ``motor_speed``
    [(rad/s)/(N m)], ``slide_position`` [m/(N m)], ``slide_acceleration`` [(m/s^2)/(N m)]
    and, for a plant with a ``tool`` method, ``tool_position`` [m/(N m)] and
    ``tool_acceleration`` [(m/s^2)/(N m)] (the tool in the axis direction).
    """
    s = 1j * np.asarray(omega, float)
    angle = plant.angle(s)
    slide = angle * plant.slide(s)  # DrivePlant: one solve, cached between the calls
    out = {
        "motor_angle": angle,
        "motor_speed": s * angle,
        "slide_position": slide,
        "slide_acceleration": s * s * slide,
    }
    if hasattr(plant, "tool"):
        tool = plant.tool(s)
        out["tool_position"] = tool
        out["tool_acceleration"] = s * s * tool
    return out


_call = call_hook  # kept for callers of the old name


def model_frfs(axis, effects, omega=None, *, axis_name: str = "z") -> dict[str, np.ndarray]:
    """Plant FRFs of ``axis`` with ``effects`` on, without the closed loop.

    Parameters
    ----------
    axis : slides.model.design.Axis
        The axis design.
    effects : iterable of (Effect, params)
        Effects and their parameters (a params model or a dict with units), applied in
        slot order like :func:`slides.pipeline.evaluate` (mechanics hooks, then plant hooks).
    omega : array_like, optional
        Frequencies [rad/s]; default :data:`OMEGA`.
    axis_name : {"z", "x"}
        Which axis ``axis`` is (per-axis parameters).

    Returns
    -------
    dict
        See :func:`plant_frfs`.
    """
    from slides.model.effects import SLOTS

    chosen = sorted(effects, key=lambda ep: SLOTS.index(ep[0].slot))
    chosen = [(e, p if not isinstance(p, dict) else e.validate_params(p)) for e, p in chosen]
    from slides.pipeline import axis_plant

    _, pl = axis_plant(axis_name, axis, chosen)
    return plant_frfs(pl, OMEGA if omega is None else omega)


# --- the effect ----------------------------------------------------------------------------


class Params(AxisParams):
    # Bellows couplings for 30-40 mm screws are rated ~10-100 kN m/rad; below 1 kN m/rad
    # the motor-on-coupling mode (sqrt(k / J), J ~ 1e-3 kg m^2) would fall below ~200 Hz,
    # into the axial band; above 1e8 (1e4 x the screw's own G Ip / L ~ 1e4) it is rigid.
    coupling_stiffness: Annotated[quantity("N*m/rad"), Field(ge=1e3, le=1e8)] = 2.0e4
    # Measured torsional damping 0.015-0.034 (thesis Tables 3.4/3.5); 0.2 leaves room
    # for a fit without turning the modes into overdamped ones.
    damping_ratio: Annotated[float, Field(ge=0.0, le=0.2)] = 0.02
    # At least 2 so the nut can sit on an inner node; 16 puts the first two modes within
    # 2e-4 of the continuous solution (h^2 at the inertia-loaded end, h^4 along the
    # shaft); 200 bounds the cost (a few ms per 400-point grid at 16).
    elements: Annotated[int, Field(ge=2, le=200)] = 16
    # Inertia at the screw's driven end (screw-side hub, bearing inner rings, locknut),
    # taken from the motor side so m1 is unchanged; None: half the coupling inertia.
    # 0.1 kg m^2 is ~50 x a 32 mm screw's rotor-side inertia.
    screw_side_inertia: Annotated[quantity("kg*m^2"), Field(ge=0.0, le=0.1)] | None = None
    # Nut distance from the screw's driven end; None: from axial_stiffness.nut_position.v1
    # if it is on, else mid-screw. Checked against the screw length when applied.
    nut_position: Annotated[quantity("m"), Field(ge=0.0, le=20.0)] | None = None
    # Design values, read from the axis when the pipeline passes it to the hook; give
    # them here otherwise. A screw_length shorter than the design's models only that
    # part as twisting (the rest of the screw's inertia stays on the motor side, m1 is
    # unchanged). 20 m bounds any machine-tool screw; G and rho bound metals (steel
    # 80 GPa / 7850 kg/m^3).
    screw_length: Annotated[quantity("m"), Field(gt=0.0, le=20.0)] | None = None
    shear_modulus: Annotated[quantity("Pa"), Field(ge=1e9, le=5e11)] | None = None
    density: Annotated[quantity("kg/m^3"), Field(ge=500.0, le=2.5e4)] | None = None


def torsion_spec(p: Params, mech: AxisMechanics, axis=None) -> TorsionSpec:
    """Resolve ``p`` (one axis) against the mechanics and, if given, the axis design."""
    from slides.model.design import Material

    screw = None if axis is None else axis.screw
    length = p.screw_length or (screw.length if screw is not None else None)
    if length is None:
        raise EffectError(
            "needs the screw length: give params.screw_length (the pipeline does not pass "
            "the axis design to effect hooks)",
            field="effects.torsion.params.screw_length",
        )
    mat = screw.material if screw is not None else Material()
    g_mod = p.shear_modulus or mat.shear_modulus
    rho = p.density or mat.density
    if screw is not None:
        ip = float(tor.polar_moment(screw.diameter))
    else:  # the design's screw inertia rho Ip L fixes Ip
        ip = mech.inertia_screw / (rho * length)
    gr = 2 * math.pi / mech.lead
    j_total = mech.m1 / gr**2
    j_shaft = rho * ip * length
    j_b = mech.inertia_coupling / 2 if p.screw_side_inertia is None else p.screw_side_inertia
    j_m = j_total - j_shaft - j_b
    if j_m <= 0:
        raise EffectError(
            f"screw-side inertia {j_b:.3g} kg m^2 plus the screw {j_shaft:.3g} kg m^2 exceed "
            f"the rotary inertia {j_total:.3g} kg m^2; expected less",
            field="effects.torsion.params.screw_side_inertia",
        )
    a_mech = getattr(mech, "nut_position", None)
    a = p.nut_position
    if a is not None and a_mech is not None and abs(a - a_mech) > 1e-6:
        raise EffectError(
            f"nut_position {a:g} m differs from the axial_stiffness effect's {a_mech:g} m",
            field="effects.torsion.params.nut_position",
        )
    a = a if a is not None else (a_mech if a_mech is not None else length / 2)
    if not 0.0 <= a <= length:
        raise EffectError(
            f"nut position {a:g} m is outside the screw (0..{length:g} m)",
            field="effects.torsion.params.nut_position",
        )
    return TorsionSpec(
        motor_inertia=j_m,
        screw_side_inertia=j_b,
        coupling_stiffness=p.coupling_stiffness,
        torsional_rigidity=g_mod * ip,
        inertia_per_length=rho * ip,
        length=length,
        nut_position=a,
        elements=p.elements,
        damping_ratio=p.damping_ratio,
    )


def plant(axis_name, plant, params: Params, mech, axis=None):
    """Plant hook: ``plant`` with the torsional screw (a :class:`DrivePlant`).

    ``axis`` is the axis design (screw length, diameter, material); without it they come
    from ``params``.
    """
    if not params.applies(axis_name):
        return plant
    t = torsion_spec(params.for_axis(axis_name), mech, axis)
    return as_drive_plant(plant, replace(drive_spec(plant, mech), torsion=t))


def frf(axis, params=None, omega=None, *, axis_name: str = "z") -> dict[str, np.ndarray]:
    """Plant FRFs of ``axis`` with this effect on (see :func:`model_frfs`)."""
    return model_frfs(axis, [(EFFECT, params or {})], omega, axis_name=axis_name)


def torsional_frequencies(plant: DrivePlant, *, above: float | None = None) -> np.ndarray:
    """Elastic modal frequencies of ``plant`` above the axial mode [Hz], ascending.

    ``above`` [Hz] defaults to 1.5 x the two-mass structural resonance (eq. 1.33).
    """
    from slides.physics import drive

    spec = plant.spec
    if above is None:
        g = spec.g
        above = 1.5 * float(
            drive.structural_resonance_frequency(spec.k, spec.inertia * g * g, spec.m2a + spec.m2b)
        )
    f = plant.modal_frequencies()
    return f[f > above]


def fit_coupling_stiffness(axis, first_mode_hz, params=None, *, axis_name: str = "z") -> float:
    """The coupling stiffness [N m/rad] that puts the first torsional mode at ``first_mode_hz``.

    One parameter, one target: the second torsional mode is then a prediction.
    """
    from scipy.optimize import brentq

    from slides.stages.mechanics import axis_mechanics
    from slides.stages.plant import plant as two_mass_plant

    base = EFFECT.validate_params(params or {}) if not isinstance(params, Params) else params
    mech = axis_mechanics(axis)
    p0 = two_mass_plant(mech)

    one = base.for_axis(axis_name).model_dump(exclude={"z", "x"})

    def first(log_k):
        p = Params.model_validate({**one, "coupling_stiffness": float(np.exp(log_k))})
        return torsional_frequencies(plant(axis_name, p0, p, mech, axis=axis))[0] - first_mode_hz

    lo, hi = np.log(1e3) + 1e-12, np.log(1e8) - 1e-12  # inside the bounds of Params
    return float(np.exp(brentq(first, lo, hi, xtol=1e-10)))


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
    plant=plant,
    needs=(
        "screw.length",
        "screw.diameter",
        "screw.lead",
        "screw.material.shear_modulus",
        "screw.material.density",
        "motor.rotor_inertia",
        "motor.coupling_inertia",
        "masses.nut",
        "masses.slide",
        "stiffness",
    ),
)
