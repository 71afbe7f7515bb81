"""Truth models: one ball-screw axis in physical coordinates, two structures, four damping forms.

Everything here is numpy/scipy written for the campaign; nothing comes from ``slides``.
The structures are deliberately *not* the library's (its two-mass plant with a chain
spring, its 16-element mixed-inertia torsional shaft re-meshed at the nut, its tool mass
on a spring joined by substructuring):

``lumped``
    motor rotor ``J_m`` -- coupling spring ``k_c`` -- a torsionally **rigid** screw
    (one inertia ``J_s``: screw, hub, screw-side coupling half) -- an axial screw DOF
    ``u`` (mass ``share * rho A L``) on the support spring (side plate, bearings and
    EA / span in series) -- the nut contact spring ``k_nut`` -- the slide (nut + slide
    body) -- optionally a tool mass. Without the torsion effect motor and screw are one
    rigid rotor.
``distributed``
    the screw as two independent finite-element meshes over its true length: ``N_t``
    torsional elements (effective ``G J = gj_factor * G Ip``, consistent inertia
    ``rho Ip h / 6 [[2, 1], [1, 2]]``) and ``N_a`` axial rod elements (``EA / h``,
    consistent mass ``rho A h / 6 [[2, 1], [1, 2]]``); the thrust bearing (side plate
    and bearings in series) is a spring from axial node 0 to ground, the far end free
    axially (fixed-supported); the nut couples the two meshes and the slide by **linear
    interpolation** at its true position (no node there). Without the torsion effect
    the torsional mesh is one rigid rotor, the axial mesh stays.

A **fixed-fixed** screw (:class:`FixedFixed`; the design file says fixed-supported) has a
second thrust bearing at the far end, its own stiffness in series with its own span:
in the lumped structure the two branches (near bearing + ``EA / a``, far bearing +
``EA / (L - a)``) act in parallel on the nut; in the distributed one the axial mesh gets
a spring to ground at both ends. The nut then sits at ``a(p) = a0 + direction * p``
(it moves with the slide), so the axial mode moves with position.

A **rocking** slide (:class:`Rocking`): a pitch DOF ``psi`` of the slide on its
guideways' rotational stiffness; the nut acts at ``x + e_nut psi``, the linear scale
reads ``x + e_scale psi``, the tool ``x + e_tool psi`` (offsets from the centre of mass).

The nut contact is the only link between rotation and translation: its extension is
``delta = u(a) + theta(a) / g - x_c`` (``g = 2 pi / lead``, ``x_c`` the slide's contact
point), stiffness ``k_nut``.

Where the nut sits (``a`` from the screw's driven end, where the thrust bearing is):
with the nut-span effect the axial mesh sees the nut at ``a(p) = a0 + direction * p``
(slide position ``p``), so EA / a changes with position; without it the axial nut point
stays at the design's effective length (the design's constant chain stiffness, which is
what "no nut-span effect" means). The torsional nut point always moves with the slide
(``torsion.nut_at_zero + torsion.direction * p``); it matters only with torsion.

Damping forms (:data:`DAMPING_FORMS`), applied per *group* of springs (axial chain,
torsion, tool, outside, rocking), each group with a damping ratio at its own reference mode:

``modal``       the drive train's own modes (rotor, coupling, screw, free at the nut)
                each with the torsion group's ratio, ``C = M Phi diag(2 zeta w) Phi^T M``
                on the rotational DOFs; the other groups as ``rayleigh``. (A modal
                damping matrix of the whole axis would couple the rotor's velocity
                into the tool and slide -- non-local forces that lift the tool FRF by
                20-35 dB at 3 kHz -- so it is applied per component.)
``rayleigh``    stiffness-proportional ``C_g = beta_g K_g`` per group, ``beta_g = 2 zeta_g
                / omega_g`` (no mass term: the axis floats, ``alpha M`` would be friction
                to ground);
``hysteretic``  ``K_g (1 + i eta_g)``, ``eta_g = 2 zeta_g`` (frequency-independent loss);
``discrete``    dashpots on the contact springs only (coupling, tool, outside, rocking); the
                screw's torsional elements undamped.

The axial chain is the nominal part: in every form it keeps the design's viscous
damping, ``c_i / k_i = c / k(p)`` on each of its springs (side plate, bearings, screw
elements, nut; ``k(p)`` the chain's static stiffness at the slide position), which in
series is exactly the design's ``c = 3e-5 s * k_nut`` across the chain -- also when the
nut span changes ``k`` (the nut's damping does not depend on where it sits, thesis ch. 4
assumption 4). A hysteretic or contacts-only chain
damping loses the design's ``c s`` zero at ``k / (2 pi c) = 1.7 kHz`` and changes the
slide FRFs above 1 kHz by 40-150 %, which is not "nominal".

The screw's axial inertia is kept at :data:`AXIAL_MASS_FACTOR` of ``rho A L`` for the
same reason: the full 4.5 kg put the screw's local axial mode (on bearings and nut) at
3-4 kHz and change the slide FRFs by 10-30 % above 1 kHz -- physics outside the library
(a hypothesis for Appendix A's 1867 Hz peak, which
tests/physics/test_screw_axial_appendix_a_1867.py weighs), not part of the design's model.

Viscous friction (the friction effect) is a dashpot to ground on the motor rotor (or
the screw's driven end) and/or the slide, added to every form.

Sensors: the motor encoder reports ``theta_m`` (minus the motor housing's angle when it
has a mount mode), delayed by ``delay.speed``; the linear encoder reports the slide's
reading point, delayed by ``delay.position``; the tool accelerometer reports the tool
point, no delay. Delays are pure ``exp(-s T)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

from .design import AxisDesign

STRUCTURES = ("lumped", "distributed")
#: Share of the screw's axial inertia kept in the nominal part (see the module docstring)
AXIAL_MASS_FACTOR = 2e-3
DAMPING_FORMS = ("modal", "rayleigh", "hysteretic", "discrete")
OUTSIDE_KINDS = ("encoder_head", "cover_plate", "motor_mount")


# --------------------------------------------------------------------------- hidden physics
@dataclass(frozen=True)
class Torsion:
    """A compliant drive train (the library's ``torsion.coupled_screw.v1`` should be named).

    Attributes
    ----------
    coupling_stiffness : float
        Coupling torsional stiffness [N m/rad].
    gj_factor : float
        Effective torsional rigidity over the geometric ``G Ip`` [-] (distributed only).
    coupling_split : float
        Share of the coupling inertia on the motor side [-].
    hub_inertia : float
        Extra screw-side inertia (bearing rings, locknut) taken from the rotor [kg m^2].
    screw_inertia_factor : float
        True screw inertia over ``rho Ip L`` [-]; the rotor takes the difference.
    damping_ratio : float
        The torsion group's damping ratio [-].
    nut_at_zero : float
        Nut distance from the driven end at slide position 0 [m].
    direction : {-1, 1}
        Sign of ``d a / d p``.
    elements : int
        Torsional elements (distributed).
    """

    coupling_stiffness: float
    gj_factor: float = 1.0
    coupling_split: float = 0.5
    hub_inertia: float = 0.0
    screw_inertia_factor: float = 1.0
    damping_ratio: float = 0.02
    nut_at_zero: float = 0.6
    direction: int = -1
    elements: int = 60


@dataclass(frozen=True)
class NutSpan:
    """Screw axial stiffness EA / a(p), ``a(p) = span_at_zero + direction * p`` [m]."""

    span_at_zero: float
    direction: int = -1


@dataclass(frozen=True)
class Tool:
    """A tool-side mass on a spring (frequency on a held slide) [-, Hz, -, -].

    ``sensor_participation``: the accelerometer reads ``x + r (x_tool - x)`` (it sits
    on the mode shape, not necessarily on the modal mass).
    """

    mass_fraction: float
    frequency: float
    damping_ratio: float = 0.03
    sensor_participation: float = 1.0


@dataclass(frozen=True)
class Delay:
    """Pure delays of the linear encoder (``position``) and the motor encoder (``speed``) [s]."""

    position: float = 0.0
    speed: float = 0.0


@dataclass(frozen=True)
class Friction:
    """Viscous friction [N s/m, translational equivalents ``b_rot g^2`` on the motor side].

    ``motor_at``: ``"rotor"`` or ``"screw"`` (the screw's driven end, e.g. bearing drag).
    """

    motor: float = 0.0
    slide: float = 0.0
    motor_at: str = "rotor"


@dataclass(frozen=True)
class FixedFixed:
    """Thrust bearings at both ends of the screw (fixed-fixed; the design says fixed-supported).

    The nut at ``a(p) = span_at_zero + direction * p`` from the driven end splits the
    screw (bearing to bearing: the truth's screw length ``L``) into two spans, each in
    series with its own bearing and side plate: ``k_near`` (the design's side plate and
    bearings, or ``near_support``) with ``EA / a`` and ``far_support`` with ``EA / (L -
    a)``; the two branches act in parallel on the nut (lumped), or the axial mesh has a
    spring to ground at both ends (distributed). The axial mode moves with the slide
    because ``a (L - a)`` does (stiffest with the nut at mid-screw).

    Attributes
    ----------
    far_support : float
        Far bearing and its side plate in series [N/m].
    span_at_zero : float
        Nut distance from the driven-end bearing at slide position 0 [m].
    direction : {-1, 1}
        Sign of ``d a / d p``.
    near_support : float, optional
        Driven-end bearing and side plate in series [N/m] (None: the design's).
    """

    far_support: float
    span_at_zero: float
    direction: int = -1
    near_support: float | None = None


@dataclass(frozen=True)
class Rocking:
    """The slide pitching on its guideways (a rigid-body mode; library: ``rocking.pitch.v1``).

    Pitch inertia ``m_x rho^2`` (``m_x`` the slide's translating mass, ``rho`` the
    gyration radius) on the guideways' rotational stiffness to ground, chosen so the
    pitch alone (slide held in x) rings at ``frequency``. The drive line (the nut) acts
    ``nut_offset`` from the pitch centre, so the screw force excites the pitch (it
    lies below or above the centre of mass); the linear scale reads ``x +
    encoder_offset * psi``, the tool ``x + tool_offset * psi`` [m, signed].
    ``frequency`` is the local mode's own frequency [Hz]; the coupled one is in the
    case's truth.json (``rocking_frequency``).
    """

    frequency: float
    damping_ratio: float = 0.03
    gyration_radius: float = 0.2
    nut_offset: float = 0.06
    encoder_offset: float = 0.1
    tool_offset: float = 0.25


@dataclass(frozen=True)
class Outside:
    """Physics outside the library.

    ``encoder_head``  the linear encoder's reading head on a bracket: a base-excited
                      resonator, the reading ``x (1 - r s^2 / (s^2 + 2 z w s + w^2))``;
    ``cover_plate``   the tool accelerometer on a cover plate bolted to the tool side: the
                      plate is a base-excited resonator (no feedback on the structure),
                      the reading ``a_tool (1 - r s^2 / (s^2 + 2 z w s + w^2))`` -- a
                      resonance with an anti-resonance above it, seen only at the tool
                      (the thesis's 305 Hz cover-plate mode, there seen in y);
    ``motor_mount``   the motor housing (``inertia_ratio`` x the rotor-side inertia) on a
                      torsional mount to ground; the torque reacts on it and the encoder
                      reads rotor minus housing.

    (The slide's guideway rocking, outside the library before ``rocking.pitch.v1``, is
    :class:`Rocking`.) ``frequency`` is the local mode's own frequency [Hz]; the coupled
    one is in the case's truth.json.
    """

    kind: str
    frequency: float
    damping_ratio: float = 0.03
    participation: float = 0.25
    inertia_ratio: float = 20.0


@dataclass(frozen=True)
class Truth:
    """One measured machine: nominal values, structure, damping form and hidden physics.

    ``design`` holds the nominal values (the design's, or spread by a few per cent);
    ``screw_length`` the true screw length (None: the design's); ``axial_elements`` the
    axial mesh (distributed); ``screw_mass_share`` the lumped axial screw mass as a
    share of ``rho A L``; ``axial_mass_factor`` the share of the screw's axial inertia
    kept (module docstring).
    """

    design: AxisDesign
    structure: str = "lumped"
    damping: str = "rayleigh"
    axial_elements: int = 60
    screw_mass_share: float = 0.33
    axial_mass_factor: float = AXIAL_MASS_FACTOR
    screw_length: float | None = None
    torsion: Torsion | None = None
    nut_span: NutSpan | None = None
    tool: Tool | None = None
    delay: Delay | None = None
    friction: Friction | None = None
    outside: Outside | None = None
    fixed_fixed: FixedFixed | None = None
    rocking: Rocking | None = None
    _ref: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.structure not in STRUCTURES:
            raise ValueError(f"structure {self.structure!r}; expected one of {STRUCTURES}")
        if self.damping not in DAMPING_FORMS:
            raise ValueError(f"damping {self.damping!r}; expected one of {DAMPING_FORMS}")
        if self.outside is not None and self.outside.kind not in OUTSIDE_KINDS:
            raise ValueError(f"outside kind {self.outside.kind!r}; expected {OUTSIDE_KINDS}")
        if self.fixed_fixed is not None and self.nut_span is not None:
            raise ValueError("fixed_fixed carries its own nut span: no nut_span with it")

    # ---- geometry ---------------------------------------------------------------------
    @property
    def length(self) -> float:
        return self.design.length if self.screw_length is None else self.screw_length

    def axial_nut(self, p: float) -> float:
        """Where the axial mesh sees the nut at slide position ``p`` [m]."""
        span = self.nut_span or self.fixed_fixed
        if span is None:
            return self.design.effective_length
        return span.span_at_zero + span.direction * p

    def near_support(self) -> float:
        """The driven-end thrust bearing and side plate in series [N/m]."""
        ff = self.fixed_fixed
        if ff is None or ff.near_support is None:
            return self.design.bearing_support
        return ff.near_support

    def chain_stiffness(self, p: float) -> float:
        """Static axial stiffness from the rotor to the slide's contact point [N/m]: the
        support (one bearing branch, or two in parallel when fixed-fixed) and the nut in
        series."""
        d = self.design
        a = self.axial_nut(p)
        ff = self.fixed_fixed
        if ff is None:
            return d.chain(a)
        k_sup = 1.0 / (1.0 / self.near_support() + 1.0 / d.screw_axial(a))
        k_sup += 1.0 / (1.0 / ff.far_support + 1.0 / d.screw_axial(self.length - a))
        return 1.0 / (1.0 / k_sup + 1.0 / d.nut_stiffness)

    def torsional_nut(self, p: float) -> float:
        """Where the torsional mesh sees the nut at slide position ``p`` [m]."""
        t = self.torsion
        return self.length / 2 if t is None else t.nut_at_zero + t.direction * p

    def without(self, *names: str) -> Truth:
        """A copy with the named hidden physics switched off (``"tool"``, ``"delay"`` ...)."""
        return replace(self, **{n: None for n in names})

    # ---- reference damping values (position independent) -------------------------------
    def group_damping(self) -> dict[str, tuple[float, float]]:
        """``{group: (zeta, omega_ref [rad/s])}`` of the damping groups."""
        if "groups" in self._ref:
            return self._ref["groups"]
        d = self.design
        w_ax = 2 * math.pi * d.axial_frequency()
        beta_ax = d.axial_damping / d.chain()
        # the design's ratio at its axial mode, for reference: the chain's dashpots follow
        # c / k(p) at every position (assemble)
        out = {"axial": (beta_ax * w_ax / 2, w_ax)}
        if self.tool is not None:
            out["tool"] = (self.tool.damping_ratio, 2 * math.pi * self.tool.frequency)
        if self.outside is not None:
            out["outside"] = (self.outside.damping_ratio, 2 * math.pi * self.outside.frequency)
        if self.rocking is not None:
            out["rocking"] = (self.rocking.damping_ratio, 2 * math.pi * self.rocking.frequency)
        if self.torsion is not None:
            # provisional omega: the undamped assembly below reads only the zeta
            self._ref["groups"] = {**out, "torsion": (self.torsion.damping_ratio, 1.0)}
            mid = 0.5 * sum(d.travel)
            w = self.group_frequency("torsion", mid) * 2 * math.pi
            out["torsion"] = (self.torsion.damping_ratio, w)
        self._ref["groups"] = out
        return out

    # ---- assembly ----------------------------------------------------------------------
    def assemble(self, p: float) -> _System:
        """The undamped matrices, damper data, input and output vectors at slide position ``p``."""
        d = self.design
        b = _Builder()
        g = d.g
        length = self.length
        t = self.torsion
        o = self.outside
        # -- rotation
        j_total = d.total_inertia
        if t is None:
            rotor = b.dof("theta_rotor", j_total)
            motor, nut_rot = rotor, {rotor: 1.0}
            screw_end = rotor
        else:
            j_hub = (1 - t.coupling_split) * d.coupling_inertia + t.hub_inertia
            j_screw = t.screw_inertia_factor * d.density * d.polar_moment * length
            j_m = j_total - j_hub - j_screw
            if j_m <= 0:
                raise ValueError(f"motor inertia {j_m:g} kg m^2 <= 0")
            motor = b.dof("theta_motor", j_m)
            kc = t.coupling_stiffness
            _, w_t = self._zeta_omega("torsion")
            c_coupling = 2 * t.damping_ratio / w_t * kc
            if self.structure == "lumped":
                s = b.dof("theta_screw", j_hub + j_screw)
                b.spring("torsion", {motor: 1.0, s: -1.0}, kc, c_coupling)
                nut_rot, screw_end = {s: 1.0}, s
            else:
                n = t.elements
                h = length / n
                nodes = [b.dof(f"theta_{i}") for i in range(n + 1)]
                b.mass(nodes[0], nodes[0], j_hub)
                inertia = t.screw_inertia_factor * d.density * d.polar_moment
                gj = t.gj_factor * d.shear_modulus * d.root_polar_moment
                for i in range(n):
                    b.element("torsion", nodes[i], nodes[i + 1], gj / h, inertia * h)
                b.spring("torsion", {motor: 1.0, nodes[0]: -1.0}, kc, c_coupling)
                nut_rot, screw_end = _interpolate(nodes, h, self.torsional_nut(p)), nodes[0]
        housing = None
        if o is not None and o.kind == "motor_mount":
            jh = o.inertia_ratio * j_total
            housing = b.dof("theta_housing", jh)
            kh = jh * (2 * math.pi * o.frequency) ** 2
            b.spring("outside", {housing: 1.0}, kh, 2 * o.damping_ratio / _w(o.frequency) * kh)
        # -- axial chain
        a = self.axial_nut(p)
        ff = self.fixed_fixed
        if not 0.0 < a <= length or (ff is not None and a >= length):
            raise ValueError(f"axial nut point {a:g} m outside the screw (0, {length:g}]")
        if self.structure == "lumped":
            k_sup = 1.0 / (1.0 / self.near_support() + 1.0 / d.screw_axial(a))
            if ff is not None:  # the far branch in parallel
                k_sup += 1.0 / (1.0 / ff.far_support + 1.0 / d.screw_axial(length - a))
            mu = self.screw_mass_share * self.axial_mass_factor
            u = b.dof("u_screw", mu * d.density * d.area * length)
            b.spring("axial", {u: 1.0}, k_sup)
            nut_ax = {u: 1.0}
        else:
            n = self.axial_elements
            h = length / n
            nodes = [b.dof(f"u_{i}") for i in range(n + 1)]
            ea = d.youngs_modulus * d.root_area
            for i in range(n):
                rho_a = self.axial_mass_factor * d.density * d.area
                b.element("axial", nodes[i], nodes[i + 1], ea / h, rho_a * h)
            b.spring("axial", {nodes[0]: 1.0}, self.near_support())
            if ff is not None:
                b.spring("axial", {nodes[-1]: 1.0}, ff.far_support)
            nut_ax = _interpolate(nodes, h, a)
        # -- slide, tool, rocking
        tool = self.tool
        m_tool = 0.0 if tool is None else tool.mass_fraction * d.slide_mass
        x = b.dof("x_slide", d.nut_mass + d.slide_mass - m_tool)
        contact = {x: 1.0}
        reading = {x: 1.0}
        tool_point = {x: 1.0}
        rk = self.rocking
        if rk is not None:
            ip = (d.nut_mass + d.slide_mass - m_tool) * rk.gyration_radius**2
            psi = b.dof("psi_slide", ip)
            kp = ip * _w(rk.frequency) ** 2
            b.spring("rocking", {psi: 1.0}, kp, 2 * rk.damping_ratio / _w(rk.frequency) * kp)
            contact[psi] = rk.nut_offset
            reading[psi] = rk.encoder_offset
            tool_point[psi] = rk.tool_offset
        if tool is not None:
            xt = b.dof("x_tool", m_tool)
            kt = m_tool * _w(tool.frequency) ** 2
            b.spring(
                "tool", {x: 1.0, xt: -1.0}, kt, 2 * tool.damping_ratio / _w(tool.frequency) * kt
            )
            r = tool.sensor_participation
            tool_point[x] = tool_point[x] - r
            tool_point[xt] = r
        nut = {i: w / g for i, w in nut_rot.items()}
        for i, w in nut_ax.items():
            nut[i] = nut.get(i, 0.0) + w
        for i, w in contact.items():
            nut[i] = nut.get(i, 0.0) - w
        b.spring("axial", nut, d.nut_stiffness)
        # -- friction
        f = self.friction
        if f is not None:
            if f.motor > 0:
                at = motor if f.motor_at == "rotor" else screw_end
                b.ground_damper({at: 1.0}, f.motor / g**2)
            if f.slide > 0:
                b.ground_damper({x: 1.0}, f.slide)
        torque = {motor: 1.0}
        angle = {motor: 1.0}
        if housing is not None:
            torque[housing] = -1.0
            angle[housing] = -1.0
        return b.build(
            inputs=torque,
            outputs={"angle": angle, "slide": reading, "tool": tool_point},
            axial_beta=d.axial_damping / self.chain_stiffness(p),
        )

    def _zeta_omega(self, group: str) -> tuple[float, float]:
        return self.group_damping()[group]

    # ---- modes ---------------------------------------------------------------------------
    def modes(self, p: float) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Undamped ``(frequency [Hz], mass-normalised shapes, {group: strain energy share})``."""
        sys_ = self.assemble(p)
        return sys_.modes()

    def group_frequency(self, group: str, p: float) -> float:
        """Frequency [Hz] of the lowest elastic mode with most of its strain energy in ``group``."""
        f, _, share = self.modes(p)
        s = np.where(f > 0, share[group], -1.0)
        major = np.flatnonzero(s >= 0.5)
        return float(f[major[0]] if major.size else f[int(np.argmax(s))])

    def outside_frequency(self, p: float) -> float | None:
        """The coupled frequency [Hz] of the outside-library mode at ``p`` (None without one)."""
        if self.outside is None:
            return None
        if self.outside.kind in ("encoder_head", "cover_plate"):  # base-excited: no feedback
            return float(self.outside.frequency)
        return self.group_frequency("outside", p)

    def rocking_frequency(self, p: float) -> float | None:
        """The coupled frequency [Hz] of the slide's pitch mode at ``p`` (None without one)."""
        return None if self.rocking is None else self.group_frequency("rocking", p)

    def torsional_frequency(self, p: float) -> float | None:
        """First mode dominated by torsional strain energy [Hz] (None without torsion)."""
        return None if self.torsion is None else self.group_frequency("torsion", p)

    # ---- responses ---------------------------------------------------------------------
    def receptances(self, p: float, frequency) -> dict[str, np.ndarray]:
        """Per motor torque, no sensor effects: ``angle`` [rad/(N m)] (what the encoder
        sees mechanically), ``slide`` (the encoder's reading point) and ``tool`` [m/(N m)]."""
        sys_ = self.assemble(p)
        s = 2j * np.pi * np.asarray(frequency, float)
        return sys_.solve(s, self.damping, self.group_damping())

    def sensors(self, p: float, frequency) -> dict[str, np.ndarray]:
        """What the instruments report per motor torque: ``angle`` [rad/(N m)] (motor
        encoder), ``slide`` [m/(N m)] (linear encoder), ``tool`` [m/(N m)] (tool point)."""
        f = np.asarray(frequency, float)
        s = 2j * np.pi * f
        r = self.receptances(p, f)
        dl = self.delay or Delay()
        angle = r["angle"] * np.exp(-s * dl.speed)
        slide = r["slide"] * np.exp(-s * dl.position)
        tool = r["tool"]
        o = self.outside
        if o is not None and o.kind in ("encoder_head", "cover_plate"):
            w = _w(o.frequency)
            bracket = 1 - o.participation * s**2 / (s**2 + 2 * o.damping_ratio * w * s + w**2)
            if o.kind == "encoder_head":
                slide = slide * bracket
            else:
                tool = tool * bracket
        return {"angle": angle, "slide": slide, "tool": tool}

    def frfs(self, p: float, frequency) -> dict[str, np.ndarray]:
        """The measurable transfers (keys of :data:`KINDS`) in SI, without noise."""
        f = np.asarray(frequency, float)
        s = 2j * np.pi * f
        m = self.sensors(p, f)
        return {
            "speed": s * m["angle"],
            "slide_angle": m["slide"] / m["angle"],
            "slide_torque": m["slide"],
            "tool": s**2 * m["tool"],
        }


#: measurable transfers: kind -> (input, output, SI unit); ``{axis}`` is the excited axis
KINDS = {
    "speed": ("motor_torque", "motor_speed", "(rad/s)/(N*m)"),
    "slide_angle": ("motor_angle", "slide_position", "m/rad"),
    "slide_torque": ("motor_torque", "slide_position", "m/(N*m)"),
    "tool": ("motor_torque", "tool_acceleration_{axis}", "(m/s^2)/(N*m)"),
}


# --------------------------------------------------------------------------- assembly kit
def _w(f_hz: float) -> float:
    return 2 * math.pi * f_hz


def _interpolate(nodes: list[int], h: float, a: float) -> dict[int, float]:
    """Linear shape-function weights of the point ``a`` on a uniform mesh of spacing ``h``."""
    n = len(nodes) - 1
    u = min(max(a / h, 0.0), n - 1e-12)
    j = int(math.floor(u))
    xi = u - j
    out = {nodes[j]: 1.0 - xi}
    out[nodes[j + 1]] = out.get(nodes[j + 1], 0.0) + xi
    return out


class _Builder:
    """Collects DOFs, masses and springs (as ``k b b^T`` on a sparse vector ``b``)."""

    def __init__(self):
        self.names: list[str] = []
        self.masses: list[tuple[int, int, float]] = []
        self.springs: list[tuple[str, dict[int, float], float, float]] = []
        self.dampers: list[tuple[dict[int, float], float]] = []

    def dof(self, name: str, mass: float = 0.0) -> int:
        self.names.append(name)
        i = len(self.names) - 1
        if mass:
            self.masses.append((i, i, mass))
        return i

    def mass(self, i: int, j: int, m: float) -> None:
        self.masses.append((i, j, m))

    def spring(self, group: str, b: dict[int, float], k: float, c_discrete: float = 0.0) -> None:
        self.springs.append((group, dict(b), float(k), float(c_discrete)))

    def element(self, group: str, i: int, j: int, k: float, m: float) -> None:
        """A two-node element: spring ``k`` (undamped in the discrete form), consistent mass ``m``."""
        self.springs.append((group, {i: 1.0, j: -1.0}, float(k), 0.0))
        self.masses += [(i, i, m / 3), (j, j, m / 3), (i, j, m / 6), (j, i, m / 6)]

    def ground_damper(self, b: dict[int, float], c: float) -> None:
        self.dampers.append((dict(b), float(c)))

    def build(self, inputs, outputs, axial_beta: float) -> _System:
        n = len(self.names)
        m = np.zeros((n, n))
        for i, j, v in self.masses:
            m[i, j] += v
        groups: dict[str, np.ndarray] = {}
        c_discrete = np.zeros((n, n))
        for group, b, k, c in self.springs:
            kg = groups.setdefault(group, np.zeros((n, n)))
            idx = np.fromiter(b, int)
            w = np.fromiter(b.values(), float)
            kg[np.ix_(idx, idx)] += k * np.outer(w, w)
            if c:
                c_discrete[np.ix_(idx, idx)] += c * np.outer(w, w)
        friction = [(_vec(b, n), c) for b, c in self.dampers]
        return _System(
            names=tuple(self.names),
            mass=m,
            stiffness=groups,
            discrete=c_discrete,
            friction=friction,
            input=_vec(inputs, n),
            outputs={k: _vec(v, n) for k, v in outputs.items()},
            axial_beta=axial_beta,
        )


def _direct(s, k, c, m, b, lt) -> np.ndarray:
    """``lt (K + s C + s^2 M)^-1 b`` at every ``s``: one banded LU per frequency after a
    reverse Cuthill-McKee ordering (the meshes are chains); batched dense solves when
    the band is wide (small models, a modally damped screw)."""
    n = m.shape[0]
    pattern = (k != 0) | (c != 0) | (m != 0)
    perm = reverse_cuthill_mckee(sp.csr_matrix(pattern), symmetric_mode=True)
    ix = np.ix_(perm, perm)
    i, j = np.nonzero(pattern[ix])
    bw = int(np.abs(i - j).max())
    if n <= 40 or bw > 24:
        y = np.empty((lt.shape[0], s.size), complex)
        rhs = b.astype(complex)
        for lo in range(0, s.size, 32):
            sc = s[lo : lo + 32]
            a = k[None] + sc[:, None, None] * c[None] + (sc**2)[:, None, None] * m[None]
            q = np.linalg.solve(a, np.broadcast_to(rhs, (sc.size, n))[..., None])[..., 0]
            y[:, lo : lo + sc.size] = lt @ q.T
        return y

    def band(x):
        ab = np.zeros((2 * bw + 1, n), complex)
        ab[bw + i - j, j] = x[ix][i, j]
        return ab

    kb, cb, mb = band(k), band(c), band(m)
    rhs = b[perm].astype(complex)
    ltp = lt[:, perm]
    y = np.empty((lt.shape[0], s.size), complex)
    for t, si in enumerate(s):
        q = sla.solve_banded(
            (bw, bw), kb + si * cb + (si * si) * mb, rhs, overwrite_ab=True, check_finite=False
        )
        y[:, t] = ltp @ q
    return y


def _vec(b: dict[int, float], n: int) -> np.ndarray:
    v = np.zeros(n)
    for i, w in b.items():
        v[i] += w
    return v


@dataclass(frozen=True)
class _System:
    names: tuple[str, ...]
    mass: np.ndarray
    stiffness: dict[str, np.ndarray]
    discrete: np.ndarray
    friction: list
    input: np.ndarray
    outputs: dict[str, np.ndarray]
    axial_beta: float = 0.0

    @property
    def k(self) -> np.ndarray:
        return sum(self.stiffness.values())

    def modes(self):
        lam, phi = sla.eigh(self.k, self.mass)
        lam = np.clip(lam, 0.0, None)
        f = np.sqrt(lam) / (2 * np.pi)
        f[f < 1e-6 * f.max()] = 0.0
        energy = {g: np.sum(phi * (kg @ phi), axis=0) for g, kg in self.stiffness.items()}
        total = np.maximum(sum(energy.values()), 1e-300)
        share = {g: np.where(f > 0, e / total, 0.0) for g, e in energy.items()}
        return f, phi, share

    def solve(self, s: np.ndarray, form: str, groups: dict) -> dict[str, np.ndarray]:
        """Output responses to a unit input at the complex frequencies ``s``."""
        names = list(self.outputs)
        lt = np.array([self.outputs[k] for k in names])
        k, c = self.damped(form, groups)
        y = _direct(s, k, c, self.mass, self.input, lt)
        return dict(zip(names, y, strict=True))

    def damped(self, form: str, groups: dict) -> tuple[np.ndarray, np.ndarray]:
        """(stiffness, possibly complex; viscous damping) of the damping ``form``."""
        c = self.axial_beta * self.stiffness["axial"]  # the design's c (module docstring)
        k = self.k
        others = {g: kg for g, kg in self.stiffness.items() if g != "axial"}
        if form == "hysteretic":
            k = k + sum(2j * groups[g][0] * kg for g, kg in others.items())
        elif form == "discrete":
            c = c + self.discrete
        else:  # rayleigh; modal: rayleigh but the drive train's own modes for torsion
            for g, kg in others.items():
                if not (form == "modal" and g == "torsion"):
                    c = c + 2 * groups[g][0] / groups[g][1] * kg
            if form == "modal" and "torsion" in others:
                c = c + self._torsion_modal(others["torsion"], groups["torsion"][0])
        for v, cf in self.friction:
            c = c + cf * np.outer(v, v)
        return k, c

    def _torsion_modal(self, kt: np.ndarray, zeta: float) -> np.ndarray:
        """``M Phi diag(2 zeta w) Phi^T M`` of the drive train alone (free at the nut)."""
        idx = np.flatnonzero(np.any(kt != 0, axis=1))
        m = self.mass[np.ix_(idx, idx)]
        lam, phi = sla.eigh(kt[np.ix_(idx, idx)], m)
        w = np.sqrt(np.clip(lam, 0.0, None))
        w[w < 1e-6 * w.max()] = 0.0
        mp = m @ phi
        out = np.zeros_like(self.mass)
        out[np.ix_(idx, idx)] = (mp * (2 * zeta * w)) @ mp.T
        return out
