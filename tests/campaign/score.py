"""Scoring a diagnosis against its truth: per-case verdicts, the confusion matrix, the goals.

Reads only what the external check reads from ``slides diagnose ... --json``:
``candidates[].effect / accepted / round / error_before / error_after`` (and
``candidates[].settings`` when present), top-level ``error_before / error_after`` and
``unexplained[]`` (objects with a ``frequency`` or strings "... near N Hz ...").

Definitions (the campaign's goals, docs/diagnose.md "The campaign"):

* **said**: the first accepted effect (lowest round, then rank); ``unexplained-only``
  when nothing was accepted but something was reported unexplained; ``none`` when
  neither; ``error`` when diagnose failed or timed out.
* **effect named**: the first accepted effect is one of the truth's expected effects;
  for a truth with none expected (``none``, ``outside``): nothing accepted.
* **settings right** (classes with expected settings, cases.SETTINGS: fixed-fixed):
  the effect named and, if its candidate carries a ``settings`` key, every expected
  setting in it (``supports == "fixed-fixed"``); None for the other classes.
* **top-1 correct**: effect named and settings right where they apply.
* **never worse**: every accepted candidate's ``error_after <= error_before`` and the
  diagnosis's final ``error_after <= error_before`` (to 1e-9 of the error: rounding);
  None when diagnose failed.
* **wrong acceptance**: some accepted effect is not among the expected ones.
* **outside as unexplained** (outside cases): an unexplained entry within +/- 10 % of
  the outside mode's frequency, and nothing accepted.
* **error halved** (cases where an expected effect was accepted): the error after the
  last accepted round is at most half the error before the first.
* **two rounds** (two-effect cases): exactly the two expected effects accepted, in
  rounds 1 and 2.
"""

from __future__ import annotations

import re
import statistics
from collections import Counter

#: the campaign's goals (benchmark figures over 200 cases): figure -> (comparison, threshold)
GOALS = {
    "top1": (">=", 0.95),
    "wrong_acceptance": ("<=", 0.02),
    "outside_unexplained": (">=", 0.90),
    "error_halved": (">=", 0.95),
    "two_rounds": (">=", 0.90),
    "never_worse": (">=", 1.0),
    "settings_right": (">=", 0.95),
}

#: the speed goal of a 12-FRF set (issue 9): median and max wall time of diagnose [s]
SPEED_GOAL = {"median": 3.0, "max": 6.0}

SHORT = {
    "sensors.delay.v1": "delay",
    "torsion.coupled_screw.v1": "torsion",
    "axial_stiffness.nut_position.v1": "nut_span",
    "tool_structure.tool_mode.v1": "tool",
    "friction.viscous.v1": "friction",
    "current_loop.lag.v1": "current",
    "cross_coupling.other_axis.v1": "cross",
    "hydrostatics.rigid_body.v1": "hydro",
    "rocking.pitch.v1": "rocking",
}

_NEAR = re.compile(r"near\s+([0-9]+(?:\.[0-9]*)?)\s*(k?Hz)", re.IGNORECASE)


def short(effect: str | None) -> str:
    if effect is None:
        return "none"
    return SHORT.get(effect, effect.split(".")[0])


def unexplained_frequencies(result: dict) -> list[float]:
    """Frequencies [Hz] of the ``unexplained`` entries (object field or "near N Hz")."""
    out = []
    for u in result.get("unexplained") or []:
        if isinstance(u, dict) and isinstance(u.get("frequency"), int | float):
            out.append(float(u["frequency"]))
            continue
        text = u.get("text", "") if isinstance(u, dict) else str(u)
        for value, unit in _NEAR.findall(text):
            out.append(float(value) * (1e3 if unit.lower() == "khz" else 1.0))
    return out


def accepted(result: dict) -> list[dict]:
    """Accepted candidates in the order diagnose switched them on."""
    cands = [c for c in result.get("candidates") or [] if c.get("accepted")]
    return sorted(cands, key=lambda c: (c.get("round", 0), c.get("rank", 0)))


def verdict(truth: dict, result: dict | None, *, error: str | None = None, seconds=None) -> dict:
    """Score one case: ``truth`` is its truth.json, ``result`` diagnose's JSON (None: failed)."""
    expected = set(truth["expected"])
    base = {
        "id": truth["id"],
        "class": truth["class"],
        "subtype": truth.get("subtype", ""),
        "axis": truth.get("axis"),
        "structure": truth.get("structure"),
        "damping": truth.get("damping"),
        "robust": bool(truth.get("robust")),
        "expected": sorted(expected),
        "seconds": seconds,
        "outside_frequency": truth.get("outside_frequency"),
        "rocking_frequency": truth.get("rocking_frequency"),
        "measurement": truth.get("measurement", "h1"),
        "frfs": truth.get("frfs"),
        "settings_expected": dict(truth.get("settings") or {}),
    }
    if result is None:
        return {
            **base,
            "said": "error",
            "error": error or "no result",
            "accepted": [],
            "unexplained": [],
            "top1": False,
            "effect_named": False,
            "settings_right": False if truth.get("settings") else None,
            "settings": None,
            "never_worse": None,
            "wrong": [],
            "wrong_acceptance": False,
            "outside_unexplained": False if truth["class"] == "outside" else None,
            "error_halved": None,
            "two_rounds": False if len(expected) == 2 else None,
        }
    acc = accepted(result)
    names = [c["effect"] for c in acc]
    freqs = unexplained_frequencies(result)
    first = names[0] if names else None
    said = first if first else ("unexplained-only" if freqs else "none")
    wrong = [n for n in names if n not in expected]
    named = (first in expected) if expected else first is None
    want = dict(truth.get("settings") or {})
    got = acc[0].get("settings") if acc else None
    settings_ok = None
    if want:
        settings_ok = named and (
            "settings" not in acc[0] or all((got or {}).get(k) == v for k, v in want.items())
        )
    top1 = named and settings_ok is not False
    never_worse = _never_worse(acc, result)
    out_ok = None
    f0 = truth.get("outside_frequency")
    if truth["class"] == "outside":
        out_ok = not names and any(abs(f - f0) <= 0.1 * f0 for f in freqs)
    halved = None
    if expected & set(names):
        e0 = acc[0].get("error_before", result.get("error_before"))
        e1 = acc[-1].get("error_after", result.get("error_after"))
        halved = e0 is not None and e1 is not None and e1 <= 0.5 * e0
    two = None
    if len(expected) == 2:
        rounds = sorted(c.get("round") for c in acc)
        two = set(names) == expected and len(names) == 2 and rounds == [1, 2]
    return {
        **base,
        "said": said,
        "error": None,
        "accepted": [
            {
                "effect": c["effect"],
                "axis": c.get("axis"),
                "round": c.get("round"),
                "error_before": c.get("error_before"),
                "error_after": c.get("error_after"),
            }
            for c in acc
        ],
        "unexplained": freqs,
        "error_before": result.get("error_before"),
        "error_after": result.get("error_after"),
        "top1": bool(top1),
        "effect_named": bool(named),
        "settings_right": settings_ok,
        "settings": got,
        "never_worse": never_worse,
        "wrong": wrong,
        "wrong_acceptance": bool(wrong),
        "outside_unexplained": out_ok,
        "error_halved": halved,
        "two_rounds": two,
    }


def _not_above(after, before) -> bool:
    if after is None or before is None:
        return True  # nothing reported, nothing raised
    return after <= before + 1e-9 * abs(before)


def _never_worse(acc: list[dict], result: dict) -> bool:
    """No accepted candidate raises its error, nor the diagnosis its final one."""
    return all(_not_above(c.get("error_after"), c.get("error_before")) for c in acc) and (
        _not_above(result.get("error_after"), result.get("error_before"))
    )


def _rate(values) -> dict:
    v = [bool(x) for x in values if x is not None]
    return {"rate": (sum(v) / len(v)) if v else None, "hits": sum(v), "of": len(v)}


def figures(verdicts: list[dict]) -> dict:
    """The goal figures over ``verdicts`` (module docstring) and the wall times [s]."""
    times = [
        v["seconds"] for v in verdicts if v.get("seconds") is not None and v["said"] != "error"
    ]
    out = {
        "cases": len(verdicts),
        "top1": _rate(v["top1"] for v in verdicts),
        "wrong_acceptance": _rate(v["wrong_acceptance"] for v in verdicts),
        "outside_unexplained": _rate(v["outside_unexplained"] for v in verdicts),
        "error_halved": _rate(v["error_halved"] for v in verdicts),
        "two_rounds": _rate(v["two_rounds"] for v in verdicts),
        "never_worse": _rate(v.get("never_worse") for v in verdicts),
        "effect_named": _rate(v.get("effect_named") for v in verdicts),
        "settings_right": _rate(v.get("settings_right") for v in verdicts),
        "errors": sum(v["said"] == "error" for v in verdicts),
        "unexplained_on_none": _rate(
            bool(v["unexplained"])
            for v in verdicts
            if v["class"] == "none" and v["said"] != "error"
        ),
        "time_median": statistics.median(times) if times else None,
        "time_max": max(times) if times else None,
    }
    out["goals"] = {name: meets(out[name]["rate"], *GOALS[name]) for name in GOALS}
    return out


def meets(rate, op: str, threshold: float) -> bool | None:
    if rate is None:
        return None
    return rate >= threshold if op == ">=" else rate <= threshold


EFFECT_COLUMNS = ("delay", "torsion", "nut_span", "tool", "friction", "rocking")
FIXED_COLUMNS = ("none", "unexplained-only", "error")


def column(v: dict) -> str:
    """The confusion-matrix column of a verdict."""
    return v["said"] if v["said"] in ("unexplained-only", "error") else short(v["said"])


def confusion(verdicts: list[dict]) -> tuple[list[str], list[str], dict]:
    """(rows, columns, counts[(row, column)]) of truth class x what diagnose said first."""
    rows = list(dict.fromkeys(v["class"] for v in verdicts))
    seen = {column(v) for v in verdicts}
    extra = sorted(seen - set(EFFECT_COLUMNS) - set(FIXED_COLUMNS))
    cols = [*EFFECT_COLUMNS, *extra, *FIXED_COLUMNS]
    counts = Counter((v["class"], column(v)) for v in verdicts)
    return rows, cols, dict(counts)


# --------------------------------------------------------------------------- text output
def format_confusion(verdicts: list[dict]) -> str:
    rows, cols, counts = confusion(verdicts)
    head = {"unexplained-only": "unexpl", "error": "error"}
    w = max(len(r) for r in rows) + 2 if rows else 8
    lines = [
        "truth \\ first accepted".ljust(w + 2)
        + " ".join(f"{head.get(c, c):>8}" for c in cols)
        + "   n"
    ]
    for r in rows:
        n = sum(counts.get((r, c), 0) for c in cols)
        cells = " ".join(f"{counts.get((r, c), 0) or '.':>8}" for c in cols)
        lines.append(f"  {r:<{w}}{cells}  {n:>3}")
    return "\n".join(lines)


def format_figures(fig: dict, title: str = "") -> str:
    def pct(x):
        r = x["rate"]
        return "   n/a" if r is None else f"{100 * r:5.1f} % ({x['hits']}/{x['of']})"

    lines = [title] if title else []
    names = {
        "top1": "top-1 correct attribution",
        "wrong_acceptance": "wrong acceptance (any accepted not in truth)",
        "outside_unexplained": "outside library reported as unexplained",
        "error_halved": "error at least halved (right effect accepted)",
        "two_rounds": "two-effect cases found in two rounds",
        "never_worse": "never worse (no accepted effect raises an error)",
        "settings_right": "fixed-fixed named with supports fixed-fixed",
    }
    for key, label in names.items():
        op, thr = GOALS[key]
        ok = fig["goals"][key]
        mark = "  " if ok is None else ("ok" if ok else "NO")
        lines.append(f"  {label:<48} {pct(fig[key]):<22} goal {op} {100 * thr:g} %  {mark}")
    lines.append(f"  {'effect named (settings not checked)':<48} {pct(fig['effect_named'])}")
    lines.append(f"  {'unexplained reported on none cases':<48} {pct(fig['unexplained_on_none'])}")
    lines.append(f"  {'diagnose failures (error / timeout)':<48} {fig['errors']}")
    if fig["time_median"] is not None:
        lines.append(
            f"  {'diagnose wall time median / max':<48} {fig['time_median']:.1f} s / {fig['time_max']:.1f} s"
        )
    return "\n".join(lines)


def failed(v: dict) -> bool:
    """A case that misses any goal criterion that applies to it."""
    return (
        not v["top1"]
        or v["wrong_acceptance"]
        or v["outside_unexplained"] is False
        or v["error_halved"] is False
        or v["two_rounds"] is False
        or v.get("never_worse") is False
    )


def describe(v: dict) -> str:
    """What diagnose said, in one line."""
    if v["said"] == "error":
        return f"error: {v['error']}"

    def db(x):
        return "?" if x is None else f"{x:.2f}"

    acc = ", ".join(
        f"r{a['round']} {short(a['effect'])} ({db(a['error_before'])}->{db(a['error_after'])} dB)"
        for a in v["accepted"]
    )
    un = ", ".join(f"{f:.0f}" for f in v["unexplained"])
    parts = [f"accepted: {acc or '-'}"]
    if v.get("settings"):
        parts.append("settings " + ",".join(f"{k}={x}" for k, x in v["settings"].items()))
    if v.get("never_worse") is False:
        parts.append("WORSE")
    if un:
        parts.append(f"unexplained near {un} Hz")
    return "; ".join(parts)


def format_failures(verdicts: list[dict]) -> str:
    lines = []
    for v in verdicts:
        if not failed(v):
            continue
        truth = v["class"] + (f" [{v['subtype']}]" if v["subtype"] else "")
        f0 = v.get("outside_frequency") or v.get("rocking_frequency")
        if f0:
            truth += f" @{f0:.0f} Hz"
        tags = f"{v['axis']} {v['structure']}/{v['damping']}" + (" robust" if v["robust"] else "")
        lines.append(f"  {v['id']:<22} {truth:<34} {tags:<28} {describe(v)}")
    return "\n".join(lines) if lines else "  (none)"


def speed_figures(verdicts: list[dict]) -> dict:
    """Wall times of diagnose on the speed sets [s] (failed runs count with their time)
    and whether they meet :data:`SPEED_GOAL`."""
    times = [v["seconds"] for v in verdicts if v.get("seconds") is not None]
    med = statistics.median(times) if times else None
    top = max(times) if times else None
    return {
        "sets": len(verdicts),
        "median": med,
        "max": top,
        "goal": dict(SPEED_GOAL),
        "meets": med is not None
        and med <= SPEED_GOAL["median"]
        and top <= SPEED_GOAL["max"]
        and all(v["said"] != "error" for v in verdicts),
        "right": sum(bool(v["top1"]) and not v["wrong_acceptance"] for v in verdicts),
        "never_worse": sum(v.get("never_worse") is True for v in verdicts),
    }


def format_speed(verdicts: list[dict], title: str = "") -> str:
    """One line per set (verdict, right/wrong, never worse, wall time), then median / max."""
    lines = [title] if title else []
    for v in verdicts:
        right = bool(v["top1"]) and not v["wrong_acceptance"]
        nw = {True: "yes", False: "NO", None: "n/a"}[v.get("never_worse")]
        t = "-" if v.get("seconds") is None else f"{v['seconds']:6.2f} s"
        lines.append(
            f"  {v['id']:<26} {v.get('frfs') or '?':>3} FRFs  {t:>9}  "
            f"{'right' if right else 'WRONG':<5}  never worse {nw:<3}  {describe(v)}"
        )
    fig = speed_figures(verdicts)
    if fig["median"] is not None:
        g = fig["goal"]
        lines.append(
            f"  wall time median / max {fig['median']:.2f} s / {fig['max']:.2f} s "
            f"(goal <= {g['median']:g} s / <= {g['max']:g} s: {'met' if fig['meets'] else 'NOT met'}); "
            f"right {fig['right']}/{fig['sets']}, never worse {fig['never_worse']}/{fig['sets']}"
        )
    return "\n".join(lines)
