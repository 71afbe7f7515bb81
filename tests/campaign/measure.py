"""Measurement realism: an H1 estimator with noise, and a case written as CSVs + manifest.

Noise model (:func:`h1`). The analyser averages ``n_d`` (20-100) spectra: the input
``X_k`` is complex Gaussian (random excitation), the output ``Y_k = H X_k + N_k`` with
output noise ``N_k`` of standard deviation ``sigma sqrt(|H|^2 + h_floor^2) sqrt(n_d - 1)``:
a part proportional to the response (``sigma``, 1-5 %: sensor and excitation jitter,
leakage) and a floor ``h_floor`` (1-6 % of the FRF's level within +/- 1/3 octave,
:func:`envelope`) that dominates in anti-resonances. Then ``H1 = sum Y_k X_k^* / sum
|X_k|^2`` has the relative complex error ``sigma sqrt(1 + (h_floor / |H|)^2)``
(``E[1 / sum |X|^2] = 1 / (n_d - 1)`` for ``n_d`` unit complex Gaussians), and the
coherence is the estimator's own ``|sum Y X^*|^2 / (sum |X|^2 sum |Y|^2)`` in (0, 1] --
consistent with the error by construction (Bendat & Piersol, *Random Data*, 4th ed.,
§9.2: the random error of ``|H1|`` is ``sqrt(1 - gamma^2) / (|gamma| sqrt(2 n_d))``).
A floor relative to the local level rather than to one number per FRF keeps the
steeply falling position FRFs (80 dB per decade above the axial mode) measurable where
a real test would make them so (by its excitation level and sensor choice).

Files (:func:`write_case`): one CSV per FRF (``frequency_hz, real, imag, coherence``),
``manifest.yaml`` in the schema of ``slides schema measurements`` (the machine is the
repository's configs/hembrug100.yaml by absolute path) and ``truth.json`` (class,
expected effects, every truth parameter, the outside-library mode's frequency).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from . import truth as tr
from .cases import CLASSES, Case

ROOT = Path(__file__).resolve().parents[2]
DESIGN_FILE = ROOT / "configs" / "hembrug100.yaml"


def envelope(frequency, h, *, width: float = 1.26) -> np.ndarray:
    """The largest ``|h|`` within ``[f / width, f * width]`` of every point (default: +/-
    1/3 octave): the level around a point, which a narrow anti-resonance does not lower."""
    f = np.asarray(frequency, float)
    mag = np.abs(np.asarray(h, complex))
    lo = np.searchsorted(f, f / width, side="left")
    hi = np.searchsorted(f, f * width, side="right")
    return np.array([mag[a:b].max() for a, b in zip(lo, hi, strict=True)])


def noise_sigma(frequency, h_true, *, sigma: float, floor: float) -> np.ndarray:
    """The relative complex error of :func:`h1` at every point,
    ``sigma sqrt(1 + (floor * envelope / |H|)^2)`` [-]."""
    mag = np.abs(np.asarray(h_true, complex))
    return sigma * np.sqrt(1 + (floor * envelope(frequency, h_true) / mag) ** 2)


def h1(frequency, h_true, rng: np.random.Generator, *, sigma: float, floor: float, averages: int):
    """(measured H1, coherence) of ``h_true`` on ``frequency`` (module docstring).

    Parameters
    ----------
    frequency : array_like
        Increasing frequencies [Hz] (for the floor's envelope).
    h_true : array_like of complex
        The true FRF.
    rng : numpy.random.Generator
    sigma : float
        Relative noise away from anti-resonances [-].
    floor : float
        Output noise floor as a share of the FRF's envelope (:func:`envelope`) [-].
    averages : int
        Number of averaged spectra ``n_d`` (>= 2).
    """
    h = np.asarray(h_true, complex)
    nd = int(averages)
    amp = noise_sigma(frequency, h, sigma=sigma, floor=floor) * np.abs(h) * np.sqrt(nd - 1)
    shape = (h.size, nd)
    x = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2)
    n = amp[:, None] * (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2)
    y = h[:, None] * x + n
    sxy = np.sum(y * np.conj(x), axis=1)
    sxx = np.sum(np.abs(x) ** 2, axis=1)
    syy = np.sum(np.abs(y) ** 2, axis=1)
    return sxy / sxx, np.abs(sxy) ** 2 / (sxx * syy)


def frf_id(case: Case, kind: str, i: int) -> str:
    return f"{case.axis}_{kind}_{i}"


def write_case(case: Case, folder, *, design: Path = DESIGN_FILE) -> Path:
    """Write ``case`` into ``folder`` (created); returns the manifest's path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    f = case.frequency
    rng = np.random.default_rng([case.seed, list(CLASSES).index(case.label), case.index, 1])
    entries = []
    for i, p in enumerate(case.positions):
        frfs = case.truth.frfs(p, f)
        for kind in case.kinds:
            h, coh = h1(f, frfs[kind], rng, **case.noise)
            name = f"{kind}_{i}.csv"
            data = np.column_stack([f, h.real, h.imag, coh])
            np.savetxt(
                folder / name,
                data,
                delimiter=",",
                header="frequency_hz,real,imag,coherence",
                comments="",
                fmt=["%.10g", "%.10g", "%.10g", "%.8f"],
            )
            inp, out, unit = tr.KINDS[kind]
            axis = case.axis
            xpos = p if axis == "x" else case.truth.design.other_position
            zpos = p if axis == "z" else case.truth.design.other_position
            entries.append(
                "\n".join(
                    [
                        f"  - id: {frf_id(case, kind, i)}",
                        f"    file: {name}",
                        f"    input: {inp}",
                        f"    output: {out.format(axis=axis)}",
                        f'    unit: "{unit}"',
                        f"    axis: {axis}",
                        f"    x_position: {xpos * 1e3:g} mm",
                        f"    z_position: {zpos * 1e3:g} mm",
                        f"    position_label: P{i}",
                    ]
                )
            )
    manifest = folder / "manifest.yaml"
    manifest.write_text(
        "kind: measurements\n"
        f"name: campaign-{case.id}\n"
        "description: diagnosis campaign case (tests/campaign, truth in truth.json)\n"
        f"machine: {Path(design).resolve()}\n"
        "travel: {x: [0 mm, 200 mm], z: [0 mm, 500 mm]}\n"
        "frfs:\n" + "\n".join(entries) + "\n",
        encoding="utf-8",
    )
    (folder / "truth.json").write_text(json.dumps(truth_record(case), indent=2), encoding="utf-8")
    return manifest


def truth_record(case: Case) -> dict:
    """What truth.json holds: the label, the expected effects and every parameter."""
    t = case.truth
    params = dataclasses.asdict(t)
    mid = case.mid_position
    return {
        "id": case.id,
        "class": case.label,
        "expected": list(case.expected),
        "subtype": case.subtype,
        "axis": case.axis,
        "structure": t.structure,
        "damping": t.damping,
        "robust": case.robust,
        "nominal_spread": case.nominal_spread,
        "seed": case.seed,
        "positions": list(case.positions),
        "kinds": list(case.kinds),
        "grid": case.grid,
        "noise": case.noise,
        "outside_frequency": case.outside_frequency(),
        "torsional_frequency": t.torsional_frequency(mid),
        "axial_frequency": {f"{p:g}": t.group_frequency("axial", p) for p in case.positions},
        "parameters": params,
    }
