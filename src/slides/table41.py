"""Regenerate the thesis's Table 4.1 from the model (the in-memory core of ``slides table``).

Five screw configurations x four clock pairs (500/1000 Hz x 8/16 kHz) x DSC off/on.
Each z row is evaluated on the machine it belongs to in the thesis (z 32-6 with
x 32-6; z 40-8 with x 32-8, the recommended machine) and each x row likewise
(x 32-6 with z 32-6; x 32-8 and x 20-8 with z 40-8), because the shared kxp couples
the axes (ch. 4 assumption 7). A cell is the thesis's method (§4.1.1: "the maximum
value for the proportional gain in the position control ... is limited in the z-axis.
Therefore the x-axis is forced to use a too low proportional gain"): the axis's best
cut-off with kxp no higher than the other axis's largest feasible kxp
(:func:`slides.stages.tuning.max_kxp`). The machine's own optimum, one kxp for both
axes maximising the smaller cut-off (what ``slides run`` and ``slides sweep`` report),
is the column *machine*. :func:`compute` takes the machines of :data:`MACHINES`;
reading them from ``configs/`` and writing the table are :mod:`slides.io.table41`.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping
from dataclasses import dataclass

from slides.data import thesis_table
from slides.model.design import Machine
from slides.pipeline import evaluate_many
from slides.stages import tuning

#: (axis, diameter mm, lead mm) -> machine config that holds that screw row
MACHINES = {
    ("z", 32, 6): "hembrug100.yaml",
    ("x", 32, 6): "hembrug100.yaml",
    ("z", 40, 8): "hembrug100-z40-8-x32-8.yaml",
    ("x", 32, 8): "hembrug100-z40-8-x32-8.yaml",
    ("x", 20, 8): "hembrug100-z40-8-x20-8.yaml",
}

COLUMNS = [
    "axis",
    "screw_diameter_mm",
    "lead_mm",
    "position_drive_hz",
    "speed_drive_hz",
    "dsc",
    "cutoff_hz",
    "smooth",
    "kxp_per_s",
    "limiting_axis",
    "thesis_cutoff_hz",
    "thesis_smooth",
    "machine_cutoff_hz",
    "binds",
]


@dataclass(frozen=True)
class Row:
    axis: str
    diameter_mm: int
    lead_mm: int
    position_hz: int
    speed_hz: int
    dsc: bool
    cutoff_hz: float | None
    smooth: bool | None
    kxp: float | None
    limiting_axis: str | None
    thesis_cutoff_hz: float
    thesis_smooth: bool
    standalone_hz: float | None = None
    machine_hz: float | None = None
    binds: str = ""

    @property
    def error_hz(self) -> float | None:
        return None if self.cutoff_hz is None else self.cutoff_hz - self.thesis_cutoff_hz


def with_drive(machine: Machine, position_hz: float, speed_hz: float, dsc: bool) -> Machine:
    data = machine.model_dump()
    for ax in ("x", "z"):
        d = data["axes"][ax]["drive"]
        d.update(position_clock=position_hz, speed_clock=speed_hz, dsc=dsc)
    data["name"] = f"{machine.name}-{position_hz:g}-{speed_hz:g}-{'dsc' if dsc else 'nodsc'}"
    return Machine.model_validate(data)


def compute(machines: Mapping[str, Machine], *, transform=None) -> list[Row]:
    """All 40 cells; ``machines``: file name of :data:`MACHINES` -> its machine;
    ``transform(machine) -> machine`` applies a global setting to every machine (used
    by the calibration grid, never per cell). The 24 machines behind the cells are
    evaluated in one batch (:func:`slides.pipeline.evaluate_many`)."""
    table = thesis_table("table_4_1_cutoff")
    todo: dict = {}
    for t in table:
        key = (t["axis"], int(t["screw_diameter_mm"]), int(t["lead_mm"]))
        fp, fv = int(t["position_drive_hz"]), int(t["speed_drive_hz"])
        for dsc in (False, True):
            ck = (MACHINES[key], fp, fv, dsc)
            if ck not in todo:
                m = with_drive(machines[MACHINES[key]], fp, fv, dsc)
                todo[ck] = transform(m) if transform else m
    results = evaluate_many(list(todo.values()))
    for res in results:
        if isinstance(res, BaseException):
            raise res
    cache = dict(zip(todo, results, strict=True))
    cells = _bounded_cells(results)
    rows = []
    for t in table:
        key = (t["axis"], int(t["screw_diameter_mm"]), int(t["lead_mm"]))
        fp, fv = int(t["position_drive_hz"]), int(t["speed_drive_hz"])
        for dsc in (False, True):
            ck = (MACHINES[key], fp, fv, dsc)
            res = cache[ck]
            cell, bound_by, binds = cells[(list(todo).index(ck), key[0])]
            cl = cell.closed
            tag = "dsc" if dsc else "no_dsc"
            rows.append(
                Row(
                    axis=key[0],
                    diameter_mm=key[1],
                    lead_mm=key[2],
                    position_hz=fp,
                    speed_hz=fv,
                    dsc=dsc,
                    cutoff_hz=cell.cutoff_hz,
                    smooth=None if cl is None else cl.smooth,
                    kxp=None if cell.gains is None else cell.gains.kxp,
                    limiting_axis=bound_by,
                    thesis_cutoff_hz=float(t[f"{tag}_cutoff_hz"]),
                    thesis_smooth=t[f"{tag}_smooth"] == "yes",
                    standalone_hz=res.standalone_cutoff_hz.get(key[0]),
                    machine_hz=res.cutoff_hz,
                    binds=binds,
                )
            )
    return rows


#: a cell's kxp this close below the other axis's largest feasible kxp is set by it
BOUND = 1e-3


def _bounded_cells(results) -> dict:
    """Per (machine index, axis): the axis's best tuning with kxp no higher than the other
    axis's largest feasible kxp, and which axis sets its kxp (the other one where that
    bound binds)."""
    axes, where = [], []
    for i, res in enumerate(results):
        for n, a in res.axes.items():
            axes.append((a.blocks, res.machine.tuning))
            where.append((i, n))
    kmax = dict(zip(where, tuning.max_kxp(axes), strict=True))
    todo, keys, bounds = [], [], []
    for (i, n), (blocks, lim) in zip(where, axes, strict=True):
        other = [kmax[(i, m)] for m in results[i].axes if m != n]
        bound = min([k for k in other if k is not None], default=lim.kxp_max)
        bound = min(bound, lim.kxp_max)
        todo.append((blocks, lim.model_copy(update={"kxp_max": max(bound, lim.kxp_min * 1.001)})))
        keys.append((i, n))
        bounds.append((bound, [m for m in results[i].axes if m != n]))
    out = {}
    for key, t, (bound, others), (blocks, lim) in zip(
        keys, tuning.tune_axes(todo), bounds, todo, strict=True
    ):
        by = key[1]
        if t.gains is not None and others and t.gains.kxp >= bound * (1.0 - BOUND):
            by = others[0]
        out[key] = (t, by, _binds(blocks, t, lim, None if by == key[1] else by))
    return out


#: short names of the limits in the table's *binds* column
SHORT = {
    "position_phase_margin": "PM",
    "position_gain_margin": "GM",
    "peak": "peak",
    "speed_phase_margin": "speed PM",
    "speed_gain_margin": "speed GM",
}


def _binds(blocks, t, lim, other: str | None) -> str:
    """What binds a cell's optimum: the kxp limit (or the other axis's largest feasible
    kxp), the kvp limit where it binds too, and the cut-off criterion (thesis §4.1)."""
    if t.gains is None:
        return ""
    b = tuning.binding_limits(blocks, t.gains, lim, closed=t.closed)
    if other is not None:
        kxp = f"{other}'s kxp"
    elif b.binds_kxp:
        kxp = SHORT.get(b.kxp.name, b.kxp.name)
    else:
        at_box = b.kxp is None and b.kxp_headroom < 1.0 + tuning.binding.BINDS
        kxp = "kxp box" if at_box else "kxp interior"
    parts = [kxp]
    if b.kvp is not None and b.kvp_headroom < 1.0 + tuning.binding.BINDS:
        parts.append(SHORT.get(b.kvp.name, b.kvp.name))
    return f"{', '.join(parts)}; {b.cutoff_criterion}"


def mean_absolute_error(rows: list[Row]) -> float:
    errs = [abs(r.error_hz) for r in rows if r.error_hz is not None]
    return sum(errs) / len(errs) if errs else float("nan")


def _yn(v: bool | None) -> str:
    return "" if v is None else ("yes" if v else "no")


def to_csv(rows: list[Row]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow(
            [
                r.axis,
                r.diameter_mm,
                r.lead_mm,
                r.position_hz,
                r.speed_hz,
                _yn(r.dsc),
                "" if r.cutoff_hz is None else f"{r.cutoff_hz:.1f}",
                _yn(r.smooth),
                "" if r.kxp is None else f"{r.kxp:.2f}",
                r.limiting_axis or "",
                f"{r.thesis_cutoff_hz:g}",
                _yn(r.thesis_smooth),
                "" if r.machine_hz is None else f"{r.machine_hz:.1f}",
                r.binds,
            ]
        )
    return buf.getvalue()


def best(rows: list[Row], axis: str, *, thesis: bool = False) -> Row:
    cand = [r for r in rows if r.axis == axis and (thesis or r.cutoff_hz is not None)]
    return max(cand, key=lambda r: r.thesis_cutoff_hz if thesis else r.cutoff_hz)


def to_markdown(rows: list[Row]) -> str:
    mae = mean_absolute_error(rows)
    out = [
        "# Table 4.1 regenerated by the model",
        "",
        "Closed-loop position cut-off (first crossing of -3 dB or -180 deg, thesis §4.1) with",
        "auto-tuned P-PI gains: each axis's best with kxp no higher than the other axis's",
        "largest feasible kxp (thesis §4.1.1, the z axis limits the kxp the x axis can use);",
        "*machine*: the machine's optimum, one kxp for both axes maximising the smaller",
        "cut-off (what `slides run` reports). *binds*: what bounds the cell's optimum, the",
        "limit that ends its feasible kxp interval (or the other axis's largest feasible",
        "kxp), a speed-loop limit that binds kvp too, and the crossing that defines the",
        "cut-off. Thesis values from Table 4.1.",
        "Generated by `slides table`; do not edit.",
        "",
        "| axis | screw | clocks (Hz) | DSC | model (Hz) | thesis (Hz) | diff (Hz) "
        "| smooth model / thesis | kxp (1/s) | kxp set by | binds | own kxp (Hz) | machine (Hz) |",
        "| --- | --- | --- | --- | ---: | ---: | ---: | --- | ---: | --- | --- | ---: | ---: |",
    ]
    for r in rows:
        cut = "no stable tuning" if r.cutoff_hz is None else f"{r.cutoff_hz:.1f}"
        diff = "" if r.error_hz is None else f"{r.error_hz:+.1f}"
        kxp = "" if r.kxp is None else f"{r.kxp:.1f}"
        alone = "" if r.standalone_hz is None else f"{r.standalone_hz:.1f}"
        mach = "" if r.machine_hz is None else f"{r.machine_hz:.1f}"
        out.append(
            f"| {r.axis} | {r.diameter_mm}-{r.lead_mm} | {r.position_hz}/{r.speed_hz} "
            f"| {_yn(r.dsc)} | {cut} | {r.thesis_cutoff_hz:g} | {diff} "
            f"| {_yn(r.smooth)} / {_yn(r.thesis_smooth)} | {kxp} | {r.limiting_axis or ''} "
            f"| {r.binds} | {alone} | {mach} |"
        )
    agree = sum(1 for r in rows if r.smooth is not None and r.smooth == r.thesis_smooth)
    alone = [abs(r.standalone_hz - r.thesis_cutoff_hz) for r in rows if r.standalone_hz is not None]
    out += [
        "",
        f"**Mean absolute error: {mae:.1f} Hz over {len(rows)} cells.** "
        f"Smoothness agrees in {agree} of {len(rows)} cells.",
        "",
        "*own kxp*: the axis tuned alone, kxp free; against the "
        f"thesis its mean absolute error is {sum(alone) / max(len(alone), 1):.1f} Hz.",
        "",
    ]
    for ax in ("z", "x"):
        m, t = best(rows, ax), best(rows, ax, thesis=True)
        out.append(
            f"- Best {ax}: model {m.diameter_mm}-{m.lead_mm} at {m.position_hz}/{m.speed_hz} "
            f"{'DSC' if m.dsc else 'no DSC'} ({m.cutoff_hz:.1f} Hz); thesis "
            f"{t.diameter_mm}-{t.lead_mm} at {t.position_hz}/{t.speed_hz} "
            f"{'DSC' if t.dsc else 'no DSC'} ({t.thesis_cutoff_hz:g} Hz)."
        )
    return "\n".join(out) + "\n"


README_BEGIN = "<!-- table_4_1 begin: generated by `slides table --readme README.md` -->"
README_END = "<!-- table_4_1 end -->"


def readme_block(markdown: str) -> str:
    """The table as embedded in the README: the generated Markdown minus its title."""
    body = markdown.split("\n", 2)[2].strip()
    return f"{README_BEGIN}\n{body}\n{README_END}"


def with_readme_block(readme: str, markdown: str) -> str:
    """``readme`` with its table block replaced by the current table.

    Raises
    ------
    ValueError
        The begin/end markers are missing or out of order.
    """
    i, j = readme.find(README_BEGIN), readme.find(README_END)
    if i < 0 or j < i:
        raise ValueError(f"expected the markers {README_BEGIN!r} ... {README_END!r}")
    j += len(README_END)
    return readme[:i] + readme_block(markdown) + readme[j:]
