"""What the structural plant of an axis is built from: :class:`DriveSpec` and its parts (SI).

The spec starts as the two-mass drive of the axis mechanics
(:meth:`DriveSpec.from_mechanics`); effects edit it (a torsional screw, a tool mode,
viscous friction, the slide's rigid-body modes, the other axis's axial mode), and
:class:`slides.plant.structural.Plant` turns it into frequency responses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slides.physics import cross_axis as ca
from slides.physics import drive
from slides.physics import rigid_body as rb
from slides.physics import torsion as tor
from slides.plant.mechanics import AxisMechanics

#: Machine directions, in the order of every 3-vector here.
DIRECTIONS = ("x", "y", "z")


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
    nut_restraint: float = 0.0  # [N m/rad], parallel to the chain at the nut


@dataclass(frozen=True)
class ToolSpec:
    """Tool-side mode of substructure B: modal mass share, frequency [rad/s], damping [-]."""

    mass_fraction: float
    frequency: float
    damping_ratio: float


@dataclass(frozen=True)
class RigidBodySpec:
    """The slide's rigid-body modes on its pads, ready to evaluate (SI).

    Attributes
    ----------
    feed : str
        The axis direction (the translation left to the drive).
    frequencies : tuple of float
        Undamped modal frequencies [rad/s], ascending (eq. 1.11).
    shapes : tuple of tuple of float
        Mass-normalised mode shapes, shape (6, m), coordinates
        :data:`slides.physics.rigid_body.COORDINATES` (eq. 1.12, 1.13).
    damping : tuple of tuple of float
        ``Q^T C Q`` [1/s], shape (m, m).
    load : tuple of float
        ``Q^T g_nut``: modal force per newton at the nut along the feed.
    output : tuple of tuple of float
        Tool displacement along x, y, z per modal coordinate, shape (3, m).
    """

    feed: str
    frequencies: tuple[float, ...]
    shapes: tuple[tuple[float, ...], ...]
    damping: tuple[tuple[float, ...], ...]
    load: tuple[float, ...]
    output: tuple[tuple[float, ...], ...]

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Eigenfrequencies [Hz], ascending."""
        return np.asarray(self.frequencies) / (2 * np.pi)

    def tool_per_nut_force(self, s) -> np.ndarray:
        """Tool displacement along x, y, z per nut force [m/N], shape ``(len(s), 3)``."""
        return rb.modal_response(s, self.frequencies, self.damping, self.load, self.output)


@dataclass(frozen=True)
class RockingSpec:
    """The slide's pitch on its guideways, coupled both ways to the drive (SI).

    The slide body (mass ``m2b`` less a tool mode's share) pitches about its centre of
    mass; heights are along the guide plane's normal, positive above the centre of mass
    (:mod:`slides.physics.rocking`).

    Attributes
    ----------
    inertia : float
        Pitch inertia about the centre of mass ``J`` [kg m^2].
    stiffness : float
        Guideway pitch stiffness ``k_theta`` [N m/rad].
    damping : float
        Guideway pitch damping ``c_theta`` [N m s/rad].
    drive_offset : float
        Height of the drive line (where the nut pushes) ``h_d`` [m].
    scale_offset : float
        Height of the linear scale's reading head ``h_s`` [m].
    tool_offset : float
        Height of the tool point (where a tool mode hangs, where a tool force acts)
        ``h_t`` [m].
    """

    inertia: float
    stiffness: float
    damping: float
    drive_offset: float
    scale_offset: float
    tool_offset: float

    @property
    def frequency_hz(self) -> float:
        """Pitch frequency of the slide with its translation held, sqrt(k_theta / J) [Hz]."""
        return float(np.sqrt(self.stiffness / self.inertia) / (2 * np.pi))


@dataclass(frozen=True)
class CrossAxisSpec:
    """The other axis's axial mode, inertially coupled to this slide (SI).

    Attributes
    ----------
    direction : str
        The other axis (the direction its slide moves in).
    coupling : float
        Coupling factor ``kappa`` [-].
    coupling_mass : float
        Mass of the upper slide ``m_c`` [kg] (``mu = kappa m_c``).
    mass, stiffness, damping : float
        The other axis's m2 [kg], k [N/m], c [N s/m].
    rotary_mass : float or None
        Its m1 [kg] with a free rotor; None: rotor locked.
    """

    direction: str
    coupling: float
    coupling_mass: float
    mass: float
    stiffness: float
    damping: float
    rotary_mass: float | None = None

    @property
    def frequency_hz(self) -> float:
        """The other mode's own frequency [Hz]: locked-rotor (eq. 2.1) or two-mass (eq. 1.33)."""
        k, m2, m1 = self.stiffness, self.mass, self.rotary_mass
        if m1 is None:
            return float(drive.locked_rotor_frequency(k, m2))
        return float(drive.structural_resonance_frequency(k, m1, m2))

    def dynamic_stiffness(self, s) -> np.ndarray:
        """The other slide's dynamic stiffness along its axis [N/m]."""
        return ca.other_mode_dynamic_stiffness(
            s, self.mass, self.stiffness, self.damping, self.rotary_mass
        )

    def substructure_b(self, s, y22b, y32b, tool_mass=0.0):
        """This axis's substructure B with the other mode coupled (see
        :func:`slides.physics.cross_axis.coupled_slide_receptances`)."""
        return ca.coupled_slide_receptances(
            s,
            y22b,
            y32b,
            self.coupling,
            self.coupling_mass,
            self.dynamic_stiffness(s),
            tool_mass,
        )

    def extend(
        self, mass, stiffness, damping, *, nut: int, g: float, tool=None, slide=None, base=None
    ):
        """The axis's matrices with the other mode's degrees of freedom added.

        Parameters
        ----------
        mass, stiffness, damping : ndarray, shape (n, n)
            The axis's matrices (:meth:`slides.plant.structural.Plant.assembled`),
            angle-equivalent coordinates (``q = g x``).
        nut : int
            Index of the nut, where the slide's mass sits.
        g : float
            2 pi / lead [rad/m].
        tool : (float, float) or None
            Stiffness [N/m] and damping [N s/m] of the tool mode whose coordinate is the
            last one (it stays last), or None without a tool mode.
        slide, base : ndarray, shape (n,), or None
            Rows reading ``g`` times the slide's feed translation (its centre of mass, the
            motion the other slide rides on) and ``g`` times the feed motion of the point
            the tool mode hangs on; None: the nut's coordinate (a slide that does not
            pitch, :class:`RockingSpec`).

        Returns
        -------
        mass, stiffness, damping : ndarray, shape (n + 1, n + 1) or (n + 2, n + 2)
            With the other slide ``q`` [m] (and its free rotor), the cross mass ``mu / g``
            between ``q`` and the nut (the kinetic energy's ``mu x' q'``) and the tool
            mode's spring re-attached to the upper slide's feed motion ``x + kappa q``.
        """
        n0 = mass.shape[0]
        e = 1 if self.rotary_mass is None else 2
        n = n0 + e
        old = list(range(n0))
        new = list(range(n0 - 1, n0 - 1 + e)) if tool is not None else list(range(n0, n))
        if tool is not None:
            old[-1] = n - 1
        out = []
        for a in (mass, stiffness, damping):
            b = np.zeros((n, n))
            b[np.ix_(old, old)] = a
            out.append(b)
        m, k, c = out
        q = new[0]
        m[q, q] = self.mass
        if slide is None:
            m[nut, q] = m[q, nut] = self.coupling * self.coupling_mass / g
        else:  # the cross mass couples q with the slide's translation, a row of coordinates
            row = np.zeros(n)
            row[old] = slide
            m[:, q] += self.coupling * self.coupling_mass / g * row
            m[q, :] += self.coupling * self.coupling_mass / g * row
        if self.rotary_mass is None:
            k[q, q] += self.stiffness
            c[q, q] += self.damping
        else:
            r = new[1]
            m[r, r] = self.rotary_mass
            pair = np.array([[1.0, -1.0], [-1.0, 1.0]])
            k[np.ix_([q, r], [q, r])] += self.stiffness * pair
            c[np.ix_([q, r], [q, r])] += self.damping * pair
        if tool is not None:
            # the tool spring acts on (t - x - kappa q) g (angle-equivalent) instead of
            # (t - x) g: add kt / g^2 (v v^T - w w^T) with v = w - g kappa e_q
            t = n - 1
            w = np.zeros(n)
            if base is None:
                w[t], w[nut] = 1.0, -1.0
            else:
                w[old] = -np.asarray(base, float)
                w[t] += 1.0
            v = w.copy()
            v[q] = -g * self.coupling
            for mat, val in ((k, tool[0]), (c, tool[1])):
                mat += val / g**2 * (np.outer(v, v) - np.outer(w, w))
        return m, k, c


@dataclass(frozen=True)
class DriveSpec:
    """Everything the structural plant of one axis is built from (SI).

    ``feed`` is the axis direction; ``m1`` the equivalent rotary mass of motor, coupling
    and screw (eq. 1.31, the only place the rotary inertia is stored: the rotary view is
    :attr:`rotary_inertia`); ``m2a`` the nut, ``m2b`` the slide with its attachments (eq.
    2.7); ``k, c`` the axial chain; ``b1, b2`` viscous friction on the motor side and on
    the slide (fig. 1.18, translational equivalents). The optional parts: ``torsion``
    (motor, coupling and screw as a torsional shaft), ``tool`` (a tool mode on the
    slide), and the slide's out-of-feed parts ``rigid_body`` (its modes on the
    hydrostatic pads, one-way) and ``cross`` (the other axis's axial mode, two-way).
    ``k_guide, c_guide`` tie the slide body to the frame along the feed through its guides
    (a spring [N/m] and a viscous damper [N s/m], e.g. the pre-sliding stiffness of
    roller or sliding guideways); 0 for guides that carry no feed force at rest (the
    thesis's hydrostatic pads, §1.3); they act through the slide's centre of mass.
    ``rocking`` lets the slide body pitch on its guideways, driven by the nut off its
    centre of mass and seen at the scale and the tool (:class:`RockingSpec`, two-way).
    """

    feed: str
    lead: float
    m1: float
    m2a: float
    m2b: float
    k: float
    c: float
    b1: float = 0.0
    b2: float = 0.0
    torsion: TorsionSpec | None = None
    tool: ToolSpec | None = None
    rigid_body: RigidBodySpec | None = None
    cross: CrossAxisSpec | None = None
    k_guide: float = 0.0
    c_guide: float = 0.0
    rocking: RockingSpec | None = None

    @classmethod
    def from_mechanics(cls, mech: AxisMechanics, feed: str) -> DriveSpec:
        """The two-mass drive of ``mech`` (axis direction ``feed``)."""
        return cls(feed, mech.lead, mech.m1, mech.m2a, mech.m2b, mech.k, mech.c)

    @property
    def g(self) -> float:
        """Rotation per translation, 2 pi / lead [rad/m]."""
        return float(drive.rotation_per_translation(self.lead))

    @property
    def m2(self) -> float:
        return self.m2a + self.m2b

    @property
    def rotary_inertia(self) -> float:
        """Motor, coupling and screw inertia m1 (l / 2 pi)^2 [kg m^2]."""
        return self.m1 / self.g**2

    @property
    def is_two_mass(self) -> bool:
        """True when the spec is the bare two-mass drive (no part, no friction)."""
        return (
            self.torsion is None
            and self.tool is None
            and self.rigid_body is None
            and self.cross is None
            and self.rocking is None
            and self.b1 == 0.0
            and self.b2 == 0.0
            and not self.has_guide
        )

    @property
    def has_guide(self) -> bool:
        """True when the guides tie the slide to the frame (``k_guide`` or ``c_guide``)."""
        return self.k_guide != 0.0 or self.c_guide != 0.0

    @property
    def has_tool(self) -> bool:
        """True when the tool is modelled apart from the slide (a tool mode).

        A tool mode of zero modal mass still moves the tool through its own transfer,
        but gives no degree of freedom a force could act on (:attr:`has_tool_dof`).
        """
        return self.tool is not None

    @property
    def has_tool_dof(self) -> bool:
        """True when the tool is a degree of freedom with mass (a force can act on it)."""
        return self.tool is not None and self.tool.mass_fraction > 0

    def substructure_a(self) -> dict:
        """Matrices of substructure A (motor ... nut), angle-equivalent coordinates."""
        if self.torsion is None:
            return tor.rigid_drive_matrices(
                inertia=self.rotary_inertia,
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
            nut_restraint=t.nut_restraint,
        )

    def slide_and_tool_masses(self) -> tuple[float, float]:
        """The slide body's and the tool mode's share of m2b [kg]."""
        mu = 0.0 if self.tool is None else self.tool.mass_fraction
        return (1.0 - mu) * self.m2b, mu * self.m2b
