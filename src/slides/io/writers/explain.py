"""``slides explain`` output: the text report and the JSON of an
:class:`~slides.analyses.explain.Explanation`."""

from __future__ import annotations

import math

from slides.analyses.explain import Explanation

#: sensitivities the text report lists (the JSON has them all)
TEXT_TOP = 12


def _finite(x):
    """JSON-safe: non-finite floats become None, containers recursively."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    return x


def explain_dict(ex: Explanation) -> dict:
    """The ``--json`` document: ``machine_cutoff_hz``, ``limited_by``,
    ``sensitivities`` (movable fields, largest elasticity first, then the fields that
    cannot move with ``movable: false`` and why), ``suggestions``; values SI."""
    return _finite(ex.as_dict())


def _si(v: float, unit: str) -> str:
    return f"{v:.4g} {unit}" if unit != "-" else f"{v:.4g}"


def explain_text(ex: Explanation, *, top: int = TEXT_TOP) -> str:
    """The text report: the limits, the ``top`` sensitivities, the suggestions."""
    lb = ex.limited_by
    mc = ex.machine_cutoff_hz
    lines = [
        f"{ex.machine.name}: machine cut-off " + ("none" if mc is None else f"{mc:.1f} Hz"),
        "",
        "limited by",
        f"  {lb.sentence}",
    ]
    lines += [f"  {a.sentence}" for a in lb.axes.values()]
    sens = [s for s in ex.sensitivities if s.elasticity is not None]
    lines += [
        "",
        f"sensitivities (central differences +-{ex.step:.0%} with re-tuning; "
        f"{len(sens)} fields, top {min(top, len(sens))} by |elasticity|)",
        f"  {'field':44s} {'value (SI)':>16s} {'elasticity':>10s} {'Hz/+10%':>8s} "
        f"{'-' + format(ex.step, '.0%') + ' / +' + format(ex.step, '.0%') + ' [Hz]':>17s}  "
        "largest constraint change /+10%",
    ]
    for s in sens[:top]:
        moved = max(s.constraints.items(), key=lambda kv: abs(kv[1]), default=None)
        cons = "-" if moved is None or moved[1] == 0 else f"{moved[0]} {moved[1]:+.3f}"
        flags = []
        if not s.smooth:
            flags.append("not smooth")
        if not s.resolved:
            flags.append("within the tuner's numerical tolerance")
        if s.one_sided_kink:
            switch = "; ".join(
                f"{side}: {text}"
                for side, text in (("down", s.switch_down), ("up", s.switch_up))
                if text
            )
            flags.append("kink" + (f" ({switch})" if switch else ""))
        flag = f"  [{', '.join(flags)}]" if flags else ""
        dn, up = s.cutoff_change_down_hz, s.cutoff_change_up_hz
        sides = "-" if dn is None or up is None else f"{dn:+.2f} / {up:+.2f}"
        lines.append(
            f"  {s.field:44s} {_si(s.value, s.unit):>16s} {s.elasticity:>+10.3f} "
            f"{s.cutoff_change_hz_per_10pct:>+8.2f} {sides:>17s}  {cons}{flag}"
        )
    zero = sum(1 for s in sens if s.elasticity == 0.0)
    kinks = [s for s in sens if not s.smooth]
    lines.append(
        f"  ... {zero} fields do not move the cut-off; {len(kinks)} not smooth; "
        f"{len(ex.fixed)} cannot move (integers, choices, unset, zero or invalid alone: "
        "see --json)"
    )
    lines += [
        "",
        "suggestions (each applied and re-evaluated, ranked by its actual gain; every "
        "constraint met)",
    ]
    if not ex.suggestions:
        lines.append("  none: no lever raises the cut-off and keeps every constraint")
    for i, g in enumerate(ex.suggestions, 1):
        pred = "-" if g.predicted_cutoff_hz is None else f"{g.predicted_cutoff_hz:.2f} Hz"
        lines.append(
            f"  {i}. {g.lever}: {g.text}: {ex.machine_cutoff_hz:.2f} -> "
            f"{g.actual_cutoff_hz:.2f} Hz ({g.gain_hz:+.2f} Hz; predicted {pred}); worst "
            f"constraint {g.worst_constraint} {g.max_utilisation:.2f}"
        )
    return "\n".join(lines)
