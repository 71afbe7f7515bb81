"""Evaluate one case into a flat, JSON-ready record; failures become records too."""

from __future__ import annotations

import math
import time
import traceback
from typing import Any

import numpy as np

from slides.errors import SlidesError
from slides.model.design import Machine

STATUS_ORDER = ("feasible", "infeasible", "unstable", "failed")


def _r(x, nd=4):
    if x is None:
        return None
    x = float(x)
    return round(x, nd) if math.isfinite(x) else None


#: grid of the disturbance compliance recorded per case [rad/s]
_COMPLIANCE_OMEGA = 2 * math.pi * np.geomspace(1.0, 2000.0, 300)


def _compliance_peak(a) -> float | None:
    """Peak load-side compliance, cutting force -> slide, through the sampled cascade
    (thesis §2.3.2, fig. 4.19) [um/N]; None without a stable closed loop."""
    from slides.stages.closed_loop import sampled_compliance

    if not a.stable:
        return None
    c = sampled_compliance(a.blocks, a.closed_loop.gains, 1j * _COMPLIANCE_OMEGA)
    return _r(float(np.max(np.abs(c))) * 1e6, 5)


def record(machine: Machine) -> dict[str, Any]:
    """Run the pipeline on ``machine`` and flatten what a ranking needs."""
    from slides.pipeline import evaluate

    t0 = time.perf_counter()
    res = evaluate(machine)
    rec: dict[str, Any] = {
        "name": machine.name,
        "cutoff_hz": _r(res.cutoff_hz, 3),
        "cutoff_axis": res.cutoff_axis,
        "kxp_per_s": _r(res.shared_kxp, 3),
        "kxp_limiting_axis": res.limiting_axis,
    }
    z = machine.axes.z.drive
    rec.update(position_clock_hz=z.position_clock, speed_clock_hz=z.speed_clock, dsc=z.dsc)
    for name, a in res.axes.items():
        ax = machine.axis(name)
        cl = a.closed_loop
        rec[f"{name}_diameter_mm"] = _r(ax.screw.diameter * 1e3, 3)
        rec[f"{name}_lead_mm"] = _r(ax.screw.lead * 1e3, 3)
        rec[f"{name}_cutoff_hz"] = _r(a.cutoff_hz, 3)
        rec[f"{name}_locked_rotor_hz"] = _r(a.eigen.locked_rotor_frequency, 2)
        rec[f"{name}_mass_ratio"] = _r(a.eigen.mass_ratio, 4)
        rec[f"{name}_kxp_per_s"] = None if cl is None else _r(cl.gains.kxp, 3)
        rec[f"{name}_kvp"] = None if cl is None else _r(cl.gains.kvp, 6)
        rec[f"{name}_tn_ms"] = None if cl is None else _r(cl.gains.tn * 1e3, 4)
        rec[f"{name}_smooth"] = None if cl is None else cl.smooth
        for c in a.constraints.checks:
            rec[f"{name}_{c.name}_utilisation"] = _r(c.utilisation, 4)
        life = a.constraints.life
        rec[f"{name}_root_diameter_mm"] = _r(a.constraints.root_diameter * 1e3, 4)
        rec[f"{name}_life_hours"] = None if life is None else _r(life.hours, 1)
        rec[f"{name}_life_km"] = None if life is None else _r(life.km, 1)
        rec[f"{name}_compliance_peak_um_per_n"] = _compliance_peak(a)
    peaks = [rec[f"{n}_compliance_peak_um_per_n"] for n in res.axes]
    rec["compliance_peak_um_per_n"] = None if None in peaks else max(peaks)
    if not res.stable:
        status = "unstable"
    elif not res.feasible:
        status = "infeasible"
    else:
        status = "feasible"
    rec["status"] = status
    rec["reason"] = "; ".join(res.problems())
    rec["seconds"] = round(time.perf_counter() - t0, 5)
    return rec


def evaluate_payload(payload: tuple[str, str, dict]) -> tuple[str, dict]:
    """Worker entry point (picklable): ``(key, label, design dict) -> (key, record)``.

    Never raises for a bad design: the failure is the record.
    """
    key, label, data = payload
    try:
        machine = Machine.model_validate(data)
        rec = record(machine)
    except SlidesError as exc:
        rec = {"name": label, "status": "failed", "reason": exc.line()}
    except Exception as exc:  # a model bug must not end the sweep; keep its trace
        tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
        rec = {"name": label, "status": "failed", "reason": f"internal error: {tb}"}
    rec["name"] = label
    return key, rec


def evaluate_batch(payloads: list) -> list[tuple[str, dict]]:
    return [evaluate_payload(p) for p in payloads]
