"""Text and JSON of the guaranteed cut-off (:mod:`slides.analyses.robust`)."""

from __future__ import annotations

import math

from slides.analyses.robust import CLIFF, Robust
from slides.model.tolerances import Toleranced


def robust_dict(r: Robust) -> dict:
    """The ``robust`` object of ``slides run --robust --json`` (SI values)."""
    return r.as_dict()


def _value(t: Toleranced, v: float) -> str:
    rel = (v / t.value - 1.0) if t.value else math.nan
    return f"{v:.4g} {t.unit} ({100 * rel:+.1f} %)" if math.isfinite(rel) else f"{v:.4g} {t.unit}"


def _where(r: Robust, at: dict, *, most: int = 4) -> str:
    """The fields of ``at`` away from their design value, largest relative move first."""
    box = {t.field: t for t in r.tolerances}
    moved = []
    for f, v in at.items():
        t = box.get(f)
        if t is None or not t.value:
            continue
        rel = v / t.value - 1.0
        if abs(rel) > 1e-9:
            moved.append((abs(rel), f, _value(t, v)))
    moved.sort(reverse=True)
    text = ", ".join(f"{f} {s}" for _, f, s in moved[:most])
    if len(moved) > most:
        text += f", and {len(moved) - most} more"
    return text or "the design values"


def robust_text(r: Robust) -> str:
    """The guaranteed cut-off as a report section: the bands (with what each costs alone,
    re-tuned), the two guarantees and each tuning limit under the nominal gains."""
    fc = r.nominal_cutoff_hz
    rt = r.retuned
    n = len(r.tolerances)
    lines = ["", f"guaranteed cut-off over the tolerances ({n} field{'s' if n != 1 else ''})"]
    sources: list[str] = []
    lines.append(
        f"  {'field':<44} {'design':>12}  {'band':<22} {'alone, re-tuned (low / high end)':<30}"
    )
    for t in r.tolerances:
        ref = ""
        if t.source:
            if t.source not in sources:
                sources.append(t.source)
            ref = f" [{sources.index(t.source) + 1}]"
        lo, hi = rt.alone.get(t.field, (math.nan, math.nan))
        lines.append(
            f"  {t.field:<44} {t.value:>10.4g} {t.unit:<3} {t.low:.4g} .. {t.high:.4g}".ljust(84)
            + f" {lo:.1f} / {hi:.1f} Hz{ref}"
        )
    share = f" ({100 * rt.value / fc:.0f} % of the nominal {fc:.1f} Hz)" if fc else ""
    lines.append(
        f"  retuned (each machine tuned on site): {rt.value:.1f} Hz{share}"
        + (f", limited by {rt.limited_by}" if rt.limited_by else "")
        + f"; worst at {_where(r, rt.worst_at)}; {rt.evaluations} machines searched"
    )
    if r.on_cliff:
        lines.append(
            f"  ON A CLIFF: the guarantee is below {CLIFF:.0%} of the nominal cut-off; the "
            f"costliest band alone is {rt.cause}"
        )
    ng = r.nominal_gains
    verdict = (
        "stable on every machine searched"
        if ng.stable
        else f"UNSTABLE at {_where(r, ng.unstable_at or {})}"
    )
    cut = f"{ng.cutoff_hz:.1f} Hz" if ng.cutoff_hz is not None else "none"
    lines.append(
        f"  nominal gains on every machine: {verdict}; worst cut-off {cut} at "
        f"{_where(r, ng.worst_at)}; {ng.evaluations} machines searched"
    )
    for c in ng.limits:
        sign = "<=" if c.name.endswith("peak_db") else ">="
        mark = f"  VIOLATED by {c.by:.3g} {c.unit}" if c.violated else ""
        lines.append(
            f"    {c.name:<30} {sign} {c.required:g} {c.unit}: nominal {c.nominal:.3g}, "
            f"worst {c.worst:.3g}{mark}"
            + (f" at {_where(r, c.worst_at, most=2)}" if c.violated else "")
        )
    for i, src in enumerate(sources, 1):
        lines.append(f"  [{i}] {src}")
    return "\n".join(lines)


__all__ = ["robust_dict", "robust_text"]
