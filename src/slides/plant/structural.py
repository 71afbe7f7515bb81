"""The structural plant of one axis: one multi-input, multi-output frequency response.

Inputs (:data:`INPUTS`): motor torque [N m], force at the slide [N], force at the tool
[N]. Outputs (:data:`OUTPUTS`): motor angle [rad] and speed [rad/s], slide position [m],
tool position [m] (feed, x, y, z) and the nut force on the slide [N], per unit input.
The bare two-mass drive uses the exact rationals of eq. 1.32 / 1.37; any other spec is
joined by dynamic substructuring (eq. 2.5), a pitching slide solved from the assembled
matrices. Conventions and the evaluation: ``docs/structural-plant.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from slides import kept
from slides.physics import drive
from slides.physics import rocking as rk
from slides.physics import structure as st
from slides.physics import substructure as sub
from slides.physics.lti import Rational
from slides.plant.spec import DIRECTIONS, DriveSpec

INPUTS = ("motor_torque", "slide_force", "tool_force")
OUTPUTS = (
    "motor_angle",
    "motor_speed",
    "slide_position",
    "tool_position",
    *(f"tool_position_{d}" for d in DIRECTIONS),
    "nut_force",
)


@dataclass(frozen=True, eq=False)
class TwoMass:
    """The two-mass transfers of a spec as exact rationals (``.tf()``: python-control).

    Attributes
    ----------
    force_to_shaft : Rational
        Eq. 1.32 (with b1, b2), F -> x1 [m/N].
    shaft_to_slide : Rational
        Eq. 1.37, x1 -> x2 [-].
    torque_to_angle : Rational
        T -> phi [rad/(N m)], eq. 1.32 scaled by (2 pi / l)^2.
    angle_to_slide : Rational
        phi -> x2 [m/rad] = l/(2 pi) * eq. 1.37.
    torque_to_slide : Rational
        T -> x2 [m/(N m)].
    """

    force_to_shaft: Rational
    shaft_to_slide: Rational
    torque_to_angle: Rational
    angle_to_slide: Rational
    torque_to_slide: Rational


def two_mass(spec: DriveSpec) -> TwoMass:
    """The two-mass rationals of ``spec`` (eq. 1.32 / 1.37 with b1, b2).

    Exact for a two-mass spec; for a structural one, its low-frequency two-mass model
    (same masses, chain and friction, no torsion, tool, slide parts or guides). Kept per spec
    (the designs of a study repeat their axes; the rationals are never changed).
    """
    try:
        return _two_mass_kept(spec)
    except TypeError:  # a spec that is not hashable: not kept
        return _two_mass(spec)


@kept.memo(
    name="structural.two_mass",
    owner=__name__,
    limit=1024,
    invalidated_by="nothing: a function of the (frozen) drive spec",
)
def _two_mass_kept(spec: DriveSpec) -> TwoMass:
    return _two_mass(spec)


def _two_mass(spec: DriveSpec) -> TwoMass:
    g = spec.g
    n1, n2, den = drive.two_mass_polynomials(spec.m1, spec.m2, spec.k, spec.c, spec.b1, spec.b2)
    f2x1 = Rational(n1, den)
    x1x2 = Rational(n2, n1)
    return TwoMass(
        force_to_shaft=f2x1,
        shaft_to_slide=x1x2,
        torque_to_angle=f2x1 * (g * g),  # T -> F is *g, x1 -> phi is *g
        angle_to_slide=x1x2 * (1.0 / g),
        torque_to_slide=Rational(n2 * g, den),
    )


@kept.memo(
    name="structural.resonances",
    owner=__name__,
    limit=1024,
    invalidated_by="nothing: a function of the (frozen) drive spec",
)
def _resonances_kept(spec: DriveSpec) -> np.ndarray:
    return Plant(spec)._resonances()


def _key(s: np.ndarray) -> tuple:
    return (s.shape, s.tobytes())


@dataclass(frozen=True, eq=False)
class Plant:
    """The structural plant of one axis built from ``spec`` (module docstring).

    :meth:`response` is the frequency-response interface; :meth:`angle` and
    :meth:`slide` are the two motor-torque transfers the cascade multiplies.
    """

    spec: DriveSpec
    _cache: dict = field(default_factory=dict, init=False, repr=False)

    # --- what the spec holds --------------------------------------------------------------
    @property
    def g(self) -> float:
        """Rotation per translation, 2 pi / lead [rad/m]."""
        return self.spec.g

    @property
    def is_two_mass(self) -> bool:
        return self.spec.is_two_mass

    @property
    def has_tool(self) -> bool:
        """The tool is modelled apart from the slide (:attr:`DriveSpec.has_tool`)."""
        return self.spec.has_tool

    @property
    def has_tool_dof(self) -> bool:
        return self.spec.has_tool_dof

    @cached_property
    def two_mass(self) -> TwoMass:
        """The two-mass rationals of the spec (:func:`two_mass`)."""
        return two_mass(self.spec)

    @cached_property
    def _substructure_a(self) -> dict:
        return self.spec.substructure_a()

    # --- the motor-torque transfers of the loop ---------------------------------------------
    def angle(self, s):
        """Motor torque -> motor angle at complex ``s`` [rad/(N m)]."""
        s = np.asarray(s, dtype=complex)
        if self.is_two_mass:
            return self.two_mass.torque_to_angle(s)
        return self._torque(s)["motor_angle"].copy()

    def slide(self, s):
        """Motor angle -> slide position at complex ``s`` [m/rad]."""
        if self.is_two_mass:
            return self.two_mass.angle_to_slide(s)
        r = self._torque(np.asarray(s, complex))
        return r["slide_position"] / r["motor_angle"]

    # --- the frequency-response interface ---------------------------------------------------
    def response(self, s, input: str = "motor_torque") -> dict[str, np.ndarray]:
        """Every output per unit ``input`` at complex ``s`` (:data:`INPUTS`, :data:`OUTPUTS`).

        A force input gives ``motor_angle``, ``motor_speed``, ``slide_position`` and
        ``tool_position`` (the tool along the feed). ``tool_force`` without a tool degree
        of freedom (:attr:`has_tool_dof`) acts on the slide (of a pitching slide: at its
        tool point, whose lever pitches it; ``slide_force`` acts on its drive line).
        """
        s = np.asarray(s, complex)
        if input == "motor_torque":
            if self.is_two_mass:
                r = self._two_mass_torque(s)
            else:
                r = {k: v.copy() for k, v in self._torque(s).items()}
        elif input in ("slide_force", "tool_force"):
            tool_point = self.has_tool_dof or self.spec.rocking is not None
            at = "tool" if input == "tool_force" and tool_point else "slide"
            r = self._two_mass_force(s) if self.is_two_mass else self._matrix_force(s, at)
        else:
            raise ValueError(f"input must be one of {', '.join(INPUTS)}, got {input!r}")
        r["motor_speed"] = s * r["motor_angle"]
        return r

    def frfs(self, omega, input: str = "motor_torque") -> dict[str, np.ndarray]:
        """:meth:`response` on ``omega`` [rad/s] in the measurement vocabulary.

        Adds ``slide_acceleration``, ``tool_acceleration`` and (motor torque in)
        ``tool_acceleration_<d>``, ``s^2`` times the positions; keys as
        :data:`slides.model.measurements.QUANTITIES`.
        """
        s = 1j * np.asarray(omega, float)
        r = self.response(s, input)
        out = {k: v for k, v in r.items() if k != "nut_force"}
        for k in [k for k in out if k.startswith(("slide_position", "tool_position"))]:
            out[k.replace("position", "acceleration")] = s * s * r[k]
        return out

    # --- two-mass evaluation ----------------------------------------------------------------
    def _two_mass_torque(self, s):
        angle = self.angle(s)
        slide = angle * self.slide(s)
        zero = np.zeros(s.shape, complex)
        out = {"motor_angle": angle, "slide_position": slide, "tool_position": slide}
        out.update(
            {f"tool_position_{d}": slide if d == self.spec.feed else zero for d in DIRECTIONS}
        )
        out["nut_force"] = self.spec.m2b * s * s * slide
        return out

    def _two_mass_force(self, s):
        spec = self.spec
        a2s = self.slide(s)
        phi_f = self.angle(s) * a2s  # reciprocity: = torque -> slide position
        ys = 1.0 / (spec.m2 * s * s + spec.c * s + spec.k)  # the blocked-shaft slide
        x_f = ys + a2s * phi_f
        return {"motor_angle": phi_f, "slide_position": x_f, "tool_position": x_f}

    # --- structural evaluation: substructuring (torque in) ----------------------------------
    def substructure_receptances(self, s) -> tuple[np.ndarray, ...]:
        """``Y11A, Y12A, Y21A, Y22A, Y22B, Y32B`` at ``s`` (flattened).

        Substructure A: motor, coupling, screw and nut (unit torque on the motor, unit
        force on the nut); B: the slide with its tool mode, friction b2 and its guides'
        spring and damper to the frame, without the other axis's mode. Without a tool
        mode the tool moves with the slide, ``Y32B = Y22B``.
        """
        s = np.asarray(s, complex).ravel()
        a, spec = self._substructure_a, self.spec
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
        if spec.has_guide:
            # the guides' dynamic stiffness z on the slide body, at the interface point:
            # x2 = Y22B (f - z x2), x3 = Y32B (f - z x2)
            d = 1.0 + (spec.k_guide + spec.c_guide * s) * y22b
            y22b, y32b = y22b / d, y32b / d
        return x[:, 0, 0], x[:, 0, 1], x[:, 1, 0] / spec.g, x[:, 1, 1] / spec.g, y22b, y32b

    def _torque(self, s) -> dict[str, np.ndarray]:
        key = _key(s)
        hit = self._cache.get("torque")
        if hit is not None and hit[0] == key:  # the loop asks for angle and slide at one s
            return hit[1]
        out = self._receptances(s)
        self._cache["torque"] = (key, out)
        return out

    def _receptances(self, s):
        spec = self.spec
        if spec.rocking is not None:
            return self._direct_torque(s)
        shape = s.shape
        s = s.ravel()
        y11a, y12a, y21a, y22a, y22b, y32b = self.substructure_receptances(s)
        zero = np.zeros(s.shape, complex)
        y3o = zero
        if spec.cross is not None:
            y22b, y32b, y3o = spec.cross.substructure_b(
                s, y22b, y32b, spec.slide_and_tool_masses()[1]
            )
        y11, y21, y31 = sub.join(y11a, y12a, y21a, y22a, y22b, y32b)
        nut = y21a / (y22a + y22b)  # interface force per motor torque [N/(N m)], eq. 2.5
        tool = {d: zero.copy() for d in DIRECTIONS}
        tool[spec.feed] = tool[spec.feed] + y31
        if spec.cross is not None:
            tool[spec.cross.direction] = tool[spec.cross.direction] + y3o * nut
        if spec.rigid_body is not None:
            extra = spec.rigid_body.tool_per_nut_force(s) * nut[:, None]
            for i, d in enumerate(DIRECTIONS):
                tool[d] = tool[d] + extra[:, i]
        out = {
            "motor_angle": y11,
            "slide_position": y21,
            "tool_position": tool[spec.feed],
            "nut_force": nut,
        }
        out.update({f"tool_position_{d}": v for d, v in tool.items()})
        return {k: v.reshape(shape) for k, v in out.items()}

    # --- structural evaluation: the assembled matrices (poles, force in) --------------------
    def assembled(self) -> dict:
        """Matrices of the whole axis for poles, zeros and force inputs.

        Substructure A, the slide mass, the other axis's mode (its degrees of freedom
        before the tool's) and the tool DOF last; angle-equivalent coordinates. The
        rigid-body modes are one-way and not in them; an uncoupled other mode
        (``coupling = 0``) is not observable from this axis and is left out. A pitching
        slide adds its pitch coordinate after substructure A (:meth:`_assembled_rocking`).
        """
        a, spec = self._substructure_a, self.spec
        if spec.rocking is not None:
            if "rocking" not in self._cache:  # the matrices are never changed
                self._cache["rocking"] = self._assembled_rocking()
            return self._cache["rocking"]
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
        c[b, b] += (spec.b2 + spec.c_guide) * r2
        k[b, b] += spec.k_guide * r2
        tool = None
        if mt > 0:
            t = spec.tool
            pair = np.array([[1.0, -1.0], [-1.0, 1.0]])
            idx = np.ix_([b, n - 1], [b, n - 1])
            m[n - 1, n - 1] = mt * r2
            k[idx] += mt * t.frequency**2 * r2 * pair
            c[idx] += 2 * t.damping_ratio * t.frequency * mt * r2 * pair
            tool = (mt * t.frequency**2, 2 * t.damping_ratio * t.frequency * mt)
        if spec.cross is not None and spec.cross.coupling != 0:
            m, k, c = spec.cross.extend(m, k, c, nut=b, g=spec.g, tool=tool)
        return {"mass": m, "stiffness": k, "damping": c, "motor": a["motor"], "nut": b}

    def _matrix_force(self, s, at: str) -> dict[str, np.ndarray]:
        """Force column at the slide (the nut DOF) or the tool DOF, by a direct solve.

        Coordinates are angle-equivalent (``q = g x`` for a translating DOF), so a force
        ``F`` there is the generalised force ``F / g`` and the displacement ``q / g``.
        """
        g = self.spec.g
        a = self.assembled()
        if self.spec.rocking is not None:
            return self._rocking_force(s, a, at)
        nut = a["nut"]
        n = a["mass"].shape[0]
        tool = n - 1 if self.has_tool_dof else nut
        ss = s.ravel()
        z = (
            a["mass"][None] * (ss * ss)[:, None, None]
            + a["damping"][None] * ss[:, None, None]
            + a["stiffness"][None]
        )
        rhs = np.zeros((ss.size, n, 1), complex)
        rhs[:, tool if at == "tool" else nut, 0] = 1.0 / g
        x = np.linalg.solve(z, rhs)[..., 0]
        return {
            "motor_angle": x[:, a["motor"]].reshape(s.shape),
            "slide_position": (x[:, nut] / g).reshape(s.shape),
            "tool_position": (x[:, tool] / g).reshape(s.shape),
        }

    # --- a slide that pitches (RockingSpec): the assembled matrices, solved directly ---------
    def _assembled_rocking(self) -> dict:
        """:meth:`assembled` with the slide's pitch (:class:`~slides.plant.spec.RockingSpec`).

        The slide's coordinates are the nut's (the contact point ``x_c`` on the drive line,
        shared with substructure A) and the pitch ``theta`` as ``u = g L theta`` (``L =
        sqrt(J / m_s)``, so that both carry masses of one order), right after A; the
        slide's matrices are :func:`slides.physics.rocking.slide_matrices` (the guides'
        feed spring and dampers through the centre of mass). A tool mode hangs on the
        tool point ``x_c + (h_t - h_d) theta``; the other axis's mode rides on the
        centre of mass ``x_c - h_d theta``.
        """
        a, spec, p = self._substructure_a, self.spec, self.spec.rocking
        g = spec.g
        ms, mt = spec.slide_and_tool_masses()
        length = float(np.sqrt(p.inertia / ms))
        na = a["mass"].shape[0]
        b, u = a["nut"], na
        n = na + 1 + (1 if mt > 0 else 0)
        m, k, c = (np.zeros((n, n)) for _ in range(3))
        m[:na, :na] = a["mass"]
        k[:na, :na] = a["stiffness"]
        c[:na, :na] = a["damping_relative"] + a["damping_absolute"]
        ms2, cs2, ks2 = rk.slide_matrices(
            ms,
            p.inertia,
            p.stiffness,
            p.damping,
            p.drive_offset,
            translational_stiffness=spec.k_guide,
            translational_damping=spec.b2 + spec.c_guide,
        )
        scale = np.diag([1.0 / g, 1.0 / (g * length)])  # (x_c, theta) per (q_b, u)
        idx = np.ix_([b, u], [b, u])
        for mat, part in ((m, ms2), (c, cs2), (k, ks2)):
            mat[idx] += scale @ part @ scale

        def row(offset):  # g times the feed motion at ``offset``, per coordinate
            r = np.zeros(n)
            r[b], r[u] = rk.point_row(offset, p.drive_offset) / np.array([1.0, length])
            return r

        tool_point, centre = row(p.tool_offset), row(0.0)
        tool = None
        if mt > 0:
            t = spec.tool
            w = -tool_point
            w[n - 1] += 1.0
            kt, ct = mt * t.frequency**2, 2 * t.damping_ratio * t.frequency * mt
            m[n - 1, n - 1] = mt / g**2
            k += kt / g**2 * np.outer(w, w)
            c += ct / g**2 * np.outer(w, w)
            tool = (kt, ct)
        out = {
            "motor": a["motor"],
            "nut": b,
            "pitch": u,
            "scale_row": row(p.scale_offset),
            "tool_row": tool_point,
            "cross": None,
        }
        if spec.cross is not None and spec.cross.coupling != 0:
            keep = n - 1 if mt > 0 else n
            m, k, c = spec.cross.extend(
                m,
                k,
                c,
                nut=b,
                g=g,
                tool=tool,
                slide=centre,
                base=tool_point if mt > 0 else None,
            )
            grow = np.zeros(m.shape[0])
            for name in ("scale_row", "tool_row"):
                r = grow.copy()
                r[:keep] = out[name][:keep]
                out[name] = r
            out["cross"] = keep
        out.update(mass=m, stiffness=k, damping=c, a_size=na)
        return out

    def _rocking_solve(self, s, a, rhs_row):
        """Displacements of every coordinate per unit generalised load ``rhs_row``."""
        ss = np.asarray(s, complex).ravel()
        z = (
            a["mass"][None] * (ss * ss)[:, None, None]
            + a["damping"][None] * ss[:, None, None]
            + a["stiffness"][None]
        )
        rhs = np.broadcast_to(np.asarray(rhs_row, complex), (ss.size, rhs_row.size))[..., None]
        return ss, np.linalg.solve(z, rhs)[..., 0]

    def _rocking_tool(self, ss, a, x):
        """The tool's feed and other-axis motion [m] from the coordinates ``x``."""
        spec, g = self.spec, self.spec.g
        n = a["mass"].shape[0]
        zero = np.zeros(ss.shape, complex)
        q = a["cross"]
        upper = zero if q is None else spec.cross.coupling * x[:, q]
        other = zero if q is None else np.sqrt(1.0 - spec.cross.coupling**2) * x[:, q]
        if self.has_tool_dof:
            feed = x[:, n - 1] / g
        else:
            feed = x @ a["tool_row"] / g + upper
            if spec.tool is not None:  # a massless tool mode: base excitation
                t = spec.tool
                w, z = t.frequency, t.damping_ratio
                feed = feed * (w * w + 2 * z * w * ss) / (ss * ss + 2 * z * w * ss + w * w)
        return feed, other

    def _direct_torque(self, s):
        """The motor-torque column of a pitching slide, by a direct solve (module doc)."""
        spec, g = self.spec, self.spec.g
        shape = s.shape
        a = self.assembled()
        n = a["mass"].shape[0]
        load = np.zeros(n)
        load[a["motor"]] = 1.0  # unit torque on the motor
        ss, x = self._rocking_solve(s, a, load)
        na, b = a["a_size"], a["nut"]
        # the nut's force on the slide: substructure A's unbalanced load at the nut
        za = (
            self._substructure_a["mass"][b] * (ss * ss)[:, None]
            + (
                self._substructure_a["damping_relative"][b]
                + self._substructure_a["damping_absolute"][b]
            )
            * ss[:, None]
            + self._substructure_a["stiffness"][b]
        )
        nut = -g * np.sum(za * x[:, :na], axis=1)
        feed, other = self._rocking_tool(ss, a, x)
        tool = {d: np.zeros(ss.shape, complex) for d in DIRECTIONS}
        tool[spec.feed] = tool[spec.feed] + feed
        if spec.cross is not None:
            tool[spec.cross.direction] = tool[spec.cross.direction] + other
        if spec.rigid_body is not None:
            extra = spec.rigid_body.tool_per_nut_force(ss) * nut[:, None]
            for i, d in enumerate(DIRECTIONS):
                tool[d] = tool[d] + extra[:, i]
        out = {
            "motor_angle": x[:, a["motor"]],
            "slide_position": x @ a["scale_row"] / g,
            "tool_position": tool[spec.feed],
            "nut_force": nut,
        }
        out.update({f"tool_position_{d}": v for d, v in tool.items()})
        return {k: v.reshape(shape) for k, v in out.items()}

    def _rocking_force(self, s, a, at: str) -> dict[str, np.ndarray]:
        """Force column of a pitching slide: at the drive line (``slide``) or the tool."""
        g = self.spec.g
        n = a["mass"].shape[0]
        load = np.zeros(n)
        if at != "tool":
            load[a["nut"]] = 1.0 / g  # on the slide at the drive line, as without pitch
        elif self.has_tool_dof:
            load[n - 1] = 1.0 / g
        else:
            load = a["tool_row"] / g  # at the tool point: its moment pitches the slide
        ss, x = self._rocking_solve(s, a, load)
        feed = x[:, n - 1] / g if self.has_tool_dof else x @ a["tool_row"] / g
        return {
            "motor_angle": x[:, a["motor"]].reshape(s.shape),
            "slide_position": (x @ a["scale_row"] / g).reshape(s.shape),
            "tool_position": feed.reshape(s.shape),
        }

    # --- poles and modes ----------------------------------------------------------------
    def poles(self) -> np.ndarray:
        """Poles of the axis [rad/s] (complex; the rigid-body pole pair at 0 included)."""
        if self.is_two_mass:
            return self.two_mass.torque_to_angle.poles()
        a = self.assembled()
        return st.state_space_poles(a["mass"], a["damping"], a["stiffness"])

    def resonances(self) -> np.ndarray:
        """|pole| and |zero| frequencies [rad/s] where a Nyquist contour needs more points
        (read-only; kept per spec)."""
        if "resonances" in self._cache:
            return self._cache["resonances"]
        try:
            out = _resonances_kept(self.spec)
        except TypeError:  # a spec that is not hashable: not kept
            out = self._resonances()
        self._cache["resonances"] = out
        return out

    def _resonances(self) -> np.ndarray:
        if self.is_two_mass:
            t2a = self.two_mass.torque_to_angle
            w = np.abs(np.r_[t2a.poles(), t2a.zeros()])
            out = np.unique(w[w > 0])
        else:
            a = self.assembled()
            keep = np.arange(a["mass"].shape[0]) != a["motor"]
            held = np.ix_(keep, keep)
            roots = np.r_[
                self.poles(),
                # zeros of T -> phi: the axis with the motor held
                st.state_space_poles(a["mass"][held], a["damping"][held], a["stiffness"][held]),
            ]
            w = np.abs(roots)
            out = np.unique(w[np.isfinite(w) & (w > 1e-6 * max(w.max(), 1.0))])
        out.flags.writeable = False
        return out

    def poles_and_zeros(self) -> tuple[np.ndarray, np.ndarray]:
        """Complex poles of the axis and zeros of torque -> motor angle [rad/s] (the
        resonances and anti-resonances the speed and position loops see; the rigid-body
        pole pair at 0 and zeros at infinity left out)."""
        if self.is_two_mass:
            t2a = self.two_mass.torque_to_angle
            poles, zeros = t2a.poles(), t2a.zeros()
        else:
            a = self.assembled()
            keep = np.arange(a["mass"].shape[0]) != a["motor"]
            held = np.ix_(keep, keep)
            poles = self.poles()
            zeros = st.state_space_poles(a["mass"][held], a["damping"][held], a["stiffness"][held])
        out = []
        for r in (poles, zeros):
            r = np.asarray(r, complex)
            w = np.abs(r)
            out.append(r[np.isfinite(w) & (w > 1e-6 * max(w.max(initial=0.0), 1.0))])
        return out[0], out[1]

    def modal_frequencies(self) -> np.ndarray:
        """|pole| / 2 pi of the elastic modes and the slide's rigid-body modes [Hz], ascending."""
        p = self.poles()
        w = np.abs(p[p.imag > 0])
        f = np.sort(w[w > 1e-6 * max(w.max(initial=0.0), 1.0)]) / (2 * np.pi)
        if self.spec.rigid_body is not None:
            f = np.sort(np.r_[f, self.spec.rigid_body.frequencies_hz])
        return f
