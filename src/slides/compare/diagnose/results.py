"""What a diagnosis returns: its options, the candidates it tried, what is left (frozen)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slides.compare import residuals as rsd
from slides.compare.dataset import Options
from slides.compare.parameters import FreeParameter
from slides.compare.spec import ModelSpec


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
        The features a unit explains must hold at least this share of the model's
        total excess chi^2 (a unit that removes a small side feature while the big
        misfit stays is not the missing physics) [-].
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
    """

    bic_threshold: float = 10.0
    halving: float = 0.5
    worsening: float = 0.1
    min_explained: float = 0.2
    max_rounds: int = 6
    full_fits: int = 2
    significant: float = 0.1
    max_points: int = 250
    sparse: bool = True
    unexplained_sigma: float = 3.0
    unexplained_db: float = 1.0
    peak_tolerance_pct: float = 5.0
    reduces: float = 0.25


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
    fit: object = field(repr=False, default=None)

    @property
    def label(self) -> str:
        return f"{self.effect} ({self.axis})"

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
        }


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

    ``rounds`` holds every candidate of every round, best first; ``accepted`` the units
    switched on, in order; ``spec``, ``free`` and ``values`` the final model;
    ``features`` the model-free signature of the base model's misfit.
    """

    design: str
    data: str
    before: rsd.ErrorSummary
    after: rsd.ErrorSummary
    rounds: tuple[tuple[Candidate, ...], ...]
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
    steps: tuple = field(default=(), repr=False)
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
                "total and where it is strongest, and no signal fits worse by more than "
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
