"""Text and Markdown reports of a comparison, a diagnosis and a calibration.

Pure functions of the frozen results (:class:`~slides.compare.metrics.CompareResult`,
:class:`~slides.compare.diagnose.Diagnosis`, :class:`~slides.compare.calibrate.Calibration`);
plots are drawn by :mod:`slides.io.plots.compare` and only linked here. Every report lists
the effects that were on, their sources and the residual model.
"""

from __future__ import annotations

import math
from pathlib import Path

from slides.compare.modes import ModeMatch
from slides.compare.residuals import ErrorSummary


def _f(x, fmt=".3g", none="-") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return none
    return format(x, fmt)


def _table(header: list[str], rows: list[list]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(out)


def _summary(s: ErrorSummary) -> str:
    parts = []
    if s.frf_db is not None:
        parts.append(
            f"FRFs: {s.frf_db:.3g} dB coherence-weighted (magnitude {s.frf_magnitude_db:.3g} dB, "
            f"phase {s.frf_phase_deg:.3g} deg RMS)"
        )
    if s.peak_pct is not None:
        parts.append(
            f"peaks: {s.peak_pct:.3g} % RMS frequency error, {s.unpaired} without a partner"
        )
    parts.append(f"{s.rms_sigma:.3g} sigma RMS over n = {s.n}")
    return "; ".join(parts)


def mode_groups(matches: tuple[ModeMatch, ...], spread: float = 1.08) -> list[dict]:
    """Measured peaks grouped per axis into clusters of nearby frequency (within ``spread``)."""
    rows = sorted(matches, key=lambda m: (m.axis, m.frequency))
    groups: list[list[ModeMatch]] = []
    for m in rows:
        if (
            groups
            and groups[-1][0].axis == m.axis
            and m.frequency <= groups[-1][0].frequency * spread
        ):
            groups[-1].append(m)
        else:
            groups.append([m])
    out = []
    for g in groups:
        errs = [m.error_pct for m in g if m.partner]
        out.append(
            {
                "axis": g[0].axis,
                "measured": (min(m.frequency for m in g), max(m.frequency for m in g)),
                "model": (
                    min((m.model_frequency for m in g if m.partner), default=None),
                    max((m.model_frequency for m in g if m.partner), default=None),
                ),
                "error": (min(errs), max(errs)) if errs else None,
                "n": len(g),
                "paired": len(errs),
                "points": sorted({f"{m.point}/{m.direction}" for m in g}),
            }
        )
    return out


def _mode_rows(matches) -> list[list]:
    rows = []
    for g in mode_groups(matches):
        lo, hi = g["measured"]
        mlo, mhi = g["model"]
        err = g["error"]
        rows.append(
            [
                g["axis"],
                f"{lo:.0f}" if lo == hi else f"{lo:.0f}-{hi:.0f}",
                "-"
                if mlo is None
                else (f"{mlo:.0f}" if abs(mhi - mlo) < 0.5 else f"{mlo:.0f}-{mhi:.0f}"),
                "-" if err is None else f"{err[0]:+.1f} .. {err[1]:+.1f}",
                f"{g['paired']}/{g['n']}",
                ", ".join(g["points"]),
            ]
        )
    return rows


# --------------------------------------------------------------------------- compare


def compare_text(r) -> str:
    """Plain-text summary of a :class:`~slides.compare.metrics.CompareResult`."""
    lines = [f"{r.design} vs {r.data}: {_summary(r.summary)}"]
    lines.append(
        "effects: " + (", ".join(f"{s}={n}" for s, n, _ in r.effects) if r.effects else "none")
    )
    for f in r.frfs:
        fails = ", ".join(b.band.label for b in f.failing_bands) or "none"
        lines.append(
            f"  {f.id:<22} {f.input} -> {f.output}: {f.weighted_db:6.2f} dB "
            f"(|.| {f.magnitude_db:.2f} dB, phase {f.phase_deg:.1f} deg); failing bands: {fails}"
        )
    if r.modes:
        lines.append("  peaks (axis, measured Hz, model Hz, error %, paired):")
        for row in _mode_rows(r.modes):
            lines.append("    " + "  ".join(str(c) for c in row[:5]))
    for i, why in r.skipped:
        lines.append(f"  skipped {i}: {why}")
    return "\n".join(lines)


def compare_markdown(r, *, plots: dict | None = None, title: str | None = None) -> str:
    """Markdown report of a comparison; ``plots`` maps FRF id (or ``"peaks"``) to PNG paths."""
    out = [f"# {title or f'{r.design} against {r.data}'}", ""]
    out.append(f"**Error:** {_summary(r.summary)}.")
    out.append("")
    out.append("## Effects on")
    out.append("")
    if r.effects:
        out.append(_table(["slot", "effect", "source"], [[s, n, src] for s, n, src in r.effects]))
    else:
        out.append("None: the design's base model (thesis §1.7, §2.2).")
    out.append("")
    out.append(
        f"Slide position -> nut position: `nut_direction = {r.options.nut_direction:+d}` "
        "(slides.compare.model_frf). A band fails above "
        f"{r.options.magnitude_limit_db:g} dB RMS magnitude or {r.options.phase_limit_deg:g} deg "
        "RMS phase error."
    )
    if r.frfs:
        out += ["", "## FRFs", ""]
        out.append(
            _table(
                [
                    "id",
                    "transfer",
                    "position",
                    "weighted [dB]",
                    "magnitude [dB]",
                    "phase [deg]",
                    "failing bands",
                ],
                [
                    [
                        f.id,
                        f"{f.input} -> {f.output}",
                        f.position_label
                        or f"x {f.x_position * 1e3:g} / z {f.z_position * 1e3:g} mm",
                        f"{f.weighted_db:.3g}",
                        f"{f.magnitude_db:.3g}",
                        f"{f.phase_deg:.3g}",
                        ", ".join(b.band.label for b in f.failing_bands) or "-",
                    ]
                    for f in r.frfs
                ],
            )
        )
        out += ["", "### Per band", ""]
        for f in r.frfs:
            out.append(f"**{f.id}**")
            out.append("")
            out.append(
                _table(
                    ["band", "n", "magnitude [dB]", "phase [deg]", "weighted [dB]", "fails"],
                    [
                        [
                            b.band.label,
                            b.n,
                            f"{b.magnitude_db:.3g}",
                            f"{b.phase_deg:.3g}",
                            f"{b.weighted_db:.3g}",
                            "yes" if b.failing else "",
                        ]
                        for b in f.bands
                    ],
                )
            )
            if plots and f.id in plots:
                for p in plots[f.id]:
                    out.append(f"\n![{f.id}]({p})")
            out.append("")
    if r.positions:
        out += ["## Error against slide position", ""]
        out.append(
            _table(
                ["position", "x [mm]", "z [mm]", "FRFs [dB]", "peaks [%]", "n FRFs", "n peaks"],
                [
                    [
                        p.label,
                        f"{p.x_position * 1e3:g}",
                        f"{p.z_position * 1e3:g}",
                        _f(p.frf_db),
                        _f(p.peak_pct),
                        p.n_frfs,
                        p.n_peaks,
                    ]
                    for p in r.positions
                ],
            )
        )
        out.append("")
    if r.modes:
        out += ["## Modes: measured peaks and their model partners", ""]
        out.append(
            "Grouped per axis by frequency; a peak's partner is the nearest model mode seen at "
            "that point within ±20 % (slides.compare.modes)."
        )
        out.append("")
        out.append(
            _table(
                ["axis", "measured [Hz]", "model [Hz]", "error [%]", "paired", "seen at"],
                _mode_rows(r.modes),
            )
        )
        if plots and "peaks" in plots:
            for p in plots["peaks"]:
                out.append(f"\n![peaks]({p})")
        out.append("")
    if r.skipped:
        out += ["## Not compared", ""]
        out.append(_table(["id", "why"], [[i, w] for i, w in r.skipped]))
        out.append("")
    return "\n".join(out)


# --------------------------------------------------------------------------- diagnose


def _params(c) -> str:
    return "; ".join(
        f"{q['field']} = {q['value']:.4g} ± {q['sigma']:.2g} {q['unit']}".strip()
        + (" (at bound)" if q["at_bound"] else "")
        for q in c.parameters
    )


def _wrap(text: str, width: int = 96, indent: str = "        ") -> list[str]:
    import textwrap

    return textwrap.wrap(text, width, initial_indent=indent, subsequent_indent=indent) or []


def _held(c) -> str:
    h = c.held_out
    if h is None:
        return "-"
    return f"{h.error_before:.3g} -> {h.error_after:.3g}"


def diagnosis_text(d) -> str:
    """Plain-text summary of a :class:`~slides.compare.diagnose.Diagnosis`: a verdict
    table per round (candidate, slot, error before/after on the fitted and on held-out
    data, evidence, the feature it explains, verdict and reason; the fitted parameters
    with their uncertainty below the accepted unit and each unit fitted in full)."""
    unit = d.before.unit
    lines = [
        f"{d.design} vs {d.data}: error {d.before.value:.3g} -> {d.after.value:.3g} {unit} "
        f"(n = {d.n})"
    ]
    for rnd in d.rounds:
        lines.append("")
        lines.append(
            f"round {rnd[0].round}: {len(rnd)} candidates "
            f"(error {rnd[0].error_before:.3g} {unit}, BIC {rnd[0].bic_before:.6g})"
        )
        lines.append(
            f"  {'':1}{'#':>2} {'candidate':<44} {'slot':<16} {'fitted [' + unit + ']':>17} "
            f"{'held out':>17} {'dBIC':>10}  verdict"
        )
        for c in rnd:
            mark = "*" if c.accepted else " "
            verdict = "accepted" if c.accepted else c.note.split(":")[0]
            lines.append(
                f"  {mark}{c.rank:2d} {c.label:<44} {c.slot:<16} "
                f"{c.error_before:8.3g} -> {c.error_after:<8.3g}"
                f"{_held(c):>17} {c.delta_bic:10.4g}  {verdict}"
            )
            if c.accepted or not c.scanned_only:
                params = _params(c)
                if params:
                    lines += _wrap("parameters: " + params)
            if c.accepted:
                if c.arrangement:
                    lines += _wrap(c.arrangement)
                if c.explains:
                    lines += _wrap("explains: " + "; ".join(e.split(",")[0] for e in c.explains))
                lines += _wrap("why: " + c.note)
            elif not c.scanned_only:
                lines += _wrap("why: " + c.note)
    if d.unexplained:
        lines.append("")
    for u in d.unexplained:
        lines.append(u.text)
    for s in d.skipped:
        lines.append(f"skipped {s.effect}{'' if s.axis is None else f' ({s.axis})'}: {s.reason}")
    return "\n".join(lines)


def diagnosis_markdown(d, *, plots: dict | None = None) -> str:
    """Markdown report of a diagnosis, with held-out validation when it was run."""
    out = [f"# Diagnosis: {d.design} against {d.data}", ""]
    out.append(f"**Before:** {_summary(d.before)}.  ")
    out.append(f"**After:** {_summary(d.after)}.")
    out.append("")
    out.append("## Method")
    out.append("")
    out.append(
        "Residual model: per FRF point the real and imaginary parts of ln(M/H) over sigma "
        "(noise level from the second difference of ln H, shaped by the coherence); per "
        "peak ln(f_model/f) over (line spacing / sqrt 12) / f, a peak without a model "
        "partner within ±20 % counted at ln 1.2. "
        f"n = {d.n} residuals. Criterion: BIC = chi2 + k ln n (sigma from the data, not the "
        "fit); a unit is accepted "
        f"when delta BIC >= {d.options.bic_threshold:g}, it removes at least "
        f"{100 * d.options.min_explained:g} % of the excess chi2 where it acts, and no "
        "fitted parameter sits at a bound (slides.compare.diagnose)."
    )
    out.append("")
    if d.accepted:
        out += ["## Effects switched on", ""]
        for c in d.accepted:
            band = "-" if c.band is None else f"{c.band[0]:.0f}-{c.band[1]:.0f} Hz"
            out.append(f"### Round {c.round}: {c.label}")
            out.append("")
            out.append(
                f"- error {c.error_before:.3g} -> {c.error_after:.3g} {c.unit}; delta BIC "
                f"{c.delta_bic:.1f}; explains {100 * c.explained:.0f} % of the excess where it acts"
            )
            out.append(f"- helps most in {band}: {c.where or '-'}")
            out.append(f"- fitted: {_params(c) or '-'}")
            if getattr(c, "arrangement", ""):
                out.append(f"- arrangement: {c.arrangement}")
            out.append(f"- its signature: {c.signature or '-'}")
            out.append("")
    else:
        out += ["No library effect is supported by the data.", ""]
    out += ["## Every candidate", ""]
    rows = []
    for c in d.candidates:
        rows.append(
            [
                c.round,
                c.rank,
                c.label,
                f"{c.error_before:.3g}",
                f"{c.error_after:.3g}",
                c.k,
                f"{c.delta_bic:.1f}",
                f"{100 * c.explained:.0f} %",
                "-" if c.band is None else f"{c.band[0]:.0f}-{c.band[1]:.0f}",
                c.note,
            ]
        )
    out.append(
        _table(
            [
                "round",
                "rank",
                "unit",
                f"before [{d.before.unit}]",
                f"after [{d.before.unit}]",
                "k",
                "dBIC",
                "explains",
                "band [Hz]",
                "verdict",
            ],
            rows,
        )
    )
    out.append("")
    out += ["## Unexplained", ""]
    if d.unexplained:
        for u in d.unexplained:
            out.append(f"- {u.text}")
    else:
        out.append("Nothing: every band and peak is within the limits.")
    out.append("")
    if d.skipped:
        out += ["## Not tried", ""]
        out.append(
            _table(
                ["effect", "axis", "why"],
                [[s.effect, s.axis or "all", s.reason] for s in d.skipped],
            )
        )
        out.append("")
    if d.validation:
        out += ["## Held-out validation", ""]
        out.append(
            "For the model after each accepted unit, its parameters were refitted without one "
            "slide position at a time; the error at that position (base model, fitted on all "
            "data, fitted without it):"
        )
        out.append("")
        out.append(
            _table(
                ["model", "position", f"base [{d.before.unit}]", "fitted on all", "held out"],
                [
                    [v.model, v.position, f"{v.base:.3g}", f"{v.fitted:.3g}", f"{v.held_out:.3g}"]
                    for v in d.validation
                ],
            )
        )
        out.append("")
    if plots:
        out += ["## Plots", ""]
        for key, paths in plots.items():
            for p in paths:
                out.append(f"![{key}]({p})")
        out.append("")
    return "\n".join(out)


# --------------------------------------------------------------------------- calibrate


def _headline(p):
    return p.frf_db if p.frf_db is not None else p.peak_pct


def calibration_text(c) -> str:
    """Plain-text summary of a :class:`~slides.compare.calibrate.Calibration`."""
    lines = [
        f"{c.design} vs {c.data}: error {c.before.value:.3g} -> {c.after.value:.3g} {c.before.unit} "
        f"(every measurement); fitted on {', '.join(c.used)}"
        + (f", held out {', '.join(c.held_out)}" if c.held_out else "")
    ]
    for q in c.parameters():
        lines.append(
            f"  {q['name']} = {q['value']:.6g} ± {q['sigma']:.2g} {q['unit']}"
            + ("  (at a bound)" if q["at_bound"] else "")
        )
    for b, a in zip(c.before_positions, c.after_positions, strict=True):
        tag = "held out" if b.label in c.held_out else "fitted"
        lines.append(
            f"  {b.label:<12} {tag:<8} {_f(_headline(b))} -> {_f(_headline(a))} {c.before.unit}"
        )
    return "\n".join(lines)


def calibration_markdown(c, *, out: Path | None = None) -> str:
    """Markdown report of a calibration."""
    lines = [f"# Calibration: {c.design} against {c.data}", ""]
    lines.append(f"**Before:** {_summary(c.before)}.  ")
    lines.append(f"**After:** {_summary(c.after)}.")
    if out is not None:
        lines.append(f"\nWritten: `{out}`.")
    lines += ["", "## Fitted parameters", ""]
    lines.append(
        _table(
            ["name", "value", "1 sigma", "unit", "bounds", "at bound"],
            [
                [
                    q["name"],
                    f"{q['value']:.6g}",
                    f"{q['sigma']:.2g}",
                    q["unit"],
                    f"{q['lower']:.3g} .. {q['upper']:.3g}",
                    "yes" if q["at_bound"] else "",
                ]
                for q in c.parameters()
            ],
        )
    )
    lines += ["", "## Error against slide position", ""]
    rows = []
    for b, a in zip(c.before_positions, c.after_positions, strict=True):
        rows.append(
            [
                b.label,
                "held out" if b.label in c.held_out else "fitted",
                _f(b.frf_db),
                _f(a.frf_db),
                _f(b.peak_pct),
                _f(a.peak_pct),
            ]
        )
    lines.append(
        _table(
            [
                "position",
                "role",
                "FRFs before [dB]",
                "FRFs after [dB]",
                "peaks before [%]",
                "peaks after [%]",
            ],
            rows,
        )
    )
    lines.append("")
    return "\n".join(lines)
