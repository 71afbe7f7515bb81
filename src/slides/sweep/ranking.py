"""Ranking: a pure function over stored records.

Feasible designs (stable, every constraint met) are ranked by machine cut-off (the
lower axis); infeasible ones are listed with the violated constraint; unstable and
failed ones with their reason. The Pareto front is taken among feasible designs only.
"""

from __future__ import annotations

from dataclasses import dataclass

from slides.stages.constraints import NAMES as CONSTRAINTS

DEFAULT_OBJECTIVE = "screw_diameter_sum_mm"

#: per-axis numeric fields of a case record (``z_...`` and ``x_...``): the design, the
#: closed loop, every constraint's utilisation (:data:`slides.stages.constraints.NAMES`)
#: and the nut life
_AXIS_FIELDS = (
    "diameter_mm",
    "lead_mm",
    "cutoff_hz",
    "locked_rotor_hz",
    "mass_ratio",
    "kxp_per_s",
    "kvp",
    "tn_ms",
    *(f"{c}_utilisation" for c in CONSTRAINTS),
    "root_diameter_mm",
    "life_hours",
    "life_km",
    "compliance_peak_um_per_n",
)

#: every Pareto objective a ranking knows: the numeric, deterministic fields of a case
#: record (``slides.sweep.evaluate.record``) and the diameter sum (the default)
OBJECTIVES = (
    DEFAULT_OBJECTIVE,
    "compliance_peak_um_per_n",
    "cutoff_hz",
    "kxp_per_s",
    "position_clock_hz",
    "speed_clock_hz",
    *(f"{a}_{f}" for a in ("z", "x") for f in _AXIS_FIELDS),
)

SENSES = ("min", "max")


def check_objective(objective: str) -> str:
    """``objective`` if a ranking knows it, else ValueError naming the known ones.

    >>> check_objective("compliance_peak_um_per_n")
    'compliance_peak_um_per_n'
    """
    if objective not in OBJECTIVES:
        raise ValueError(
            f"unknown Pareto objective {objective!r}; expected one of {', '.join(OBJECTIVES)}"
        )
    return objective


def parse_objective(text: str) -> tuple[str, str]:
    """``"FIELD"`` or ``"FIELD:min|max"`` -> (field, sense); ValueError otherwise.

    >>> parse_objective("z_mass_ratio:max")
    ('z_mass_ratio', 'max')
    """
    field, colon, sense = text.strip().partition(":")
    if colon and sense not in SENSES:
        raise ValueError(f"unknown sense {sense!r} in {text!r}; expected FIELD:min or FIELD:max")
    return check_objective(field), sense or "min"


@dataclass(frozen=True)
class Ranking:
    feasible: tuple[dict, ...]
    infeasible: tuple[dict, ...]
    unstable: tuple[dict, ...]
    failed: tuple[dict, ...]
    pareto: tuple[dict, ...]
    objective: str
    sense: str

    @property
    def total(self) -> int:
        return len(self.feasible) + len(self.infeasible) + len(self.unstable) + len(self.failed)

    @property
    def best(self) -> dict | None:
        return self.feasible[0] if self.feasible else None


def objective_value(rec: dict, objective: str):
    if objective == DEFAULT_OBJECTIVE:
        z, x = rec.get("z_diameter_mm"), rec.get("x_diameter_mm")
        return None if z is None or x is None else z + x
    return rec.get(objective)


def pareto_front(recs, objective: str, sense: str = "min") -> list[dict]:
    """Non-dominated records: higher cut-off and better ``objective`` (min or max)."""
    sign = 1.0 if sense == "min" else -1.0
    pts = [
        (r, r["cutoff_hz"], sign * objective_value(r, objective))
        for r in recs
        if r.get("cutoff_hz") is not None and objective_value(r, objective) is not None
    ]
    # sort by objective (better first), then cut-off descending: sweep keeps a running max
    pts.sort(key=lambda p: (p[2], -p[1], p[0].get("key", "")))
    front, best = [], float("-inf")
    for r, fc, _ in pts:
        if fc > best:
            front.append(r)
            best = fc
    return front


def rank(records: list[dict], *, objective: str = DEFAULT_OBJECTIVE, sense: str = "min") -> Ranking:
    by = {s: [] for s in ("feasible", "infeasible", "unstable", "failed")}
    for r in records:
        by.get(r.get("status"), by["failed"]).append(r)

    def key_cut(r):
        return (-(r.get("cutoff_hz") or 0.0), r.get("key", ""), r.get("name", ""))

    feas = sorted(by["feasible"], key=key_cut)
    return Ranking(
        feasible=tuple(feas),
        infeasible=tuple(sorted(by["infeasible"], key=key_cut)),
        unstable=tuple(sorted(by["unstable"], key=lambda r: (r.get("name", ""), r.get("key", "")))),
        failed=tuple(sorted(by["failed"], key=lambda r: (r.get("name", ""), r.get("key", "")))),
        pareto=tuple(pareto_front(feas, objective, sense)),
        objective=objective,
        sense=sense,
    )
