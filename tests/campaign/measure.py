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

Lab-style time-domain H1 (:func:`lab_h1`, the cases whose ``measurement`` is ``"lab"``).
What a test lab's analyser does, on time signals: periodic random excitation of the
motor torque (each of ``n_d`` blocks one period of a new random signal, flat over the
analyser's lines up to ``fmax``, the structure in steady state: its response is the
circular convolution of the torque with the truth's impulse response, computed as
``irfft(H X)``), every channel recorded with its own noise, and Welch-averaged H1 =
Pxy / Pxx with the coherence |Pxy|^2 / (Pxx Pyy) from ``scipy.signal.csd / welch /
coherence`` (rectangular window over one period: periodic excitation has no leakage, as
an analyser's periodic-random mode). Channels, all taken at once per position: the
measured torque (motor current x torque constant; white noise ``input``, 2-10 % of its
per-line level in each record -- input noise biases H1 low by ``1 / (1 + input^2)``),
the motor encoder's angle and speed, the linear scale and the tool accelerometer, each
with an output noise whose spectrum is ``floor`` (5-20 %; the encoder:
``encoder_floor``, 1-5 %) times the channel's 1/3-octave level (:func:`envelope`, as
above) in each record. The levels are per record (a signal-to-noise ratio of 14-26 dB
per line and record on the scale and the tool, 20-34 dB on the torque); the average of
``n_d`` = 20-100 records is ``sqrt(n_d)`` cleaner: 0.5-3 % errors away from
anti-resonances, as the frequency-domain model's ``sigma``. The
``slide_angle`` FRF is the H1 from the encoder-angle channel to the scale channel, so
the encoder's noise is its input noise. The lines written are those of ``fmax /
lines`` from ``fmin`` to ``fmax`` (800 lines, 1600 for the friction classes, whose
corner lies at 5-10 Hz).

Files (:func:`write_case`): one CSV per FRF (``frequency_hz, real, imag, coherence``),
``manifest.yaml`` in the schema of ``slides schema measurements`` (the machine is the
repository's configs/hembrug100.yaml by absolute path) and ``truth.json`` (class,
expected effects, every truth parameter, the outside-library mode's frequency).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import scipy.signal as ss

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


#: lab channels: which sensor each FRF kind reads as (input, output)
LAB_PAIRS = {
    "speed": ("torque", "speed"),
    "slide_angle": ("angle", "scale"),
    "slide_torque": ("torque", "scale"),
    "tool": ("torque", "tool"),
}


def lab_channels(sensors: dict[str, np.ndarray], frequency) -> dict[str, np.ndarray]:
    """Per motor torque, what each lab channel records (``torque`` 1; ``angle`` the motor
    encoder, ``speed`` its derivative, ``scale`` the linear encoder, ``tool`` the tool
    acceleration) from :meth:`.truth.Truth.sensors`."""
    s = 2j * np.pi * np.asarray(frequency, float)
    return {
        "torque": np.ones(s.size, complex),
        "angle": sensors["angle"],
        "speed": s * sensors["angle"],
        "scale": sensors["slide"],
        "tool": s**2 * sensors["tool"],
    }


def lab_h1(
    frequency,
    channels: dict[str, np.ndarray],
    pairs: dict[str, tuple[str, str]],
    rng: np.random.Generator,
    *,
    noise: dict[str, float],
    averages: int,
    fmax: float,
    lines: int,
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Lab-style time-domain H1 and coherence of ``pairs`` (module docstring).

    Parameters
    ----------
    frequency : array_like
        The analyser lines to return, multiples of ``fmax / lines`` [Hz] (increasing).
    channels : dict
        Channel name -> its response per unit excitation on ``frequency`` (``torque``
        is the excitation itself, 1).
    pairs : dict
        Result name -> (input channel, output channel).
    rng : numpy.random.Generator
    noise : dict
        Channel name -> noise level: for ``torque`` white at that share of its per-line
        level, for the others that share of the channel's :func:`envelope` [-].
    averages : int
        Number of blocks (periods) averaged, ``n_d`` (>= 2).
    fmax, lines : float, int
        The analyser's band [Hz] and lines (resolution ``fmax / lines``).

    Returns
    -------
    dict
        Result name -> (H1 on ``frequency``, coherence on ``frequency``).
    """
    f = np.asarray(frequency, float)
    df = fmax / lines
    k = np.rint(f / df).astype(int)
    if np.any(np.abs(k * df - f) > 1e-6 * df) or k.min() < 1 or k.max() > lines:
        raise ValueError("frequency must be analyser lines k * fmax / lines, 1 <= k <= lines")
    nperseg = 1 << int(math.ceil(math.log2(2.56 * lines)))  # the analyser's 2.56 x band
    fs = nperseg * df
    nd = int(averages)
    nl = nperseg // 2 + 1

    def spectrum(values):  # lines k of a one-period block, zero elsewhere
        out = np.zeros(nl, complex)
        out[k] = values
        return out

    def gauss(n):
        return (rng.standard_normal(n) + 1j * rng.standard_normal(n)) / math.sqrt(2)

    used = sorted({c for pair in pairs.values() for c in pair})
    level = {
        c: noise.get(c, 0.0) * (1.0 if c == "torque" else envelope(f, channels[c])) for c in used
    }
    records = {c: np.empty(nd * nperseg) for c in used}
    for b in range(nd):
        x = gauss(k.size)  # periodic random: a new random period per block
        for c in used:
            clean = x * channels[c]  # steady state: circular convolution, H X per line
            if c == "torque":  # white over the whole band up to fs / 2
                n = level[c] * gauss(nl)
                n[0] = n[0].real
                y = np.fft.irfft(spectrum(clean) + n, nperseg)
            else:
                y = np.fft.irfft(spectrum(clean + level[c] * gauss(k.size)), nperseg)
            records[c][b * nperseg : (b + 1) * nperseg] = y
    opts = dict(fs=fs, window="boxcar", nperseg=nperseg, noverlap=0, detrend=False)
    out = {}
    for name, (ci, co) in pairs.items():
        _, pxx = ss.welch(records[ci], **opts)
        _, pxy = ss.csd(records[ci], records[co], **opts)
        _, coh = ss.coherence(records[ci], records[co], **opts)
        out[name] = (pxy[k] / pxx[k], np.clip(coh[k], 0.0, 1.0))
    return out


def frf_id(case: Case, kind: str, i: int) -> str:
    return f"{case.axis}_{kind}_{i}"


def write_case(case: Case, folder, *, design: Path = DESIGN_FILE) -> Path:
    """Write ``case`` into ``folder`` (created); returns the manifest's path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    f = case.frequency
    c = list(CLASSES).index(case.label)
    lab = case.measurement == "lab"
    stream = (3 if lab else 1) + (10 if case.speed else 0)  # the speed sets: their own noise
    rng = np.random.default_rng([case.seed, c, case.index, stream])
    entries = []
    for i, p in enumerate(case.positions):
        if lab:
            nz = case.noise
            noise = {"torque": nz["input"], "angle": nz["encoder_floor"],
                     "speed": nz["encoder_floor"], "scale": nz["floor"], "tool": nz["floor"]}  # fmt: skip
            measured = lab_h1(
                f,
                lab_channels(case.truth.sensors(p, f), f),
                {kind: LAB_PAIRS[kind] for kind in case.kinds},
                rng,
                noise=noise,
                averages=nz["averages"],
                fmax=case.grid["fmax"],
                lines=case.grid["lines"],
            )
        else:
            frfs = case.truth.frfs(p, f)
            measured = {kind: h1(f, frfs[kind], rng, **case.noise) for kind in case.kinds}
        for kind in case.kinds:
            h, coh = measured[kind]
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
        "settings": case.settings,
        "measurement": case.measurement,
        "frfs": case.frf_count,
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
        "rocking_frequency": case.rocking_frequency(),
        "torsional_frequency": t.torsional_frequency(mid),
        "axial_frequency": {f"{p:g}": t.group_frequency("axial", p) for p in case.positions},
        "parameters": params,
    }
