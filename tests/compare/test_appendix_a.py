"""Thesis Appendix A end to end: the diagnosis of the real data and results/appendix-a/.

The slow test runs the full real-data diagnosis (every registered effect) and checks that
the committed files are what the code computes; the others read the committed files (which
CI checks are current, `slides table --appendix-a --check`) and hold the verdict to what the
data and the general rules say.

Sources: the peak table is the thesis's Appendix A (Tables A.1-A.8); a peak frequency is
uncertain by one 3.9 Hz line (eq. 3.1), sigma = 3.9 / sqrt(12) Hz.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import pytest

from slides.compare import appendix_a as apx

ROOT = Path(__file__).resolve().parents[2]
FOLDER = ROOT / "results" / apx.FOLDER


@pytest.fixture(scope="module")
def summary():
    return apx.read_summary(ROOT)


def _peaks():
    text = (FOLDER / "peaks.csv").read_text(encoding="utf-8")
    return list(csv.DictReader(io.StringIO(text)))


def test_every_output_is_there():
    assert sorted(p.name for p in FOLDER.iterdir()) == sorted(apx.OUTPUTS)


def test_per_peak_evidence(summary):
    # every Appendix A row (152) and Table 3.3 row (4) has its line; a paired peak names
    # its model mode, frequency error and likelihood term, which is (error / sigma)^2 with
    # sigma = (3.9 Hz / sqrt 12) / f (eq. 3.1), to the 0.01 % the error is written with
    rows = _peaks()
    assert len(rows) == 156 == summary["n"]
    paired = [r for r in rows if r["paired"] == "True"]
    assert paired
    for r in paired:
        f = float(r["frequency_hz"])
        err = float(r["after_error_pct"]) / 100
        sigma = float(r["sigma_pct"]) / 100
        assert sigma == pytest.approx(3.9 / math.sqrt(12) / f, rel=2e-3)
        assert r["after_model_mode"] != ""
        term = float(r["after_term"])
        assert term == pytest.approx((math.log1p(err) / sigma) ** 2, rel=0.05, abs=0.6)
    unpaired = [r for r in rows if r["paired"] != "True"]
    cap = math.log(1.2)  # an unpaired peak counts as a 20 % miss
    for r in unpaired:
        f = float(r["frequency_hz"])
        sigma = 3.9 / math.sqrt(12) / f
        assert float(r["after_term"]) == pytest.approx((cap / sigma) ** 2, rel=1e-3)


def test_the_error_falls(summary):
    assert summary["error_after_pct"] < summary["error_before_pct"] / 2
    assert summary["unpaired_after"] < summary["unpaired_before"]


def test_the_304_308_hz_peaks_follow_the_general_rule(summary):
    # Appendix A: 304-308 Hz is seen at the tool in y at every position of series 7
    # (8 spectra; the plant models no y motion) and at the slide in z at z = 480 mm only
    # (5C, 5F, 5I); series 8, the tool in z, shows it at no position. No accepted unit
    # acting along z claims it: the peaks stay unpaired and are reported unexplained, the
    # y-only positions with the direction rule's reason.
    rows = [r for r in _peaks() if r["axis"] == "z" and 300 <= float(r["frequency_hz"]) <= 312]
    assert len(rows) == 11
    assert not any(r["paired"] == "True" for r in rows)
    y = [r for r in rows if r["direction"] == "y"]
    assert len(y) == 8 and all("a direction no effect of the model acts along" in r["reason"]
                               for r in y)  # fmt: skip
    assert not any(a["effect"] == "tool_structure.tool_mode.v1" and a["axis"] == "z"
                   for a in summary["accepted"])  # fmt: skip
    near = [
        u for u in summary["unexplained"] if u["kind"] == "peak" and 300 <= u["frequency_hz"] <= 312
    ]
    assert len(near) == 1
    text = near[0]["text"]
    assert "at the tool in z in 0 of 9 spectra" in text
    assert "a unit acting along z cannot explain them there" in text


def test_calibrated_on_a_e_i(summary):
    # docs/physics/measurement.md: calibrated on A, E, I (Table 3.2's diagonal), the six
    # other positions held out
    c = summary["calibration"]
    assert c["positions"] == ["A", "E", "I"]
    assert sorted(c["held_out"]) == list("BCDFGH")
    assert c["parameters"]


def test_the_docs_paragraph_is_made_from_the_results(summary):
    text = apx.paragraph(summary)
    for page in (ROOT / "docs" / "physics" / "measurement.md", ROOT / "README.md"):
        body = page.read_text(encoding="utf-8")
        if apx.BEGIN in body:
            assert text in body, page


@pytest.mark.slow
def test_the_real_data_diagnosis_is_what_results_hold():
    # the full diagnosis of the thesis's real data, every registered effect
    from slides.io.comparisons import load

    res = apx.compute(*load(ROOT / apx.DESIGN, ROOT / apx.MANIFEST))
    texts = apx.files(res)
    assert apx.stale_outputs(FOLDER, texts) == []
    d = res.diagnosis
    assert d.after.value < d.before.value
    assert all(m.term is not None for m in res.after.matches)
    # what a z tool mode at 306 Hz (what nearest-neighbour matching accepted; the
    # effect's other parameters at their defaults, as then) does on top of the final
    # model (docs/physics/measurement.md): it pairs the peaks at z = 480 mm but the
    # spectra of series 8 (the tool in z) lack the peak it puts there, the y peaks at
    # z = 160 and 288 mm (A, D, E, G, H) stay unpaired by the direction rule, and the
    # likelihood is worse than without it
    from slides.compare import residuals as rsd
    from slides.effects import registry

    tool = registry.get("tool_structure", "tool_structure.tool_mode.v1")
    spec = d.spec.with_values(d.free, d.values).switched_on(
        tool, "z", res.data.axes, settings={"frequency": 306.0}
    )
    ev = rsd.Objective(spec, (), res.data, d.fit_options).evaluate(())
    series8 = {u.source for u in ev.unseen if u.source.startswith("appendix_a:8")}
    assert len(series8) >= 5, series8
    y = [m for m in ev.matches if m.direction == "y" and 300 <= m.frequency <= 312]
    alone = sorted(m.position_label for m in y if not m.partner)
    assert alone == list("ADEGH") and all(m.reason for m in y if not m.partner)
    assert ev.chi2 > res.after.chi2
