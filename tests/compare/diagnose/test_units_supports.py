"""A screw held at both ends, diagnosed with a design that holds it at one.

The data are the library's own model FRFs (:func:`slides.compare.model_frf.model_frf`) of
``configs/hembrug100-measured.yaml`` with the z screw's ``supports: fixed-fixed`` and
``axial_stiffness.nut_position.v1`` on: the nut 0.60 m from the motor at z = 0, moving
towards the motor as z grows (rate -1), the far end's thrust bearing 0.8e9 N/m against
the drive end's 1.5e9 N/m (0.53 x: inside the 0.3-3 x of real bearings). Five z
positions, motor torque -> motor speed and motor angle -> slide position, 1 % complex
noise with the coherence an H1 estimator with 50 averages reports (as
tests/compare/synthetic.py). The nut passes the middle of the screw over the travel, so
the axial mode moves 152 -> 150 -> 152 -> 166 Hz: not monotonic, which no single thrust
end gives (its span compliance is linear in the nut position).

The diagnosis reads the design as it is (fixed-supported): the accepted unit must be the
nut-position effect with the setting ``supports: fixed-fixed`` and the arrangement said
in the design's words. The fitted values are recovered (the model is the library's own:
the tolerance is the fit's 4 sigma plus 1e-3 of the truth for the thinned data's
convergence).
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from slides.compare.diagnose import diagnose
from slides.compare.diagnose.results import DiagnoseOptions
from slides.compare.model_frf import model_frf
from slides.effects.registry import machine_from_data
from slides.io.readers.designs import load_machine
from slides.io.readers.manifest import load_measurements
from slides.model import paths

ROOT = Path(__file__).resolve().parents[3]
DESIGN = ROOT / "configs" / "hembrug100-measured.yaml"

#: the hidden arrangement and its continuous parameters (SI)
TRUTH = {"nut_position": 0.60, "nut_rate": -1.0, "far_end_stiffness": 0.8e9}
POSITIONS = (0.08, 0.16, 0.288, 0.40, 0.48)  # z [m]: Table 3.2's three and two more
KINDS = {
    "speed": ("motor_torque", "motor_speed", "(rad/s)/(N*m)"),
    "slide": ("motor_angle", "slide_position", "m/rad"),
}


def fixed_fixed_truth(machine):
    """``machine`` with the z screw held at both ends and the nut-position effect on."""
    data = paths.apply(machine, {"axes.z.screw.supports": "fixed-fixed"})
    data["effects"] = {
        "axial_stiffness": {
            "name": "axial_stiffness.nut_position.v1",
            "params": {"axes": ["z"], **TRUTH},
        }
    }
    return machine_from_data(data)


def write_library_data(folder: Path, truth, *, noise=0.01, seed=0) -> Path:
    """The truth's model FRFs at :data:`POSITIONS` as CSVs and a manifest; the manifest."""
    f = np.geomspace(10.0, 3000.0, 220)
    rng = np.random.default_rng(seed)
    entries = []
    for i, z in enumerate(POSITIONS):
        for kind, (inp, out, unit) in KINDS.items():
            frf = SimpleNamespace(
                input=inp, output=out, axis="z", x_position=0.02, z_position=z, frequency=f
            )
            h = model_frf(frf, truth)
            floor = 0.05 * np.median(np.abs(h))
            sigma = noise * np.sqrt(1 + (floor / np.abs(h)) ** 2)
            e = (
                sigma
                / np.sqrt(2)
                * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
            )
            h = h * (1 + e)
            coherence = 1 / (1 + 2 * 50 * sigma**2)
            rows = ["frequency_hz,real,imag,coherence"] + [
                f"{f[j]:.10g},{h[j].real:.10g},{h[j].imag:.10g},{coherence[j]:.8f}"
                for j in range(f.size)
            ]
            (folder / f"{kind}_{i}.csv").write_text("\n".join(rows) + "\n")
            entries.append(
                f"  - {{id: z_{kind}_{i}, file: {kind}_{i}.csv, input: {inp}, output: {out}, "
                f'unit: "{unit}", axis: z, x_position: 20 mm, z_position: {z * 1e3:g} mm, '
                f"position_label: P{i}}}"
            )
    manifest = folder / "manifest.yaml"
    manifest.write_text(
        "kind: measurements\nname: fixed-fixed\n"
        "description: a z screw held at both ends (library model FRFs, 1 % noise)\n"
        f"machine: {DESIGN}\ntravel: {{x: [0 mm, 200 mm], z: [0 mm, 500 mm]}}\n"
        "frfs:\n" + "\n".join(entries) + "\n"
    )
    return manifest


@pytest.fixture(scope="module")
def fixed_fixed_data(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fixed_fixed")
    machine = load_machine(DESIGN)
    return machine, write_library_data(folder, fixed_fixed_truth(machine))


@pytest.fixture(scope="module")
def diagnosed(fixed_fixed_data):
    machine, manifest = fixed_fixed_data
    return diagnose(
        machine, load_measurements(manifest), options=DiagnoseOptions(max_rounds=2), only=None
    )


def test_the_truth_moves_the_mode_as_no_single_thrust_end_can():
    from slides.effects import axial_stiffness as A
    from slides.effects.base import AxisContext
    from slides.physics import drive
    from slides.plant.mechanics import axis_mechanics

    truth = fixed_fixed_truth(load_machine(DESIGN)).axis("z")
    mech = axis_mechanics(truth)
    f = []
    for z in POSITIONS:
        p = A.Params(nut_position=TRUTH["nut_position"] - z, far_end_stiffness=8e8)
        m = A.mechanics(AxisContext("z", truth), mech, p)
        f.append(float(drive.structural_resonance_frequency(m.k, m.m1, m.m2)))
    assert 0 < int(np.argmin(f)) < len(f) - 1, f  # softest inside the travel


def test_fixed_fixed_is_accepted_with_its_settings_and_sentence(diagnosed):
    d = diagnosed
    first = d.rounds[0].accepted
    assert first is not None, [c.note for c in d.rounds[0]]
    assert first.effect == "axial_stiffness.nut_position.v1" and first.axis == "z"
    assert first.settings == {"supports": "fixed-fixed"}
    assert "held at both ends: supports fixed-fixed" in first.arrangement
    row = first.to_dict()
    assert row["settings"] == {"supports": "fixed-fixed"} and row["arrangement"]
    # the design's own arrangement (one thrust end) was tried beside it, not accepted
    own = [c for c in d.rounds[0] if c.effect == first.effect and c.axis == "z" and not c.settings]
    assert own and not own[0].accepted
    assert own[0].arrangement == ""
    # never worse
    assert first.error_after < first.error_before
    got = {q["field"]: q for q in first.parameters}
    for name, value in TRUTH.items():
        if name in got:
            q = got[name]
            tol = 4 * q["sigma"] + 1e-3 * abs(value)
            assert q["value"] == pytest.approx(value, abs=tol), (name, q)
    assert {"nut_position", "nut_rate"} <= set(got)


def test_the_text_says_the_arrangement(diagnosed):
    from slides.compare.report import diagnosis_text

    assert "the screw behaves as held at both ends: supports fixed-fixed" in diagnosis_text(
        diagnosed
    )
