"""The synthetic generator is independent of the fitting code and agrees with it when nothing
is hidden (the null case of the hidden-effect proof)."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from slides.compare import compare

HERE = Path(__file__).resolve().parent


def test_generator_imports_nothing_from_slides():
    # the proof needs a model written separately from the one that is fitted
    tree = ast.parse((HERE / "synthetic.py").read_text())
    mods = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            mods.add(node.module)
    assert not [m for m in mods if m.split(".")[0] == "slides"], mods
    assert {m.split(".")[0] for m in mods} <= {
        "__future__",
        "csv",
        "dataclasses",
        "pathlib",
        "numpy",
    }


def test_generator_two_mass_resonance_is_eq_1_33(syn):
    # identity: thesis eq. 1.33 with Table 2.3's z values, built as the generator builds
    # them (rigid drive, m1 = J (2 pi / l)^2, k the series chain), is the undamped
    # eigenfrequency of its rotor + slide matrices
    d = syn.DESIGN_Z
    ip = np.pi * d["diameter"] ** 4 / 32
    j = d["rotor_inertia"] + d["coupling_inertia"] + d["density"] * ip * d["length"]
    m1 = j * (2 * np.pi / d["lead"]) ** 2
    m2 = d["nut_mass"] + d["slide_mass"]
    k = syn._chain_stiffness(d["effective_length"])
    f_r = np.sqrt(k * (m1 + m2) / (m1 * m2)) / (2 * np.pi)
    mats = syn.matrices(syn.Hidden(), 0.3)
    lam = np.linalg.eigvals(np.linalg.solve(mats["mass"], mats["stiffness"])).real
    assert np.sqrt(lam.max()) / (2 * np.pi) == pytest.approx(f_r, rel=1e-9)
    assert f_r == pytest.approx(119.5, abs=0.05)  # the base model's z axial mode


def test_noise_and_coherence_follow_bendat_piersol(syn):
    # 1 % relative complex noise: the scatter of H/H_true - 1 is 1 % away from deep
    # anti-resonances; gamma^2 = 1 / (1 + 2 n_d sigma^2) = 0.990 there (n_d = 50)
    rng = np.random.default_rng(3)
    h_true = np.ones(20000, complex)
    h, coh = syn.noisy(h_true, rng)
    e = h / h_true - 1
    assert np.std(e) == pytest.approx(0.01 * np.sqrt(1 + 0.05**2), rel=0.03)  # 20000 draws: 1 %
    assert coh[0] == pytest.approx(1 / (1 + 100 * 1e-4 * (1 + 0.05**2)), rel=1e-9)


def test_null_case_matches_the_base_model_at_noise_level(dataset, machine):
    # nothing hidden: the library's two-mass model and the generator's lumped chain are
    # the same physics (Table 2.3), so the residual is the noise: about one sigma RMS
    # (the noise level is estimated from the data, model-free), 0.1-0.3 dB
    ds, ms = dataset("none")
    r = compare(machine, ms)
    assert r.summary.rms_sigma == pytest.approx(1.0, abs=0.35)
    assert r.summary.frf_db < 0.35
    assert all(not f.failing_bands for f in r.frfs)
    assert len(r.frfs) == 9 and not r.skipped
