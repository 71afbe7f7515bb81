"""Turn pipeline results into JSON-ready dicts and readable text."""

from __future__ import annotations

import math

from slides.pipeline import AxisResult, MachineResult


def _f(x, nd=4):
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return round(x, nd)


def axis_dict(a: AxisResult) -> dict:
    e, m, cl = a.eigen, a.mechanics, a.closed_loop
    out = {
        "locked_rotor_frequency_hz": _f(e.locked_rotor_frequency),
        "structural_resonance_frequency_hz": _f(e.structural_resonance_frequency),
        "torsional_eq_2_2_hz": [_f(v, 1) for v in e.torsional_eq_2_2_hz],
        "mass_ratio": _f(e.mass_ratio, 5),
        "equivalent_rotary_mass_kg": _f(m.m1, 2),
        "translating_mass_kg": _f(m.m2, 2),
        "axial_stiffness_n_per_m": _f(m.k, 0),
        "screw_stiffness_n_per_m": _f(m.k_screw, 0),
        "nut_stiffness_n_per_m": _f(m.k_nut, 0),
        "damping_n_s_per_m": _f(m.c, 1),
        "cutoff_frequency_hz": _f(a.cutoff_hz, 3),
        "stable": a.stable,
    }
    if cl is not None:
        out.update(
            gains={
                "kxp_per_s": _f(cl.gains.kxp, 4),
                "kxp_m_per_min_per_mm": _f(cl.gains.kxp / (1000 / 60), 4),
                "kvp_n_m_s_per_rad": _f(cl.gains.kvp, 6),
                "tn_s": _f(cl.gains.tn, 7),
            },
            speed_loop={
                "phase_margin_deg": _f(cl.speed_margins.phase_margin_deg, 2),
                "gain_margin_db": _f(cl.speed_margins.gain_margin_db, 2),
                "crossover_hz": _f(cl.speed_margins.crossover_hz, 2),
                "nyquist_stable": cl.stable_speed,
            },
            position_loop={
                "phase_margin_deg": _f(cl.position_margins.phase_margin_deg, 2),
                "gain_margin_db": _f(cl.position_margins.gain_margin_db, 2),
                "crossover_hz": _f(cl.position_margins.crossover_hz, 2),
                "nyquist_stable": cl.stable_position,
            },
            peak_db=_f(cl.peak_db, 3),
            smooth=cl.smooth,
        )
    else:
        out["reason"] = a.tuning.reason if a.tuning else "not evaluated"
    if a.tuning is not None:
        out["tuning"] = {"reason": a.tuning.reason, "evaluations": a.tuning.evaluations}
    out["constraints"] = {
        c.name: {
            "utilisation": _f(c.utilisation, 4),
            "margin": _f(c.margin, 4),
            "ok": c.ok,
            "demand": _f(c.demand, 3),
            "capacity": _f(c.capacity, 3),
            "unit": c.unit,
            "reason": c.reason,
        }
        for c in a.constraints.checks
    }
    out["feasible"] = a.constraints.feasible
    return out


def machine_dict(r: MachineResult) -> dict:
    return {
        "name": r.machine.name,
        "cutoff_frequency_hz": _f(r.cutoff_hz, 3),
        "cutoff_axis": r.cutoff_axis,
        "stable": r.stable,
        "feasible": r.feasible,
        "shared_kxp_per_s": _f(r.shared_kxp, 4),
        "kxp_limiting_axis": r.limiting_axis,
        "problems": r.problems(),
        "axes": {name: axis_dict(a) for name, a in r.axes.items()},
        "plant_modes_hz": {
            name: [_f(x, 2) for x in a.plant.modal_frequencies()]
            for name, a in r.axes.items()
            if not a.plant.is_two_mass
        },
        "effects": [{"slot": s, "name": n, "source": src} for s, n, src in r.effects],
    }


def machine_text(r: MachineResult) -> str:
    lines = [f"{r.machine.name}: {r.machine.description}".rstrip(": ")]
    on = [f"{s}={n}" for s, n, _ in r.effects if n != "none"]
    lines.append(f"effects: {', '.join(on) if on else 'none'}")
    for name, a in r.axes.items():
        e, m, cl = a.eigen, a.mechanics, a.closed_loop
        s = a.blocks
        lines += [
            "",
            f"axis {name}  (screw {m.lead * 1e3:g} mm lead; clocks {1 / s.position_period:g} Hz / "
            f"{1 / s.speed_period:g} Hz; DSC {'on' if s.dsc else 'off'})",
            f"  m1 {m.m1:8.1f} kg   m2 {m.m2:6.1f} kg   mass ratio {e.mass_ratio:.3f}",
            f"  k  {m.k:8.3g} N/m (screw EA/L {m.k_screw:.3g}, nut {m.k_nut:.3g})   c {m.c:.3g} N s/m",
            f"  locked-rotor {e.locked_rotor_frequency:7.1f} Hz   structural resonance "
            f"{e.structural_resonance_frequency:7.1f} Hz   eq. 2.2 torsion "
            f"{e.torsional_eq_2_2_hz[0]:.0f}/{e.torsional_eq_2_2_hz[1]:.0f} Hz (as printed)",
        ]
        if not a.plant.is_two_mass:  # the structural plant of the effects
            f = [x for x in a.plant.modal_frequencies() if x < 5000]
            lines.append(
                "  plant modes with effects (< 5 kHz): " + ", ".join(f"{x:.0f}" for x in f) + " Hz"
            )
        if cl is None:
            lines.append(f"  closed loop: {a.tuning.reason if a.tuning else 'not evaluated'}")
        else:
            g = cl.gains
            cut = "unstable: no cut-off" if cl.cutoff_hz is None else f"{cl.cutoff_hz:.1f} Hz"
            lines += [
                f"  gains  kxp {g.kxp:.1f} 1/s ({g.kxp / (1000 / 60):.2f} (m/min)/mm)   "
                f"kvp {g.kvp:.4g} N m s/rad   Tn {g.tn * 1e3:.2f} ms",
                f"  speed loop    PM {cl.speed_margins.phase_margin_deg:5.1f} deg  GM "
                f"{cl.speed_margins.gain_margin_db:5.1f} dB  crossover {cl.speed_margins.crossover_hz:6.1f} Hz",
                f"  position loop PM {cl.position_margins.phase_margin_deg:5.1f} deg  GM "
                f"{cl.position_margins.gain_margin_db:5.1f} dB  crossover {cl.position_margins.crossover_hz:6.1f} Hz",
                f"  cut-off {cut}   peak {cl.peak_db:.2f} dB   smoothly declining "
                f"{'yes' if cl.smooth else 'no'}   Nyquist {'stable' if cl.stable else 'UNSTABLE'}",
            ]
        for c in a.constraints.checks:
            flag = "ok " if c.ok else "VIOLATED"
            lines.append(f"  {c.name:15s} utilisation {c.utilisation:6.3f}  {flag}  {c.reason}")
    lines.append("")
    if r.shared_kxp is not None:
        lines.append(f"shared kxp {r.shared_kxp:.1f} 1/s, set by axis {r.limiting_axis}")
    mc = r.cutoff_hz
    lines.append(
        f"machine cut-off: {'none' if mc is None else f'{mc:.1f} Hz (axis {r.cutoff_axis})'}; "
        f"{'feasible' if r.feasible else 'NOT feasible'}"
    )
    for p in r.problems():
        lines.append(f"  - {p}")
    return "\n".join(lines)
