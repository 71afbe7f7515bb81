"""``cross_coupling.other_axis.v1``: the other slide's axial mode in this axis's responses.

Source: thesis §3.5, fig. 3.22: the z axis's load-side response "after 200 Hz ...
sharply increase[s], showing a peak at the structural resonance frequency of the
x-axis. This effect is not included in the model, since the model describes the axis as
if there is no other axis." The two slides are stacked (x on z), so each axis's slide
carries, or rides on, the other axis's slide with its own axial mode (its two-mass
drive of §1.7: m2 on the chain k, c, with the rotor held by its control or free).

Model (:mod:`slides.physics.cross_axis`): the other axis's axial mode is coupled to this
axis's slide inertially, through a coupling factor ``kappa``, the direction cosine
between the other slide's axial motion and this feed (an equivalent skew of that mode's
shape, lumping the structure's compliance). The coupling acts on substructure B of eq.
2.5: the other mode is a vibration absorber on this slide, so

- the tool moves along the *other* axis at the other axis's axial frequency, in
  proportion to ``kappa`` (exciting z, the tool shows the x axial mode in x);
- this axis's slide, motor and tool along the feed get an anti-resonance at the other
  axis's own frequency and a resonance just above it, in proportion to ``kappa^2``: the
  peak of fig. 3.22 in the z encoder's position error.

With ``kappa = 0`` every transfer is the uncoupled axis's.

The other axis's mode (frequency, damping, mass; with a free rotor its m1) comes from
its own design (:func:`other_axis_params`, through
:func:`slides.stages.mechanics.axis_mechanics` and the design's mechanics effects). The
pipeline passes an effect hook only its own axis, so until it passes the machine
(``machine=``, which :func:`plant` accepts) the values go in the parameters, e.g. from
:func:`other_axis_params`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from slides.effects.base import AxisParams, Effect, call_hook
from slides.effects.hydrostatics import slide_frfs, with_slide_parts
from slides.errors import EffectError
from slides.model.units import quantity
from slides.physics import cross_axis as ca
from slides.stages.mechanics import AxisMechanics

_OTHER = {"z": "x", "x": "z"}
_MODE = ("other_frequency", "other_damping_ratio", "other_mass")


class Params(AxisParams):
    # Direction cosine between the other slide's axial motion and this feed. 0: the axes
    # are independent (the thesis's model); 0.5 would be a 30 deg skew, far beyond any
    # assembly error or structural compliance of a cross-slide.
    coupling: Annotated[float, Field(ge=-0.5, le=0.5)] = 0.05
    # The other axis's axial mode; None: from the machine (other_axis_params), which the
    # pipeline does not pass to effect hooks yet: give them here meanwhile.
    # Its locked-rotor frequency sqrt(k / m2) (eq. 2.1): 20 Hz - 2 kHz covers any
    # ball-screw axial mode.
    other_frequency: Annotated[quantity("Hz"), Field(ge=20.0, le=2000.0)] | None = None
    # c / (2 sqrt(k m2)): 0.05 with Table 2.3's x values; 0.5 bounds a fit.
    other_damping_ratio: Annotated[float, Field(ge=0.0, le=0.5)] | None = None
    # The other axis's translating mass m2 (eq. 2.7): 1 kg to 10 t.
    other_mass: Annotated[quantity("kg"), Field(ge=1.0, le=1e4)] | None = None
    # "locked": the other rotor held by its control (D = m2 s^2 + c s + k; the screw as a
    # spring, as in the FE model of §2.1); "free": a free rotor (the two-mass mode, eq.
    # 1.33), valid above the other axis's speed-loop bandwidth.
    rotor: Literal["locked", "free"] = "locked"
    # The other axis's m1 (eq. 1.31) for rotor: free; Table 2.3 has 1.2e3-1.5e3 kg.
    other_rotary_mass: Annotated[quantity("kg"), Field(ge=1.0, le=1e6)] | None = None
    # The slide that rides on the other and carries the tool (the Hembrug: x on z, as
    # slides.model.design.Machine has it).
    upper_axis: Literal["x", "z"] = "x"


@dataclass(frozen=True)
class CrossAxisSpec:
    """The other axis's axial mode coupled to this slide (SI), for :class:`SlideAssemblyPlant`.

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
        w2 = k / m2 if m1 is None else k * (m1 + m2) / (m1 * m2)
        return math.sqrt(w2) / (2 * math.pi)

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

    def extend(self, mass, stiffness, damping, *, nut: int, g: float, tool=None):
        """The axis's matrices with the other mode's degrees of freedom added.

        Parameters
        ----------
        mass, stiffness, damping : ndarray, shape (n, n)
            The axis's matrices (:meth:`~slides.effects.torsion.DrivePlant.assembled`),
            angle-equivalent coordinates (``q = g x``).
        nut : int
            Index of the nut, where the slide's mass sits.
        g : float
            2 pi / lead [rad/m].
        tool : (float, float) or None
            Stiffness [N/m] and damping [N s/m] of the tool mode whose coordinate is the
            last one (it stays last), or None without a tool mode.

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
        m[nut, q] = m[q, nut] = self.coupling * self.coupling_mass / g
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
            w[t], w[nut] = 1.0, -1.0
            v = w.copy()
            v[q] = -g * self.coupling
            for mat, val in ((k, tool[0]), (c, tool[1])):
                mat += val / g**2 * (np.outer(v, v) - np.outer(w, w))
        return m, k, c


def other_axis_params(machine, axis_name: str) -> dict[str, float]:
    """The other axis's axial mode, from its own design: values for :class:`Params`.

    Parameters
    ----------
    machine : slides.model.design.Machine
        The design (its mechanics effects, e.g. ``axial_stiffness.nut_position.v1``, are
        applied to the other axis as the pipeline does).
    axis_name : {"z", "x"}
        The axis the effect acts on (the *other* axis is read).

    Returns
    -------
    dict
        ``other_frequency`` [Hz] (locked rotor, sqrt(k / m2) / 2 pi, eq. 2.1),
        ``other_damping_ratio`` [-] (c / (2 sqrt(k m2))), ``other_mass`` [kg] (m2) and
        ``other_rotary_mass`` [kg] (m1, eq. 1.31).
    """
    from slides.effects import registry
    from slides.model.effects import SLOTS
    from slides.stages.mechanics import axis_mechanics

    name = _OTHER[axis_name]
    axis = machine.axis(name)
    mech = axis_mechanics(axis)
    for slot in SLOTS:
        choice = getattr(machine.effects, slot)
        eff = registry.get(slot, choice.name)
        if eff.mechanics:
            mech = call_hook(
                eff.mechanics, name, mech, eff.validate_params(choice.params), axis=axis
            )
    return {
        "other_frequency": math.sqrt(mech.k / mech.m2) / (2 * math.pi),
        "other_damping_ratio": mech.c / (2 * math.sqrt(mech.k * mech.m2)),
        "other_mass": mech.m2,
        "other_rotary_mass": mech.m1,
    }


def cross_axis_spec(p: Params, mech: AxisMechanics, axis_name: str, machine=None) -> CrossAxisSpec:
    """Resolve ``p`` (one axis) into a :class:`CrossAxisSpec`.

    Missing mode values come from ``machine`` (:func:`other_axis_params`) when given;
    without it they must be in ``p``.
    """
    vals = {k: getattr(p, k) for k in (*_MODE, "other_rotary_mass")}
    want = list(_MODE) + (["other_rotary_mass"] if p.rotor == "free" else [])
    missing = [k for k in want if vals[k] is None]
    if missing and machine is not None:
        derived = other_axis_params(machine, axis_name)
        vals.update({k: derived[k] for k in missing})
        missing = []
    if missing:
        raise EffectError(
            f"needs the {_OTHER[axis_name]} axis's axial mode: give {', '.join(missing)} "
            "(slides.effects.cross_coupling.other_axis_params(machine, "
            f"{axis_name!r}) computes them from the design; the pipeline does not pass the "
            "other axis to effect hooks)",
            field=f"effects.cross_coupling.params.{missing[0]}",
        )
    m2o = vals["other_mass"]
    w = 2 * math.pi * vals["other_frequency"]
    upper = axis_name == p.upper_axis
    if upper and m2o <= mech.m2:
        raise EffectError(
            f"other_mass {m2o:g} kg: the {_OTHER[axis_name]} slide carries this one "
            f"({mech.m2:g} kg), so its translating mass must be larger",
            field="effects.cross_coupling.params.other_mass",
        )
    if not upper and m2o >= mech.m2b:
        raise EffectError(
            f"other_mass {m2o:g} kg: this slide carries the {_OTHER[axis_name]} slide, so "
            f"its mass {mech.m2b:g} kg (masses.slide) must be larger",
            field="effects.cross_coupling.params.other_mass",
        )
    coupling_mass = mech.m2 if upper else m2o
    return CrossAxisSpec(
        direction=_OTHER[axis_name],
        coupling=p.coupling,
        coupling_mass=coupling_mass,
        mass=m2o,
        stiffness=m2o * w * w,
        damping=2 * vals["other_damping_ratio"] * w * m2o,
        rotary_mass=vals["other_rotary_mass"] if p.rotor == "free" else None,
    )


def plant(axis_name, plant, params: Params, mech, axis=None, machine=None):
    """Plant hook: ``plant`` with the other axis's axial mode coupled to the slide.

    Returns a :class:`~slides.effects.hydrostatics.SlideAssemblyPlant`; ``machine`` (the
    whole design) supplies the other axis's mode when the parameters leave it out.
    """
    if not params.applies(axis_name):
        return plant
    spec = cross_axis_spec(params.for_axis(axis_name), mech, axis_name, machine)
    return with_slide_parts(plant, mech, axis_name, cross=spec)


def frf(axis, params=None, omega=None, *, axis_name: str = "z", machine=None):
    """Plant FRFs of ``axis`` with this effect on, the tool along x, y, z included.

    See :func:`slides.effects.hydrostatics.slide_frfs`; ``machine`` supplies the other
    axis's mode where ``params`` leaves it out.
    """
    return slide_frfs(axis, [(EFFECT, params or {})], omega, axis_name=axis_name, machine=machine)


EFFECT = Effect(
    name="cross_coupling.other_axis.v1",
    slot="cross_coupling",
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
    plant=plant,
    needs=(
        "masses.slide",
        "masses.nut",
        "<other axis>.masses",
        "<other axis>.stiffness",
        "<other axis>.screw",
        "<other axis>.motor",
    ),
)
