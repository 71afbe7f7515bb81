"""What a diagnosis works on and returns, all frozen: its options, the units a round tries,
their trials and verdicts, the rounds, the candidates reported, what is left."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slides.compare import optimiser as opt
from slides.compare import residuals as rsd
from slides.compare.dataset import Options
from slides.compare.diagnose.signatures import Feature
from slides.compare.model_spec import ModelSpec
from slides.compare.parameters import FreeParameter
from slides.effects.base import Alternative, Effect


@dataclass(frozen=True)
class DiagnoseOptions:
    """Thresholds of the diagnosis (:mod:`slides.compare.diagnose.run`).

    Attributes
    ----------
    bic_threshold : float
        Smallest BIC improvement that accepts a unit ("very strong" evidence, Kass &
        Raftery 1995) [-].
    halving : float
        A unit explains a residual feature when it leaves at most this share of the
        feature's excess chi^2, in total and in the signal where it is strongest [-].
    worsening : float
        A unit contradicts the data when it raises a signal's excess chi^2 by more than
        this share of the total excess (and beyond noise) [-].
    min_explained : float
        Peak-only data (no FRF features): smallest share of the excess chi^2 a unit must
        remove where it acts [-].
    max_rounds : int
    full_fits : int
        Units fitted in full per round (the best by their coarse scan, and those whose
        scan already explains a significant feature, at most ``full_fits + 1``); the
        others are scored on the scan.
    significant : float
        A unit must remove at least this share of the model's total excess chi^2 (one
        that removes a small side feature while the big misfit stays is not the missing
        physics; on independent data the model's own structural error leaves a misfit
        that any flexible unit trims by 10-20 %, a missing effect removes most of it:
        0.25 separates the two on the campaign's development set, seed 101) [-].
    max_points : int
        FRF points per FRF the diagnosis works on: the nearest to a log-spaced grid
        (:meth:`~slides.compare.dataset.FrfItem.thinned`); the error figures are on
        the same points.
    sparse : bool
        Run the sparse modal fit of the signature (cvxpy); False: phase slopes and bands.
    unexplained_sigma, unexplained_db : float
        A band is unexplained above both (RMS residual [sigma], weighted error [dB]).
    peak_tolerance_pct : float
        A paired peak further off than this is unexplained [%].
    reduces : float
        A candidate "reduces" an unexplained residual when it removes this share [-].
    workers : int or None
        Worker processes for a round's scans and full fits (None: ``SLIDES_WORKERS``, else
        the cores, at most 4; 1: in this process); the result does not depend on it
        (:mod:`.parallel`).
    """

    bic_threshold: float = 10.0
    halving: float = 0.5
    worsening: float = 0.1
    min_explained: float = 0.2
    max_rounds: int = 6
    full_fits: int = 2
    significant: float = 0.25
    max_points: int = 250
    sparse: bool = True
    unexplained_sigma: float = 3.0
    unexplained_db: float = 1.0
    peak_tolerance_pct: float = 5.0
    reduces: float = 0.25
    workers: int | None = None


@dataclass(frozen=True)
class Suspect:
    """A design field the fitted effective values call into question.

    Attributes
    ----------
    field : str
        Dotted design path (``axes.z.screw.length``) or effect parameter.
    message : str
        One sentence: what the data want, what the design says.
    """

    field: str
    message: str

    def to_dict(self) -> dict:
        return {"field": self.field, "message": self.message}


@dataclass(frozen=True, eq=False)
class FittedModel:
    """The model a round starts from: the design with the units switched on so far.

    Attributes
    ----------
    model_spec : ModelSpec
        The design and its effects, the accepted units on.
    free : tuple of FreeParameter
        The accepted units' fitted parameters, in the order they were accepted.
    values : ndarray
        Their values [SI].
    evaluation : Evaluation
        The model at ``values`` against the data.
    """

    model_spec: ModelSpec
    free: tuple[FreeParameter, ...]
    values: np.ndarray
    evaluation: rsd.Evaluation

    @property
    def bic(self) -> float:
        """``chi^2 + k ln n`` of the model, ``k`` its free parameters [-]."""
        return opt.bic(self.evaluation.chi2, self.evaluation.n, len(self.free))

    def to_dict(self) -> dict:
        return {
            "effects": self.model_spec.with_values(self.free, self.values).effects_section(),
            "free": [p.key for p in self.free],
            "values": [float(v) for v in self.values],
            "chi2": self.evaluation.chi2,
            "n": self.evaluation.n,
        }


@dataclass(frozen=True, eq=False)
class EffectUnit:
    """One library effect on one axis: what a round tries switching on.

    Attributes
    ----------
    effect : Effect
        The registered effect (its slot, name, fit stages and nulls).
    axis : str
        The axis it acts on.
    alternative : Alternative or None
        A discrete alternative to the design the unit tries (its settings held, e.g. the
        screw's supports; :attr:`Effect.alternatives`); None: the effect as the design has it.
    """

    effect: Effect
    axis: str
    alternative: Alternative | None = None

    @property
    def settings(self) -> dict:
        """The settings held while the unit is on (``{}``: none)."""
        return {} if self.alternative is None else self.alternative.settings

    @property
    def label(self) -> str:
        return unit_label(self.effect.name, self.axis, self.settings)

    def null_values(self, machine) -> dict[str, float]:
        """The effect's nulls on this axis of ``machine``, the alternative's where it has them."""
        nulls = self.effect.null_values(machine.axis(self.axis))
        return nulls if self.alternative is None else {**nulls, **dict(self.alternative.nulls)}

    def to_dict(self) -> dict:
        return {
            "effect": self.effect.name,
            "slot": self.effect.slot,
            "axis": self.axis,
            "settings": self.settings,
        }


def unit_label(effect: str, axis: str, settings=None) -> str:
    """``effect (axis)``, the settings beside the axis where a unit holds any.

    >>> unit_label("axial_stiffness.nut_position.v1", "z", {"supports": "fixed-fixed"})
    'axial_stiffness.nut_position.v1 (z, supports fixed-fixed)'
    """
    held = "".join(f", {k} {v}" for k, v in (settings or {}).items())
    return f"{effect} ({axis}{held})"


@dataclass(frozen=True, eq=False)
class UnitSetup:
    """A unit switched on in the model, ready to fit one stage of it.

    Attributes
    ----------
    model_spec : ModelSpec
        The model with the unit on; the earlier units' parameters still free.
    earlier : tuple of FreeParameter
        The parameters of the units accepted before: held at ``earlier_values`` while
        this unit is fitted, and counted in its BIC.
    earlier_values : ndarray
        [SI].
    parameters : tuple of FreeParameter
        The unit's own parameters of this stage, each with its starting value (the
        effect's null, or the value an earlier stage or another slot hands over).
    """

    model_spec: ModelSpec
    earlier: tuple[FreeParameter, ...]
    earlier_values: np.ndarray
    parameters: tuple[FreeParameter, ...]

    @property
    def held_spec(self) -> ModelSpec:
        """``model_spec`` with the earlier units' parameters set to their values."""
        return self.model_spec.with_values(self.earlier, self.earlier_values)

    def to_dict(self) -> dict:
        return {
            "earlier": [p.key for p in self.earlier],
            "earlier_values": [float(v) for v in self.earlier_values],
            "parameters": [p.key for p in self.parameters],
            "starts": [p.start for p in self.parameters],
        }


@dataclass(frozen=True, eq=False)
class Trial:
    """One unit fitted, or only scanned: the model with it on and how well it does.

    Attributes
    ----------
    effect : Effect
    axis : str
    spec : ModelSpec
        The model with the unit on, the earlier units' parameters and any of the unit's
        own the fit holds (back at their null, or undetermined) set to their values.
    earlier : tuple of FreeParameter
        The earlier units' parameters, held during this fit (counted in ``bic``).
    earlier_values : ndarray
        [SI].
    fit : FitResult
        The unit's own parameters at their best; for a scan, the best scan point.
    bic : float
        ``chi^2 + k ln n`` with ``k`` the earlier and the unit's fitted parameters
        (inf when the model cannot be evaluated) [-].
    scanned_only : bool
        Scored on the coarse scan, not fitted in full.
    scan_points : tuple of ndarray
        The scan's best points, best first (where a full fit starts).
    dropped : tuple of str
        The unit's fields the data put back at their null, held there.
    alternative : Alternative or None
        The unit's discrete alternative to the design (:attr:`EffectUnit.alternative`).
    """

    effect: Effect
    axis: str
    spec: ModelSpec
    earlier: tuple[FreeParameter, ...]
    earlier_values: np.ndarray
    fit: opt.FitResult
    bic: float
    scanned_only: bool = False
    scan_points: tuple = ()
    dropped: tuple[str, ...] = ()
    alternative: Alternative | None = None

    @property
    def evaluation(self) -> rsd.Evaluation:
        return self.fit.evaluation

    @property
    def unit(self) -> EffectUnit:
        """The unit tried (its effect, axis and alternative)."""
        return EffectUnit(self.effect, self.axis, self.alternative)

    def to_dict(self) -> dict:
        return {
            "effect": self.effect.name,
            "axis": self.axis,
            "fields": [p.field for p in self.fit.free],
            "values": [float(v) for v in self.fit.values],
            "bic": self.bic,
            "scanned_only": self.scanned_only,
            "dropped": list(self.dropped),
            "settings": self.unit.settings,
        }


@dataclass(frozen=True)
class HeldOutCheck:
    """A unit refitted on part of the data and judged on the rest (never worse, held out).

    Attributes
    ----------
    by : str
        What was held out: ``"positions B, D"`` or ``"every other frequency point"``.
    error_before, error_after : float
        The headline error on the held-out data, of the model without the unit and of the
        unit refitted without them [``unit``].
    chi2_before, chi2_after : float
        Their chi^2 on the held-out data [-].
    n : int
        Held-out residuals.
    margin : float
        The fall of chi^2 the noise justifies: two standard deviations of a chi^2 of
        ``n`` noise-normalised residuals, ``2 sqrt(2 n)`` [-].
    unit : str
    passes : bool
        chi^2 falls by more than ``margin`` and the held-out error does not rise.
    """

    by: str
    error_before: float
    error_after: float
    chi2_before: float
    chi2_after: float
    n: int
    margin: float
    unit: str
    passes: bool

    @property
    def why(self) -> str:
        """One sentence: why it fails (empty when it passes)."""
        if self.passes:
            return ""
        fall = self.chi2_before - self.chi2_after
        if fall > self.margin:  # the likelihood falls, the error the user is shown does not
            chi2 = f"chi2 falls by {fall:.3g}, beyond the noise's {self.margin:.3g}, but the error rises"
        elif fall > 0:
            chi2 = f"chi2 falls by {fall:.3g}, not beyond the noise's {self.margin:.3g}"
        else:
            chi2 = f"chi2 rises by {-fall:.3g}"
        return (
            f"on held-out data ({self.by}) the error goes {self.error_before:.3g} -> "
            f"{self.error_after:.3g} {self.unit} and {chi2}: it does not predict data it "
            "was not fitted on"
        )

    def to_dict(self) -> dict:
        return {
            "by": self.by,
            "error_before": self.error_before,
            "error_after": self.error_after,
            "chi2_before": self.chi2_before,
            "chi2_after": self.chi2_after,
            "n": self.n,
            "margin": self.margin,
            "unit": self.unit,
            "passes": self.passes,
        }


@dataclass(frozen=True)
class Verdict:
    """What the evidence says about one trial (:mod:`.scoring`).

    Attributes
    ----------
    delta_bic : float
        ``BIC_before - BIC_after``: positive when the unit earns its parameters [-].
    explains : tuple of (Feature, str)
        The residual features of the signature it removes.
    misses : tuple of (Feature, str)
        The features it does not remove, each with why.
    contradictions : tuple of str
        Where it makes the fit worse, or why it is not the effect it claims to be.
    explained : float
        Share of the excess chi^2 it removes where it acts (-inf: not evaluated) [-].
    removed : float
        Share of the model's total excess chi^2 it removes [-].
    passes : bool
        Every test passed: fitted in full, ``delta_bic`` beyond the threshold, supported
        by the signature (or, peaks only, by ``explained``), no contradiction. The best
        trial that passes is accepted.
    design_suspects : tuple of Suspect
        Design fields that, refitted instead of the unit, explain the data as well.
    held_out : HeldOutCheck or None
        The unit refitted without part of the data and judged there (made for the units
        that pass everything else, best first, until one passes it).
    not_this : str
        Why its values are not its effect's physics by the effect's own test ("" when
        they are; also among ``contradictions``).
    """

    delta_bic: float
    explains: tuple[tuple[Feature, str], ...]
    misses: tuple[tuple[Feature, str], ...]
    contradictions: tuple[str, ...]
    explained: float
    removed: float
    passes: bool
    design_suspects: tuple[Suspect, ...] = ()
    held_out: HeldOutCheck | None = None
    not_this: str = ""

    def to_dict(self) -> dict:
        return {
            "held_out": None if self.held_out is None else self.held_out.to_dict(),
            "delta_bic": self.delta_bic,
            "explains": [f.describe() for f, _ in self.explains],
            "misses": [{"feature": f.describe(), "why": why} for f, why in self.misses],
            "contradictions": list(self.contradictions),
            "explained": self.explained,
            "removed": self.removed,
            "passes": self.passes,
            "design_suspects": [s.to_dict() for s in self.design_suspects],
        }


@dataclass(frozen=True, eq=False)
class Scored:
    """A trial and its verdict."""

    trial: Trial
    verdict: Verdict

    @property
    def rank_key(self) -> tuple[bool, float]:
        """Sort key of a round: the trials that pass first, then by BIC."""
        return (not self.verdict.passes, self.trial.bic)

    def to_dict(self) -> dict:
        return {"trial": self.trial.to_dict(), "verdict": self.verdict.to_dict()}


@dataclass(frozen=True, eq=False)
class Candidate:
    """One ``(effect, axis)`` unit tried in one round.

    Attributes
    ----------
    effect, slot, axis : str
    round, rank : int
        Round (1-based) and rank in it (1 = best).
    error_before, error_after : float
        Headline error (:attr:`ErrorSummary.value`) before and with the unit [``unit``].
    unit : str
        ``"dB"`` (FRFs) or ``"%"`` (peaks).
    parameters : list of dict
        Fitted values with their one-sigma uncertainty (:meth:`FitResult.parameters`).
    fields : tuple of str
        The parameters kept (the sub-unit after dropping those the data put at the
        effect's null).
    bic_before, bic_after, delta_bic : float
    explained : float
        Share of the excess chi^2 removed where the unit acts [-].
    explains : tuple of str
        The residual features it removes (:class:`~.signatures.Feature` descriptions).
    contradicts : tuple of str
        Where it makes the data fit worse, or leaves a feature where it is strongest.
    band : tuple of float or None
        ``(lo, hi)`` [Hz] where the unit lowers the residuals most.
    where : str
        Which measurements improve there.
    accepted : bool
    signature : str
        The residual the effect explains, from its registration.
    note : str
        Why it was accepted or not.
    suspects : tuple of Suspect
        Design fields its effective values disagree with.
    scanned_only : bool
        Scored on the coarse scan (not among the round's best), not fitted in full.
    fit : FitResult or None
        The fit behind the figures; its evaluation is what :mod:`.unexplained` asks
        whether the unit reduces a residual left at the end.
    settings : dict
        What the unit held besides the design (:attr:`EffectUnit.settings`; ``{}``: none).
    arrangement : str
        Where the unit is an alternative to the design's arrangement, what it says in the
        design's words ("the screw behaves as held at both ends: supports fixed-fixed").
    held_out : HeldOutCheck or None
        Its error on data it was not fitted on (:class:`HeldOutCheck`), where made.
    not_this : str
        Why its fitted values are not the effect's physics, by the effect's own test
        (:attr:`~slides.effects.base.Effect.not_this`; "" when they are): such a unit is
        named as reducing no residual.
    ambiguous_with : tuple of str
        Other units of the round that pass as well, explain the same feature and are not
        worse by the BIC threshold: the data do not tell them apart (their fits are among
        the round's candidates).
    """

    effect: str
    slot: str
    axis: str
    round: int
    rank: int
    error_before: float
    error_after: float
    unit: str
    parameters: list
    fields: tuple[str, ...]
    bic_before: float
    bic_after: float
    delta_bic: float
    explained: float
    explains: tuple[str, ...]
    contradicts: tuple[str, ...]
    band: tuple[float, float] | None
    where: str
    accepted: bool
    signature: str
    note: str
    suspects: tuple[Suspect, ...] = ()
    scanned_only: bool = False
    fit: opt.FitResult | None = field(repr=False, default=None)
    settings: dict = field(default_factory=dict)
    arrangement: str = ""
    held_out: HeldOutCheck | None = None
    ambiguous_with: tuple[str, ...] = ()
    not_this: str = ""

    @property
    def label(self) -> str:
        return unit_label(self.effect, self.axis, self.settings)

    @property
    def k(self) -> int:
        return len(self.parameters)

    def to_dict(self) -> dict:
        return {
            "effect": self.effect,
            "slot": self.slot,
            "axis": self.axis,
            "round": self.round,
            "rank": self.rank,
            "accepted": self.accepted,
            "error_before": self.error_before,
            "error_after": self.error_after,
            "unit": self.unit,
            "parameters_added": self.k,
            "fields": list(self.fields),
            "parameters": self.parameters,
            "bic_before": self.bic_before,
            "bic_after": self.bic_after,
            "delta_bic": self.delta_bic,
            "explained": self.explained,
            "explains": list(self.explains),
            "contradicts": list(self.contradicts),
            "band": None if self.band is None else list(self.band),
            "where": self.where,
            "signature": self.signature,
            "note": self.note,
            "suspect_fields": [s.to_dict() for s in self.suspects],
            "scanned_only": self.scanned_only,
            "settings": dict(self.settings),
            "arrangement": self.arrangement,
            "held_out": None if self.held_out is None else self.held_out.to_dict(),
            "ambiguous_with": list(self.ambiguous_with),
            "not_this": self.not_this,
        }


@dataclass(frozen=True, eq=False)
class Round:
    """One round of the forward selection: every unit tried, best first.

    A round reads as the sequence of its candidates (``round[0]`` is the best,
    ``len(round)`` how many were tried).

    Attributes
    ----------
    number : int
        1-based.
    bic_before : float
        BIC of the model the round starts from [-].
    candidates : tuple of Candidate
        Every unit tried, best first.
    """

    number: int
    bic_before: float
    candidates: tuple[Candidate, ...]

    @property
    def accepted(self) -> Candidate | None:
        """The unit switched on this round (None: nothing was)."""
        return next((c for c in self.candidates if c.accepted), None)

    def __iter__(self):
        return iter(self.candidates)

    def __len__(self) -> int:
        return len(self.candidates)

    def __getitem__(self, index):
        return self.candidates[index]

    def to_dict(self) -> dict:
        return {
            "round": self.number,
            "bic_before": self.bic_before,
            "accepted": None if self.accepted is None else self.accepted.label,
            "candidates": [c.to_dict() for c in self.candidates],
        }


@dataclass(frozen=True, eq=False)
class Step:
    """The model after one accepted unit, jointly refitted (what validation checks).

    Attributes
    ----------
    label : str
        The unit accepted (``effect (axis)``).
    model : FittedModel
    """

    label: str
    model: FittedModel

    def to_dict(self) -> dict:
        return {"label": self.label, "model": self.model.to_dict()}


@dataclass(frozen=True)
class Skipped:
    """An effect (or unit) not tried, and why."""

    effect: str
    axis: str | None
    reason: str

    def to_dict(self) -> dict:
        return {"effect": self.effect, "axis": self.axis, "reason": self.reason}


@dataclass(frozen=True)
class Unexplained:
    """A residual no accepted effect explains.

    Attributes
    ----------
    kind : {"resonance", "delay", "frf", "peak"}
    frequency : float
        Where it is largest [Hz].
    band : (float, float)
        [Hz].
    where : str
        The signals or FRF pair and ids, or the peaks' axis and series.
    error : float
        RMS error there (dB for FRFs, % for peaks), or the feature's strength [sigma].
    reduced_by : str or None
        The last round's candidate that lowers it most, if it lowers it by at least
        ``reduces``.
    text : str
        One sentence (with "near N Hz").
    """

    kind: str
    frequency: float
    band: tuple[float, float]
    where: str
    error: float
    reduced_by: str | None
    text: str

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "frequency": self.frequency,
            "band": list(self.band),
            "where": self.where,
            "error": self.error,
            "reduced_by": self.reduced_by,
            "text": self.text,
        }


@dataclass(frozen=True)
class HeldOut:
    """Error at one slide position: base model, fitted on all data, fitted without it."""

    model: str
    position: str
    base: float
    fitted: float
    held_out: float
    unit: str

    def to_dict(self) -> dict:
        return {
            "model": self.model,
            "position": self.position,
            "base": self.base,
            "fitted_all": self.fitted,
            "held_out": self.held_out,
            "unit": self.unit,
        }


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """Outcome of :func:`~slides.compare.diagnose.run.diagnose` (frozen).

    ``rounds`` holds every round, each with its candidates best first; ``accepted`` the
    units switched on, in order; ``spec``, ``free`` and ``values`` the final model;
    ``steps`` the model after each accepted unit; ``features`` the model-free signature
    of the base model's misfit.
    """

    design: str
    data: str
    before: rsd.ErrorSummary
    after: rsd.ErrorSummary
    rounds: tuple[Round, ...]
    accepted: tuple[Candidate, ...]
    skipped: tuple[Skipped, ...]
    unexplained: tuple[Unexplained, ...]
    spec: ModelSpec
    free: tuple[FreeParameter, ...]
    values: np.ndarray
    options: DiagnoseOptions
    fit_options: Options
    n: int
    validation: tuple[HeldOut, ...] = ()
    skipped_data: tuple[tuple[str, str], ...] = ()
    steps: tuple[Step, ...] = field(default=(), repr=False)
    features: tuple = ()
    suspects: tuple[Suspect, ...] = ()

    @property
    def candidates(self) -> tuple[Candidate, ...]:
        return tuple(c for r in self.rounds for c in r)

    def to_dict(self) -> dict:
        return {
            "design": self.design,
            "data": self.data,
            "n": self.n,
            "residual_model": (
                "ln(M/H) real and imaginary parts per FRF point over sigma (noise level from "
                "the second difference of ln H, shaped by the coherence); ln(f_model/f) per "
                "peak over (line spacing / sqrt 12) / f; unpaired peaks at ln 1.2"
            ),
            "criterion": (
                f"BIC = chi2 + k ln n (sigma from the data); accept when delta_bic >= "
                f"{self.options.bic_threshold:g}, the unit removes at least "
                f"{100 * (1 - self.options.halving):g} % of a residual feature's excess in "
                "total and where it is strongest, removes at least "
                f"{100 * self.options.significant:g} % of the model's total excess chi2, "
                "and no signal fits worse by more than "
                f"{100 * self.options.worsening:g} % of the excess"
            ),
            "nut_direction": self.fit_options.nut_direction,
            "error_before": self.before.value,
            "error_after": self.after.value,
            "unit": self.before.unit,
            "before": self.before.to_dict(),
            "after": self.after.to_dict(),
            "features": [f.to_dict() for f in self.features],
            "candidates": [c.to_dict() for c in self.candidates],
            "accepted": [c.label for c in self.accepted],
            "suspect_fields": [s.to_dict() for s in self.suspects],
            "skipped": [s.to_dict() for s in self.skipped],
            "unexplained": [u.to_dict() for u in self.unexplained],
            "validation": [v.to_dict() for v in self.validation],
            "effects": self.spec.with_values(self.free, self.values).effects_section(),
            "skipped_data": [{"id": i, "reason": r} for i, r in self.skipped_data],
        }
