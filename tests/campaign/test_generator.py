"""The campaign's generator is independent of slides and physical (docs/diagnose.md).

Fast: small truths, no diagnosis. tests/compare/diagnose/test_diagnose_campaign.py runs the campaign itself.
"""

from __future__ import annotations

import ast
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from campaign import cases, design, measure, run, score  # noqa: E402
from campaign import truth as tr  # noqa: E402

RUNNER = HERE.parents[1] / "tests" / "benchmarks" / "diagnose_campaign.py"
F = np.geomspace(5.0, 3000.0, 160)


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("path", sorted(HERE.glob("*.py")) + [RUNNER], ids=lambda p: p.name)
def test_campaign_imports_nothing_from_slides(path):
    assert "slides" not in _imports(path)


def test_import_check_sees_a_slides_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from slides.compare import diagnose\n")
    assert "slides" in _imports(bad)


# --------------------------------------------------------------------------- truths
@pytest.mark.parametrize("axis", ["z", "x"])
@pytest.mark.parametrize("structure", tr.STRUCTURES)
def test_nominal_truth_is_the_designs_two_mass_machine(axis, structure):
    """No hidden effect: the design's axial mode (eq. 1.33) within 0.2 % (the distributed
    nut interpolation at 40 elements), the FRFs within a few per cent of the two-mass
    model everywhere, for every damping form."""
    d = design.AXES[axis]
    for form in tr.DAMPING_FORMS:
        t = tr.Truth(d, structure=structure, damping=form, axial_elements=40)
        assert t.group_frequency("axial", 0.1) == pytest.approx(d.axial_frequency(), rel=2e-3)
        r = t.receptances(0.1, F)
        ref = design.two_mass_frfs(d, F)
        for ours, theirs in (("angle", "motor_angle"), ("slide", "slide_position")):
            err = np.abs(np.log(r[ours] / ref[theirs]))
            assert err.max() < 0.06, (form, ours, F[err.argmax()])
            assert np.sqrt(np.mean(err**2)) < 0.01, (form, ours)


def _torsion(**kw):
    base = dict(coupling_stiffness=1e4, gj_factor=1.3, nut_at_zero=0.6, elements=60)
    return tr.Torsion(**{**base, **kw})


@pytest.mark.parametrize("torsion", [None, _torsion()], ids=["rigid", "torsion"])
def test_lumped_and_distributed_truths_agree_at_low_frequency(torsion):
    d = design.Z
    lumped = tr.Truth(d, structure="lumped", torsion=torsion, tool=tr.Tool(0.05, 300.0))
    dist = replace(lumped, structure="distributed", axial_elements=120)
    f_top = 0.5 * d.axial_frequency() if torsion is None else 0.1 * lumped.torsional_frequency(0.2)
    f = np.geomspace(5.0, f_top, 40)
    a, b = lumped.receptances(0.2, f), dist.receptances(0.2, f)
    # 1.5 %: the screw on its thread root d1 (EA/L) holds 58 % of the chain's compliance
    # at the design span (47 % with d0), and the lumped form's one mass share for the
    # distributed screw mass is 1.25 % off at 86 Hz (0.7 x the axial mode; 0.7 % with d0)
    for k in a:
        assert np.abs(np.log(a[k] / b[k])).max() < 0.015, k
    # and they do differ where the structures differ (the distributed screw twists)
    if torsion is not None:
        g = np.geomspace(500.0, 3000.0, 60)
        a, b = lumped.receptances(0.2, g), dist.receptances(0.2, g)
        assert np.abs(np.log(a["angle"] / b["angle"])).max() > 0.1


@pytest.mark.parametrize("structure", tr.STRUCTURES)
def test_axial_mode_moves_with_position_only_with_the_nut_span_effect(structure):
    t = tr.Truth(design.Z, structure=structure, axial_elements=50)
    fixed = [t.group_frequency("axial", p) for p in (0.05, 0.25, 0.45)]
    assert fixed == pytest.approx([fixed[0]] * 3, rel=1e-9)
    moving = replace(t, nut_span=tr.NutSpan(0.65, -1))  # a = 0.6, 0.4, 0.2 m
    f = [moving.group_frequency("axial", p) for p in (0.05, 0.25, 0.45)]
    assert f[0] < f[1] < f[2]  # the span shortens: the chain stiffens
    assert f[2] / f[0] > 1.05
    if structure == "lumped":  # EA / a(p) in the chain, the design's nut damping c kept
        for p in (0.05, 0.45):
            ref = design.two_mass_frfs(replace(design.Z, effective_length=0.65 - p), F)
            r = moving.receptances(p, F)
            np.testing.assert_allclose(r["angle"], ref["motor_angle"], rtol=3e-3)
    other = replace(t, nut_span=tr.NutSpan(0.1, +1))  # a = 0.15 ... 0.55 m
    g = [other.group_frequency("axial", p) for p in (0.05, 0.25, 0.45)]
    assert g[0] > g[1] > g[2]


def test_delays_are_pure_phase_on_their_own_path():
    t = tr.Truth(design.Z, structure="lumped", torsion=_torsion())
    tp, tv = 4e-4, 2.5e-4
    d = replace(t, delay=tr.Delay(position=tp, speed=tv))
    a, b = d.frfs(0.2, F), t.frfs(0.2, F)
    w = 2 * np.pi * F
    for kind, delay in {"speed": tv, "slide_torque": tp, "slide_angle": tp - tv, "tool": 0}.items():
        ratio = a[kind] / b[kind]
        np.testing.assert_allclose(np.abs(ratio), 1.0, rtol=1e-9)
        np.testing.assert_allclose(ratio, np.exp(-1j * w * delay), atol=1e-9)


def test_encoder_head_cover_plate_and_motor_mount_are_seen_only_where_they_act():
    t = tr.Truth(design.Z, structure="distributed", axial_elements=40)
    plain = t.frfs(0.2, F)
    head = replace(t, outside=tr.Outside("encoder_head", 600.0, participation=0.2)).frfs(0.2, F)
    for kind in ("speed", "tool"):
        np.testing.assert_allclose(head[kind], plain[kind], rtol=1e-12)
    assert np.abs(np.log(head["slide_torque"] / plain["slide_torque"])).max() > 0.5
    mount = replace(t, outside=tr.Outside("motor_mount", 700.0, inertia_ratio=20.0))
    m = mount.frfs(0.2, F)
    for kind in ("slide_torque", "tool"):  # the housing reacts, the rotor is the same
        np.testing.assert_allclose(m[kind], plain[kind], rtol=1e-9)
    assert np.abs(np.log(m["speed"] / plain["speed"])).max() > 0.5
    assert mount.outside_frequency(0.2) == pytest.approx(700.0, rel=1e-6)
    plate = replace(t, outside=tr.Outside("cover_plate", 305.0, participation=0.3))
    c = plate.frfs(0.2, F)
    for kind in ("speed", "slide_torque", "slide_angle"):  # base-excited, at the tool only
        np.testing.assert_allclose(c[kind], plain[kind], rtol=1e-12)
    ratio = np.abs(c["tool"] / plain["tool"])
    assert ratio.max() > 2 and ratio[F > 1500].min() == pytest.approx(0.7, rel=0.02)


def test_tool_mode_is_strongest_at_the_tool():
    t = tr.Truth(design.Z, structure="lumped")
    tool = replace(t, tool=tr.Tool(0.05, 400.0, 0.02))
    a, b = tool.frfs(0.2, F), t.frfs(0.2, F)
    dev = {k: np.abs(np.log(a[k] / b[k])).max() for k in ("speed", "slide_torque", "tool")}
    assert dev["tool"] > 1.0
    assert dev["tool"] > 3 * dev["speed"]
    assert dev["tool"] > 3 * dev["slide_torque"]


def test_modal_form_of_a_one_mode_drive_train_is_a_dashpot_across_the_coupling():
    """The lumped drive train (rotor, coupling, rigid screw) has one elastic mode, at
    sqrt(k_c (1/J_m + 1/J_s)) when free at the nut: its modal damping matrix is then
    exactly 2 zeta / w k_c across the coupling, and nothing else."""
    tor = _torsion(damping_ratio=0.03)
    t = tr.Truth(design.Z, structure="lumped", damping="modal", torsion=tor)
    sys_ = t.assemble(0.2)
    _, c_modal = sys_.damped("modal", t.group_damping())
    c_rest = c_modal - design.Z.axial_damping / design.Z.chain() * sys_.stiffness["axial"]
    d = design.Z
    j_s = (1 - tor.coupling_split) * d.coupling_inertia + tor.hub_inertia + d.screw_inertia
    j_m = d.total_inertia - j_s
    w_free = math.sqrt(tor.coupling_stiffness * (1 / j_m + 1 / j_s))
    expected = 2 * 0.03 / w_free * sys_.stiffness["torsion"]
    np.testing.assert_allclose(c_rest, expected, atol=1e-12 * np.abs(expected).max())
    # the distributed screw has more modes: not one dashpot
    dist = replace(t, structure="distributed")
    sys_d = dist.assemble(0.2)
    c_d = sys_d.damped("modal", dist.group_damping())[1]
    kt = sys_d.stiffness["torsion"]
    assert np.count_nonzero(np.abs(c_d) > 1e-12 * np.abs(c_d).max()) > np.count_nonzero(kt)


def test_viscous_friction_flattens_the_motor_frf_at_low_frequency():
    t = tr.Truth(design.Z, structure="lumped")
    f = np.array([2.0, 5.0])
    s = 2j * np.pi * f
    plain = s * t.receptances(0.2, f)["angle"]
    motor = s * replace(t, friction=tr.Friction(motor=1e5)).receptances(0.2, f)["angle"]
    np.testing.assert_allclose(np.angle(plain), -np.pi / 2, atol=1e-3)  # 1 / (J s)
    # b / (2 pi M) = 8.6 Hz corner: the phase lifts towards 0, the magnitude drops
    assert np.all(np.angle(motor) > np.angle(plain) + 0.5)
    assert np.all(np.abs(motor) < np.abs(plain))


def _hand_fixed_fixed(d, a, length, k_far):
    """The two-mass estimate (eq. 1.33) of a fixed-fixed screw, by hand: the near bearing in
    series with EA / a and the far one with EA / (L - a), the two in parallel, then the nut."""
    k1 = 1 / (1 / d.bearing_support + a / (d.youngs_modulus * d.root_area))
    k2 = 1 / (1 / k_far + (length - a) / (d.youngs_modulus * d.root_area))
    k = 1 / (1 / (k1 + k2) + 1 / d.nut_stiffness)
    return math.sqrt(k * (d.m1 + d.m2) / (d.m1 * d.m2)) / (2 * math.pi)


@pytest.mark.parametrize("axis", ["z", "x"])
@pytest.mark.parametrize(("structure", "elements"), [("lumped", 40), ("distributed", 40),
                                                     ("distributed", 120)])  # fmt: skip
@pytest.mark.parametrize("far", [0.3, 3.0])
def test_fixed_fixed_axial_mode_is_the_two_spans_in_parallel(axis, structure, elements, far):
    """The axial mode against the hand formula at three positions. Lumped: the screw's
    axial DOF (2e-3 of rho A L) is the only difference, < 1e-5. Distributed: the nut is
    linearly interpolated inside an element, which leaves out at most the compliance
    xi (1 - xi) h / EA <= h / (4 EA) between the element's nodes, so the mode is high
    by at most k h / (8 EA) (k the chain stiffness) -- and not below the formula."""
    d = design.AXES[axis]
    ff = tr.FixedFixed(far * d.bearing_support, 0.6 if axis == "z" else 0.25, -1)
    t = tr.Truth(d, structure=structure, axial_elements=elements, fixed_fixed=ff)
    f = []
    for p in np.linspace(*d.travel, 3):
        ref = _hand_fixed_fixed(d, t.axial_nut(p), t.length, ff.far_support)
        f.append(t.group_frequency("axial", p))
        err = f[-1] / ref - 1
        if structure == "lumped":
            assert abs(err) < 1e-5
        else:
            bound = (
                t.chain_stiffness(p) * t.length / elements / (8 * d.youngs_modulus * d.root_area)
            )
            assert -1e-5 < err <= bound
    # the mode moves with the slide (the spans change), and the design's fixed-supported
    # screw is the limit of a far bearing of no stiffness
    assert max(f) / min(f) > 1.02
    loose = replace(t, fixed_fixed=replace(ff, far_support=1e-3))
    span = replace(t, fixed_fixed=None, nut_span=tr.NutSpan(ff.span_at_zero, ff.direction))
    np.testing.assert_allclose(
        loose.receptances(0.13, F)["slide"], span.receptances(0.13, F)["slide"], rtol=1e-6
    )


@pytest.mark.parametrize("structure", tr.STRUCTURES)
def test_rocking_mode_is_the_hand_model_of_a_pitching_slide(structure):
    """Rigid-body pitch of the slide (inertia m rho^2 on the guideways' stiffness), the nut
    acting e_nut below the centre of mass: the hand model (rotor mass m1 -- chain spring
    k -- the slide's two DOFs x, psi, the spring on x + e_nut psi) gives the coupled mode
    within 1e-4 (lumped: 1e-5; distributed: the 60-element screw's interpolation)."""
    d = design.Z
    e_nut = -0.06
    r = tr.Rocking(800.0, 0.03, gyration_radius=0.2, nut_offset=e_nut, encoder_offset=0.1,
                   tool_offset=0.25)  # fmt: skip
    t = tr.Truth(d, structure=structure, axial_elements=60, rocking=r)
    ip = d.m2 * 0.2**2
    m = np.diag([d.m1, d.m2, ip])
    b = np.array([1.0, -1.0, -e_nut])
    k = d.chain() * np.outer(b, b)
    k[2, 2] += ip * (2 * np.pi * 800.0) ** 2
    f_hand = np.sqrt(np.clip(sla.eigh(k, m, eigvals_only=True), 0, None)) / (2 * np.pi)
    assert t.rocking_frequency(0.2) == pytest.approx(
        f_hand[2], rel=1e-5 if structure == "lumped" else 1e-4
    )
    # seen at the scale and the tool; a drive line through the centre of mass does not
    # excite it at all
    plain = t.without("rocking").frfs(0.2, F)
    on = t.frfs(0.2, F)
    for kind in ("slide_torque", "tool"):
        assert np.abs(np.log(on[kind] / plain[kind])).max() > 0.5
    central = replace(t, rocking=replace(r, nut_offset=0.0)).frfs(0.2, F)
    for kind in central:
        np.testing.assert_allclose(central[kind], plain[kind], rtol=1e-9)


# --------------------------------------------------------------------------- noise
def test_noise_matches_its_nominal_sigma_and_the_coherence_agrees():
    rng = np.random.default_rng(1)
    f = np.geomspace(10.0, 3000.0, 20000)
    h = np.exp(1j * np.linspace(0, 3, f.size)) / f  # smooth: the floor adds only 1 %
    sigma, floor, nd = 0.03, 0.1, 40
    m, coh = measure.h1(f, h, rng, sigma=sigma, floor=floor, averages=nd)
    e = (m - h) / h
    expected = measure.noise_sigma(f, h, sigma=sigma, floor=floor)
    assert np.median(expected) == pytest.approx(sigma, rel=0.02)
    assert np.sqrt(np.mean(np.abs(e / expected) ** 2)) == pytest.approx(1.0, abs=0.03)
    assert np.all((coh > 0) & (coh <= 1))
    # Bendat & Piersol: random error of |H1| = sqrt(1 - g^2) / (|g| sqrt(2 n_d))
    implied = np.sqrt((1 - coh) / (coh * 2 * nd))
    assert np.median(implied) == pytest.approx(np.median(expected) / math.sqrt(2), rel=0.1)
    assert np.std(np.abs(m) / np.abs(h) - 1) == pytest.approx(
        np.sqrt(np.mean(expected**2) / 2), rel=0.05
    )


def test_noise_floor_raises_the_error_at_anti_resonances():
    """Two-mass anti-resonance: the error there is the floor's, away from it sigma's."""
    rng = np.random.default_rng(2)
    f = np.linspace(20.0, 300.0, 40000)
    s = 2j * np.pi * f
    w0 = 2 * np.pi * 100.0
    h = (s**2 + 2 * 0.01 * w0 * s + w0**2) / (
        s**2 * (s**2 + 2 * 0.02 * 1.5 * w0 * s + (1.5 * w0) ** 2)
    )
    m, coh = measure.h1(f, h, rng, sigma=0.02, floor=0.05, averages=50)
    e = np.abs(m / h - 1)
    expected = measure.noise_sigma(f, h, sigma=0.02, floor=0.05)
    dip = np.abs(f - 100.0) < 1.0
    far = np.abs(f - 100.0) > 60.0
    assert expected[dip].min() > 1.5 * 0.02  # |H| is ~1/23 of its envelope there
    assert np.sqrt(np.mean(e[dip] ** 2)) == pytest.approx(
        np.sqrt(np.mean(expected[dip] ** 2)), rel=0.2
    )
    assert np.sqrt(np.mean(e[far] ** 2)) < 1.5 * 0.02
    assert coh[dip].mean() < coh[far].mean()


def _lines(fmax=2000.0, lines=800, fmin=10.0):
    df = fmax / lines
    return np.arange(math.ceil(fmin / df), lines + 1) * df


def _two_mass(f):
    """A smooth two-mass position FRF (resonance 150 Hz, 3 %) [m/N]."""
    s = 2j * np.pi * f
    w = 2 * np.pi * 150.0
    return (2 * 0.03 * w * s + w**2) / (s**2 * (s**2 + 2 * 0.03 * w * s + w**2)) / 350.0


def test_lab_h1_is_the_frf_with_coherence_one_without_noise():
    f = _lines()
    h = _two_mass(f)
    out = measure.lab_h1(f, {"torque": np.ones_like(h), "scale": h}, {"x": ("torque", "scale")},
                         np.random.default_rng(0), noise={}, averages=3, fmax=2000.0, lines=800)  # fmt: skip
    est, coh = out["x"]
    np.testing.assert_allclose(est, h, rtol=1e-9)  # periodic excitation: no leakage
    np.testing.assert_allclose(coh, 1.0, atol=1e-9)
    with pytest.raises(ValueError, match="analyser lines"):
        measure.lab_h1(f + 0.1, {"torque": np.ones_like(h), "scale": h},
                       {"x": ("torque", "scale")}, np.random.default_rng(0), noise={},
                       averages=3, fmax=2000.0, lines=800)  # fmt: skip


def test_lab_h1_converges_as_averages_grow_with_the_textbook_bias_and_coherence():
    """Input noise n_x and output noise n_y (relative to their signals per record): H1's
    relative error has the variance (n_x^2 + n_y^2) / n_d (so it falls as 1 / sqrt(n_d)),
    the bias -n_x^2 / (1 + n_x^2) (H1 is biased low by input noise) and the coherence
    1 / ((1 + n_x^2)(1 + n_y^2)) (Bendat & Piersol, Random Data, 4th ed., §9.1-9.2)."""
    f = _lines(lines=1600, fmin=5.0)
    h = np.exp(-2j * np.pi * f * 1e-4) / (1 + f / 300.0)  # smooth: the envelope is |H|
    nx, floor = 0.2, 0.1
    ny = floor * measure.envelope(f, h) / np.abs(h)
    chans = {"torque": np.ones_like(h), "y": h}
    rms = {}
    for nd in (8, 128):
        est, coh = measure.lab_h1(f, chans, {"y": ("torque", "y")}, np.random.default_rng(nd),
                                  noise={"torque": nx, "y": floor}, averages=nd, fmax=2000.0,
                                  lines=1600)["y"]  # fmt: skip
        e = est / h - 1
        bias = -(nx**2) / (1 + nx**2)
        rms[nd] = np.sqrt(np.mean(np.abs(e - bias) ** 2 / ((nx**2 + ny**2) / nd)))
        if nd == 128:
            assert np.mean(e.real) == pytest.approx(bias, abs=0.004)
            expected = 1 / ((1 + nx**2) * (1 + ny**2))
            assert np.median(coh / expected) == pytest.approx(1.0, abs=0.01)
    # the error per line falls as 1 / sqrt(n_d): the normalised RMS stays ~1 (1600 lines:
    # +/- 2 % sampling; n_d = 8 a few % above, the finite-average excess of 1 / sum |X|^2)
    assert rms[128] == pytest.approx(1.0, abs=0.05)
    assert rms[8] == pytest.approx(1.0, abs=0.15)


# --------------------------------------------------------------------------- plan and files
@pytest.fixture(scope="module")
def plan18():
    """Two cases of every class (the name is from the nine-class plan)."""
    return cases.plan(2 * len(cases.CLASSES), seed=0)


def test_plan_is_deterministic_nested_and_balanced(plan18):
    counts = {label: sum(c.label == label for c in plan18) for label in cases.CLASSES}
    assert set(counts.values()) == {2}
    assert {c.truth.structure for c in plan18} == set(tr.STRUCTURES)
    assert {c.truth.damping for c in plan18} == set(tr.DAMPING_FORMS)
    # a case does not depend on how many are planned or which classes are chosen
    again = cases.plan(2, seed=0, classes=["outside", "torsion"])
    assert [c.id for c in again] == ["outside-000", "torsion-000"]
    assert again[1].truth == next(c.truth for c in plan18 if c.id == "torsion-000")
    assert again[0] == next(c for c in plan18 if c.id == "outside-000")
    assert cases.make_case("torsion", 0, seed=1).truth != again[1].truth
    spans = [c.truth.nut_span.direction for c in plan18 if c.truth.nut_span is not None]
    assert sorted(spans) == [-1, -1, 1, 1]  # nut_span-000/001, torsion+nut_span-000/001
    third = cases.make_case("outside", 2, seed=0)  # sub-types cycle with the index
    kinds = {c.subtype for c in plan18 if c.label == "outside"} | {third.subtype}
    assert kinds == set(cases.OUTSIDE_SUBTYPES)
    assert {c.subtype for c in plan18 if c.label == "rocking"} == set(cases.ROCKING_BANDS)
    assert {c.subtype for c in plan18 if c.label == "fixed_fixed"} == set(cases.FAR_BEARINGS)
    # the new classes are all lab-style and on both axes; the old ones partly lab-style
    new = [c for c in plan18 if c.label in cases.NEW_CLASSES]
    assert {c.measurement for c in new} == {"lab"} and {c.axis for c in new} == {"x", "z"}
    assert {c.measurement for c in plan18 if c.label not in cases.NEW_CLASSES} == {"h1", "lab"}


def test_plan_and_files_are_deterministic(tmp_path):
    a, b = cases.make_case("rocking", 1, seed=0), cases.make_case("rocking", 1, seed=0)
    assert a == b and a.measurement == "lab"
    for name, c in (("one", a), ("two", b)):
        measure.write_case(c, tmp_path / name)
    for f in sorted((tmp_path / "one").iterdir()):
        assert f.read_bytes() == (tmp_path / "two" / f.name).read_bytes(), f.name


def test_speed_plan_makes_12_frf_sets_of_every_class():
    sets = cases.speed_plan(12, seed=0)
    assert len(sets) == 12 and all(c.frf_count == 12 for c in sets)
    assert {c.label for c in sets} == set(cases.CLASSES)
    assert all(c.id.startswith("speed-") and not c.robust for c in sets)
    assert sets[3] == cases.speed_plan(4, seed=0)[3]  # nested, deterministic
    assert sets[3].truth != cases.make_case(sets[3].label, 0, seed=0).truth  # own stream


def test_planned_effects_are_visible_and_within_their_ranges(plan18):
    for c in plan18:
        t = c.truth
        assert c.expected == cases.CLASSES[c.label]
        if t.torsion is not None:
            assert 5e3 <= t.torsion.coupling_stiffness <= 6e4
            assert t.torsional_frequency(c.mid_position) < 0.85 * c.grid["fmax"]
        if t.delay is not None:
            assert {c.subtype} <= set(cases.DELAY_PATHS)
            on = [v for v in (t.delay.position, t.delay.speed) if v]
            assert on and all(1e-4 <= v <= 1e-3 for v in on)
        if t.tool is not None:
            assert "tool" in c.kinds and 150 <= t.tool.frequency <= 700
        if c.label == "outside":
            assert t.outside.kind == c.subtype
            fo = c.outside_frequency()
            assert 1.5 * c.grid["fmin"] < fo < 0.8 * c.grid["fmax"]
        if c.label == "rocking":
            r = t.rocking
            lo = 700.0 if c.subtype == "near_800" else 200.0
            assert lo <= r.frequency <= 900 and 0.15 <= r.gyration_radius <= 0.3
            assert 0.03 <= abs(r.nut_offset) <= 0.1 and 0.05 <= abs(r.encoder_offset) <= 0.2
            assert 0.1 <= abs(r.tool_offset) <= 0.35
            assert "tool" in c.kinds and {"slide_angle", "slide_torque"} & set(c.kinds)
        if c.label == "fixed_fixed":
            ff = t.fixed_fixed
            ratio = ff.far_support / t.design.bearing_support
            assert (0.3 <= ratio <= 1.0) if c.subtype == "softer" else (1.0 <= ratio <= 3.0)
            f = [t.group_frequency("axial", p) for p in c.positions]
            assert max(f) / min(f) > 1.015  # the mode moves (chain >= 4 %)
            assert c.settings == {"supports": "fixed-fixed"}
        for p in c.positions:
            assert 0 < t.axial_nut(p) <= t.length


def test_write_case_makes_a_manifest_the_csvs_and_the_truth(tmp_path):
    c = cases.make_case("outside", 1, seed=0)
    manifest = measure.write_case(c, tmp_path / c.id)
    m = yaml.safe_load(manifest.read_text())
    assert m["kind"] == "measurements"
    assert Path(m["machine"]).is_absolute() and Path(m["machine"]).name == "hembrug100.yaml"
    assert Path(m["machine"]).exists()
    assert len(m["frfs"]) == len(c.positions) * len(c.kinds)
    for entry in m["frfs"]:
        data = np.loadtxt(manifest.parent / entry["file"], delimiter=",", skiprows=1)
        assert data.shape == (c.frequency.size, 4)
        assert np.all(np.diff(data[:, 0]) > 0)
        assert np.all((data[:, 3] > 0) & (data[:, 3] <= 1))
        assert entry["axis"] == c.axis
    truth = json.loads((manifest.parent / "truth.json").read_text())
    assert truth["class"] == "outside" and truth["expected"] == []
    assert truth["outside_frequency"] == pytest.approx(c.outside_frequency())
    assert truth["parameters"]["outside"]["kind"] == c.subtype


# --------------------------------------------------------------------------- scoring
def _cand(effect, rnd, accepted=True, before=10.0, after=1.0):
    return {
        "effect": effect,
        "axis": "z",
        "round": rnd,
        "rank": 1,
        "accepted": accepted,
        "error_before": before,
        "error_after": after,
    }


def _truth(label, f0=None):
    return {"id": f"{label}-0", "class": label, "expected": list(cases.CLASSES[label]),
            "outside_frequency": f0}  # fmt: skip


def test_verdict_scores_the_goal_criteria():
    v = score.verdict(_truth("torsion"), {"candidates": [_cand("torsion.coupled_screw.v1", 1)]})
    assert v["top1"] and not v["wrong_acceptance"] and v["error_halved"]
    wrong = {"candidates": [_cand("tool_structure.tool_mode.v1", 1, before=10, after=8)]}
    v = score.verdict(_truth("torsion"), wrong)
    assert not v["top1"] and v["wrong_acceptance"] and v["error_halved"] is None
    assert v["said"] == "tool_structure.tool_mode.v1"
    # outside: an unexplained entry within 10 % and nothing accepted
    out = {"candidates": [], "unexplained": ["unexplained resonance near 655 Hz in the ..."]}
    assert score.verdict(_truth("outside", 600.0), out)["outside_unexplained"]
    far = {"candidates": [], "unexplained": [{"frequency": 700.0, "text": "near 700 Hz"}]}
    v = score.verdict(_truth("outside", 600.0), far)
    assert v["outside_unexplained"] is False and v["top1"] and v["said"] == "unexplained-only"
    two = {
        "candidates": [
            _cand("axial_stiffness.nut_position.v1", 2, after=0.5),
            _cand("torsion.coupled_screw.v1", 1, after=3.0),
            _cand("friction.viscous.v1", 2, accepted=False),
        ]
    }
    v = score.verdict(_truth("torsion+nut_span"), two)
    assert v["two_rounds"] and v["top1"] and v["said"] == "torsion.coupled_screw.v1"
    assert v["error_halved"]  # 10 dB before round 1, 0.5 dB after round 2
    failed = score.verdict(_truth("none"), None, error="timeout after 5 s")
    assert failed["said"] == "error" and not failed["top1"]


def test_verdict_scores_never_worse_and_the_fixed_fixed_settings():
    ok = {"candidates": [_cand("torsion.coupled_screw.v1", 1)], "error_before": 10.0,
          "error_after": 1.0}  # fmt: skip
    assert score.verdict(_truth("torsion"), ok)["never_worse"] is True
    # an accepted candidate that raises its error, or a final error above the first
    worse = {"candidates": [_cand("torsion.coupled_screw.v1", 1, before=1.0, after=1.2)]}
    v = score.verdict(_truth("torsion"), worse)
    assert v["never_worse"] is False and v["top1"] and score.failed(v)
    final = {**ok, "error_after": 10.5}
    assert score.verdict(_truth("torsion"), final)["never_worse"] is False
    assert score.verdict(_truth("none"), None, error="x")["never_worse"] is None
    # fixed-fixed: the nut-position effect, and supports fixed-fixed when settings are given
    ff = {**_truth("fixed_fixed"), "settings": {"supports": "fixed-fixed"}}
    nut = "axial_stiffness.nut_position.v1"

    def said(**settings):
        c = _cand(nut, 1)
        if settings:
            c["settings"] = settings["s"]
        return score.verdict(ff, {"candidates": [c]})

    assert said()["top1"] and said()["settings_right"]  # no settings key: the effect counts
    right = said(s={"supports": "fixed-fixed"})
    assert right["top1"] and right["settings_right"] and right["settings"]["supports"]
    wrong = said(s={"supports": "fixed-supported"})
    assert not wrong["top1"] and wrong["effect_named"] and wrong["settings_right"] is False
    assert said(s={})["settings_right"] is False
    fig = score.figures([right, wrong])
    assert fig["effect_named"]["hits"] == 2 and fig["settings_right"]["hits"] == 1
    assert score.verdict(_truth("torsion"), ok)["settings_right"] is None


def test_speed_figures_against_the_goal():
    vs = [score.verdict(_truth("torsion"), {"candidates": [_cand("torsion.coupled_screw.v1", 1)]},
                        seconds=t) for t in (2.0, 2.5, 5.5)]  # fmt: skip
    fig = score.speed_figures(vs)
    assert fig["median"] == 2.5 and fig["max"] == 5.5 and fig["meets"]
    assert not score.speed_figures([*vs, {**vs[0], "seconds": 6.5}])["meets"]
    assert "median / max 2.50 s / 5.50 s" in score.format_speed(vs)


def test_figures_and_confusion_count_cases():
    vs = [
        score.verdict(_truth("torsion"), {"candidates": [_cand("torsion.coupled_screw.v1", 1)]}),
        score.verdict(_truth("none"), {"candidates": [_cand("friction.viscous.v1", 1)]}),
        score.verdict(_truth("none"), {"candidates": []}),
    ]
    fig = score.figures(vs)
    assert fig["top1"]["hits"] == 2 and fig["top1"]["of"] == 3
    assert fig["wrong_acceptance"]["rate"] == pytest.approx(1 / 3)
    assert fig["goals"]["wrong_acceptance"] is False
    rows, cols, counts = score.confusion(vs)
    assert counts[("none", "friction")] == 1 and counts[("none", "none")] == 1
    assert "none" in score.format_confusion(vs)


# --------------------------------------------------------------------------- runner wiring
FAKE = """
import json, sys, time
from pathlib import Path
manifest = Path(sys.argv[3])
truth = json.loads((manifest.parent / "truth.json").read_text())
mode = truth["id"].split("-")[0]
if mode == "slow":
    time.sleep(30)
if mode == "bad":
    print("error[E100]: manifest.yaml: frfs: broken", file=sys.stderr)
    sys.exit(2)
cands = [{"effect": e, "round": i + 1, "accepted": True, "error_before": 5.0, "error_after": 1.0}
         for i, e in enumerate(truth["expected"])]
print(json.dumps({"candidates": cands, "unexplained": []}))
"""


def test_runner_records_results_timeouts_and_errors(tmp_path):
    fake = tmp_path / "fake_slides.py"
    fake.write_text(FAKE)
    folders = []
    for name, expected in (("good", ["torsion.coupled_screw.v1"]), ("slow", []), ("bad", [])):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "manifest.yaml").write_text("kind: measurements\n")
        truth = {"id": f"{name}-0", "class": "torsion" if expected else "none",
                 "expected": expected}  # fmt: skip
        (folder / "truth.json").write_text(json.dumps(truth))
        folders.append(folder)
    # the fake sees argv = [script, "diagnose", design, manifest, "--json"]
    vs = run.run_all(folders, workers=2, timeout=3.0, command=f"{sys.executable} {fake}")
    assert [v["id"] for v in vs] == ["good-0", "slow-0", "bad-0"]
    assert vs[0]["top1"] and vs[0]["said"] == "torsion.coupled_screw.v1"
    assert vs[1]["said"] == "error" and "timeout" in vs[1]["error"]
    assert vs[2]["said"] == "error" and "exit 2" in vs[2]["error"] and "E100" in vs[2]["error"]
    assert (folders[0] / "diagnose.json").exists()
