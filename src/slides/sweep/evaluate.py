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
    rec = flatten(machine, res)
    rec["seconds"] = round(time.perf_counter() - t0, 5)
    return rec


def flatten(machine: Machine, res) -> dict[str, Any]:
    """The record of ``machine`` from its :class:`~slides.pipeline.MachineResult`;
    ``limited_by`` is the axis and tuning limit that bind the machine
    (:func:`slides.analyses.explain.limit_label`, e.g. ``z:peak``)."""
    from slides.analyses.explain import limit_label

    rec: dict[str, Any] = {
        "name": machine.name,
        "cutoff_hz": _r(res.cutoff_hz, 3),
        "cutoff_axis": res.cutoff_axis,
        "kxp_per_s": _r(res.shared_kxp, 3),
        "kxp_limiting_axis": res.limiting_axis,
        "limited_by": limit_label(res),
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
    return rec


def evaluate_payload(payload: tuple[str, str, dict]) -> tuple[str, dict]:
    """Worker entry point (picklable): ``(key, label, design dict) -> (key, record)``.

    Never raises for a bad design: the failure is the record.
    """
    key, label, data = payload
    try:
        machine = Machine.model_validate(data)
        rec = record(machine)
    except Exception as exc:
        rec = _failed(label, exc)
    rec["name"] = label
    return key, rec


def _failed(label: str, exc: BaseException) -> dict[str, Any]:
    if isinstance(exc, SlidesError):
        return {"name": label, "status": "failed", "reason": exc.line()}
    # a model bug must not end the sweep; keep its trace
    tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
    return {"name": label, "status": "failed", "reason": f"internal error: {tb}"}


def evaluate_batch(payloads: list, *, memory_budget: int | None = None) -> list[tuple[str, dict]]:
    """Worker entry point for a batch (picklable): the records of :func:`evaluate_payload`
    for ``(key, label, design)`` payloads (a design dict, or a validated ``Machine``),
    the designs' tuning vectorised across the batch
    (:func:`slides.pipeline.evaluate_many`); ``seconds`` is each case's share of the
    batch's time. Split into tuning batches of
    :func:`slides.stages.tuning.batch_size` designs within ``memory_budget`` [bytes].
    """
    from slides.pipeline import evaluate_many
    from slides.stages.tuning import MEMORY_BUDGET, batch_size

    budget = MEMORY_BUDGET if memory_budget is None else memory_budget
    size = batch_size(budget)
    out: list[tuple[str, dict]] = []
    for a in range(0, len(payloads), size):
        part = payloads[a : a + size]
        t0 = time.perf_counter()
        recs: dict[int, dict] = {}
        machines = []
        for i, (_, label, data) in enumerate(part):
            try:
                m = data if isinstance(data, Machine) else Machine.model_validate(data)
                machines.append((i, m))
            except Exception as exc:
                recs[i] = _failed(label, exc)
        results = evaluate_many([m for _, m in machines], memory_budget=budget)
        for (i, m), res in zip(machines, results, strict=True):
            try:
                if isinstance(res, BaseException):
                    raise res
                recs[i] = flatten(m, res)
            except Exception as exc:
                recs[i] = _failed(part[i][1], exc)
        share = round((time.perf_counter() - t0) / max(1, len(part)), 5)
        for i, (key, label, _) in enumerate(part):
            rec = recs[i]
            if "status" in rec and rec["status"] != "failed":
                rec["seconds"] = share
            rec["name"] = label
            out.append((key, rec))
    return out
