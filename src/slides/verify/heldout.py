"""Held-out designs for the tuner's checks against brute force: a baseline design (the
shipped configs/hembrug100.yaml) with its screws, clocks, DSC, nut stiffness, slide mass
and effects changed, drawn with a fixed seed from the study's space, and the study's
best design with its nut stiffness stepped.
The tests (``tests/stages``) and the tuner benchmark (``tests/benchmarks/bench_tuner.py``)
draw from here, so both check the same designs; nothing here is used by the tuner."""

from __future__ import annotations

import numpy as np

from slides.model.design import Machine

#: effects that change the loop, with their default parameters
EFFECTS = {
    "torsion": {"name": "torsion.coupled_screw.v1"},
    "tool_structure": {"name": "tool_structure.tool_mode.v1"},
    "cross_coupling": {"name": "cross_coupling.other_axis.v1"},
}


def design(
    base: Machine,
    zd=32.0,
    zl=6.0,
    xd=32.0,
    xl=None,
    clocks=(500, 8000),
    dsc=False,
    nut=1.0,
    mass=1.0,
    effects=None,
    name="tuner-test",
) -> Machine:
    """``base`` (the shipped baseline) with z and x screws ``d-lead`` [mm], one clock
    pair and DSC for both axes, the nut stiffness and slide mass scaled, and ``effects`` (a design's
    ``effects:`` mapping)."""
    d = base.model_dump()
    d["name"] = name
    xl = zl if xl is None else xl
    for ax, dia, lead in (("z", zd, zl), ("x", xd, xl)):
        a = d["axes"][ax]
        a["screw"]["diameter"] = dia * 1e-3
        a["screw"]["lead"] = lead * 1e-3
        a["drive"]["position_clock"], a["drive"]["speed_clock"] = clocks
        a["drive"]["dsc"] = dsc
        a["stiffness"]["nut"]["stiffness"] *= nut
        a["masses"]["slide"] *= mass
    if effects:
        d["effects"] = effects
    return Machine.model_validate(d)


def study_designs(base: Machine, n: int, seed: int) -> list[tuple[str, Machine]]:
    """``n`` designs drawn with ``seed`` from the study's space: screws
    16-50 mm, leads 5-16 mm (one for both axes), both clock pairs, DSC on and off, nut
    stiffness +-15 %, slide mass +-10 %, each effect of :data:`EFFECTS` on or off."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        zd, xd = rng.uniform(16.0, 50.0, 2)
        lead = rng.uniform(5.0, 16.0)
        clocks = ((500, 8000), (1000, 16000))[rng.integers(2)]
        dsc = bool(rng.integers(2))
        nut, mass = rng.uniform(0.85, 1.15), rng.uniform(0.9, 1.1)
        effects = {k: v for k, v in EFFECTS.items() if rng.random() < 0.25}
        label = (
            f"z{zd:.0f}-{lead:.1f} x{xd:.0f} {clocks[0]}/{clocks[1]}{' DSC' if dsc else ''}"
            f" nut{nut:.2f} m{mass:.2f}{' +' + '+'.join(effects) if effects else ''}"
        )
        out.append(
            (
                label,
                design(base, zd, lead, xd, None, clocks, dsc, nut, mass, effects, f"held-out-{i}"),
            )
        )
    return out


def near_best(
    base: Machine, steps=(0.92, 0.94, 0.96, 0.98, 1.0, 1.02)
) -> list[tuple[str, Machine]]:
    """The study's best design (z 40-10, x 20-10, 1 kHz / 16 kHz, DSC) with its nut
    stiffness scaled (where a staircase tuner jumped)."""
    return [
        (
            f"best nut x{f:.2f}",
            design(base, 40, 10, 20, 10, (1000, 16000), True, nut=f, name=f"near-best-{i}"),
        )
        for i, f in enumerate(steps)
    ]
