"""Thesis Appendix A end to end: the diagnosis of the real data, kept in ``results/appendix-a/``.

:func:`compute` runs :func:`slides.compare.diagnose.diagnose` of the baseline design
(``configs/hembrug100.yaml``) against the thesis's measurements
(``configs/measurements/hembrug100/manifest.yaml``: the Appendix A peak table, Table 3.3),
then refits the accepted units on positions A, E, I only (:data:`CALIBRATION_POSITIONS`)
and evaluates every position, the six held out included. :func:`files` turns the result
into the text of each output (:data:`OUTPUTS`):

* ``summary.md`` -- the verdict table (every candidate of every round), the error before
  and after, the calibrated values, the held-out positions' errors and what is left
  unexplained;
* ``verdicts.csv`` -- the verdict table;
* ``peaks.csv`` -- every measured peak with its model partner before and after (point,
  direction, position, model mode, frequency error, likelihood term, the reason when it
  stays unpaired);
* ``model_peaks.csv`` -- the final model's peaks a spectrum should show but does not;
* ``appendix_a.json`` -- the same in one file; the README's and the docs' paragraph on
  Appendix A is generated from it (:func:`paragraph`, ``python -m slides.readme``).

``slides table --appendix-a`` writes them (each to a temporary file renamed into place);
``--check`` exits non-zero when a file differs from what the code computes (CI). Numbers
are rounded (frequencies to 0.01 Hz, errors to 0.01 %, parameters to 5 digits) so that the
files do not change with the last bits of a floating-point sum.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slides.compare import optimiser as opt
from slides.compare import residuals as rsd
from slides.compare.dataset import Dataset
from slides.compare.metrics import position_errors
from slides.compare.model_spec import ModelSpec

DESIGN = "configs/hembrug100.yaml"
MANIFEST = "configs/measurements/hembrug100/manifest.yaml"
#: docs/physics/measurement.md: "Calibrated on positions A, E, I ..." (the corners and the
#: centre of Table 3.2's grid).
CALIBRATION_POSITIONS = ("A", "E", "I")
FOLDER = "appendix-a"
OUTPUTS = ("summary.md", "verdicts.csv", "peaks.csv", "model_peaks.csv", "appendix_a.json")
#: The markers of the generated paragraph in README.md and docs/ (``python -m slides.readme``).
BEGIN = (
    "<!-- appendix-a begin: generated from results/appendix-a/appendix_a.json by "
    "`python -m slides.readme --write`; do not edit -->"
)
END = "<!-- appendix-a end -->"


@dataclass(frozen=True, eq=False)
class AppendixA:
    """The diagnosis of the thesis's real data and the calibration on A, E, I.

    Attributes
    ----------
    diagnosis : Diagnosis
    data : Dataset
    before, after : Evaluation
        The design, and the diagnosis's final model, against every measurement.
    calibration : FitResult or None
        The accepted units' parameters refitted on :data:`CALIBRATION_POSITIONS` (None:
        nothing accepted).
    calibrated : Evaluation
        The calibrated model against every measurement.
    """

    diagnosis: object
    data: Dataset
    before: rsd.Evaluation
    after: rsd.Evaluation
    calibration: opt.FitResult | None
    calibrated: rsd.Evaluation


def compute(machine, measurements, *, progress=None) -> AppendixA:
    """Diagnose and calibrate the thesis's real data (module docstring).

    ``machine`` and ``measurements``: :data:`DESIGN` and :data:`MANIFEST` as read by
    :func:`slides.io.comparisons.load` (the CLI and the tests read them).
    """
    from slides.compare.dataset import build_dataset
    from slides.compare.diagnose import diagnose

    d = diagnose(machine, measurements, progress=progress)
    data = build_dataset(measurements, machine, d.fit_options)
    options = d.fit_options
    before = rsd.Objective(ModelSpec.from_machine(machine), (), data, options).evaluate(())
    final = rsd.Objective(d.spec, d.free, data, options, amplitudes=True)
    after = final.evaluate(d.values)
    fit, calibrated = None, after
    free = tuple(d.free) + _design_fields(d)
    if free:
        groups = data.groups()
        keep = {groups[p] for p in CALIBRATION_POSITIONS if p in groups}
        part = data.select(lambda pos: pos in keep)
        if progress is not None:
            progress(
                f"appendix-a: refitting {len(free)} parameter(s) on "
                f"{', '.join(CALIBRATION_POSITIONS)}"
            )
        start = np.array([*d.values, *(p.start for p in free[len(d.free) :])], float)
        fit = opt.fit(rsd.Objective(d.spec, free, part, options), start=start, scan="light")
        calibrated = rsd.Objective(d.spec, free, data, options, amplitudes=True).evaluate(
            fit.values
        )
    return AppendixA(d, data, before, after, fit, calibrated)


def _design_fields(d) -> tuple:
    """The design field the diagnosis found off, per axis, as a free parameter: where
    the design's nominal values refitted explain a misfit as well as an effect, the first
    of them (the nut stiffness; the slide mass moves the same mode, :data:`~slides.compare.
    diagnose.run.DESIGN_ALTERNATIVE`), so that the calibration refits it too."""
    from slides.compare.diagnose.run import DESIGN_ALTERNATIVE
    from slides.compare.parameters import design_parameter
    from slides.errors import ValidationError

    out = []
    for s in d.suspects:
        parts = s.field.split(".")
        if len(parts) > 2 and parts[0] == "axes" and ".".join(parts[2:]) == DESIGN_ALTERNATIVE[0]:
            try:
                out.append(design_parameter(d.spec.machine, s.field))
            except ValidationError:
                continue
    return tuple(out)


# --------------------------------------------------------------------------- numbers


def _r(x, nd: int = 2):
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return round(x, nd)


def _sig(x, digits: int = 5):
    if x is None or not math.isfinite(float(x)):
        return None
    x = float(x)
    if x == 0:
        return 0.0
    return float(f"{x:.{digits}g}")


def _measurement(source: str) -> str:
    return source.split(":", 1)[-1]


def _series(source: str) -> str:
    m = _measurement(source)
    return m.rstrip("ABCDEFGHI") or m


def _peak_rows(res: AppendixA) -> list[dict]:
    n = len(res.data.peaks)
    rows = []
    b_r, a_r = res.before.peak_residuals(), res.after.peak_residuals()
    for i, (p, mb, ma) in enumerate(
        zip(res.data.peaks, res.before.matches[:n], res.after.matches[:n], strict=True)
    ):
        rows.append(
            {
                "measurement": _measurement(p.source),
                "series": _series(p.source),
                "axis": p.axis,
                "position": p.position_label,
                "point": p.point,
                "direction": p.direction,
                "frequency_hz": _r(p.frequency),
                "sigma_pct": _sig(100 * p.sigma, 4),
                "before_model_hz": _r(mb.model_frequency) if mb.partner else None,
                "before_error_pct": _r(mb.error_pct) if mb.partner else None,
                "before_term": _r(b_r[i] ** 2, 1),
                "after_model_hz": _r(ma.model_frequency) if ma.partner else None,
                "after_model_mode": ma.model_mode if ma.partner else None,
                "after_error_pct": _r(ma.error_pct) if ma.partner else None,
                "after_term": _r(a_r[i] ** 2, 1),
                "paired": bool(ma.partner),
                "reason": ma.reason,
            }
        )
    for j, q in enumerate(res.data.modes):
        mb, ma = res.before.matches[n + j], res.after.matches[n + j]
        rows.append(
            {
                "measurement": _measurement(q.source),
                "series": "table_3_3",
                "axis": q.axis,
                "position": None,
                "point": "motor",
                "direction": q.axis,
                "frequency_hz": _r(q.frequency),
                "sigma_pct": _sig(100 * q.sigma, 4),
                "before_model_hz": _r(mb.model_frequency) if mb.partner else None,
                "before_error_pct": _r(mb.error_pct) if mb.partner else None,
                "before_term": _r(b_r[n + j] ** 2, 1),
                "after_model_hz": _r(ma.model_frequency) if ma.partner else None,
                "after_model_mode": ma.model_mode if ma.partner else None,
                "after_error_pct": _r(ma.error_pct) if ma.partner else None,
                "after_term": _r(a_r[n + j] ** 2, 1),
                "paired": bool(ma.partner),
                "reason": ma.reason,
            }
        )
    return rows


def _verdict_rows(res: AppendixA) -> list[dict]:
    out = []
    for c in res.diagnosis.candidates:
        out.append(
            {
                "round": c.round,
                "rank": c.rank,
                "effect": c.effect,
                "axis": c.axis,
                "accepted": bool(c.accepted),
                "delta_bic": None if not math.isfinite(c.delta_bic) else int(round(c.delta_bic)),
                "error_before_pct": _r(c.error_before),
                "error_after_pct": _r(c.error_after),
                "parameters": "; ".join(f"{p['name']} = {_sig(p['value'])}" for p in c.parameters),
                "note": c.note,
            }
        )
    return out


def _positions(ev: rsd.Evaluation) -> dict[str, float | None]:
    return {p.label: _r(p.peak_pct) for p in position_errors(ev)}


def _paired_at(ev: rsd.Evaluation) -> dict[str, tuple[float | None, int]]:
    """``{position: (largest |error| of a paired peak [%], peaks without a partner)}``."""
    out: dict[str, list] = {}
    for m, p in zip(ev.matches, ev.data.peaks, strict=False):
        row = out.setdefault(p.position_label, [None, 0])
        if m.partner:
            e = abs(m.error_pct)
            row[0] = e if row[0] is None else max(row[0], e)
        else:
            row[1] += 1
    return {k: (_r(v[0]), v[1]) for k, v in out.items()}


def summary(res: AppendixA) -> dict:
    """Everything the files hold, as one JSON-ready dict."""
    d = res.diagnosis
    accepted = [
        {
            "unit": c.label,
            "effect": c.effect,
            "axis": c.axis,
            "round": c.round,
            "error_before_pct": _r(c.error_before),
            "error_after_pct": _r(c.error_after),
            "parameters": [
                {
                    "name": p["name"],
                    "value": _sig(p["value"]),
                    "sigma": _sig(p.get("sigma"), 2),
                    "unit": p.get("unit", ""),
                }
                for p in c.parameters
            ],
        }
        for c in d.accepted
    ]
    cal = []
    if res.calibration is not None:
        for p in res.calibration.parameters():
            cal.append(
                {
                    "name": p["name"],
                    "value": _sig(p["value"]),
                    "sigma": _sig(p.get("sigma"), 2),
                    "unit": p.get("unit", ""),
                }
            )
    held = [g for g in res.data.groups() if g not in CALIBRATION_POSITIONS]
    pos_before, pos_cal = _positions(res.before), _positions(res.calibrated)
    paired = _paired_at(res.calibrated)
    positions = [
        {
            "position": g,
            "held_out": g in held,
            "design_pct": pos_before.get(g),
            "calibrated_pct": pos_cal.get(g),
            "calibrated_max_paired_pct": paired.get(g, (None, 0))[0],
            "calibrated_unpaired": paired.get(g, (None, 0))[1],
        }
        for g in res.data.groups()
    ]
    unexplained = [
        {"kind": u.kind, "frequency_hz": _r(u.frequency, 0), "text": u.text} for u in d.unexplained
    ]
    peaks = _peak_rows(res)
    return {
        "design": DESIGN,
        "manifest": MANIFEST,
        "error_before_pct": _r(d.before.value),
        "error_after_pct": _r(d.after.value),
        "unpaired_before": d.before.unpaired,
        "unpaired_after": d.after.unpaired,
        "unseen_model_peaks_after": d.after.unseen,
        "n": d.n,
        "accepted": accepted,
        "unexplained": unexplained,
        "calibration": {
            "positions": list(CALIBRATION_POSITIONS),
            "held_out": held,
            "parameters": cal,
            "error_pct": _r(res.calibrated.summary().value),
            "by_position": positions,
        },
        "verdicts": _verdict_rows(res),
        "peaks": peaks,
        "model_peaks": [
            {
                **u.to_dict(),
                "model_frequency": _r(u.frequency),
                "model_level": _sig(u.level, 3),
                "lowest_measured_peak": _sig(u.floor, 3),
                "term": _r(u.term, 1),
            }
            for u in res.after.unseen
        ],
    }


def _csv(rows: list[dict]) -> str:
    if not rows:
        return ""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: "" if v is None else v for k, v in r.items()})
    return buf.getvalue()


def _fmt(v, unit="") -> str:
    return "-" if v is None else f"{v:g}{unit}"


def to_markdown(s: dict) -> str:
    """``summary.md`` from :func:`summary`."""
    out = [
        "# Thesis Appendix A: the diagnosis of the real data",
        "",
        "Generated by `slides table --appendix-a` (library: `slides.compare.appendix_a`); "
        "`slides table --appendix-a --check` checks it is current. Design "
        f"`{s['design']}`, measurements `{s['manifest']}` (Appendix A peaks, Table 3.3).",
        "",
        f"**Error** (RMS peak frequency error): {s['error_before_pct']:g} % -> "
        f"{s['error_after_pct']:g} %; peaks without a partner {s['unpaired_before']} -> "
        f"{s['unpaired_after']} of {s['n']}; model peaks a spectrum should show but does not "
        f"after: {s['unseen_model_peaks_after']}.",
        "",
        "## Accepted units",
        "",
        "| round | unit | error before -> after [%] | fitted values |",
        "| --- | --- | --- | --- |",
    ]
    for a in s["accepted"]:
        vals = ", ".join(
            f"{p['name']} = {p['value']:g} ± {_fmt(p['sigma'])} {p['unit']}".rstrip()
            for p in a["parameters"]
        )
        out.append(
            f"| {a['round']} | {a['unit']} | {a['error_before_pct']:g} -> "
            f"{a['error_after_pct']:g} | {vals} |"
        )
    out += ["", "## Left unexplained", ""]
    out += [f"- {u['text']}" for u in s["unexplained"]] or ["- nothing"]
    c = s["calibration"]
    out += [
        "",
        f"## Calibrated on positions {', '.join(c['positions'])}",
        "",
        "The accepted units' parameters refitted on those positions only; the other "
        f"positions ({', '.join(c['held_out'])}) are held out. Error over every "
        f"measurement: {_fmt(c['error_pct'], ' %')}.",
        "",
        "| parameter | value | sigma | unit |",
        "| --- | --- | --- | --- |",
    ]
    out += [
        f"| {p['name']} | {p['value']:g} | {_fmt(p['sigma'])} | {p['unit']} |"
        for p in c["parameters"]
    ]
    out += [
        "",
        "RMS peak error per position (unpaired peaks at the 20 % cap), the largest error of a "
        "paired peak and the peaks without a partner:",
        "",
        "| position | held out | design [%] | calibrated [%] | largest paired [%] | unpaired |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for p in c["by_position"]:
        out.append(
            f"| {p['position']} | {'yes' if p['held_out'] else 'no'} | "
            f"{_fmt(p['design_pct'])} | {_fmt(p['calibrated_pct'])} | "
            f"{_fmt(p['calibrated_max_paired_pct'])} | {p['calibrated_unpaired']} |"
        )
    out += [
        "",
        "## Verdicts (every candidate of every round)",
        "",
        "| round | rank | effect | axis | accepted | delta BIC | error after [%] | note |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for v in s["verdicts"]:
        note = v["note"].replace("|", "\\|")
        out.append(
            f"| {v['round']} | {v['rank']} | {v['effect']} | {v['axis']} | "
            f"{'**yes**' if v['accepted'] else 'no'} | "
            f"{'-' if v['delta_bic'] is None else v['delta_bic']} | "
            f"{_fmt(v['error_after_pct'])} | {note} |"
        )
    out += [
        "",
        "Per-peak evidence: `peaks.csv` (every measured peak, its model partner before and "
        "after, the frequency error and its likelihood term); `model_peaks.csv` (model "
        "peaks without a measured partner where the spectrum should show them).",
        "",
    ]
    return "\n".join(out)


def files(res: AppendixA) -> dict[str, str]:
    """``{file name: text}`` of every output (:data:`OUTPUTS`)."""
    s = summary(res)
    model_peaks = s["model_peaks"]
    return {
        "summary.md": to_markdown(s),
        "verdicts.csv": _csv(s["verdicts"]),
        "peaks.csv": _csv(s["peaks"]),
        "model_peaks.csv": _csv(model_peaks) if model_peaks else "source\n",
        "appendix_a.json": json.dumps(s, indent=1, sort_keys=False) + "\n",
    }


def paragraph(s: dict) -> str:
    """The README's and the docs' paragraph on Appendix A, from ``appendix_a.json``."""
    acc = ", ".join(a["unit"] for a in s["accepted"]) or "nothing"
    c = s["calibration"]
    held = [p for p in c["by_position"] if p["held_out"]]
    left = "; ".join(u["text"] for u in s["unexplained"]) or "nothing is left unexplained"
    cal = ""
    if held and c["parameters"]:
        worst = max(held, key=lambda p: p["calibrated_max_paired_pct"] or 0.0)
        design = [p["name"] for p in c["parameters"] if p["name"].startswith("axes.")]
        also = f" (and {', '.join(design)}, a design value it names as off)" if design else ""
        cal = (
            f" With the accepted units' parameters{also} refitted on positions "
            f"{', '.join(c['positions'])} only, every paired peak at "
            f"the held-out positions ({', '.join(p['position'] for p in held)}) is within "
            f"{worst['calibrated_max_paired_pct']:g} % (position {worst['position']})."
        )
    return (
        f"**Real data** (thesis Appendix A; generated from `results/appendix-a/`, which CI "
        f"regenerates): the base model's RMS peak frequency error is "
        f"{s['error_before_pct']:g} % ({s['unpaired_before']} of {s['n']} peaks and mode "
        f"rows without a partner). Diagnose switches on {acc}; the error falls to "
        f"{s['error_after_pct']:g} % ({s['unpaired_after']} without a partner, "
        f"{s['unseen_model_peaks_after']} model peaks missing from a spectrum). Left: {left}."
        f"{cal}"
    )


# --------------------------------------------------------------------------- files


def stale_outputs(out: str | Path, texts: dict[str, str]) -> list[str]:
    """Names of ``texts`` whose copy in ``out`` is missing or differs."""
    stale = []
    for name, text in texts.items():
        p = Path(out) / name
        try:
            same = p.read_text(encoding="utf-8") == text
        except OSError:
            same = False
        if not same:
            stale.append(name)
    return stale


def write_outputs(out: str | Path, texts: dict[str, str]) -> None:
    """Write every file of ``texts`` into ``out`` (each atomically: temporary file, rename)."""
    from slides.files import atomic_write

    Path(out).mkdir(parents=True, exist_ok=True)
    for name, text in texts.items():
        atomic_write(Path(out) / name, text)


def with_block(text: str, summary_: dict) -> str:
    """``text`` with the paragraph between :data:`BEGIN` and :data:`END` made from
    ``summary_`` (unchanged when it has no markers).

    Raises
    ------
    ValueError
        A begin marker without its end marker.
    """
    if BEGIN not in text:
        return text
    head, rest = text.split(BEGIN, 1)
    if END not in rest:
        raise ValueError(f"{BEGIN!r} without {END!r}")
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{paragraph(summary_)}\n{END}{tail}"


def read_summary(root: str | Path = ".") -> dict:
    """The committed ``results/appendix-a/appendix_a.json`` of ``root``."""
    p = Path(root) / "results" / FOLDER / "appendix_a.json"
    return json.loads(p.read_text(encoding="utf-8"))


__all__ = [
    "AppendixA",
    "BEGIN",
    "CALIBRATION_POSITIONS",
    "END",
    "OUTPUTS",
    "compute",
    "files",
    "paragraph",
    "read_summary",
    "stale_outputs",
    "summary",
    "with_block",
    "write_outputs",
]
