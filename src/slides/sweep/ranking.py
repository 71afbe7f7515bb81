"""Ranking: a pure function over stored records.

Feasible designs (stable, every constraint met) are ranked by machine cut-off (the
lower axis); infeasible ones are listed with the violated constraint; unstable and
failed ones with their reason. The Pareto front is taken among feasible designs only.
"""

from __future__ import annotations

from array import array
from dataclasses import dataclass

import numpy as np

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


#: the status groups of a ranking, in the order it lists them
STATUSES = ("feasible", "infeasible", "unstable", "failed")

#: records a ranking of a store keeps of each status group, best first, and of its Pareto
#: front (``ranking.md`` lists them; every case is counted and written to ``ranking.csv``)
TOP = 30


@dataclass(frozen=True)
class Ranking:
    """A ranking: of each status group its first records (all of them when ranked with
    ``top=None``) and how many there are; the Pareto front among the feasible designs
    (its first records, and all its points); the plot's points of every feasible and
    infeasible design, as arrays of (objective, cut-off)."""

    feasible: tuple[dict, ...]
    infeasible: tuple[dict, ...]
    unstable: tuple[dict, ...]
    failed: tuple[dict, ...]
    pareto: tuple[dict, ...]
    objective: str
    sense: str
    #: records of each status group ranked (``feasible`` may hold fewer)
    counts: dict
    #: points on the Pareto front (``pareto`` may hold fewer)
    n_pareto: int
    #: ``feasible``, ``infeasible``, ``pareto``: (objective values, cut-offs [Hz]) arrays
    points: dict
    #: the ``var:`` columns of every ranked record, sorted
    var_columns: tuple[str, ...]

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    @property
    def best(self) -> dict | None:
        return self.feasible[0] if self.feasible else None

    @property
    def complete(self) -> bool:
        """True when every ranked record is held (ranked with ``top=None``, or fewer)."""
        return all(len(getattr(self, s)) == self.counts[s] for s in STATUSES)

    def rows(self):
        """``(status group, record)`` of every record, in ranking order (a complete
        ranking; a ranking of a store streams them from it: ``StoreReader.rows``)."""
        if not self.complete:
            raise ValueError("this ranking holds only its top records; stream the rest")
        for s in STATUSES:
            for rec in getattr(self, s):
                yield s, rec


def objective_value(rec: dict, objective: str):
    if objective == DEFAULT_OBJECTIVE:
        z, x = rec.get("z_diameter_mm"), rec.get("x_diameter_mm")
        return None if z is None or x is None else z + x
    return rec.get(objective)


def status_group(rec: dict) -> str:
    """The status group a record is ranked in (an unknown status counts as failed)."""
    s = rec.get("status")
    return s if s in STATUSES else "failed"


def by_cutoff(rec: dict) -> tuple:
    """The order of the feasible and the infeasible group: higher cut-off first, then key
    (the store sorts the same way: ``slides.sweep.store.ORDER``)."""
    return (-(rec.get("cutoff_hz") or 0.0), rec.get("key", ""), rec.get("name", ""))


def by_name(rec: dict) -> tuple:
    """The order of the unstable and the failed group: name, then key."""
    return (rec.get("name", ""), rec.get("key", ""))


ORDER = {"feasible": by_cutoff, "infeasible": by_cutoff, "unstable": by_name, "failed": by_name}


def _front(obj: np.ndarray, cut: np.ndarray, tiebreak: np.ndarray, sense: str) -> np.ndarray:
    """Indices of the non-dominated points, in front order: better objective first; of
    points with equal objective the highest cut-off (then the lowest ``tiebreak``)."""
    if not len(obj):
        return np.zeros(0, dtype=np.intp)
    sign = 1.0 if sense == "min" else -1.0
    order = np.lexsort((tiebreak, -cut, sign * obj))
    c = cut[order]
    before = np.concatenate(([-np.inf], np.maximum.accumulate(c)[:-1]))
    return order[c > before]


def pareto_front(recs, objective: str, sense: str = "min") -> list[dict]:
    """Non-dominated records: higher cut-off and better ``objective`` (min or max)."""
    pts = [
        r
        for r in recs
        if r.get("cutoff_hz") is not None and objective_value(r, objective) is not None
    ]
    keys = sorted(range(len(pts)), key=lambda i: pts[i].get("key", ""))  # stable
    tiebreak = np.empty(len(pts), dtype=np.intp)
    tiebreak[keys] = np.arange(len(pts))
    obj = np.array([objective_value(r, objective) for r in pts], dtype=float)
    cut = np.array([r["cutoff_hz"] for r in pts], dtype=float)
    return [pts[i] for i in _front(obj, cut, tiebreak, sense)]


def rank(
    records, *, objective: str = DEFAULT_OBJECTIVE, sense: str = "min", top: int | None = None
) -> Ranking:
    """Rank ``records`` in memory (sorted here; :func:`rank_sorted` does the rest)."""
    by = {s: [] for s in STATUSES}
    for r in records:
        by[status_group(r)].append(r)
    for s, recs in by.items():
        recs.sort(key=ORDER[s])
    return rank_sorted(
        lambda: (r for s in STATUSES for r in by[s]), objective=objective, sense=sense, top=top
    )


def rank_sorted(
    rows, *, objective: str = DEFAULT_OBJECTIVE, sense: str = "min", top: int | None = TOP
) -> Ranking:
    """Rank records that arrive already in ranking order, holding only ``top`` of them.

    ``rows()`` returns an iterator of records in which each status group's records come
    in the group's order (:data:`ORDER`; the groups may interleave): a case store's
    sorted query, a ``ranking.csv``, a sorted list. One pass counts every group, keeps
    its first ``top`` records (all with ``top=None``) and the plot's points; a second,
    over the feasible records only, fetches the Pareto front's records beyond them.
    Memory: ``top`` records per group, and 24 bytes per feasible or infeasible record
    (objective, cut-off, position) until the front is found.
    """
    kept = {s: [] for s in STATUSES}
    counts = dict.fromkeys(STATUSES, 0)
    xy = {s: (array("d"), array("d")) for s in ("feasible", "infeasible")}
    where = array("q")  # each feasible point's position among the feasible records
    var_columns: set[str] = set()
    for rec in rows():
        s = status_group(rec)
        n = counts[s]
        counts[s] = n + 1
        if top is None or n < top:
            kept[s].append(rec)
        if s in xy:
            v, fc = objective_value(rec, objective), rec.get("cutoff_hz")
            if v is not None and fc is not None:
                xy[s][0].append(v)
                xy[s][1].append(fc)
                if s == "feasible":
                    where.append(n)
        var_columns.update(k for k in rec if k.startswith("var:"))
    points = {
        s: (np.asarray(x, dtype=float), np.asarray(y, dtype=float)) for s, (x, y) in xy.items()
    }
    obj, cut = points["feasible"]
    pos = np.asarray(where, dtype=np.intp)
    front = _front(obj, cut, pos, sense)  # the feasible order breaks ties by key
    points["pareto"] = (obj[front], cut[front])
    want = [int(i) for i in pos[front][: len(front) if top is None else top]]
    have = kept["feasible"]
    found = {i: have[i] for i in want if i < len(have)}
    if len(found) < len(want):  # front records beyond the kept ones: one more pass
        missing, i = set(want) - set(found), -1
        for rec in rows():
            if status_group(rec) == "feasible":
                i += 1
                if i in missing:
                    found[i] = rec
                    if len(found) == len(want):
                        break
    return Ranking(
        feasible=tuple(kept["feasible"]),
        infeasible=tuple(kept["infeasible"]),
        unstable=tuple(kept["unstable"]),
        failed=tuple(kept["failed"]),
        pareto=tuple(found[i] for i in want),
        objective=objective,
        sense=sense,
        counts=counts,
        n_pareto=len(front),
        points=points,
        var_columns=tuple(sorted(var_columns)),
    )
