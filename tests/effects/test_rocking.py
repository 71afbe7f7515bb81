"""rocking.pitch.v1: the slide pitching on its guideways, driven and seen off its centre of mass."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from slides.effects import registry
from slides.effects import rocking as R
from slides.model.effects import SLOTS
from slides.physics import rocking as rk
from slides.physics import substructure as sub
from slides.plant.spec import RockingSpec
from slides.plant.structural import Plant

from .conftest import hooked

W = 2 * np.pi * np.geomspace(1.0, 4000.0, 300)
S = 1j * W


def _spec(axes, name="z", **kw):
    """The two-mass spec of the baseline axis with the chain's damping off (undamped roots)."""
    return replace(axes[name][2].spec, **kw)


def test_registered_in_its_own_slot_after_hydrostatics():
    eff = registry.get("rocking", "rocking.pitch.v1")
    assert eff is R.EFFECT and eff.module == "slides.effects.rocking"
    assert SLOTS.index("hydrostatics") < SLOTS.index("rocking") < SLOTS.index("cross_coupling")
    assert eff.docs.startswith("``rocking.pitch.v1``") and "hydrostatics.rigid_body.v1" in eff.docs
    assert "1.9" in eff.source and "Altintas" in eff.source
    R.Params.model_validate(eff.null_values())


@pytest.mark.parametrize("name", ["z", "x"])
def test_the_null_leaves_the_plant_bit_identical(axes, name):
    # identity: zero offsets are the effect's off state; the hook returns the spec unchanged
    base = axes[name][2]
    on = hooked(axes, name, (R, R.Params(**R.EFFECT.null_values())))
    assert on.spec == base.spec and on.spec.rocking is None
    for inp in ("motor_torque", "slide_force", "tool_force"):
        a, b = on.frfs(W, inp), base.frfs(W, inp)
        assert all(np.array_equal(a[k], b[k]) for k in a)


#: the other structure effects the pitching slide is assembled with (slot/name, params)
OTHERS = {
    "rigid": [],
    "torsion": [("torsion/torsion.coupled_screw.v1", {})],
    "tool mode": [("tool_structure/tool_structure.tool_mode.v1", {})],
    "massless tool mode": [("tool_structure/tool_structure.tool_mode.v1", {"mass_fraction": 0})],
    "friction": [("friction/friction.viscous.v1", {"b1": 100.0, "b2": 500.0})],
    "guides": [("friction/friction.presliding.v1", {})],
    "hydrostatics": [("hydrostatics/hydrostatics.rigid_body.v1", {})],
    "other axis": [("cross_coupling/cross_coupling.other_axis.v1", {})],
    "tool mode and other axis": [
        ("tool_structure/tool_structure.tool_mode.v1", {}),
        ("cross_coupling/cross_coupling.other_axis.v1", {}),
    ],
}


@pytest.mark.parametrize("others", list(OTHERS))
def test_a_drive_line_through_the_centre_of_mass_leaves_the_pitch_unobservable(baseline, others):
    # the pitch modelled (a RockingSpec) but neither driven nor seen: every FRF equals the
    # substructured plant's without it (direct solve against eq. 2.5: 1e-9 is rounding; the
    # torsional shaft's floating receptances 1e-7), and the pitch mode is decoupled, at
    # sqrt(k_theta / J) exactly
    from slides.pipeline import axis_model

    base = axis_model(baseline, "z", effects=OTHERS[others]).plant
    p = RockingSpec(13.96, 13.96 * (2 * np.pi * 700.0) ** 2, 3000.0, 0.0, 0.0, 0.0)
    on = Plant(replace(base.spec, rocking=p))
    rtol = 1e-7 if others == "torsion" else 1e-9
    for inp in ("motor_torque", "slide_force", "tool_force"):
        a, b = on.frfs(W, inp), base.frfs(W, inp)
        for k in a:
            assert np.allclose(a[k], b[k], rtol=rtol, atol=rtol * np.abs(b[k]).max()), k
    extra = np.setdiff1d(np.round(on.modal_frequencies(), 6), np.round(base.modal_frequencies(), 6))
    assert extra == pytest.approx([p.frequency_hz], rel=1e-9)


def test_the_coupled_pitch_modes_are_the_hand_derived_eigenproblem(axes):
    # undamped, no guides: the motor held (zeros of torque -> motor angle) leaves nut and
    # slide on the chain k with the slide pitching, a 2-DOF eigenproblem in (x_c, theta):
    # M = [[m2a + m, -m h_d], [-m h_d, J + m h_d^2]], K = diag(k, k_theta) (Lagrange,
    # thesis eq. 1.9-1.11). The motor free adds m1 on the chain (3 DOF).
    spec = _spec(axes, c=0.0)
    h_d, rho, f = -0.15, 0.2, 800.0
    j = spec.m2b * rho**2
    k_theta = j * (2 * np.pi * f) ** 2
    pl = Plant(replace(spec, rocking=RockingSpec(j, k_theta, 0.0, h_d, 0.0, 0.0)))
    m, m2a, k = spec.m2b, spec.m2a, spec.k
    held_m = np.array([[m2a + m, -m * h_d], [-m * h_d, j + m * h_d**2]])
    held_k = np.diag([k, k_theta])
    free_m = np.zeros((3, 3))
    free_m[0, 0], free_m[1:, 1:] = spec.m1, held_m
    free_k = np.zeros((3, 3))
    free_k[:2, :2] = k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    free_k[2, 2] = k_theta
    for mm, kk, got in (
        (held_m, held_k, pl.poles_and_zeros()[1]),
        (free_m, free_k, pl.poles_and_zeros()[0]),
    ):
        lam = np.linalg.eigvals(np.linalg.solve(mm, kk)).real
        want = np.sort(np.sqrt(lam[lam > 1e-6 * lam.max()]))
        w = np.sort(np.abs(got[got.imag > 0]))
        assert w == pytest.approx(want, rel=1e-9)
    # the coupling is real: the held pitch mode moves off sqrt(k_theta / J) (the contact
    # point's inertia m h_d^2 lowers it, the chain stiffens the nut's side)
    assert abs(pl.modal_frequencies()[-1] / f - 1) > 1e-3


def test_the_direct_solve_is_the_substructured_plant(axes):
    # identity: substructure B of the pitching slide, slides.physics.rocking.slide_receptances
    # at the drive line, scale and tool, joined to A by eq. 2.5 (motor, interface force,
    # then each channel from the interface force), equals the direct solve of the assembled
    # matrices (rounding: 1e-9)
    from slides.effects import torsion as T

    for steps in ((), ((T, T.Params()),)):
        base = hooked(axes, "z", *steps)
        j = base.spec.m2b * 0.2**2
        p = RockingSpec(
            j, j * (2 * np.pi * 750.0) ** 2, 2 * 0.04 * j * 2 * np.pi * 750.0, -0.12, -0.04, 0.3
        )
        pl = Plant(replace(base.spec, rocking=p))
        y11a, y12a, y21a, y22a, _, _ = base.substructure_receptances(S)
        yb = rk.slide_receptances(
            S,
            base.spec.m2b,
            p.inertia,
            p.stiffness,
            p.damping,
            p.drive_offset,
            [p.drive_offset, p.scale_offset, p.tool_offset],
        )
        y11, _, _ = sub.join(y11a, y12a, y21a, y22a, yb[0], yb[0])
        nut = y21a / (y22a + yb[0])
        got = pl.response(S)
        for key, want in (
            ("motor_angle", y11),
            ("nut_force", nut),
            ("slide_position", yb[1] * nut),
            ("tool_position", yb[2] * nut),
        ):
            rtol = 1e-7 if steps else 1e-9  # the torsional shaft's floating modes: 1e-7
            assert np.allclose(got[key], want, rtol=rtol, atol=0), key


def test_reciprocity_and_symmetry(axes):
    # Maxwell-Betti on the whole axis: a force on the drive line -> motor angle equals
    # motor torque -> the drive line's motion (the scale put on the drive line), and a force
    # at the tool point -> motor angle equals torque -> tool; the assembled matrices are
    # symmetric with a positive-definite mass and one rigid-body mode
    spec = _spec(axes)
    j = spec.m2b * 0.2**2
    p = RockingSpec(j, j * (2 * np.pi * 800.0) ** 2, 500.0, -0.1, -0.1, 0.25)
    pl = Plant(replace(spec, rocking=p))
    t, fs, ft = pl.response(S), pl.response(S, "slide_force"), pl.response(S, "tool_force")
    assert np.allclose(fs["motor_angle"], t["slide_position"], rtol=1e-9, atol=0)
    assert np.allclose(ft["motor_angle"], t["tool_position"], rtol=1e-9, atol=0)
    a = pl.assembled()
    for key in ("mass", "stiffness", "damping"):
        assert np.allclose(a[key], a[key].T, rtol=0, atol=1e-12 * np.abs(a[key]).max())
    assert np.all(np.linalg.eigvalsh(a["mass"]) > 0)
    ev = np.linalg.eigvalsh(a["stiffness"])
    assert np.sum(np.abs(ev) < 1e-9 * ev.max()) == 1 and ev.min() > -1e-9 * ev.max()


def test_channels_read_translation_plus_offset_times_pitch(axes):
    # every channel on the slide is x + h theta of one motion: with B free (no guides), the
    # tool over the centre-of-mass reading is 1 + h_t h_d m s^2 / (J s^2 + c s + k_theta)
    # exactly; signs: a drive line below the centre of mass (h_d < 0) and the tool above
    # it (h_t > 0) make the tool move more than the centre of mass below the pitch mode
    # (the push's moment tips the top forward as the slide accelerates), a tool below it
    # less
    spec = _spec(axes)
    m = spec.m2b
    j = m * 0.2**2
    for h_t in (0.3, -0.3):
        p = RockingSpec(j, j * (2 * np.pi * 800.0) ** 2, 800.0, -0.1, 0.0, h_t)
        r = Plant(replace(spec, rocking=p)).response(S)
        ratio = r["tool_position"] / r["slide_position"]
        want = 1 + h_t * p.drive_offset * m * S**2 / (j * S**2 + p.damping * S + p.stiffness)
        assert np.allclose(ratio, want, rtol=1e-9, atol=0)
        low = W < 2 * np.pi * 400.0
        assert np.all((ratio[low].real > 1) == (h_t > 0))


def test_composes_with_hydrostatics_and_the_other_structure_effects(axes, design_yaml):
    # different slots: the one-way hydrostatic modes at the tool and the two-way pitch may
    # both be on; with torsion, a tool mode and the other axis's mode every FRF is finite
    # and the closed loops of the whole chain are stable
    from slides.pipeline import evaluate

    m = design_yaml(
        """
        effects:
          torsion: torsion.coupled_screw.v1
          tool_structure: tool_structure.tool_mode.v1
          hydrostatics: hydrostatics.rigid_body.v1
          rocking: {name: rocking.pitch.v1, params: {frequency: 800 Hz, drive_offset: -120 mm}}
          cross_coupling: cross_coupling.other_axis.v1
        """
    )
    r = evaluate(m)
    assert r.stable
    for name in ("z", "x"):
        pl = r.axes[name].plant
        assert pl.spec.rocking is not None and pl.spec.rigid_body is not None
        for inp in ("motor_torque", "slide_force", "tool_force"):
            assert all(np.all(np.isfinite(v)) for v in pl.frfs(W, inp).values())
        # the hydrostatic modes stay one-way: the rigid body adds tool motion only
        alone = Plant(replace(pl.spec, rigid_body=None)).response(S)
        both = pl.response(S)
        assert np.array_equal(alone["motor_angle"], both["motor_angle"])
        tool = [f"tool_position_{d}" for d in "xyz"]
        assert any(not np.allclose(alone[k], both[k]) for k in tool)


def test_bounds_are_physical():
    with pytest.raises(ValueError):
        R.Params(frequency="10 Hz")
    with pytest.raises(ValueError):
        R.Params(drive_offset="1.5 m")
    with pytest.raises(ValueError):
        R.Params(damping_ratio=0.5)
    p = R.Params(drive_offset="-80 mm", frequency="0.8 kHz")
    assert p.drive_offset == pytest.approx(-0.08) and p.frequency == pytest.approx(800.0)


def test_the_spec_from_the_parameters(axes):
    # J = m2b rho^2, k_theta = J w^2, c_theta = 2 zeta J w (definitions of the parameters)
    spec = axes["z"][2].spec
    r = R.rocking_spec(spec, R.Params())
    assert r.inertia == pytest.approx(spec.m2b * 0.2**2, rel=1e-12)
    assert r.frequency_hz == pytest.approx(500.0, rel=1e-12)
    assert r.damping == pytest.approx(2 * 0.05 * r.inertia * 2 * np.pi * 500.0, rel=1e-12)
    assert (r.drive_offset, r.scale_offset, r.tool_offset) == (-0.1, -0.1, 0.25)


#: the hidden pitch of the diagnosis test: a slide rocking at 800 Hz on its guides, driven
#: 150 mm below its centre of mass, its scale 50 mm below and its tool 300 mm above it
TRUTH = {
    "frequency": 800.0,
    "damping_ratio": 0.04,
    "drive_offset": -0.15,
    "scale_offset": -0.05,
    "tool_offset": 0.3,
}
#: the measured transfers: the motor-side FRF, the linear scale per motor angle and the tool
KINDS = {
    "speed": ("motor_torque", "motor_speed", "(rad/s)/(N*m)"),
    "slide": ("motor_angle", "slide_position", "m/rad"),
    "tool": ("motor_torque", "tool_acceleration_z", "(m/s^2)/(N*m)"),
}


def _frf(inp, out, z, f):
    from types import SimpleNamespace

    return SimpleNamespace(
        input=inp, output=out, axis="z", x_position=0.02, z_position=z, frequency=f
    )


def test_the_measured_channels_read_the_scale_and_the_tool(baseline):
    # the comparison's FRFs (compare.model_frf) are the plant's channels: motor angle ->
    # slide position is the scale over the motor angle, torque -> tool acceleration s^2
    # times the tool point's motion
    from slides.compare.model_frf import model_frf
    from slides.pipeline import axis_model

    eff = [("rocking/rocking.pitch.v1", {**TRUTH, "axes": ["z"]})]
    f = np.geomspace(10.0, 2000.0, 50)
    s = 2j * np.pi * f
    r = axis_model(baseline, "z", effects=eff, position=(0.02, 0.3)).plant.response(s)
    slide = model_frf(_frf("motor_angle", "slide_position", 0.3, f), baseline, effects=eff)
    tool = model_frf(_frf("motor_torque", "tool_acceleration_z", 0.3, f), baseline, effects=eff)
    assert np.allclose(slide, r["slide_position"] / r["motor_angle"], rtol=1e-12, atol=0)
    assert np.allclose(tool, s * s * r["tool_position"], rtol=1e-12, atol=0)
    # and they differ from the rigid slide's by more than 1 % near the pitch mode
    rigid = model_frf(_frf("motor_angle", "slide_position", 0.3, f), baseline, effects=[])
    assert np.max(np.abs(slide / rigid - 1)) > 0.01


def test_diagnosis_names_the_rocking_slide(baseline, configs, tmp_path):
    # synthetic data from the library's own model with the effect on (compare.model_frf),
    # three z positions of Table 3.2, 1 % complex noise: the diagnosis restricted to the
    # slot names rocking.pitch.v1, and recovers its parameters within 4 sigma (the same
    # model: no model-form bias). The sign of all three heights together is not
    # observable (the transfers hold h_d^2, h_s h_d and h_t h_d).
    import csv

    from slides.compare.diagnose import diagnose
    from slides.compare.model_frf import model_frf
    from slides.io.readers.manifest import load_measurements

    eff = [("rocking/rocking.pitch.v1", {**TRUTH, "axes": ["z"]})]
    f = np.geomspace(10.0, 2000.0, 200)
    rng = np.random.default_rng(0)
    entries = []
    for i, z in enumerate((0.16, 0.288, 0.48)):
        for kind, (inp, out, unit) in KINDS.items():
            h = model_frf(_frf(inp, out, z, f), baseline, effects=eff)
            h = h * (1 + 0.01 * (rng.normal(size=h.size) + 1j * rng.normal(size=h.size)) / 2**0.5)
            with open(tmp_path / f"{kind}_{i}.csv", "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["frequency_hz", "real", "imag"])
                w.writerows(
                    [f"{a:.10g}", f"{b.real:.10g}", f"{b.imag:.10g}"]
                    for a, b in zip(f, h, strict=True)
                )
            entries.append(
                f"  - {{id: z_{kind}_{i}, file: {kind}_{i}.csv, input: {inp}, output: {out}, "
                f'unit: "{unit}", axis: z, x_position: 20 mm, z_position: {z * 1e3:g} mm}}'
            )
    manifest = tmp_path / "manifest.yaml"
    manifest.write_text(
        "kind: measurements\nname: rocking\ndescription: a rocking slide (synthetic)\n"
        f"machine: {(configs / 'hembrug100.yaml').resolve()}\nfrfs:\n" + "\n".join(entries) + "\n"
    )
    d = diagnose(baseline, load_measurements(manifest), only={"rocking"})
    first = d.rounds[0][0]
    assert first.effect == "rocking.pitch.v1" and first.axis == "z" and first.accepted
    assert first.error_after <= 0.1 * first.error_before and not d.unexplained
    got = {q["field"]: q for q in first.parameters}
    assert set(got) == set(TRUTH)
    sign = np.sign(got["drive_offset"]["value"] / TRUTH["drive_offset"])
    for name, truth in TRUTH.items():
        value = got[name]["value"] * (sign if name.endswith("offset") else 1)
        assert value == pytest.approx(truth, abs=4 * got[name]["sigma"] + 1e-6 * abs(truth)), name


def test_a_force_at_the_tool_acts_at_the_tool_point_of_a_pitching_slide(axes):
    # the disturbance stage's columns (stages.closed_loop.plant_columns) at the tool: a
    # cutting force on a pitching slide acts at the tool point (its moment pitches the
    # slide), so the tool's compliance is the plant's tool_force -> tool_position, not the
    # drive line's slide_force -> slide_position; by reciprocity (Maxwell-Betti) the force
    # at the tool turns the motor as a motor torque moves the tool
    from slides.stages import closed_loop as cl

    spec = _spec(axes)
    j = spec.m2b * 0.2**2
    p = RockingSpec(j, j * (2 * np.pi * 800.0) ** 2, 800.0, -0.1, 0.05, 0.3)
    plant = Plant(replace(spec, rocking=p))
    cols = cl.plant_columns(plant, S, point="tool")
    at_tool = plant.response(S, "tool_force")
    assert np.allclose(cols["y_F"], at_tool["tool_position"], rtol=1e-12, atol=0)
    assert np.allclose(cols["phi_F"], plant.response(S)["tool_position"], rtol=1e-6, atol=0)
    drive_line = plant.response(S, "slide_force")["slide_position"]
    assert np.max(np.abs(cols["y_F"] / drive_line - 1)) > 0.1  # the pitch matters at the tool


def test_a_pitch_seen_at_one_sensor_alone_is_not_the_slide_rocking():
    # a base-excited resonator at the scale (a reading head on its bracket) is imitated
    # exactly by a pitch with a tiny drive-line offset and one large sensor offset
    # (participation h_s h_d / rho^2): with both sensors measured, a rigid slide's pitch
    # must show at both
    both = {"slide_position", "tool_acceleration_z"}
    head = R.Params(drive_offset=-0.014, scale_offset=0.537, tool_offset=-0.0015)
    assert "alone" in R.not_this(head, both) and "the scale" in R.not_this(head, both)
    plate = R.Params(drive_offset=-0.023, scale_offset=0.0004, tool_offset=0.549)
    assert "the tool" in R.not_this(plate, both)
    # the campaign's rocking slides: both heights within a factor 7
    slide = R.Params(drive_offset=-0.0215, scale_offset=-0.054, tool_offset=-0.162)
    assert R.not_this(slide, both) == ""
    # with one of the two sensors not measured nothing can be said
    assert R.not_this(head, {"slide_position", "motor_speed"}) == ""


def test_a_drive_line_beyond_a_radius_of_gyration_is_not_a_feed_drive():
    # a fit that needs the nut 237 mm below the centre of mass of a slide of rho = 0.2 m
    # (the campaign's torsion set speed-torsion-000: a 1.83 kHz torsional mode seen at
    # the motor) is absorbing another mode; the campaign's pitching slides: |h_d| / rho
    # <= 0.67
    both = {"slide_position", "tool_acceleration_z"}
    far = R.Params(drive_offset=-0.237, scale_offset=0.169, tool_offset=0.225)
    assert "radii of gyration" in R.not_this(far, both)
    assert "radii of gyration" in R.not_this(far, {"motor_speed"})
    near = R.Params(drive_offset=-0.05, scale_offset=0.168, tool_offset=-0.181)
    assert R.not_this(near, both) == ""
    # only the height over the radius of gyration counts
    assert (
        R.not_this(R.Params(drive_offset=-0.3, gyration_radius=0.4, scale_offset=0.1), both) == ""
    )
