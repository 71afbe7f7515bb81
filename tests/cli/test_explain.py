"""``slides explain`` wiring, JSON keys and exit codes."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from slides.cli import app

runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def _files(folder):
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.slow  # ~6 s: an explain of the x screw fields with its suggestions
def test_explain_json_keys(configs):
    r = invoke("explain", configs / "hembrug100.yaml", "--json", "--fields", "axes.x.screw.*")
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert list(data) == ["machine_cutoff_hz", "limited_by", "sensitivities", "suggestions"]
    assert data["machine_cutoff_hz"] > 0
    assert data["limited_by"]["sentence"].startswith("machine cut-off")
    assert set(data["limited_by"]["axes"]) == {"z", "x"}
    moving = [s for s in data["sensitivities"] if s["movable"]]
    assert moving
    for s in moving:
        assert {
            "field",
            "value",
            "unit",
            "elasticity",
            "cutoff_change_hz_per_10pct",
            "constraints",
            "smooth",
        } <= set(s)
        assert s["field"].startswith("axes.x.screw.")
    d0 = next(s for s in moving if s["field"] == "axes.x.screw.diameter")
    assert d0["value"] == 0.032 and d0["unit"] == "m"  # SI, not mm
    fixed = [s for s in data["sensitivities"] if not s["movable"]]
    assert any(s["field"] == "axes.x.screw.supports" for s in fixed)
    for g in data["suggestions"]:
        assert {"lever", "changes", "predicted_cutoff_hz", "actual_cutoff_hz", "gain_hz"} <= set(g)
        assert g["gain_hz"] > 0 and g["changes"]
        assert {"field", "value", "new_value"} <= set(g["changes"][0])


def test_explain_text(configs):
    r = invoke("explain", configs / "hembrug100.yaml", "--fields", "axes.x.masses.*")
    assert r.exit_code == 0, r.output
    assert "limited by" in r.stdout and "sensitivities" in r.stdout
    assert "axes.x.masses.slide" in r.stdout
    assert "kxp is bound by the" in r.stdout


def test_explain_bad_inputs_exit_2(configs, tmp_path):
    before = _files(tmp_path)
    r = invoke("explain", tmp_path / "missing.yaml")
    assert r.exit_code == 2
    assert r.output.count("\n") == 1 and r.output.startswith("error[")
    r = invoke("explain", configs / "hembrug100.yaml", "--fields", "no.such.*")
    assert r.exit_code == 2
    assert "error[" in r.output and "--fields" in r.output and r.output.count("\n") == 1
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\naxes: {z: {}}\n")
    r = invoke("explain", bad)
    assert r.exit_code == 2 and r.output.count("\n") == 1
    assert _files(tmp_path) == sorted([*before, "bad.yaml"])


def test_explain_infeasible_exit_3(configs, tmp_path):
    d = tmp_path / "tight.yaml"
    d.write_text(
        f"extends: {configs / 'hembrug100.yaml'}\n"
        "axes:\n  x:\n    constraints: {min_mass_ratio: 0.2}\n"
    )
    r = invoke("explain", d, "--fields", "axes.x.masses.slide")
    assert r.exit_code == 3, r.output
    assert "limited by" in r.stdout and "E220" in r.output


@pytest.mark.slow  # two explains of the study's best (~12 s)
def test_write_design_applies_the_best_suggestion(configs, tmp_path):
    """--write-design writes the best suggestion as a design that extends the input;
    `slides run` on it gives the cut-off explain reported (the study's best design)."""
    out = tmp_path / "best.yaml"
    src = configs / "examples" / "study-best.yaml"
    r = invoke("explain", src, "--json", "--fields", "axes.z.*", "--write-design", out)
    assert r.exit_code == 0, r.output
    best = json.loads(r.stdout)["suggestions"][0]
    text = out.read_text()
    assert "extends:" in text and "study-best.yaml" in text
    ran = invoke("run", out, "--json")
    assert ran.exit_code == 0, ran.output
    assert json.loads(ran.stdout)["cutoff_frequency_hz"] == pytest.approx(
        best["actual_cutoff_hz"], abs=1e-3  # run --json rounds to 1 mHz
    )
    again = invoke("explain", src, "--fields", "axes.z.masses.*", "--write-design", out)
    assert again.exit_code == 2 and out.read_text() == text  # never over an existing file
