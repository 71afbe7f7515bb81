"""Torsional modes fitted with named, bounded parameters of ``torsion.coupled_screw.v1``.

Two fits, both on the pipeline's axis (the design's other effects on) with the screw's
geometry unchanged (G, rho, d0, d1, L of the design; the multi-element shaft of
:func:`slides.physics.torsion.coupled_drive_matrices`):

- :func:`fit_coupling_stiffness`: one parameter (the coupling stiffness) to the first
  mode; the second is a prediction.
- :func:`fit_torsional_modes`: the coupling stiffness, the inertia at the screw's driven
  end and the nut's torsional restraint to the measured modes (thesis Table 3.3), each
  within a physical range: the hub inertia within a catalogue bellows coupling's
  (:func:`~slides.physics.torsion.bellows_hub_inertia_range`, for the motor's peak
  torque), the restraint within what the measured axial mode allows
  (:func:`~slides.physics.torsion.nut_restraint_bound`). ``hub="free"`` is the earlier
  two-parameter fit (hub inertia within the effect's wide bounds, no restraint), kept as
  the fallback to report beside it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq, least_squares

from slides.effects import torsion
from slides.model.design import Machine
from slides.physics import drive
from slides.physics import torsion as tor
from slides.pipeline import axis_model, effect_set
from slides.plant.structural import Plant


def _axis_params(machine: Machine, axis_name: str, params) -> dict:
    """One axis's torsion parameters: ``params``, else the design's, else the defaults."""
    if params is None:
        choice = machine.effects.torsion
        params = choice.params if choice.name == torsion.EFFECT.name else {}
    base = params if isinstance(params, torsion.Params) else torsion.EFFECT.validate_params(params)
    return base.for_axis(axis_name).model_dump(exclude={"z", "x"})


def _others(machine: Machine) -> list:
    return [(e, p) for e, p in effect_set(machine) if e.slot != "torsion"]


def fit_coupling_stiffness(
    machine: Machine, axis_name: str, first_mode_hz: float, params=None
) -> float:
    """The coupling stiffness [N m/rad] that puts the first torsional mode at ``first_mode_hz``.

    One parameter, one target: the second torsional mode is then a prediction. The axis
    is the pipeline's (:func:`slides.pipeline.axis_model`) with the design's other
    effects on (e.g. the nut position of an axial-stiffness effect) and
    ``torsion.coupled_screw.v1`` with ``params`` (a dict or :class:`~slides.effects.torsion.Params`;
    default: the design's torsion parameters, else the effect's defaults).
    """
    one = _axis_params(machine, axis_name, params)
    others = _others(machine)

    def first(log_k):
        p = torsion.Params.model_validate({**one, "coupling_stiffness": float(np.exp(log_k))})
        model = axis_model(machine, axis_name, effects=[*others, (torsion.EFFECT, p)])
        return torsion.torsional_frequencies(model.plant)[0] - first_mode_hz

    lo, hi = np.log(1e3) + 1e-12, np.log(1e8) - 1e-12  # inside the bounds of Params
    return float(np.exp(brentq(first, lo, hi, xtol=1e-10)))


#: The fitted parameters of :func:`fit_torsional_modes`, in order.
FITTED = ("coupling_stiffness", "screw_side_inertia", "nut_restraint")
#: Weight of the prior that holds the nut restraint at its lower bound, per its whole
#: range; 1e-3 is a 1e-3 relative mode error's worth, against the restraint's own reach of
#: ~3e-4 on the first mode and ~1e-6 on the second (:attr:`TorsionFit.restraint_effect`).
RESTRAINT_PRIOR = 1.0e-3


@dataclass(frozen=True)
class TorsionFit:
    """The torsional modes of one axis fitted with named, bounded parameters.

    Attributes
    ----------
    axis : str
        The axis.
    hub : {"catalogue", "free"}
        Where the hub inertia was bounded: a catalogue coupling's range, or the
        effect's wide bounds (the two-parameter fallback, no nut restraint).
    parameters : dict
        ``{name: value}`` of :data:`FITTED` (SI: N m/rad, kg m^2, N m/rad).
    bounds : dict
        ``{name: (lower, upper)}`` the fit kept them in.
    measured_hz, model_hz : tuple of float
        The target modes and the fitted model's [Hz].
    restraint_effect : tuple of float
        Relative change of each mode when the nut restraint goes from its lower to its
        upper bound, the other parameters at the fit [-]: what the restraint can do.
    params : torsion.Params
        The effect's parameters of the fit (one axis, ready for ``axis_model``).
    """

    axis: str
    hub: str
    parameters: dict
    bounds: dict
    measured_hz: tuple
    model_hz: tuple
    restraint_effect: tuple
    params: torsion.Params

    @property
    def errors(self) -> np.ndarray:
        """Relative errors of the model's modes against the measured ones [-]."""
        return np.asarray(self.model_hz) / np.asarray(self.measured_hz) - 1.0

    @property
    def within_bounds(self) -> bool:
        """True when every fitted parameter lies inside its bounds (1e-9 relative slack)."""
        return all(
            lo * (1 - 1e-9) - 1e-12 <= self.parameters[k] <= hi * (1 + 1e-9) + 1e-12
            for k, (lo, hi) in self.bounds.items()
        )


def parameter_bounds(machine: Machine, axis_name: str, *, hub: str = "catalogue") -> dict:
    """``{name: (lower, upper)}`` of :data:`FITTED` for one axis of ``machine``.

    ``hub="catalogue"``: the hub inertia within the screw-side share of the catalogue
    bellows couplings rated for the motor's peak torque
    (:func:`~slides.physics.torsion.bellows_hub_inertia_range`), the nut restraint up to
    what moves the axial mode by 5 % (:func:`~slides.physics.torsion.nut_restraint_bound`;
    about the x design's gap to its measured 203 Hz: thesis §3.4.1 finds the axial modes
    as designed, so a restraint that moved them more is refuted by the data).
    ``hub="free"``: the two-parameter fit, the hub inertia within the effect's bounds
    and no nut restraint. The coupling stiffness within the effect's bounds below 1e8
    (stiffer is rigid) in both.
    """
    axis = machine.axis(axis_name)
    kc = (1.0e3, 1.0e8)
    if hub == "free":
        return {
            "coupling_stiffness": kc,
            "screw_side_inertia": (0.0, 0.1),
            "nut_restraint": (0.0, 0.0),
        }
    if hub != "catalogue":
        raise ValueError(f"hub must be 'catalogue' or 'free', got {hub!r}")
    mech = axis_model(machine, axis_name, effects=_others(machine)).mechanics
    return {
        "coupling_stiffness": kc,
        "screw_side_inertia": tor.bellows_hub_inertia_range(axis.motor.peak_torque),
        "nut_restraint": (0.0, float(tor.nut_restraint_bound(mech.k, mech.lead))),
    }


def fit_torsional_modes(
    machine: Machine,
    axis_name: str,
    measured_hz,
    *,
    hub: str = "catalogue",
    params=None,
) -> TorsionFit:
    """Fit the coupling stiffness, hub inertia and nut restraint to two torsional modes.

    Parameters
    ----------
    machine : Machine
        The design (its screw geometry and material are used unchanged).
    axis_name : {"z", "x"}
        The axis.
    measured_hz : (float, float)
        First and second torsional mode [Hz] (thesis Table 3.3).
    hub : {"catalogue", "free"}
        Bounds of the hub inertia (see :func:`parameter_bounds`).
    params : dict or torsion.Params, optional
        The other torsion parameters (default: the design's, else the effect's).

    Returns
    -------
    TorsionFit

    Notes
    -----
    Least squares on ``ln f_model - ln f_measured`` of both modes over ``ln k_c``, the hub
    inertia and the restraint, started from the one-parameter fit (the design's hub,
    no restraint) and kept inside :func:`parameter_bounds`. Three parameters for two
    modes: the restraint barely moves them (its bound is ~0.2 % of the screw's G Ip / L,
    see :attr:`TorsionFit.restraint_effect`) and a weak prior (:data:`RESTRAINT_PRIOR`)
    holds it at its lower bound, where the coupling and the hub inertia fit both modes. The fit's cost is a plant eigenvalue problem per step (the torsion spec is
    swapped on the pipeline's spec, the other effects' edits kept).
    """
    target = np.asarray(measured_hz, float)
    one = _axis_params(machine, axis_name, params)
    axis = machine.axis(axis_name)
    base = axis_model(machine, axis_name, effects=[*_others(machine), (torsion.EFFECT, one)])
    bounds = parameter_bounds(machine, axis_name, hub=hub)

    def params_of(kc, jb, kr):
        kc = min(max(float(kc), 1.0e3), 1.0e10)  # exp(ln k) rounds past the bounds of Params
        values = {**one, "coupling_stiffness": kc, "screw_side_inertia": jb, "nut_restraint": kr}
        return torsion.Params.model_validate(values)

    def modes(kc, jb, kr):
        t = torsion.torsion_spec(params_of(kc, jb, kr), base.spec, base.mechanics, axis)
        plant = Plant(replace(base.spec, torsion=t))
        return torsion.torsional_frequencies(plant, above=_above(base))[:2]

    (k_lo, k_hi), (j_lo, j_hi), (r_lo, r_hi) = (bounds[k] for k in FITTED)
    j0 = min(max(base.spec.torsion.screw_side_inertia, j_lo), j_hi)

    def first(lk):
        f = modes(np.exp(lk), j0, r_lo)
        return (f[0] if f.size else np.inf) - target[0]

    # the first mode rises with k_c; a soft coupling drops the motor's mode below the
    # search band, so bracket the root on a grid first
    grid = np.linspace(np.log(k_lo), np.log(k_hi), 26)
    r = np.array([first(v) for v in grid])
    i = np.flatnonzero((r[:-1] < 0) & (r[1:] >= 0))
    if i.size == 0:
        raise ValueError(f"no coupling stiffness puts the first torsional mode at {target[0]:g} Hz")
    k0 = brentq(first, grid[i[0]], grid[i[0] + 1], xtol=1e-12)
    # z = (ln k_c, J_b / J_hi, k_r / k_r_hi) of the parameters with a range; the rest fixed
    x0 = np.array([k0, j0, r_lo])
    lower = np.array([np.log(k_lo), j_lo, r_lo])
    upper = np.array([np.log(k_hi), j_hi, r_hi])
    scale = np.array([1.0, max(j_hi, 1e-30), max(r_hi, 1e-30)])
    free = upper > lower

    def unpack(z):
        x = x0.copy()
        x[free] = z * scale[free]
        return np.exp(x[0]), x[1], x[2]

    def residual(z):
        kc, jb, kr = unpack(z)
        f = modes(kc, jb, kr)
        misfit = np.log(f / target) if f.size == 2 else np.ones(2)
        # the modes do not determine the restraint: a weak prior holds it at its lower
        # bound (0: the nut rolls during the thesis's constant-speed excitation, §3.1, so
        # its contacts have no pre-rolling stiffness) unless the modes need it
        return np.r_[misfit, RESTRAINT_PRIOR * (kr - r_lo) / scale[2]]

    sol = least_squares(
        residual,
        x0[free] / scale[free],
        bounds=(lower[free] / scale[free], upper[free] / scale[free]),
        xtol=1e-12,
        ftol=1e-12,
    )
    kc, jb, kr = (float(v) for v in unpack(sol.x))
    f = modes(kc, jb, kr)
    # what the restraint can do: both modes with it at 0 and at its bound, the rest kept
    restraint = tuple(float(v) for v in modes(kc, jb, r_hi) / modes(kc, jb, r_lo) - 1.0)
    return TorsionFit(
        axis=axis_name,
        hub=hub,
        parameters=dict(zip(FITTED, (kc, jb, kr), strict=True)),
        bounds=bounds,
        measured_hz=tuple(float(v) for v in target),
        model_hz=tuple(float(v) for v in f),
        restraint_effect=restraint,
        params=params_of(kc, jb, kr),
    )


def _above(model) -> float:
    """300 Hz, or the default threshold of :func:`~slides.effects.torsion.torsional_frequencies` if higher."""
    s = model.spec
    return max(300.0, 1.5 * float(drive.structural_resonance_frequency(s.k, s.m1, s.m2)))
